//! Signals: each step's lane states into the `[L, T]` builder, matched by lane id.

use super::map::merge_point;
use super::{i32_of, invalid, note, Deferred, Known};
use crate::decode::SignalBuilder;
use crate::scenario::SignalState;
use crate::tfrecord::RecordLocation;
use crate::wire::{Reader, WireResult};

const DYNAMIC_MAP_STATE: &Known = &[(1, "lane_states", "length-delimited")];
const LANE_STATE: &Known = &[
    (1, "lane", "varint"),
    (2, "state", "varint"),
    (3, "stop_point", "length-delimited"),
];

pub(super) fn dynamic_map_state(
    mut r: Reader,
    step: usize,
    budget: u32,
    signals: &mut SignalBuilder,
    deferred: &mut Deferred,
    loc: &RecordLocation,
) -> WireResult<()> {
    let mut j = 0;
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            0x0a => {
                let ls = r.sub()?;
                let (lane, state, stop) = lane_state(ls, budget - 1)
                    .map_err(|e| e.at_index(j).in_field("lane_states"))?;
                match lane {
                    Some(lane) if step < signals.num_steps => {
                        signals.observe(step, lane, SignalState::from_i32(state), stop)
                    }
                    Some(_) => {}
                    None => note(&mut deferred.signals, || {
                        invalid(
                            loc,
                            format!("dynamic_map_states[{step}].lane_states[{j}].lane"),
                            "missing",
                        )
                    }),
                }
                j += 1;
            }
            k => r.other_field(k, at, DYNAMIC_MAP_STATE, budget)?,
        }
    }
    Ok(())
}

fn lane_state(mut r: Reader, budget: u32) -> WireResult<(Option<i64>, i32, [f64; 3])> {
    let (mut lane, mut state, mut stop) = (None, 0, [0.0; 3]);
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            0x08 => lane = Some(r.varint().map_err(|e| e.in_field("lane"))? as i64),
            0x10 => state = i32_of(r.varint().map_err(|e| e.in_field("state"))?),
            0x1a => {
                let p = r.sub().map_err(|e| e.in_field("stop_point"))?;
                merge_point(p, budget - 1, &mut stop).map_err(|e| e.in_field("stop_point"))?
            }
            k => r.other_field(k, at, LANE_STATE, budget)?,
        }
    }
    Ok((lane, state, stop))
}
