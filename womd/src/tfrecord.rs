//! TFRecord framing: a streaming reader that verifies both masked CRC32C values of
//! every record, and a writer. A frame is `u64 length (LE)`, `u32 masked crc(length
//! bytes)`, `payload`, `u32 masked crc(payload)`.
//!
//! The reader never loads a whole file: it holds one record at a time and can reuse
//! the caller's buffer. In [`ReadMode::SkipCorrupt`] a record whose payload CRC is
//! bad is reported and skipped (its length framing was good, so the next record can
//! be found); a bad length CRC or a truncated frame ends the file, since framing is lost.

use std::fs::File;
use std::io::{BufReader, BufWriter, ErrorKind, Read, Write};
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{FramePart, Result, WomdError};

const HEADER_LEN: usize = 12;
const CRC_LEN: usize = 4;
const MASK_DELTA: u32 = 0xa282_ead8;
/// Read buffer size. Payloads larger than this bypass it and are read straight into
/// the record buffer, so a bigger one would only add a copy.
const READ_BUF_BYTES: usize = 64 << 10;

/// TFRecord's CRC mask: rotate right by 15 bits and add a constant (wrapping).
#[inline]
pub fn mask_crc(crc: u32) -> u32 {
    crc.rotate_right(15).wrapping_add(MASK_DELTA)
}

/// The masked CRC32C (Castagnoli) of `data`, as TFRecord stores it.
#[inline]
pub fn masked_crc32c(data: &[u8]) -> u32 {
    mask_crc(crc32c::crc32c(data))
}

/// Where a record sits: file, 0-based record index, byte offset of its frame.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize)]
pub struct RecordLocation {
    /// The file (`<memory>` for in-memory bytes).
    pub path: PathBuf,
    /// 0-based index of the record in the file.
    pub index: u64,
    /// Byte offset of the record's frame (its length field) in the file.
    pub offset: u64,
}

impl RecordLocation {
    /// A location for bytes that came from memory rather than a file.
    pub fn memory(index: u64) -> Self {
        Self {
            path: PathBuf::from("<memory>"),
            index,
            offset: 0,
        }
    }
}

impl std::fmt::Display for RecordLocation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} record {} (byte {})",
            self.path.display(),
            self.index,
            self.offset
        )
    }
}

/// One record's payload with its location.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Record {
    /// Where the record was read.
    pub location: RecordLocation,
    /// The payload bytes (CRC-checked).
    pub data: Vec<u8>,
}

/// How a reader treats a corrupt record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub enum ReadMode {
    /// The first error ends reading.
    #[default]
    Strict,
    /// Bad records are counted, reported and skipped where framing allows.
    SkipCorrupt,
}

/// Streaming TFRecord reader over any `Read` (a `BufReader<File>` from [`TfRecordReader::open`]).
pub struct TfRecordReader<R: Read> {
    inner: R,
    path: PathBuf,
    /// Bytes in the source, when known; lets a corrupt length be caught before allocating.
    size: Option<u64>,
    offset: u64,
    /// Byte offset of the frame being read (named by errors).
    frame_start: u64,
    index: u64,
    mode: ReadMode,
    finished: bool,
    records_ok: u64,
    records_bad: u64,
}

impl TfRecordReader<BufReader<File>> {
    /// Opens a file for streaming.
    pub fn open(path: &Path, mode: ReadMode) -> Result<Self> {
        let io = |source| WomdError::Io {
            path: path.to_path_buf(),
            source,
        };
        let file = File::open(path).map_err(io)?;
        let size = file.metadata().map_err(io)?.len();
        let mut r = Self::new(BufReader::with_capacity(READ_BUF_BYTES, file), path, mode);
        r.size = Some(size);
        Ok(r)
    }
}

impl<R: Read> TfRecordReader<R> {
    /// Wraps a reader; `path` is only used to name errors.
    pub fn new(inner: R, path: &Path, mode: ReadMode) -> Self {
        Self {
            inner,
            path: path.to_path_buf(),
            size: None,
            offset: 0,
            frame_start: 0,
            index: 0,
            mode,
            finished: false,
            records_ok: 0,
            records_bad: 0,
        }
    }

    /// Declares the total source size (enables early detection of impossible lengths).
    pub fn with_size(mut self, size: u64) -> Self {
        self.size = Some(size);
        self
    }

    /// The file this reader reads.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Records that passed both CRC checks so far.
    pub fn records_ok(&self) -> u64 {
        self.records_ok
    }

    /// Records reported as bad so far.
    pub fn records_bad(&self) -> u64 {
        self.records_bad
    }

    /// Whether reading has ended (end of file, or an error that ends it).
    pub fn is_finished(&self) -> bool {
        self.finished
    }

    /// Reads the next record into `buf` (cleared first) and returns its location;
    /// `Ok(None)` at the end. After an error, [`Self::is_finished`] tells whether
    /// another call can go on (only a payload CRC error in skip-corrupt mode allows it).
    pub fn read_next(&mut self, buf: &mut Vec<u8>) -> Result<Option<RecordLocation>> {
        if self.finished {
            return Ok(None);
        }
        let r = self.read_frame(buf);
        match &r {
            Ok(Some(_)) => self.records_ok += 1,
            Ok(None) => self.finished = true,
            Err(e) => {
                self.records_bad += 1;
                if e.loses_framing() || self.mode == ReadMode::Strict {
                    self.finished = true;
                }
            }
        }
        r
    }

    fn read_frame(&mut self, buf: &mut Vec<u8>) -> Result<Option<RecordLocation>> {
        let start = self.offset;
        self.frame_start = start;
        let record = self.index;
        let mut header = [0u8; HEADER_LEN];
        let got = self.read_full(&mut header)?;
        if got == 0 {
            return Ok(None);
        }
        if got < HEADER_LEN {
            return Err(self.truncated(FramePart::Header, HEADER_LEN as u64, got as u64));
        }
        let (len_bytes, crc_bytes) = header.split_at(8);
        let stored = u32::from_le_bytes([crc_bytes[0], crc_bytes[1], crc_bytes[2], crc_bytes[3]]);
        let computed = masked_crc32c(len_bytes);
        if stored != computed {
            return Err(WomdError::LengthCrc {
                path: self.path.clone(),
                record,
                offset: start,
                stored,
                computed,
            });
        }
        let mut len8 = [0u8; 8];
        len8.copy_from_slice(len_bytes);
        let length = u64::from_le_bytes(len8);
        let remaining = self.size.map(|s| s.saturating_sub(self.offset));
        if let Some(rem) = remaining {
            if length > rem {
                return Err(self.truncated(FramePart::Payload, length, rem));
            }
        }
        buf.clear();
        if remaining.is_some() {
            // The length is known to fit in the file, so reserving it is safe.
            buf.reserve_exact(length as usize);
        }
        let got = (&mut self.inner)
            .take(length)
            .read_to_end(buf)
            .map_err(|source| WomdError::Io {
                path: self.path.clone(),
                source,
            })? as u64;
        self.offset += got;
        if got < length {
            return Err(self.truncated(FramePart::Payload, length, got));
        }
        let mut crc = [0u8; CRC_LEN];
        let got = self.read_full(&mut crc)?;
        if got < CRC_LEN {
            return Err(self.truncated(FramePart::PayloadCrc, CRC_LEN as u64, got as u64));
        }
        self.index += 1;
        let stored = u32::from_le_bytes(crc);
        let computed = masked_crc32c(buf);
        if stored != computed {
            return Err(WomdError::PayloadCrc {
                path: self.path.clone(),
                record,
                offset: start,
                length,
                stored,
                computed,
            });
        }
        Ok(Some(RecordLocation {
            path: self.path.clone(),
            index: record,
            offset: start,
        }))
    }

    /// Fills `dst` as far as the source allows; returns the bytes read (short only at EOF).
    fn read_full(&mut self, dst: &mut [u8]) -> Result<usize> {
        let mut n = 0;
        while n < dst.len() {
            match self.inner.read(&mut dst[n..]) {
                Ok(0) => break,
                Ok(k) => n += k,
                Err(e) if e.kind() == ErrorKind::Interrupted => continue,
                Err(source) => {
                    return Err(WomdError::Io {
                        path: self.path.clone(),
                        source,
                    })
                }
            }
        }
        self.offset += n as u64;
        Ok(n)
    }

    fn truncated(&self, part: FramePart, needed: u64, available: u64) -> WomdError {
        WomdError::Truncated {
            path: self.path.clone(),
            record: self.index,
            offset: self.frame_start,
            part,
            needed,
            available,
        }
    }
}

impl<R: Read> Iterator for TfRecordReader<R> {
    type Item = Result<Record>;

    /// Yields records with fresh buffers; use [`TfRecordReader::read_next`] to reuse one.
    fn next(&mut self) -> Option<Self::Item> {
        let mut data = Vec::new();
        match self.read_next(&mut data) {
            Ok(Some(location)) => Some(Ok(Record { location, data })),
            Ok(None) => None,
            Err(e) => Some(Err(e)),
        }
    }
}

/// Writes TFRecord frames.
pub struct TfRecordWriter<W: Write> {
    inner: W,
    path: PathBuf,
    records: u64,
}

impl TfRecordWriter<BufWriter<File>> {
    /// Creates (truncates) a file.
    pub fn create(path: &Path) -> Result<Self> {
        let file = File::create(path).map_err(|source| WomdError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(Self::new(
            BufWriter::with_capacity(READ_BUF_BYTES, file),
            path,
        ))
    }
}

impl<W: Write> TfRecordWriter<W> {
    /// Wraps a writer; `path` is only used to name errors.
    pub fn new(inner: W, path: &Path) -> Self {
        Self {
            inner,
            path: path.to_path_buf(),
            records: 0,
        }
    }

    /// Appends one record.
    pub fn write_record(&mut self, payload: &[u8]) -> Result<()> {
        let len = (payload.len() as u64).to_le_bytes();
        let mut header = [0u8; HEADER_LEN];
        header[..8].copy_from_slice(&len);
        header[8..].copy_from_slice(&masked_crc32c(&len).to_le_bytes());
        let crc = masked_crc32c(payload).to_le_bytes();
        self.inner
            .write_all(&header)
            .and_then(|_| self.inner.write_all(payload))
            .and_then(|_| self.inner.write_all(&crc))
            .map_err(|source| WomdError::Io {
                path: self.path.clone(),
                source,
            })?;
        self.records += 1;
        Ok(())
    }

    /// Records written so far.
    pub fn records(&self) -> u64 {
        self.records
    }

    /// Flushes and returns the inner writer.
    pub fn finish(mut self) -> Result<W> {
        self.inner.flush().map_err(|source| WomdError::Io {
            path: self.path.clone(),
            source,
        })?;
        Ok(self.inner)
    }
}

/// Frames one payload into a new buffer (for tests and in-memory use).
pub fn frame_record(payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(payload.len() + HEADER_LEN + CRC_LEN);
    let len = (payload.len() as u64).to_le_bytes();
    out.extend_from_slice(&len);
    out.extend_from_slice(&masked_crc32c(&len).to_le_bytes());
    out.extend_from_slice(payload);
    out.extend_from_slice(&masked_crc32c(payload).to_le_bytes());
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    #[test]
    fn crc32c_and_mask_match_known_values() {
        // CRC-32C check value for "123456789" (RFC 3720 test vector).
        assert_eq!(crc32c::crc32c(b"123456789"), 0xe306_9283);
        // mask(0) is the bare delta; mask rotates right by 15 then adds it.
        assert_eq!(mask_crc(0), MASK_DELTA);
        assert_eq!(mask_crc(1), (1u32 << 17).wrapping_add(MASK_DELTA));
        assert_eq!(mask_crc(0x8000), 1u32.wrapping_add(MASK_DELTA));
    }

    #[test]
    fn empty_record_frame_matches_tensorflow_bytes() {
        // An empty payload: length 0, masked crc of 8 zero bytes, masked crc of nothing.
        let f = frame_record(&[]);
        assert_eq!(f.len(), 16);
        assert_eq!(&f[..8], &[0u8; 8]);
        assert_eq!(u32::from_le_bytes([f[12], f[13], f[14], f[15]]), MASK_DELTA);
    }

    #[test]
    fn writer_then_reader_round_trips_with_offsets() {
        let mut w = TfRecordWriter::new(Vec::new(), Path::new("mem"));
        for p in [&b"a"[..], b"", b"hello world"] {
            w.write_record(p).unwrap();
        }
        let bytes = w.finish().unwrap();
        let r = TfRecordReader::new(Cursor::new(bytes), Path::new("mem"), ReadMode::Strict);
        let recs: Vec<Record> = r.collect::<Result<_>>().unwrap();
        assert_eq!(recs.len(), 3);
        assert_eq!(recs[1].data, b"");
        assert_eq!(recs[2].data, b"hello world");
        assert_eq!(recs[0].location.offset, 0);
        assert_eq!(recs[1].location.offset, 17);
        assert_eq!(recs[2].location.offset, 33);
        assert_eq!(recs[2].location.index, 2);
    }

    #[test]
    fn payload_crc_error_is_skippable_in_skip_mode() {
        let mut bytes = frame_record(b"one");
        let mut bad = frame_record(b"two");
        bad[13] ^= 0x01;
        bytes.extend_from_slice(&bad);
        bytes.extend_from_slice(&frame_record(b"three"));
        let size = bytes.len() as u64;
        let r = TfRecordReader::new(
            Cursor::new(bytes.clone()),
            Path::new("m"),
            ReadMode::SkipCorrupt,
        )
        .with_size(size);
        let items: Vec<_> = r.collect();
        assert_eq!(items.len(), 3);
        assert!(matches!(
            items[1],
            Err(WomdError::PayloadCrc {
                record: 1,
                offset: 19,
                ..
            })
        ));
        assert_eq!(items[2].as_ref().unwrap().data, b"three");
        assert_eq!(items[2].as_ref().unwrap().location.index, 2);

        let strict: Vec<_> =
            TfRecordReader::new(Cursor::new(bytes), Path::new("m"), ReadMode::Strict).collect();
        assert_eq!(strict.len(), 2);
        assert!(strict[1].is_err());
    }
}
