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
    /// prost rejected the bytes.
    #[error(transparent)]
    Prost(#[from] prost::DecodeError),
    /// The schema-specific Scenario decoder rejected the bytes; names the field path and byte.
    #[error(transparent)]
    Wire(#[from] crate::wire::WireError),
}

/// Errors of reading, decoding and writing WOMD files.
#[derive(Debug, thiserror::Error)]
pub enum WomdError {
    /// Opening, reading, writing or listing a file or directory failed.
    #[error("{path}: I/O error: {source}")]
    Io {
        /// The file or directory at fault.
        path: PathBuf,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },

    /// A frame's length CRC does not match; framing is lost, so the file ends here.
    #[error(
        "{path}: record {record} at byte {offset}: bad length CRC (stored {stored:#010x}, computed {computed:#010x}); framing lost, rest of file not read"
    )]
    LengthCrc {
        /// File the record is in.
        path: PathBuf,
        /// 0-based index of the record in the file.
        record: u64,
        /// Byte offset of the record's frame in the file.
        offset: u64,
        /// Masked CRC32C stored after the length.
        stored: u32,
        /// Masked CRC32C computed over the 8 length bytes.
        computed: u32,
    },

    /// A payload's CRC does not match; the length was good, so skip-corrupt reading can go on.
    #[error(
        "{path}: record {record} at byte {offset}: bad payload CRC (stored {stored:#010x}, computed {computed:#010x}) over {length} bytes"
    )]
    PayloadCrc {
        /// File the record is in.
        path: PathBuf,
        /// 0-based index of the record in the file.
        record: u64,
        /// Byte offset of the record's frame in the file.
        offset: u64,
        /// Payload length in bytes.
        length: u64,
        /// Masked CRC32C stored after the payload.
        stored: u32,
        /// Masked CRC32C computed over the payload.
        computed: u32,
    },

    /// The file ends inside a frame; framing is lost.
    #[error(
        "{path}: record {record} at byte {offset}: truncated {part}: needed {needed} bytes, only {available} left in the file"
    )]
    Truncated {
        /// File the record is in.
        path: PathBuf,
        /// 0-based index of the record in the file.
        record: u64,
        /// Byte offset of the record's frame in the file.
        offset: u64,
        /// Which part of the frame is cut short.
        part: FramePart,
        /// Bytes that part needs.
        needed: u64,
        /// Bytes that were left in the file.
        available: u64,
    },

    /// The payload's protobuf bytes did not decode.
    #[error("{path}: record {record} at byte {offset}: {kind} protobuf decode failed: {source}")]
    Protobuf {
        /// File the record is in.
        path: PathBuf,
        /// 0-based index of the record in the file.
        record: u64,
        /// Byte offset of the record's frame in the file.
        offset: u64,
        /// The message being decoded: `"Scenario"` or `"tf.Example"`.
        kind: &'static str,
        /// Why the bytes did not decode.
        #[source]
        source: ProtobufError,
    },

    /// Payload auto-detection found neither Scenario fields nor a tf.Example feature map.
    #[error(
        "{path}: record {record} at byte {offset}: payload is neither a Scenario nor a tf.Example ({reason})"
    )]
    UnknownPayload {
        /// File the record is in.
        path: PathBuf,
        /// 0-based index of the record in the file.
        record: u64,
        /// Byte offset of the record's frame in the file.
        offset: u64,
        /// What the detection saw (from [`crate::decode::detect_payload`]).
        reason: String,
    },

    /// A tf.Example lacks a feature key the decoder requires.
    #[error("{path}: record {record} at byte {offset}: tf.Example lacks required key `{key}`")]
    MissingKey {
        /// File the record is in.
        path: PathBuf,
        /// 0-based index of the record in the file.
        record: u64,
        /// Byte offset of the record's frame in the file.
        offset: u64,
        /// The missing feature key, e.g. `state/past/x`.
        key: String,
    },

    /// A tf.Example feature holds a different list type than the decoder needs.
    #[error(
        "{path}: record {record} at byte {offset}: key `{key}` is a {found}, expected a {expected}"
    )]
    WrongKeyType {
        /// File the record is in.
        path: PathBuf,
        /// 0-based index of the record in the file.
        record: u64,
        /// Byte offset of the record's frame in the file.
        offset: u64,
        /// The feature key at fault.
        key: String,
        /// The list type needed: `float_list`, `int64_list` or `bytes_list`.
        expected: &'static str,
        /// The list type present (or `feature with no list`).
        found: &'static str,
    },

    /// A tf.Example feature has a different number of values than its shape requires.
    #[error("{path}: record {record} at byte {offset}: key `{key}` has {found} values, expected {expected}")]
    BadShape {
        /// File the record is in.
        path: PathBuf,
        /// 0-based index of the record in the file.
        record: u64,
        /// Byte offset of the record's frame in the file.
        offset: u64,
        /// The feature key at fault.
        key: String,
        /// Number of values the shape requires.
        expected: usize,
        /// Number of values present.
        found: usize,
    },

    /// A decoded field is missing or has a value the columnar form cannot hold (e.g. out of range).
    #[error("{path}: record {record} at byte {offset}: field `{field}`: {detail}")]
    InvalidField {
        /// File the record is in.
        path: PathBuf,
        /// 0-based index of the record in the file.
        record: u64,
        /// Byte offset of the record's frame in the file.
        offset: u64,
        /// Path of the field, e.g. `tracks[3].id`.
        field: String,
        /// What is wrong with it.
        detail: String,
    },

    /// An input path spec (file, directory, glob or `name@N`) expands to no file.
    #[error("path spec `{spec}` matches no file{}", if .detail.is_empty() { String::new() } else { format!(" ({})", .detail) })]
    NoMatch {
        /// The spec as given.
        spec: String,
        /// Why nothing matched (e.g. `no such file or directory`); may be empty.
        detail: String,
    },

    /// An input path spec is not a valid glob pattern.
    #[error("path spec `{spec}`: bad glob pattern: {source}")]
    BadPattern {
        /// The spec as given.
        spec: String,
        /// The glob parser's error.
        #[source]
        source: glob::PatternError,
    },

    /// A scenario cannot be written as a Scenario proto: array lengths that disagree with
    /// the counts, indices out of range, values that do not fit an int32, a tf.Example payload.
    #[error("cannot write scenario `{scenario}`: {detail}")]
    Unwritable {
        /// Id of the scenario.
        scenario: String,
        /// What prevents writing it.
        detail: String,
    },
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
