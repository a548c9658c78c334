//! Scores follow their (scenario id, t) key, never a position: shuffling the scenario
//! stream, the action list, the prediction rows or the lines of a score file changes no
//! transition's score; keys from a store and from its scenarios agree; files fail loudly
//! on duplicate, unknown or missing keys.

mod common;

use std::sync::atomic::AtomicBool;

use features::store::{build_store, Dataset, StoreConfig, VecSource};
use features::testing::road_scene;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use scoring::io::{read_score_file, score_path};
use scoring::rarity::{actions_from_dataset, actions_from_scenario};
use scoring::*;
use womd::Scenario;

fn scenes() -> Vec<Scenario> {
    (0..9)
        .map(|k| {
            road_scene(
                &format!("scene-{k:02}"),
                100 + k,
                6 + k as usize,
                3,
                if k % 4 == 1 { 6 } else { 0 },
            )
        })
        .collect()
}

fn is_train(id: &str) -> bool {
    !id.ends_with('7') && !id.ends_with('8')
}

#[test]
fn heuristic_ignores_scenario_order() {
    let s = scenes();
    let keys = TransitionKeys::from_scenarios(&s, is_train).unwrap();
    let cfg = HeuristicConfig::default();
    let a = score_heuristic(s.iter().cloned().map(Ok), &keys, &cfg).unwrap();
    let mut shuffled = s.clone();
    shuffled.shuffle(&mut ChaCha8Rng::seed_from_u64(3));
    let b = score_heuristic(shuffled.into_iter().map(Ok), &keys, &cfg).unwrap();
    assert_eq!(a, b);
    // Each row's score is its own scenario's score at its own step.
    for r in a.timestep.iter() {
        let sc = s.iter().find(|x| x.id == r.scenario_id).unwrap();
        let h = scoring::heuristic::score_scenario(sc, &cfg).unwrap();
        assert_eq!(
            r.score, h.step_scores[r.t] as f32,
            "({}, {})",
            r.scenario_id, r.t
        );
    }
    // A scenario outside the keys, a repeated one, a missing one: errors.
    let mut extra = s.clone();
    extra.push(road_scene("stranger", 1, 3, 2, 0));
    assert!(matches!(
        score_heuristic(extra.into_iter().map(Ok), &keys, &cfg),
        Err(ScoringError::UnknownKey { .. })
    ));
    let mut dup = s.clone();
    dup.push(s[0].clone());
    assert!(matches!(
        score_heuristic(dup.into_iter().map(Ok), &keys, &cfg),
        Err(ScoringError::DuplicateScenario { .. })
    ));
    assert!(matches!(
        score_heuristic(s[1..].iter().cloned().map(Ok), &keys, &cfg),
        Err(ScoringError::MissingKeys { .. })
    ));
}

#[test]
fn store_keys_and_actions_match_the_scenarios() {
    let s = scenes();
    let dir = tempfile::tempdir().unwrap();
    let source = VecSource {
        units: vec![
            ("u0".into(), s[..5].to_vec()),
            ("u1".into(), s[5..].to_vec()),
        ],
    };
    let cfg = StoreConfig {
        train_scenarios: Some(
            s.iter()
                .map(|x| x.id.clone())
                .filter(|id| is_train(id))
                .collect(),
        ),
        ..Default::default()
    };
    build_store(dir.path(), &source, &cfg, &|_| {}, &AtomicBool::new(false)).unwrap();
    let ds = Dataset::open(dir.path()).unwrap();
    let from_ds = TransitionKeys::from_dataset(&ds).unwrap();
    let from_sc = TransitionKeys::from_scenarios(&s, is_train).unwrap();
    assert_eq!(from_ds, from_sc);
    assert_eq!(from_ds.fingerprint(), from_sc.fingerprint());
    // Rarity from the store's stored labels equals rarity from the logs.
    let mut a_ds = actions_from_dataset(&ds).unwrap();
    let a_sc: Vec<ActionRow> = s
        .iter()
        .flat_map(|x| actions_from_scenario(x).unwrap())
        .collect();
    let (r1, h1) = score_rarity(&a_ds, &from_ds, &RarityConfig::default()).unwrap();
    let (r2, h2) = score_rarity(&a_sc, &from_sc, &RarityConfig::default()).unwrap();
    assert_eq!(h1, h2);
    assert_eq!(r1, r2);
    a_ds.reverse();
    let (r3, _) = score_rarity(&a_ds, &from_ds, &RarityConfig::default()).unwrap();
    assert_eq!(r1, r3);
    // The sampler built from the file-read scores accepts every training transition.
    let out = tempfile::tempdir().unwrap();
    write_score_set(&r1, out.path()).unwrap();
    let (_, ts) = read_timestep_scores(
        &score_path(out.path(), ScoreKind::Rarity, Level::Timestep),
        Some(&from_ds),
    )
    .unwrap();
    features::sampler::TimestepSampler::new(&ds, &ds.train_scenarios(), &ts, 1).unwrap();
    let (_, ss) = read_scenario_scores(
        &score_path(out.path(), ScoreKind::Rarity, Level::Scenario),
        Some(&from_ds),
    )
    .unwrap();
    features::sampler::ScenarioSampler::new(&ds, &ds.train_scenarios(), &ss, 64, 1).unwrap();
}

#[test]
fn ensemble_follows_row_keys() {
    let s = scenes();
    let keys = TransitionKeys::from_scenarios(&s, is_train).unwrap();
    let rows: Vec<(String, usize)> = keys
        .transitions()
        .map(|(id, t, _)| (id.to_string(), t))
        .collect();
    let n = rows.len();
    // Scout k predicts a per-row value depending on the key, so the disagreement is keyed.
    let pred = |k: usize, (id, t): &(String, usize)| {
        let h = (id.bytes().map(|b| b as usize).sum::<usize>() * 31 + t * 7) % 13;
        [((k * h) % 5) as f32 - 2.0, 0.01 * ((k + h) % 3) as f32]
    };
    let mk = |rows: &[(String, usize)]| ScoutPredictions {
        rows: rows.to_vec(),
        num_scouts: 5,
        actions: (0..5)
            .flat_map(|k| rows.iter().flat_map(move |r| pred(k, r)))
            .collect(),
    };
    let a = score_ensemble(&mk(&rows), &keys, None, &EnsembleConfig::default()).unwrap();
    let mut perm = rows.clone();
    perm.shuffle(&mut ChaCha8Rng::seed_from_u64(9));
    let b = score_ensemble(&mk(&perm), &keys, None, &EnsembleConfig::default()).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.timestep.len(), n);
}

#[test]
fn files_round_trip_in_any_line_order_and_reject_bad_keys() {
    let s = scenes();
    let keys = TransitionKeys::from_scenarios(&s, is_train).unwrap();
    let set = score_heuristic(
        s.iter().cloned().map(Ok),
        &keys,
        &HeuristicConfig::default(),
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let [tp, sp] = write_score_set(&set, dir.path()).unwrap();
    assert_eq!(
        read_score_set(dir.path(), ScoreKind::Heuristic, Some(&keys)).unwrap(),
        set
    );
    let (h, ts) = read_timestep_scores(&tp, Some(&keys)).unwrap();
    assert_eq!(h.agent, "CQL-H");
    assert_eq!(
        h.config,
        serde_json::to_value(HeuristicConfig::default()).unwrap()
    );
    assert_eq!(ts, set.timestep_scores());
    let (h, ss) = read_scenario_scores(&sp, Some(&keys)).unwrap();
    assert_eq!(h.agent, "CQL-HS");
    assert_eq!(ss, set.scenario_scores());
    // Shuffle the rows (header stays first): same maps, same set.
    let text = std::fs::read_to_string(&tp).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    let header = lines.remove(0);
    lines.shuffle(&mut ChaCha8Rng::seed_from_u64(5));
    let shuffled = format!("{header}\n{}\n", lines.join("\n"));
    std::fs::write(&tp, &shuffled).unwrap();
    assert_eq!(read_timestep_scores(&tp, Some(&keys)).unwrap().1, ts);
    assert_eq!(
        read_score_set(dir.path(), ScoreKind::Heuristic, Some(&keys)).unwrap(),
        set
    );
    // A duplicated line: a parse error naming both lines.
    std::fs::write(
        &tp,
        format!("{header}\n{}\n{}\n", lines.join("\n"), lines[3]),
    )
    .unwrap();
    match read_score_file(&tp) {
        Err(ScoringError::Parse { reason, .. }) => {
            assert!(reason.contains("duplicate"), "{reason}")
        }
        other => panic!("{other:?}"),
    }
    // A dropped line: the row count disagrees with the header.
    std::fs::write(&tp, format!("{header}\n{}\n", lines[1..].join("\n"))).unwrap();
    assert!(matches!(
        read_score_file(&tp),
        Err(ScoringError::Parse { .. })
    ));
    // Scores made for other keys: a fingerprint mismatch, and unknown keys without it.
    std::fs::write(&tp, &shuffled).unwrap();
    let fewer = TransitionKeys::from_scenarios(&s[1..], is_train).unwrap();
    assert!(matches!(
        read_timestep_scores(&tp, Some(&fewer)),
        Err(ScoringError::Incompatible { .. })
    ));
    let (_, ts) = read_timestep_scores(&tp, None).unwrap();
    assert!(matches!(
        fewer.check_timestep(&ts, "x"),
        Err(ScoringError::UnknownKey { .. })
    ));
    // A timestep file where a scenario file is expected.
    assert!(read_scenario_scores(&tp, None).is_err());
}

#[test]
fn hybrid_combines_by_key() {
    let s = scenes();
    let keys = TransitionKeys::from_scenarios(&s, is_train).unwrap();
    let h = score_heuristic(
        s.iter().cloned().map(Ok),
        &keys,
        &HeuristicConfig::default(),
    )
    .unwrap();
    let actions: Vec<ActionRow> = s
        .iter()
        .flat_map(|x| actions_from_scenario(x).unwrap())
        .collect();
    let (r, _) = score_rarity(&actions, &keys, &RarityConfig::default()).unwrap();
    let cfg = HybridConfig {
        weights: scoring::hybrid::HybridWeights {
            heuristic: 1.0,
            ensemble: 0.0,
            rarity: 3.0,
        },
        ..Default::default()
    };
    let y = score_hybrid(&[&r, &h], &keys, &cfg).unwrap();
    let (hs, rs) = (h.timestep_scores(), r.timestep_scores());
    for row in y.timestep.iter() {
        let k = (row.scenario_id.to_string(), row.t);
        let want = (hs[&k] + 3.0 * rs[&k]) / 4.0;
        assert!((row.score - want).abs() < 1e-6);
        assert_eq!(row.components, [hs[&k], rs[&k]]);
    }
    let (hss, rss) = (h.scenario_scores(), r.scenario_scores());
    for row in &y.scenario {
        let want = (hss[&row.scenario_id] + 3.0 * rss[&row.scenario_id]) / 4.0;
        assert!((row.score - want).abs() < 1e-6);
    }
    // Rank mean: every score is a mean of mid-rank CDF values in [0, 1].
    let rk = score_hybrid(
        &[&h, &r],
        &keys,
        &HybridConfig {
            method: HybridMethod::RankMean,
            ..cfg.clone()
        },
    )
    .unwrap();
    assert!(rk.timestep.iter().all(|r| (0.0..=1.0).contains(&r.score)));
    // A positive weight without its scores, or scores from other keys: errors.
    assert!(score_hybrid(&[&h, &r], &keys, &HybridConfig::default()).is_err());
    let fewer = TransitionKeys::from_scenarios(&s[1..], is_train).unwrap();
    assert!(matches!(
        score_hybrid(&[&h, &r], &fewer, &cfg),
        Err(ScoringError::Incompatible { .. })
    ));
}
