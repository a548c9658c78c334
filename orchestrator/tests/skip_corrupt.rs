//! `--skip-corrupt` on a corpus with one bad record in the middle of a shard and one
//! truncated shard: without the flag the first bad record stops the run with a located error;
//! with it the pipeline (here up to the transition store) goes on past both, warns with the
//! location of each and keeps every readable scenario.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Scenarios per shard and shards of the test corpus.
const PER_SHARD: usize = 12;
const SHARDS: usize = 3;

/// Byte offsets of the records of a TFRecord file (8-byte length, 4-byte length CRC,
/// payload, 4-byte payload CRC).
fn record_offsets(bytes: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut at = 0;
    while at + 12 <= bytes.len() {
        let len = u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()) as usize;
        out.push((at, len));
        at += 12 + len + 4;
    }
    out
}

/// A small synthetic corpus in `dir`: shard 0 intact, a flipped payload byte in record 5 of
/// shard 1 (a payload CRC failure), shard 2 cut in the middle of record 8.
fn corrupt_corpus(dir: &Path) -> Vec<PathBuf> {
    let cfg = synth::SynthConfig {
        scenarios: PER_SHARD * SHARDS,
        seed: 21,
        shard_size: PER_SHARD,
        ..Default::default()
    };
    let summary = synth::generate(&cfg, dir, |_| {}).expect("corpus generates");
    let shards = summary.shards.clone();
    assert_eq!(shards.len(), SHARDS);
    let mut bytes = std::fs::read(&shards[1]).unwrap();
    let (at, len) = record_offsets(&bytes)[5];
    bytes[at + 12 + len / 2] ^= 0xff;
    std::fs::write(&shards[1], bytes).unwrap();
    let bytes = std::fs::read(&shards[2]).unwrap();
    let (at, len) = record_offsets(&bytes)[8];
    std::fs::write(&shards[2], &bytes[..at + 12 + len / 3]).unwrap();
    shards
}

/// `tests/suite-tiny.yaml` without its evaluation corpus (given data evaluates on its split).
fn config(dir: &Path) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let text = std::fs::read_to_string(root.join("tests/suite-tiny.yaml")).unwrap();
    assert!(
        text.contains("\neval_corpus:"),
        "suite-tiny has an eval_corpus section"
    );
    let mut in_section = false;
    let kept: Vec<&str> = text
        .lines()
        .filter(|line| {
            if line.starts_with("eval_corpus:") {
                in_section = true;
            } else if !line.starts_with(' ') {
                in_section = false;
            }
            !in_section
        })
        .collect();
    let path = dir.join("suite.yaml");
    std::fs::write(&path, kept.join("\n") + "\n").unwrap();
    path
}

fn featurize(cfg: &Path, data: &Path, work: &Path, skip: bool) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_orchestrator"));
    cmd.current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .arg("featurize")
        .arg("--config")
        .arg(cfg)
        .arg("--data")
        .arg(format!("{}/synth.tfrecord-*", data.display()))
        .arg("--work-dir")
        .arg(work);
    if skip {
        cmd.arg("--skip-corrupt");
    }
    cmd.output().expect("the orchestrator binary starts")
}

#[test]
fn strict_refuses_and_skip_corrupt_goes_on_past_a_bad_record_and_a_truncated_shard() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let shards = corrupt_corpus(&data);
    let cfg = config(tmp.path());

    let strict = featurize(&cfg, &data, &tmp.path().join("strict"), false);
    let stderr = String::from_utf8_lossy(&strict.stderr);
    assert!(
        !strict.status.success(),
        "strict mode accepted a corrupt corpus"
    );
    let bad = shards[1].file_name().unwrap().to_string_lossy().to_string();
    assert!(
        stderr.contains(&bad) && stderr.contains("record 5") && stderr.contains("--skip-corrupt"),
        "strict error names the file, the record and the flag: {stderr}"
    );

    let skip = featurize(&cfg, &data, &tmp.path().join("skip"), true);
    let stdout = String::from_utf8_lossy(&skip.stdout);
    let stderr = String::from_utf8_lossy(&skip.stderr);
    assert!(skip.status.success(), "--skip-corrupt failed: {stderr}");
    let warnings: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("warning: skipped a corrupt record"))
        .collect();
    assert_eq!(warnings.len(), 2, "one warning per bad record: {stderr}");
    assert!(warnings[0].contains(&bad) && warnings[0].contains("record 5"));
    let truncated = shards[2].file_name().unwrap().to_string_lossy().to_string();
    assert!(
        warnings[1].contains(&truncated) && warnings[1].contains("rest of the file"),
        "{}",
        warnings[1]
    );
    assert!(
        stdout.contains("2 corrupt record(s) skipped"),
        "the count is reported: {stdout}"
    );
    // Every readable scenario is kept: all of shard 0, shard 1 less one, shard 2's first 8.
    let kept = PER_SHARD + (PER_SHARD - 1) + 8;
    assert!(
        stdout.contains(&format!("scenarios: {kept} (")),
        "{kept} scenarios listed: {stdout}"
    );
}
