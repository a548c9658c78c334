//! Corrupt and hostile input: every case is a clear error (or a clean skip), never a panic.

mod common;

use common::*;
use womd::tfrecord::frame_record;
use womd::*;

/// A three-record file of the small scenario (records 0, 1, 2) and the frame length.
fn three_records() -> (Vec<u8>, usize) {
    let payload = encode_scenario(&small_scenario()).unwrap();
    let frame = frame_record(&payload);
    let n = frame.len();
    (frame.repeat(3), n)
}

fn read_all(
    bytes: &[u8],
    name: &str,
    opts: ReadOptions,
) -> (Vec<Result<(RecordLocation, Scenario)>>, Vec<FileReport>) {
    let path = temp_path(name);
    std::fs::write(&path, bytes).unwrap();
    let mut r = read_scenarios(std::slice::from_ref(&path), opts);
    let items: Vec<_> = r.by_ref().collect();
    std::fs::remove_file(&path).unwrap();
    (items, r.into_reports())
}

#[test]
fn flipped_bit_in_length_loses_framing() {
    let (mut b, n) = three_records();
    b[n] ^= 0x04; // record 1's length
    let (items, _) = read_all(&b, "len-strict", ReadOptions::default());
    assert_eq!(items.len(), 2);
    let e = items[1].as_ref().unwrap_err();
    assert!(
        matches!(e, WomdError::LengthCrc { record: 1, offset, .. } if *offset == n as u64),
        "{e}"
    );
    assert!(e.to_string().contains("len-strict"));

    let (items, reports) = read_all(&b, "len-skip", ReadOptions::skip_corrupt());
    assert_eq!(items.len(), 1, "record 2 is not guessed at");
    assert_eq!(reports[0].records_ok, 1);
    assert_eq!(reports[0].records_bad, 1);
    assert!(reports[0].stopped_early);
    assert!(matches!(reports[0].errors[0], WomdError::LengthCrc { .. }));
}

#[test]
fn flipped_bit_in_each_crc_is_caught() {
    let (b, n) = three_records();
    let mut len_crc = b.clone();
    len_crc[8] ^= 0x80;
    let (items, _) = read_all(&len_crc, "lencrc", ReadOptions::default());
    assert!(matches!(
        items[0],
        Err(WomdError::LengthCrc {
            record: 0,
            offset: 0,
            ..
        })
    ));

    let mut data_crc = b.clone();
    data_crc[n - 1] ^= 0x01;
    let (items, _) = read_all(&data_crc, "datacrc", ReadOptions::default());
    assert!(matches!(
        items[0],
        Err(WomdError::PayloadCrc {
            record: 0,
            offset: 0,
            ..
        })
    ));
}

#[test]
fn one_bad_payload_in_the_middle_is_skipped_and_reported() {
    let (mut b, n) = three_records();
    b[n + 40] ^= 0x10; // inside record 1's payload
    let (items, reports) = read_all(&b, "mid-skip", ReadOptions::skip_corrupt());
    let ok: Vec<_> = items.into_iter().collect::<Result<_>>().unwrap();
    assert_eq!(
        ok.iter().map(|(l, _)| l.index).collect::<Vec<_>>(),
        vec![0, 2]
    );
    assert_eq!(ok[1].1, small_scenario());
    let r = &reports[0];
    assert_eq!((r.records_ok, r.records_bad, r.crc_failures), (2, 1, 1));
    assert!(!r.stopped_early);
    assert!(matches!(
        r.errors[0],
        WomdError::PayloadCrc { record: 1, .. }
    ));

    let (items, _) = read_all(&b, "mid-strict", ReadOptions::default());
    assert_eq!(items.len(), 2);
    assert!(items[0].is_ok());
    assert!(matches!(
        items[1],
        Err(WomdError::PayloadCrc { record: 1, .. })
    ));

    let path = temp_path("mid-summary");
    std::fs::write(&path, &b).unwrap();
    let sum = summarize_file(&path, ReadOptions::skip_corrupt());
    std::fs::remove_file(&path).unwrap();
    assert_eq!(
        (sum.records_ok, sum.records_bad, sum.scenarios.len()),
        (2, 1, 2)
    );
    assert!(sum.errors[0].contains("bad payload CRC"));
}

#[test]
fn truncations_name_the_missing_part() {
    let (b, n) = three_records();
    let cases = [
        (n + 5, error::FramePart::Header),
        (n + 100, error::FramePart::Payload),
        (2 * n - 2, error::FramePart::PayloadCrc),
    ];
    for (cut, part) in cases {
        let (items, reports) = read_all(&b[..cut], "trunc", ReadOptions::skip_corrupt());
        assert_eq!(items.len(), 1, "record 0 survives a cut at {cut}");
        let e = &reports[0].errors[0];
        assert!(
            matches!(e, WomdError::Truncated { record: 1, part: p, .. } if *p == part),
            "cut {cut}: {e}"
        );
        assert!(reports[0].stopped_early);
    }
}

#[test]
fn empty_file_is_zero_records() {
    let (items, reports) = read_all(&[], "empty", ReadOptions::default());
    assert!(items.is_empty());
    assert_eq!((reports[0].records_ok, reports[0].records_bad), (0, 0));
}

#[test]
fn random_bytes_error_cleanly() {
    // A fixed xorshift stream: deterministic "random" bytes.
    let mut x = 0x9e37_79b9_7f4a_7c15u64;
    let bytes: Vec<u8> = (0..4096)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x as u8
        })
        .collect();
    let (items, _) = read_all(&bytes, "random", ReadOptions::default());
    assert_eq!(items.len(), 1);
    assert!(matches!(
        items[0],
        Err(WomdError::LengthCrc { record: 0, .. })
    ));
}

#[test]
fn valid_frame_with_non_protobuf_payload() {
    let b = frame_record(b"this is plain text, not a protobuf message");
    let (items, _) = read_all(&b, "text", ReadOptions::default());
    let e = items[0].as_ref().unwrap_err();
    assert!(
        matches!(e, WomdError::UnknownPayload { record: 0, .. }),
        "{e}"
    );

    for choice in [PayloadChoice::Scenario, PayloadChoice::TfExample] {
        let opts = ReadOptions {
            mode: ReadMode::Strict,
            payload: choice,
        };
        let (items, _) = read_all(&b, "text-forced", opts);
        let e = items[0].as_ref().unwrap_err();
        assert!(matches!(e, WomdError::Protobuf { .. }), "{e}");
    }

    // A well-formed Scenario with inconsistent shapes is an error naming the field.
    let mut p = write::scenario_to_proto(&small_scenario()).unwrap();
    p.tracks[1].states.pop();
    let bytes = prost::Message::encode_to_vec(&p);
    let e = decode_record(&bytes, &RecordLocation::memory(3), PayloadChoice::Auto).unwrap_err();
    assert!(
        matches!(&e, WomdError::InvalidField { field, record: 3, .. } if field == "tracks[1].states"),
        "{e}"
    );
}

#[test]
fn unopenable_file_is_reported_in_skip_mode() {
    let missing = temp_path("does-not-exist");
    let (b, _) = three_records();
    let good = temp_path("good-after-missing");
    std::fs::write(&good, &b).unwrap();
    let mut r = read_scenarios(
        &[missing.clone(), good.clone()],
        ReadOptions::skip_corrupt(),
    );
    let n = r.by_ref().filter(|i| i.is_ok()).count();
    std::fs::remove_file(&good).unwrap();
    assert_eq!(n, 3);
    let reports = r.into_reports();
    assert!(matches!(reports[0].errors[0], WomdError::Io { .. }));
    assert_eq!(reports[1].records_ok, 3);

    let mut strict = read_scenarios(&[missing], ReadOptions::default());
    assert!(matches!(strict.next(), Some(Err(WomdError::Io { .. }))));
    assert!(strict.next().is_none());
}

#[test]
fn id_filter_passes_over_unwanted_records_without_decoding() {
    // Five scenarios a..e; keep b and d. One tf.Example record (id "ex") is decoded, then filtered.
    let mut bytes = Vec::new();
    for id in ["a", "b", "c", "d", "e"] {
        let mut s = small_scenario();
        s.id = id.into();
        let payload = encode_scenario(&s).unwrap();
        assert_eq!(
            peek_scenario_id(&payload, PayloadChoice::Auto).as_deref(),
            Some(id)
        );
        bytes.extend(frame_record(&payload));
    }
    let example = prost::Message::encode_to_vec(&small_example());
    assert_eq!(peek_scenario_id(&example, PayloadChoice::Auto), None);
    bytes.extend(frame_record(&example));
    let path = temp_path("id-filter");
    std::fs::write(&path, &bytes).unwrap();
    let keep: IdFilter = std::sync::Arc::new(|id: &str| id == "b" || id == "d");
    let mut r =
        read_scenarios(std::slice::from_ref(&path), ReadOptions::default()).with_id_filter(keep);
    let got: Vec<(u64, String)> = r
        .by_ref()
        .map(|i| i.map(|(loc, s)| (loc.index, s.id)).unwrap())
        .collect();
    std::fs::remove_file(&path).unwrap();
    // Record indices are the positions in the file, as without a filter.
    assert_eq!(got, vec![(1, "b".to_string()), (3, "d".to_string())]);
    let report = &r.reports()[0];
    assert_eq!(
        (
            report.records_ok,
            report.records_filtered,
            report.records_bad
        ),
        (2, 4, 0)
    );
}

#[test]
fn ids_match_the_decoded_scenarios_and_keep_the_reader_rules() {
    // Three scenarios and one tf.Example (its id is learnt by decoding it), then a record whose
    // payload CRC is broken: the ids come in file order with their locations, and the broken
    // record fails as it does when scenarios are decoded.
    let mut bytes = Vec::new();
    for id in ["c", "a", "b"] {
        let mut s = small_scenario();
        s.id = id.into();
        bytes.extend(frame_record(&encode_scenario(&s).unwrap()));
    }
    bytes.extend(frame_record(&prost::Message::encode_to_vec(
        &small_example(),
    )));
    let path = temp_path("ids");
    std::fs::write(&path, &bytes).unwrap();
    let decoded: Vec<(u64, String)> =
        read_scenarios(std::slice::from_ref(&path), ReadOptions::default())
            .map(|i| i.map(|(loc, s)| (loc.index, s.id)).unwrap())
            .collect();
    let ids: Vec<(u64, String)> =
        read_scenarios(std::slice::from_ref(&path), ReadOptions::default())
            .ids()
            .map(|i| i.map(|(loc, id)| (loc.index, id)).unwrap())
            .collect();
    assert_eq!(ids, decoded);
    assert_eq!(
        ids.iter().map(|(_, id)| id.as_str()).collect::<Vec<_>>(),
        ["c", "a", "b", "small-example"]
    );

    let mut broken = bytes.clone();
    let last = broken.len() - 1;
    broken[last] ^= 0xff;
    std::fs::write(&path, &broken).unwrap();
    let got: Vec<_> = read_scenarios(std::slice::from_ref(&path), ReadOptions::default())
        .ids()
        .collect();
    std::fs::remove_file(&path).unwrap();
    assert_eq!(got.len(), 4);
    assert!(got[..3].iter().all(|i| i.is_ok()));
    assert!(
        got[3].is_err(),
        "a broken payload CRC is an error in id reading too"
    );
}
