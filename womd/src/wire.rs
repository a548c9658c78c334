//! Protobuf wire-format primitives: a bounds-checked reader over one message's bytes,
//! the skipping of unknown fields (groups included), and the typed [`WireError`] that
//! names the field path. The rules follow the protobuf encoding spec as prost applies
//! them (10-byte varints with the overflow check on the last byte, keys up to
//! `u32::MAX`, field number 0 and wire types 6–7 invalid, a recursion budget of 100
//! shared by nested messages and groups), so that the schema-specific decoder in
//! [`crate::scenario_wire`] accepts exactly what the prost messages accept.
//! Also holds [`Fields`], the schema-free walker used to tell payload kinds apart.

use std::fmt;

/// Nesting budget of a decode, as prost counts it: every nested message and every
/// group level takes one; a field met with none left is an error.
pub(crate) const RECURSION_LIMIT: u32 = 100;

/// What is wrong with the bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum WireProblem {
    /// A varint runs past the end of its message.
    TruncatedVarint,
    /// A varint longer than 10 bytes, or one that overflows 64 bits.
    VarintOverflow,
    /// A fixed-width value or length-delimited field runs past the end of its message.
    Truncated {
        /// Bytes the value needs.
        needed: u64,
        /// Bytes left in the message.
        available: usize,
    },
    /// A field key above `u32::MAX`.
    KeyTooLarge(u64),
    /// Wire type 6 or 7.
    InvalidWireType(u8),
    /// Field number 0.
    ZeroFieldNumber,
    /// A known field with a wire type its declared type cannot have.
    WrongWireType {
        /// Name of the wire type the declared type needs (`varint`, `fixed64`,
        /// `length-delimited`, ...).
        expected: &'static str,
        /// The wire type found (0–5).
        found: u8,
    },
    /// A packed run whose length is not a multiple of the element width.
    PackedLength {
        /// Length of the packed run in bytes.
        len: usize,
        /// Width of one element in bytes.
        width: usize,
    },
    /// An end-group key with no open group, or closing a different one.
    UnmatchedEndGroup(u32),
    /// A group that is not closed before the end of its message.
    UnterminatedGroup(u32),
    /// More nested messages and groups than the recursion budget allows.
    RecursionLimit,
    /// A string field that is not UTF-8.
    NotUtf8,
}

impl fmt::Display for WireProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TruncatedVarint => f.write_str("truncated varint"),
            Self::VarintOverflow => f.write_str("varint longer than 10 bytes or over 64 bits"),
            Self::Truncated { needed, available } => {
                write!(
                    f,
                    "needs {needed} bytes, only {available} left in the message"
                )
            }
            Self::KeyTooLarge(k) => write!(f, "field key {k} is above u32::MAX"),
            Self::InvalidWireType(w) => write!(f, "invalid wire type {w}"),
            Self::ZeroFieldNumber => f.write_str("field number 0"),
            Self::WrongWireType { expected, found } => {
                write!(f, "wire type {found}, expected {expected}")
            }
            Self::PackedLength { len, width } => {
                write!(f, "packed run of {len} bytes is not a multiple of {width}")
            }
            Self::UnmatchedEndGroup(n) => {
                write!(f, "end-group key of field {n} with no such open group")
            }
            Self::UnterminatedGroup(n) => write!(f, "group of field {n} is not closed"),
            Self::RecursionLimit => write!(f, "nesting deeper than {RECURSION_LIMIT} levels"),
            Self::NotUtf8 => f.write_str("string is not UTF-8"),
        }
    }
}

/// One step of a field path.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Step {
    Field(&'static str),
    Unknown(u32),
    Index(usize),
}

#[derive(Debug, Clone, PartialEq, Eq)]
struct Inner {
    problem: WireProblem,
    /// Byte offset in the payload where the bad field's key starts (or the bad byte).
    at: usize,
    /// Innermost step first (steps are added while the error travels outwards).
    path: Vec<Step>,
}

/// A malformed protobuf payload: what is wrong, where, and the field path
/// (`tracks[12].states[40].center_x: truncated varint`). Boxed: the happy path
/// carries only a pointer-sized `Result`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WireError(Box<Inner>);

impl WireError {
    #[cold]
    pub(crate) fn new(problem: WireProblem, at: usize) -> Self {
        Self(Box::new(Inner {
            problem,
            at,
            path: Vec::new(),
        }))
    }

    /// Prefixes the path with a named field.
    #[cold]
    pub(crate) fn in_field(mut self, name: &'static str) -> Self {
        self.0.path.push(Step::Field(name));
        self
    }

    /// Prefixes the path with an element index (`[i]` of the field outside it).
    #[cold]
    pub(crate) fn at_index(mut self, i: usize) -> Self {
        self.0.path.push(Step::Index(i));
        self
    }

    #[cold]
    fn in_unknown(mut self, num: u32) -> Self {
        self.0.path.push(Step::Unknown(num));
        self
    }

    /// What is wrong with the bytes.
    pub fn problem(&self) -> &WireProblem {
        &self.0.problem
    }

    /// Byte offset in the payload.
    pub fn byte(&self) -> usize {
        self.0.at
    }

    /// The field path, outermost first, e.g. `tracks[12].states[40].center_x`
    /// (`<message>` for the top level itself, `#N` for an unknown field N).
    pub fn field_path(&self) -> String {
        let mut s = String::new();
        for step in self.0.path.iter().rev() {
            match step {
                Step::Index(i) => s.push_str(&format!("[{i}]")),
                Step::Field(n) => {
                    if !s.is_empty() {
                        s.push('.');
                    }
                    s.push_str(n);
                }
                Step::Unknown(n) => {
                    if !s.is_empty() {
                        s.push('.');
                    }
                    s.push_str(&format!("#{n}"));
                }
            }
        }
        if s.is_empty() {
            s.push_str("<message>");
        }
        s
    }
}

impl fmt::Display for WireError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: {} (payload byte {})",
            self.field_path(),
            self.0.problem,
            self.0.at
        )
    }
}

impl std::error::Error for WireError {}

pub(crate) type WireResult<T> = std::result::Result<T, WireError>;

/// A cursor over one message's bytes. `base` is where they start in the payload, so
/// errors report payload offsets.
#[derive(Clone, Copy)]
pub(crate) struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
    base: usize,
}

impl<'a> Reader<'a> {
    pub(crate) fn new(buf: &'a [u8]) -> Self {
        Self {
            buf,
            pos: 0,
            base: 0,
        }
    }

    #[inline(always)]
    pub(crate) fn at_end(&self) -> bool {
        self.pos >= self.buf.len()
    }

    /// The bytes not yet read.
    #[inline(always)]
    pub(crate) fn remaining(&self) -> &'a [u8] {
        &self.buf[self.pos.min(self.buf.len())..]
    }

    /// The body of the length-delimited value that starts here, if its length is the
    /// single byte `len` (< 128) and the body is all present; nothing is consumed.
    #[inline(always)]
    pub(crate) fn peek_short(&self, len: u8) -> Option<&'a [u8]> {
        let b = self.buf.get(self.pos..self.pos + 1 + usize::from(len))?;
        (b[0] == len).then(|| &b[1..])
    }

    /// Consumes a value of `len` bytes that [`Reader::peek_short`] returned.
    #[inline(always)]
    pub(crate) fn consume_short(&mut self, len: u8) {
        self.pos += 1 + usize::from(len);
    }

    /// Consumes the next byte if it is the one-byte key `key`.
    #[inline(always)]
    pub(crate) fn take_key_byte(&mut self, key: u8) -> bool {
        let hit = self.buf.get(self.pos) == Some(&key);
        self.pos += usize::from(hit);
        hit
    }

    /// Payload offset of the next byte.
    #[inline(always)]
    pub(crate) fn offset(&self) -> usize {
        self.base + self.pos
    }

    #[inline(always)]
    pub(crate) fn varint(&mut self) -> WireResult<u64> {
        if let Some(&b) = self.buf.get(self.pos) {
            if b < 0x80 {
                self.pos += 1;
                return Ok(u64::from(b));
            }
        }
        self.varint_slow()
    }

    #[inline(never)]
    fn varint_slow(&mut self) -> WireResult<u64> {
        let start = self.pos;
        let mut v = 0u64;
        for i in 0..10 {
            let Some(&b) = self.buf.get(self.pos) else {
                return Err(WireError::new(
                    WireProblem::TruncatedVarint,
                    self.base + start,
                ));
            };
            self.pos += 1;
            v |= u64::from(b & 0x7f) << (7 * i);
            if b < 0x80 {
                if i == 9 && b >= 2 {
                    break;
                }
                return Ok(v);
            }
        }
        Err(WireError::new(
            WireProblem::VarintOverflow,
            self.base + start,
        ))
    }

    /// A field key, checked only against `u32::MAX`; the caller's match accepts the
    /// keys it knows, everything else goes to [`Reader::other_field`], which checks
    /// the rest.
    #[inline(always)]
    pub(crate) fn key(&mut self) -> WireResult<u32> {
        if let Some(&b) = self.buf.get(self.pos) {
            if b < 0x80 {
                self.pos += 1;
                return Ok(u32::from(b));
            }
        }
        let at = self.offset();
        let k = self.varint_slow()?;
        u32::try_from(k).map_err(|_| WireError::new(WireProblem::KeyTooLarge(k), at))
    }

    #[inline(always)]
    pub(crate) fn take(&mut self, n: usize) -> WireResult<&'a [u8]> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.buf.len());
        match end {
            Some(end) => {
                let s = &self.buf[self.pos..end];
                self.pos = end;
                Ok(s)
            }
            None => Err(self.truncated(n as u64)),
        }
    }

    #[cold]
    fn truncated(&self, needed: u64) -> WireError {
        WireError::new(
            WireProblem::Truncated {
                needed,
                available: self.buf.len().saturating_sub(self.pos),
            },
            self.offset(),
        )
    }

    #[inline(always)]
    pub(crate) fn f64(&mut self) -> WireResult<f64> {
        match self.buf.get(self.pos..self.pos + 8) {
            Some(s) => {
                self.pos += 8;
                Ok(f64::from_le_bytes(s.try_into().unwrap_or([0; 8])))
            }
            None => Err(self.truncated(8)),
        }
    }

    #[inline(always)]
    pub(crate) fn f32(&mut self) -> WireResult<f32> {
        match self.buf.get(self.pos..self.pos + 4) {
            Some(s) => {
                self.pos += 4;
                Ok(f32::from_le_bytes(s.try_into().unwrap_or([0; 4])))
            }
            None => Err(self.truncated(4)),
        }
    }

    /// A length-delimited value as a reader of its own, positioned in the payload.
    #[inline(always)]
    pub(crate) fn sub(&mut self) -> WireResult<Reader<'a>> {
        let len = self.varint()?;
        let base = self.offset();
        let n = usize::try_from(len).map_err(|_| self.truncated(len))?;
        let buf = self.take(n)?;
        Ok(Reader { buf, pos: 0, base })
    }

    /// A length-delimited value's bytes.
    #[inline(always)]
    pub(crate) fn bytes(&mut self) -> WireResult<&'a [u8]> {
        Ok(self.sub()?.buf)
    }

    /// A field whose key the caller's match did not take: the key is checked
    /// (wire type, field number 0); a field in `known` (number, name) has the wrong
    /// wire type for its declared type and is an error naming it; any other field
    /// is skipped. `budget` is the recursion budget at this message's level.
    #[cold]
    #[inline(never)]
    pub(crate) fn other_field(
        &mut self,
        key: u32,
        key_at: usize,
        known: &[(u32, &'static str, &'static str)],
        budget: u32,
    ) -> WireResult<()> {
        let (num, wire) = check_key(key, key_at)?;
        if let Some(&(_, name, expected)) = known.iter().find(|k| k.0 == num) {
            return Err(WireError::new(
                WireProblem::WrongWireType {
                    expected,
                    found: wire as u8,
                },
                key_at,
            )
            .in_field(name));
        }
        self.skip(num, wire, key_at, budget)
            .map_err(|e| e.in_unknown(num))
    }

    /// Skips the value of field `num` with wire type `wire`; groups are skipped to
    /// their matching end key, each level taking one of the budget.
    pub(crate) fn skip(
        &mut self,
        num: u32,
        wire: u32,
        key_at: usize,
        budget: u32,
    ) -> WireResult<()> {
        if budget == 0 {
            return Err(WireError::new(WireProblem::RecursionLimit, key_at));
        }
        match wire {
            0 => self.varint().map(drop),
            1 => self.take(8).map(drop),
            2 => self.bytes().map(drop),
            5 => self.take(4).map(drop),
            3 => loop {
                if self.at_end() {
                    return Err(WireError::new(WireProblem::UnterminatedGroup(num), key_at));
                }
                let at = self.offset();
                let k = self.key()?;
                let (inner, w) = check_key(k, at)?;
                if w == 4 {
                    if inner != num {
                        return Err(WireError::new(WireProblem::UnmatchedEndGroup(inner), at));
                    }
                    return Ok(());
                }
                self.skip(inner, w, at, budget - 1)?;
            },
            _ => Err(WireError::new(WireProblem::UnmatchedEndGroup(num), key_at)),
        }
    }
}

/// Splits a key into (field number, wire type), rejecting wire types 6–7 and field 0.
#[inline]
pub(crate) fn check_key(key: u32, at: usize) -> WireResult<(u32, u32)> {
    let wire = key & 7;
    if wire > 5 {
        return Err(WireError::new(WireProblem::InvalidWireType(wire as u8), at));
    }
    if key >> 3 == 0 {
        return Err(WireError::new(WireProblem::ZeroFieldNumber, at));
    }
    Ok((key >> 3, wire))
}

/// One field's value, as the wire holds it.
#[derive(Debug, Clone, Copy)]
pub(crate) enum WireValue<'a> {
    Varint,
    Fixed64,
    Bytes(&'a [u8]),
    Fixed32,
    Group,
}

/// Iterates the top-level `(field number, value)` pairs of a message (groups skipped
/// whole); stops with an error message at the first malformed byte.
pub(crate) struct Fields<'a> {
    r: Reader<'a>,
    failed: bool,
}

impl<'a> Fields<'a> {
    pub(crate) fn new(buf: &'a [u8]) -> Self {
        Self {
            r: Reader::new(buf),
            failed: false,
        }
    }

    fn step(&mut self) -> WireResult<(u32, WireValue<'a>)> {
        let at = self.r.offset();
        let (num, wire) = check_key(self.r.key()?, at)?;
        let value = match wire {
            0 => self.r.varint().map(|_| WireValue::Varint)?,
            1 => self.r.take(8).map(|_| WireValue::Fixed64)?,
            2 => WireValue::Bytes(self.r.bytes()?),
            5 => self.r.take(4).map(|_| WireValue::Fixed32)?,
            _ => self
                .r
                .skip(num, wire, at, RECURSION_LIMIT)
                .map(|_| WireValue::Group)?,
        };
        Ok((num, value))
    }
}

impl<'a> Iterator for Fields<'a> {
    type Item = Result<(u32, WireValue<'a>), String>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.failed || self.r.at_end() {
            return None;
        }
        let r = self.step().map_err(|e| e.to_string());
        self.failed = r.is_err();
        Some(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn varints_follow_the_ten_byte_rule() {
        let max = [0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x01];
        assert_eq!(Reader::new(&max).varint().unwrap(), u64::MAX);
        let over = [0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x02];
        assert_eq!(
            Reader::new(&over).varint().unwrap_err().problem(),
            &WireProblem::VarintOverflow
        );
        let eleven = [0x80; 11];
        assert_eq!(
            Reader::new(&eleven).varint().unwrap_err().problem(),
            &WireProblem::VarintOverflow
        );
        assert_eq!(
            Reader::new(&[0x80, 0x80]).varint().unwrap_err().problem(),
            &WireProblem::TruncatedVarint
        );
        assert_eq!(Reader::new(&[0xac, 0x02]).varint().unwrap(), 300);
    }

    #[test]
    fn groups_skip_to_their_own_end_key() {
        // Field 7 group { field 1 varint 5, field 2 group { } } then field 1 varint.
        let b = [0x3b, 0x08, 0x05, 0x13, 0x14, 0x3c, 0x08, 0x01];
        let f: Vec<_> = Fields::new(&b).map(|f| f.unwrap().0).collect();
        assert_eq!(f, vec![7, 1]);
        // Closed by the wrong end key.
        let bad = [0x3b, 0x44];
        let e = Fields::new(&bad).next().unwrap().unwrap_err();
        assert!(e.contains("end-group key of field 8"), "{e}");
        // A stray end key, and an unclosed group.
        assert!(Fields::new(&[0x3c]).next().unwrap().is_err());
        assert!(Fields::new(&[0x3b, 0x08, 0x01]).next().unwrap().is_err());
        // 100 nested groups exceed the budget; 99 do not.
        let nest = |n: usize| {
            let mut v = vec![0x0b; n];
            v.extend(std::iter::repeat_n(0x0c, n));
            v
        };
        assert!(Fields::new(&nest(100)).next().unwrap().is_ok());
        assert!(Fields::new(&nest(101)).next().unwrap().is_err());
    }

    #[test]
    fn errors_name_the_path_outermost_first() {
        let e = WireError::new(WireProblem::TruncatedVarint, 9)
            .in_field("center_x")
            .at_index(40)
            .in_field("states")
            .at_index(12)
            .in_field("tracks");
        assert_eq!(
            e.to_string(),
            "tracks[12].states[40].center_x: truncated varint (payload byte 9)"
        );
    }
}
