//! The crate's one error type. Every variant names where the problem is: the file,
//! the record index and byte offset inside it, and the field or key at fault.

use std::path::PathBuf;

/// Which part of a TFRecord frame ended early.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FramePart {
    /// The 8-byte length plus its 4-byte CRC.
    Header,
    /// The payload bytes.
    Payload,
    /// The 4-byte CRC after the payload.
    PayloadCrc,
}

impl std::fmt::Display for FramePart {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Header => "header (length + length crc)",
            Self::Payload => "payload",
            Self::PayloadCrc => "payload crc",
        })
    }
}

/// Why a payload's protobuf bytes did not decode: from prost (tf.Example, and the
/// reference Scenario path), or from the schema-specific Scenario decoder, which
/// names the field path.
#[derive(Debug, thiserror::Error)]
pub enum ProtobufError {
    #[error(transparent)]
    Prost(#[from] prost::DecodeError),
    #[error(transparent)]
    Wire(#[from] crate::wire::WireError),
}

/// Errors of reading, decoding and writing WOMD files.
#[derive(Debug, thiserror::Error)]
pub enum WomdError {
    #[error("{path}: I/O error: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    #[error(
        "{path}: record {record} at byte {offset}: bad length CRC (stored {stored:#010x}, computed {computed:#010x}); framing lost, rest of file not read"
    )]
    LengthCrc {
        path: PathBuf,
        record: u64,
        offset: u64,
        stored: u32,
        computed: u32,
    },

    #[error(
        "{path}: record {record} at byte {offset}: bad payload CRC (stored {stored:#010x}, computed {computed:#010x}) over {length} bytes"
    )]
    PayloadCrc {
        path: PathBuf,
        record: u64,
        offset: u64,
        length: u64,
        stored: u32,
        computed: u32,
    },

    #[error(
        "{path}: record {record} at byte {offset}: truncated {part}: needed {needed} bytes, only {available} left in the file"
    )]
    Truncated {
        path: PathBuf,
        record: u64,
        offset: u64,
        part: FramePart,
        needed: u64,
        available: u64,
    },

    #[error("{path}: record {record} at byte {offset}: {kind} protobuf decode failed: {source}")]
    Protobuf {
        path: PathBuf,
        record: u64,
        offset: u64,
        kind: &'static str,
        #[source]
        source: ProtobufError,
    },

    #[error(
        "{path}: record {record} at byte {offset}: payload is neither a Scenario nor a tf.Example ({reason})"
    )]
    UnknownPayload {
        path: PathBuf,
        record: u64,
        offset: u64,
        reason: String,
    },

    #[error("{path}: record {record} at byte {offset}: tf.Example lacks required key `{key}`")]
    MissingKey {
        path: PathBuf,
        record: u64,
        offset: u64,
        key: String,
    },

    #[error(
        "{path}: record {record} at byte {offset}: key `{key}` is a {found}, expected a {expected}"
    )]
    WrongKeyType {
        path: PathBuf,
        record: u64,
        offset: u64,
        key: String,
        expected: &'static str,
        found: &'static str,
    },

    #[error("{path}: record {record} at byte {offset}: key `{key}` has {found} values, expected {expected}")]
    BadShape {
        path: PathBuf,
        record: u64,
        offset: u64,
        key: String,
        expected: usize,
        found: usize,
    },

    #[error("{path}: record {record} at byte {offset}: field `{field}`: {detail}")]
    InvalidField {
        path: PathBuf,
        record: u64,
        offset: u64,
        field: String,
        detail: String,
    },

    #[error("path spec `{spec}` matches no file{}", if .detail.is_empty() { String::new() } else { format!(" ({})", .detail) })]
    NoMatch { spec: String, detail: String },

    #[error("path spec `{spec}`: bad glob pattern: {source}")]
    BadPattern {
        spec: String,
        #[source]
        source: glob::PatternError,
    },

    #[error("cannot write scenario `{scenario}`: {detail}")]
    Unwritable { scenario: String, detail: String },
}

/// Crate-wide result alias.
pub type Result<T> = std::result::Result<T, WomdError>;

impl WomdError {
    /// Whether this error loses the record framing, so nothing after it in the file can be trusted.
    pub fn loses_framing(&self) -> bool {
        matches!(
            self,
            Self::LengthCrc { .. } | Self::Truncated { .. } | Self::Io { .. }
        )
    }
}
