//! A minimal protobuf wire-format walker, used only to tell the two payload kinds
//! apart before decoding (no allocation, no schema).

/// One field's value, as the wire holds it.
#[derive(Debug, Clone, Copy)]
pub(crate) enum WireValue<'a> {
    Varint,
    Fixed64,
    Bytes(&'a [u8]),
    Fixed32,
}

/// Iterates the top-level `(field number, value)` pairs of a message; stops with an
/// error message at the first malformed byte. Groups (wire types 3, 4) count as malformed:
/// neither WOMD payload uses them.
pub(crate) struct Fields<'a> {
    buf: &'a [u8],
    pos: usize,
    failed: bool,
}

impl<'a> Fields<'a> {
    pub(crate) fn new(buf: &'a [u8]) -> Self {
        Self {
            buf,
            pos: 0,
            failed: false,
        }
    }

    fn varint(&mut self) -> Option<u64> {
        let mut v = 0u64;
        for shift in (0..70).step_by(7) {
            let b = *self.buf.get(self.pos)?;
            self.pos += 1;
            if shift == 63 && b > 1 {
                return None;
            }
            v |= u64::from(b & 0x7f) << shift;
            if b < 0x80 {
                return Some(v);
            }
        }
        None
    }

    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let end = self.pos.checked_add(n)?;
        let s = self.buf.get(self.pos..end)?;
        self.pos = end;
        Some(s)
    }

    fn step(&mut self) -> Result<(u32, WireValue<'a>), String> {
        let at = self.pos;
        let key = self
            .varint()
            .ok_or_else(|| format!("bad field key at byte {at}"))?;
        let field = key >> 3;
        if field == 0 || field > u64::from(u32::MAX >> 3) {
            return Err(format!("invalid field number {field} at byte {at}"));
        }
        let value = match key & 7 {
            0 => self.varint().map(|_| WireValue::Varint),
            1 => self.take(8).map(|_| WireValue::Fixed64),
            2 => self
                .varint()
                .and_then(|n| usize::try_from(n).ok())
                .and_then(|n| self.take(n))
                .map(WireValue::Bytes),
            5 => self.take(4).map(|_| WireValue::Fixed32),
            w => return Err(format!("unsupported wire type {w} at byte {at}")),
        };
        value
            .map(|v| (field as u32, v))
            .ok_or_else(|| format!("field {field} at byte {at} runs past the end"))
    }
}

impl<'a> Iterator for Fields<'a> {
    type Item = Result<(u32, WireValue<'a>), String>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.failed || self.pos >= self.buf.len() {
            return None;
        }
        let r = self.step();
        self.failed = r.is_err();
        Some(r)
    }
}
