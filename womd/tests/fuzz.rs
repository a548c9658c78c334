//! Property tests: framing and both decoders on random and mutated bytes never panic,
//! and the reader's verdict is consistent with what was written.

mod common;

use std::io::Cursor;
use std::path::Path;

use common::*;
use proptest::prelude::*;
use prost::Message;
use womd::tfrecord::frame_record;
use womd::*;

fn loc() -> RecordLocation {
    RecordLocation::memory(0)
}

fn scenario_bytes() -> Vec<u8> {
    encode_scenario(&small_scenario()).unwrap()
}

fn example_bytes() -> Vec<u8> {
    small_example().encode_to_vec()
}

/// Applies byte edits and an optional cut.
fn mutate(mut b: Vec<u8>, edits: &[(usize, u8)], cut: Option<usize>) -> Vec<u8> {
    if b.is_empty() {
        return b;
    }
    for &(i, v) in edits {
        let n = b.len();
        b[i % n] ^= v;
    }
    if let Some(c) = cut {
        let n = b.len();
        b.truncate(c % (n + 1));
    }
    b
}

fn decode_all(b: &[u8]) {
    for choice in [
        PayloadChoice::Auto,
        PayloadChoice::Scenario,
        PayloadChoice::TfExample,
    ] {
        let _ = decode_record(b, &loc(), choice);
    }
}

fn read_framed(b: Vec<u8>, mode: ReadMode) -> (usize, usize) {
    let size = b.len() as u64;
    let r = TfRecordReader::new(Cursor::new(b), Path::new("fuzz"), mode).with_size(size);
    let (mut ok, mut bad) = (0, 0);
    for item in r.take(10_000) {
        match item {
            Ok(rec) => {
                ok += 1;
                decode_all(&rec.data);
            }
            Err(e) => {
                bad += 1;
                assert!(!e.to_string().is_empty());
            }
        }
    }
    (ok, bad)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(b in proptest::collection::vec(any::<u8>(), 0..2048)) {
        read_framed(b.clone(), ReadMode::SkipCorrupt);
        decode_all(&b);
        let _ = decode::detect_payload(&b);
    }

    #[test]
    fn mutated_payloads_never_panic(
        edits in proptest::collection::vec((any::<usize>(), 1u8..=255), 0..6),
        cut in proptest::option::of(any::<usize>()),
        example in any::<bool>(),
    ) {
        let base = if example { example_bytes() } else { scenario_bytes() };
        decode_all(&mutate(base, &edits, cut));
    }

    #[test]
    fn mutated_frames_are_detected_or_read(
        edits in proptest::collection::vec((any::<usize>(), 1u8..=255), 0..4),
        cut in proptest::option::of(any::<usize>()),
    ) {
        let payload = scenario_bytes();
        let clean = [frame_record(&payload), frame_record(b"x"), frame_record(&payload)].concat();
        let b = mutate(clean.clone(), &edits, cut);
        let changed = b != clean;
        let (ok, bad) = read_framed(b, ReadMode::SkipCorrupt);
        if changed {
            // CRC32C catches every change of up to 3 bytes in a frame; a cut is a truncation.
            prop_assert!(bad >= 1 || ok < 3, "ok {ok} bad {bad}");
        } else {
            prop_assert_eq!((ok, bad), (3, 0));
        }
    }
}

/// The real payloads, read once (so the SKIPPED message prints once).
fn real_payloads() -> &'static [Vec<u8>] {
    static PAYLOADS: std::sync::OnceLock<Vec<Vec<u8>>> = std::sync::OnceLock::new();
    PAYLOADS.get_or_init(|| {
        [
            "motion_data_one_scenario.tfrecord",
            "motion_data_one_example.tfrecord",
        ]
        .iter()
        .filter_map(|n| real_record(n))
        .map(|p| first_payload(&std::fs::read(p).unwrap()).to_vec())
        .collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    #[test]
    fn mutated_real_payloads_never_panic(
        edits in proptest::collection::vec((any::<usize>(), 1u8..=255), 1..8),
        cut in proptest::option::of(any::<usize>()),
    ) {
        for p in real_payloads() {
            decode_all(&mutate(p.clone(), &edits, cut));
        }
    }
}
