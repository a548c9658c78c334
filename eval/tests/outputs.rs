//! Aggregation, the CSV files, the comparison, rollout logs, figures and the
//! report.

mod common;

use std::path::Path;

use common::*;
use eval::aggregate::{AggregateRow, IntervalKind, MetricSummary};
use eval::policy::Failure;
use eval::table::{self, compare, parse_csv_line, read_published};
use eval::{
    aggregate, evaluate, BootstrapConfig, EpisodeRecord, EvalConfig, Metric, Protocol, SdcDriver,
    SeedLabel,
};

fn rec(
    agent: &str,
    seed: u64,
    protocol: Protocol,
    success: bool,
    progression: f64,
) -> EpisodeRecord {
    let mut values = [Some(0.0); 9];
    values[Metric::CollisionRate.index()] = Some(if success { 0.0 } else { 1.0 });
    values[Metric::SuccessRate.index()] = Some(if success { 1.0 } else { 0.0 });
    values[Metric::Progression.index()] = Some(progression);
    EpisodeRecord {
        scenario_id: format!("s{progression}"),
        agent: agent.into(),
        seed,
        protocol,
        values,
        failure: None,
        collision_at_fault: (!success).then_some(true),
        offroad_clauses: None,
        failure_cause: None,
    }
}

fn row<'a>(
    rows: &'a [AggregateRow],
    agent: &str,
    p: Protocol,
    seed: SeedLabel,
) -> &'a AggregateRow {
    rows.iter()
        .find(|r| r.agent == agent && r.protocol == p && r.seed == seed)
        .unwrap()
}

#[test]
fn study_means_are_over_successes_and_empty_when_none_succeeds() {
    let mut recs = Vec::new();
    for p in Protocol::ALL {
        recs.push(rec("CQL", 0, p, true, 10.0));
        recs.push(rec("CQL", 0, p, false, 50.0));
        recs.push(rec("CQL-H", 0, p, false, 20.0));
    }
    let rows = aggregate(&recs, &BootstrapConfig::default());
    let w = row(&rows, "CQL", Protocol::Waymax, SeedLabel::Seed(0));
    let s = row(&rows, "CQL", Protocol::Study, SeedLabel::Seed(0));
    assert_eq!(w.metric(Metric::Progression).value, Some(30.0));
    assert_eq!(s.metric(Metric::Progression).value, Some(10.0));
    assert_eq!(w.metric(Metric::CollisionRate).value, Some(50.0));
    assert_eq!(s.metric(Metric::SuccessRate).value, Some(50.0));
    assert_eq!((s.episodes, s.successes, s.failures), (2, 1, 0));
    let none = row(&rows, "CQL-H", Protocol::Study, SeedLabel::Seed(0));
    assert_eq!(none.successes, 0);
    assert_eq!(none.metric(Metric::Progression).value, None);
    assert_eq!(none.metric(Metric::Progression).interval, None);
    assert_eq!(none.metric(Metric::SuccessRate).value, Some(0.0));
    // The waymax protocol still averages it.
    let w = row(&rows, "CQL-H", Protocol::Waymax, SeedLabel::Seed(0));
    assert_eq!(w.metric(Metric::Progression).value, Some(20.0));
}

#[test]
fn bootstrap_interval_contains_the_mean_and_is_deterministic() {
    let recs: Vec<EpisodeRecord> = (0..200)
        .map(|k| EpisodeRecord {
            scenario_id: format!("e{k:03}"),
            ..rec(
                "CQL",
                3,
                Protocol::Waymax,
                k % 7 != 0,
                (k % 13) as f64 * 1.5,
            )
        })
        .collect();
    let cfg = BootstrapConfig::default();
    let a = aggregate(&recs, &cfg);
    let b = aggregate(&recs, &cfg);
    assert_eq!(a, b);
    let r = row(&a, "CQL", Protocol::Waymax, SeedLabel::Seed(3));
    assert_eq!(r.interval_kind, IntervalKind::WilsonOrScenario);
    for m in [
        Metric::CollisionRate,
        Metric::SuccessRate,
        Metric::Progression,
    ] {
        let s = r.metric(m);
        let (v, iv) = (s.value.unwrap(), s.interval.unwrap());
        assert!(iv.lo < v && v < iv.hi, "{m:?}: {v} not inside {iv:?}");
    }
    // Collision rate 29/200 = 14.5 %: Wilson's interval is [10.3, 20.1] %.
    let iv = r.metric(Metric::CollisionRate).interval.unwrap();
    assert!(
        (iv.lo - 10.30).abs() < 0.05 && (iv.hi - 20.07).abs() < 0.05,
        "{iv:?}"
    );
    let other = aggregate(&recs, &BootstrapConfig { seed: 99, ..cfg });
    assert_ne!(
        row(&other, "CQL", Protocol::Waymax, SeedLabel::Seed(3))
            .metric(Metric::Progression)
            .interval,
        r.metric(Metric::Progression).interval
    );
    // A single seed: the `all` row's hierarchical bootstrap is a scenario bootstrap, the
    // same draws as the seed row's interval of a mean.
    let all = row(&a, "CQL", Protocol::Waymax, SeedLabel::All);
    assert_eq!(all.interval_kind, IntervalKind::Hierarchical);
    let prog = Metric::Progression;
    assert_eq!(all.metric(prog).value, r.metric(prog).value);
    assert_eq!(all.metric(prog).interval, r.metric(prog).interval);
    let iv = all.metric(Metric::CollisionRate).interval.unwrap();
    assert!(
        iv.lo >= 0.0 && iv.hi <= 100.0 && iv.lo < 14.5 && 14.5 < iv.hi,
        "{iv:?}"
    );
}

#[test]
fn across_seeds_resamples_seeds_and_stays_inside_the_seed_range() {
    let mut recs = Vec::new();
    // Seed means of progression: 10, 20, 30.
    for (seed, p) in [(0u64, 10.0), (1, 20.0), (2, 30.0)] {
        for k in 0..4 {
            recs.push(EpisodeRecord {
                scenario_id: format!("e{k}"),
                ..rec("CQL-E", seed, Protocol::Waymax, true, p)
            });
        }
    }
    let rows = aggregate(&recs, &BootstrapConfig::default());
    assert_eq!(rows.len(), 4);
    let all = row(&rows, "CQL-E", Protocol::Waymax, SeedLabel::All);
    assert_eq!(all.interval_kind, IntervalKind::Hierarchical);
    assert_eq!((all.seeds, all.episodes), (3, 12));
    let s = all.metric(Metric::Progression);
    assert_eq!(s.value, Some(20.0));
    let iv = s.interval.unwrap();
    // Resampling 3 seeds: the mean of a draw lies in [10, 30], and draws like (10, 10, 10)
    // (probability 1/27 each end) put the 2.5 / 97.5 % percentiles at 10 and 30 or just inside.
    // A t-interval (half-width 24.8) would reach below 0.
    assert!(
        iv.lo >= 10.0 && iv.lo < 15.0 && iv.hi <= 30.0 && iv.hi > 25.0,
        "{iv:?}"
    );
    assert_eq!(s.seeds, 3);
}

fn write_read(rows: &[AggregateRow]) -> (Vec<String>, Vec<Vec<String>>, String) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out/table.csv");
    table::write_table(&path, rows).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    let header = parse_csv_line(lines.next().unwrap());
    let body = lines.map(parse_csv_line).collect();
    (header, body, text)
}

#[test]
fn table_has_the_published_columns_then_ours_and_no_nan() {
    let mut recs = Vec::new();
    for p in Protocol::ALL {
        recs.push(rec("CQL+BC", 0, p, false, 5.0));
        recs.push(rec("Expert (log)", 0, p, true, 5.0));
    }
    // A NaN value must not leak into the table.
    recs[0].values[Metric::MaxJerk.index()] = Some(f64::NAN);
    // The same failed episode under both protocols (records 0 and 2).
    for i in [0, 2] {
        recs[i].failure = Some(Failure {
            step: Some(12),
            reason: "featurization: SDC invalid, at step 12".into(),
        });
    }
    let rows = aggregate(&recs, &BootstrapConfig::default());
    let (header, body, text) = write_read(&rows);
    let published = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../results/paper_table.csv"),
    )
    .unwrap();
    let pub_header = parse_csv_line(published.lines().next().unwrap());
    assert_eq!(header[..pub_header.len()], pub_header[..]);
    // Ours: at-fault collision; 8 run columns; 10 × (lo, hi); 10 × seeds.
    assert_eq!(header.len(), pub_header.len() + 1 + 8 + 20 + 10);
    for m in Metric::ALL {
        assert!(header.contains(&format!("{}_lo", m.column())));
        assert!(header.contains(&format!("{}_hi", m.column())));
    }
    for col in [
        "protocol",
        "stratum",
        "seed",
        "episodes",
        "failures",
        "successes",
    ] {
        assert!(header.iter().any(|h| h == col), "{col}");
    }
    assert!(!text.to_lowercase().contains("nan") && !text.contains("inf"));
    assert_eq!(body.len(), 4 * 2);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    for r in &body {
        assert_eq!(r.len(), header.len());
    }
    let cqlbc_study = body
        .iter()
        .find(|r| r[0] == "CQL+BC" && r[col("protocol")] == "study" && r[col("seed")] == "0")
        .unwrap();
    assert_eq!(cqlbc_study[col("family")], "baseline");
    assert_eq!(cqlbc_study[col("failures")], "1");
    assert_eq!(cqlbc_study[col("successes")], "0");
    assert_eq!(
        cqlbc_study[col("progression_m")],
        "",
        "no success: empty, not 0"
    );
    assert_eq!(cqlbc_study[col("success_rate_pct")], "0.0000");
    let expert = body.iter().find(|r| r[0] == "Expert (log)").unwrap();
    assert_eq!(expert[col("family")], "reference");
    assert!(body.iter().any(|r| r[col("seed")] == "all"));

    // The per-episode CSV quotes the failure reason (it holds a comma).
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("episodes.csv");
    let strata = eval::Strata::from_events([("s5", "cut_in", "merge")], 0.1, "test");
    table::write_episodes(&p, &recs, &strata).unwrap();
    let ep = std::fs::read_to_string(&p).unwrap();
    let lines: Vec<Vec<String>> = ep.lines().map(parse_csv_line).collect();
    assert_eq!(lines[0], table::episodes_header());
    assert_eq!(
        lines[1][lines[0].iter().position(|h| h == "failure_reason").unwrap()],
        "featurization: SDC invalid, at step 12"
    );
    assert_eq!(
        lines[1][lines[0].iter().position(|h| h == "max_jerk_mps3").unwrap()],
        ""
    );
    assert!(lines.iter().all(|l| l.len() == lines[0].len()));
    let at = |name: &str| lines[0].iter().position(|h| h == name).unwrap();
    assert_eq!(
        (
            &lines[1][at("stratum")][..],
            &lines[1][at("event")][..],
            &lines[1][at("map_family")][..]
        ),
        ("event", "cut_in", "merge")
    );
    // The attribution column: 1 at fault, 0 not, empty without a collision.
    recs[2].collision_at_fault = Some(false);
    table::write_episodes(&p, &recs, &strata).unwrap();
    let ep = std::fs::read_to_string(&p).unwrap();
    let at_fault: Vec<String> = ep
        .lines()
        .map(|l| parse_csv_line(l)[at("collision_at_fault")].clone())
        .collect();
    assert_eq!(at_fault, ["collision_at_fault", "1", "", "0", ""]);
}

#[test]
fn comparison_differences_and_interval_membership() {
    let published =
        read_published(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../results/paper_table.csv"))
            .unwrap();
    assert_eq!(published.len(), 8);
    let cql = published.iter().find(|p| p.agent == "CQL").unwrap();
    assert_eq!(cql.values[Metric::CollisionRate.index()], Some(16.0));
    assert_eq!(cql.values[Metric::RedLightViolation.index()], Some(15.0));
    let mut outcomes = [MetricSummary::default(); 10];
    outcomes[Metric::CollisionRate.index()] = MetricSummary {
        value: Some(12.0),
        interval: Some(eval::Interval { lo: 9.0, hi: 15.0 }),
        seeds: 3,
    };
    outcomes[Metric::OffroadRate.index()] = MetricSummary {
        value: Some(30.0),
        interval: Some(eval::Interval { lo: 25.0, hi: 35.0 }),
        seeds: 3,
    };
    outcomes[Metric::Progression.index()] = MetricSummary {
        value: Some(20.0),
        interval: None,
        seeds: 3,
    };
    let ours = |agent: &str, seed, stratum: &str| AggregateRow {
        agent: agent.into(),
        protocol: Protocol::Study,
        seed,
        stratum: stratum.into(),
        episodes: 200,
        failures: 0,
        successes: 120,
        seeds: 3,
        interval_kind: IntervalKind::Hierarchical,
        outcomes,
    };
    let rows = vec![
        ours("CQL", SeedLabel::Seed(0), "all"),
        ours("CQL", SeedLabel::All, "all"),
        ours("CQL", SeedLabel::All, "event"),
        ours("Expert (log)", SeedLabel::All, "all"),
    ];
    let cmp = compare(&rows, &published);
    assert_eq!(
        cmp.len(),
        9,
        "one agent in the published table, nine metrics, seed-all rows of the whole evaluation only"
    );
    let cell = |m: Metric| cmp.iter().find(|c| c.metric == m).unwrap();
    let c = cell(Metric::CollisionRate);
    assert_eq!(
        (c.ours, c.published, c.difference),
        (Some(12.0), Some(16.0), Some(-4.0))
    );
    assert!((cell(Metric::Progression).difference.unwrap() - 0.73).abs() < 1e-9);
    assert_eq!(cell(Metric::MaxJerk).ours, None);
    assert_eq!(cell(Metric::MaxJerk).difference, None);

    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("comparison.csv");
    table::write_comparison(&p, &cmp).unwrap();
    let text = std::fs::read_to_string(&p).unwrap();
    let lines: Vec<Vec<String>> = text.lines().map(parse_csv_line).collect();
    assert_eq!(lines[0], table::COMPARISON_HEADER);
    assert_eq!(
        lines[1],
        [
            "CQL",
            "study",
            "collision_rate_pct",
            "12.0000",
            "9.0000",
            "15.0000",
            "16.0000",
            "-4.0000",
        ]
    );
}

#[test]
fn rollout_log_figures_and_report() {
    let mut b = road_scene("film", straight(10.0));
    add_lane(&mut b);
    b.static_object(
        womd::ObjectType::Vehicle,
        4.5,
        1.9,
        (X0 + 50.0, Y0 + 3.5, 0.0, 0.0, 0.0),
    );
    let mut s = b.build();
    add_edges(&mut s);
    let cfg = EvalConfig {
        keep_rollouts: vec!["film".into()],
        ..EvalConfig::default()
    };
    let out = evaluate(std::slice::from_ref(&s), SdcDriver::ConstantVelocity, &cfg).unwrap();
    assert_eq!(out.rollouts.len(), 1);
    let r = &out.rollouts[0];
    let dir = tempfile::tempdir().unwrap();

    let mcap_path = dir.path().join("logs/film.mcap");
    eval::mcap_log::write_rollout_mcap(&mcap_path, r).unwrap();
    let bytes = std::fs::read(&mcap_path).unwrap();
    let mut per_topic = std::collections::BTreeMap::<String, usize>::new();
    let mut sdc_x = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        *per_topic.entry(m.channel.topic.clone()).or_default() += 1;
        assert_eq!(m.channel.message_encoding, "json");
        let schema = m.channel.schema.as_ref().unwrap();
        assert_eq!(schema.encoding, "jsonschema");
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        if m.channel.topic == "/sdc" {
            sdc_x.push(v["x"].as_f64().unwrap());
        }
        if m.channel.topic == "/episode" {
            assert_eq!(v["agent"], "Constant velocity");
            assert_eq!(v["waymax"]["collision"], 0.0);
        }
    }
    assert_eq!(per_topic["/map"], 1);
    assert_eq!(per_topic["/episode"], 1);
    assert_eq!(per_topic["/sdc"], 91);
    assert_eq!(per_topic["/objects"], 91);
    assert_eq!(per_topic["/flags"], 91);
    assert_eq!(per_topic["/scene"], 92);
    assert!((sdc_x[90] - (X0 + 90.0)).abs() < 0.05, "{}", sdc_x[90]);

    // Figures and the report from a two-agent table.
    let mut recs = out.records.clone();
    let expert = evaluate(std::slice::from_ref(&s), SdcDriver::ExpertLog, &cfg).unwrap();
    recs.extend(expert.records);
    let rows = aggregate(&recs, &BootstrapConfig::default());
    for p in Protocol::ALL {
        eval::figures::safety_bars(
            &dir.path().join(format!("safety_{}.png", p.name())),
            &rows,
            p,
        )
        .unwrap();
        eval::figures::safety_vs_planning(
            &dir.path().join(format!("scatter_{}.png", p.name())),
            &rows,
            p,
        )
        .unwrap();
        eval::figures::radar(
            &dir.path().join(format!("radar_{}.png", p.name())),
            &rows,
            p,
        )
        .unwrap();
    }
    assert!(dir.path().join("radar_study.png").metadata().unwrap().len() > 1000);
    let published =
        read_published(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../results/paper_table.csv"))
            .unwrap();
    let cmp = compare(&rows, &published);
    let report = dir.path().join("report.md");
    eval::report::write_report(
        &report,
        "# Evaluation\n\nRun metadata here.",
        &rows,
        &cmp,
        &eval::report::ReportParts {
            figures: vec![("Safety".into(), "safety_study.png".into())],
            findings: "- a finding".into(),
            ..Default::default()
        },
    )
    .unwrap();
    let md = std::fs::read_to_string(&report).unwrap();
    assert!(md.starts_with("# Evaluation"));
    assert!(md.contains("## Results, `study` protocol, stratum `all`"));
    assert!(md.contains("## Per-seed rates"));
    assert!(md.trim_end().ends_with("- a finding"));
    assert!(md.contains("| Constant velocity | reference |"));
    assert!(md.contains("![Safety](safety_study.png)"));
}

#[test]
fn radar_normalisation_orients_every_axis_best_high() {
    let mk = |agent: &str, coll: f64, prog: f64| {
        let mut outcomes = [MetricSummary::default(); 10];
        outcomes[Metric::CollisionRate.index()].value = Some(coll);
        outcomes[Metric::Progression.index()].value = Some(prog);
        outcomes[Metric::MaxJerk.index()].value = Some(5.0);
        AggregateRow {
            agent: agent.into(),
            protocol: Protocol::Study,
            seed: SeedLabel::All,
            stratum: "all".into(),
            episodes: 1,
            failures: 0,
            successes: 1,
            seeds: 1,
            interval_kind: IntervalKind::Hierarchical,
            outcomes,
        }
    };
    let a = mk("A", 10.0, 30.0);
    let b = mk("B", 20.0, 10.0);
    let c = mk("C", 15.0, 20.0);
    let n = eval::figures::normalised(&[&a, &b, &c]);
    assert_eq!(n[0][Metric::CollisionRate.index()], 1.0);
    assert_eq!(n[1][Metric::CollisionRate.index()], 0.0);
    assert_eq!(n[2][Metric::CollisionRate.index()], 0.5);
    assert_eq!(n[0][Metric::Progression.index()], 1.0);
    assert_eq!(n[1][Metric::Progression.index()], 0.0);
    assert_eq!(n[0][Metric::MaxJerk.index()], 1.0, "ties are all best");
    assert_eq!(n[0][Metric::DistToGoal.index()], 0.0, "undefined is 0");
}
