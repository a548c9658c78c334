//! Tracks: each `ObjectState` straight into the object's row of the ten per-step columns.

use super::{f32_at, f64_at, i32_of, invalid, note, Deferred, Known};
use crate::scenario::*;
use crate::tfrecord::RecordLocation;
use crate::wire::{Reader, WireResult};

pub(super) const TRACK: &Known = &[
    (1, "id", "varint"),
    (2, "object_type", "varint"),
    (3, "states", "length-delimited"),
];
const OBJECT_STATE: &Known = &[
    (2, "center_x", "fixed64"),
    (3, "center_y", "fixed64"),
    (4, "center_z", "fixed64"),
    (5, "length", "fixed32"),
    (6, "width", "fixed32"),
    (7, "height", "fixed32"),
    (8, "heading", "fixed32"),
    (9, "velocity_x", "fixed32"),
    (10, "velocity_y", "fixed32"),
    (11, "valid", "varint"),
];

impl Objects {
    /// The `t` entries of object `i` in every column (empty when not reserved).
    fn rows(&mut self, i: usize, t: usize) -> Rows<'_> {
        let r = i.saturating_mul(t)..(i + 1).saturating_mul(t);
        let r = if r.end <= self.x.len() { r } else { 0..0 };
        Rows {
            x: &mut self.x[r.clone()],
            y: &mut self.y[r.clone()],
            z: &mut self.z[r.clone()],
            yaw: &mut self.yaw[r.clone()],
            length: &mut self.length[r.clone()],
            width: &mut self.width[r.clone()],
            height: &mut self.height[r.clone()],
            vel_x: &mut self.vel_x[r.clone()],
            vel_y: &mut self.vel_y[r.clone()],
            valid: &mut self.valid[r],
        }
    }
}

/// One object's slice of every per-step column.
struct Rows<'c> {
    x: &'c mut [f64],
    y: &'c mut [f64],
    z: &'c mut [f64],
    yaw: &'c mut [f32],
    length: &'c mut [f32],
    width: &'c mut [f32],
    height: &'c mut [f32],
    vel_x: &'c mut [f32],
    vel_y: &'c mut [f32],
    valid: &'c mut [bool],
}

impl Rows<'_> {
    /// Writes step `s` (ignored past the end: that track's state count is an error).
    #[inline(always)]
    fn put(&mut self, s: usize, st: State) {
        if s < self.x.len() {
            self.x[s] = st.x;
            self.y[s] = st.y;
            self.z[s] = st.z;
            self.yaw[s] = wrap_angle_f32(st.heading);
            self.length[s] = st.length;
            self.width[s] = st.width;
            self.height[s] = st.height;
            self.vel_x[s] = st.vx;
            self.vel_y[s] = st.vy;
            self.valid[s] = st.valid;
        }
    }
}

/// One decoded `ObjectState`; absent fields are 0 / false, as in the prost path.
#[derive(Default)]
struct State {
    x: f64,
    y: f64,
    z: f64,
    length: f32,
    width: f32,
    height: f32,
    heading: f32,
    vx: f32,
    vy: f32,
    valid: bool,
}

pub(super) fn track(
    mut r: Reader,
    i: usize,
    t: usize,
    budget: u32,
    o: &mut Objects,
    deferred: &mut Deferred,
    loc: &RecordLocation,
) -> WireResult<()> {
    let (mut id, mut object_type) = (None, 0);
    let mut n = 0usize;
    let mut rows = o.rows(i, t);
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            0x08 => id = Some(i32_of(r.varint().map_err(|e| e.in_field("id"))?)),
            0x10 => object_type = i32_of(r.varint().map_err(|e| e.in_field("object_type"))?),
            // States come in runs; the run is read here without going back to the match.
            0x1a => loop {
                let st = object_state(&mut r, budget - 1)
                    .map_err(|e| e.at_index(n).in_field("states"))?;
                rows.put(n, st);
                n += 1;
                if !r.take_key_byte(0x1a) {
                    break;
                }
            },
            k => r.other_field(k, at, TRACK, budget)?,
        }
    }
    if n != t {
        note(&mut deferred.tracks, || {
            invalid(
                loc,
                format!("tracks[{i}].states"),
                format!("{n} states, expected {t} (one per timestamp)"),
            )
        });
    }
    if id.is_none() {
        note(&mut deferred.tracks, || {
            invalid(loc, format!("tracks[{i}].id"), "missing")
        });
    }
    o.id.push(i64::from(id.unwrap_or(0)));
    o.object_type.push(ObjectType::from_i32(object_type));
    Ok(())
}

/// Canonical encoding of an `ObjectState` with every field present: keys at these
/// offsets, 59 bytes in all. Checked byte for byte before the unrolled read.
const STATE_LEN: usize = 59;
const STATE_KEYS: [(usize, u8); 10] = [
    (0, 0x11),
    (9, 0x19),
    (18, 0x21),
    (27, 0x2d),
    (32, 0x35),
    (37, 0x3d),
    (42, 0x45),
    (47, 0x4d),
    (52, 0x55),
    (57, 0x58),
];

/// The common shape of a state at a step where the object is not valid: only
/// `center_z` and `valid`, 11 bytes.
const INVALID_STATE_LEN: usize = 11;

/// One `ObjectState`. The two shapes real records use are read unrolled after a
/// byte-for-byte check of their keys; anything else takes the general loop.
#[inline(always)]
fn object_state(outer: &mut Reader, budget: u32) -> WireResult<State> {
    if let Some(b) = outer.peek_short(STATE_LEN as u8) {
        if STATE_KEYS.iter().all(|&(i, k)| b[i] == k) && b[58] < 0x80 {
            outer.consume_short(STATE_LEN as u8);
            return Ok(State {
                x: f64_at(b, 1),
                y: f64_at(b, 10),
                z: f64_at(b, 19),
                length: f32_at(b, 28),
                width: f32_at(b, 33),
                height: f32_at(b, 38),
                heading: f32_at(b, 43),
                vx: f32_at(b, 48),
                vy: f32_at(b, 53),
                valid: b[58] != 0,
            });
        }
    }
    if let Some(b) = outer.peek_short(INVALID_STATE_LEN as u8) {
        if b[0] == 0x21 && b[9] == 0x58 && b[10] < 0x80 {
            outer.consume_short(INVALID_STATE_LEN as u8);
            return Ok(State {
                z: f64_at(b, 1),
                valid: b[10] != 0,
                ..State::default()
            });
        }
    }
    let mut r = outer.sub()?;
    let mut s = State::default();
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            0x11 => s.x = r.f64().map_err(|e| e.in_field("center_x"))?,
            0x19 => s.y = r.f64().map_err(|e| e.in_field("center_y"))?,
            0x21 => s.z = r.f64().map_err(|e| e.in_field("center_z"))?,
            0x2d => s.length = r.f32().map_err(|e| e.in_field("length"))?,
            0x35 => s.width = r.f32().map_err(|e| e.in_field("width"))?,
            0x3d => s.height = r.f32().map_err(|e| e.in_field("height"))?,
            0x45 => s.heading = r.f32().map_err(|e| e.in_field("heading"))?,
            0x4d => s.vx = r.f32().map_err(|e| e.in_field("velocity_x"))?,
            0x55 => s.vy = r.f32().map_err(|e| e.in_field("velocity_y"))?,
            0x58 => s.valid = r.varint().map_err(|e| e.in_field("valid"))? != 0,
            k => r.other_field(k, at, OBJECT_STATE, budget)?,
        }
    }
    Ok(s)
}
