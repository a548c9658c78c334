//! On a few hundred synthetic scenarios, the heuristic and rarity scores concentrate on
//! the labelled event scenarios above the base rate (method §2's long tail is what the
//! scores are meant to find). The margins asserted are modest; the measured numbers are
//! printed (run with `--nocapture`) and recorded in docs/scoring.md.

use rayon::prelude::*;
use scoring::events::{EventLabel, EventTable};
use scoring::rarity::actions_from_scenario;
use scoring::report::{build_report, ReportConfig};
use scoring::*;
use synth::{Event, EventMix, SynthConfig};

fn corpus(n: usize) -> (Vec<womd::Scenario>, EventTable) {
    // 20 % events (the default is 8 %) so a few hundred scenarios hold enough of them.
    let mut events = EventMix::default();
    let scale = 0.20 / events.total();
    events.lead_hard_brake *= scale;
    events.cut_in *= scale;
    events.merge_conflict *= scale;
    events.pedestrian_step_out *= scale;
    events.red_light_runner *= scale;
    events.stalled_vehicle *= scale;
    let cfg = SynthConfig {
        scenarios: n,
        seed: 2024,
        events,
        ..Default::default()
    };
    let gen: Vec<synth::GeneratedScenario> = (0..n)
        .into_par_iter()
        .map(|i| synth::generate_scenario(&cfg, i).expect("synthetic scenario"))
        .collect();
    let mut table = EventTable::default();
    let mut scenarios = Vec::with_capacity(n);
    for g in gen {
        table
            .insert(
                &g.scenario.id,
                EventLabel {
                    map_family: g.family.name().into(),
                    event: g.event.name().into(),
                    event_step: g.event_step.map(|s| s as usize),
                },
            )
            .unwrap();
        assert_eq!(g.event == Event::None, g.event_step.is_none());
        scenarios.push(g.scenario);
    }
    (scenarios, table)
}

#[test]
fn heuristic_and_rarity_find_the_events() {
    let n: usize = std::env::var("SCORING_SYNTH_N")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(300);
    let t0 = std::time::Instant::now();
    let (scenarios, events) = corpus(n);
    let gen_s = t0.elapsed().as_secs_f64();
    let keys = TransitionKeys::from_scenarios(&scenarios, |_| true).unwrap();
    let h = score_heuristic(
        scenarios.iter().cloned().map(Ok),
        &keys,
        &HeuristicConfig::default(),
    )
    .unwrap();
    let actions: Vec<ActionRow> = scenarios
        .iter()
        .flat_map(|s| actions_from_scenario(s).unwrap())
        .collect();
    let (r, _) = score_rarity(&actions, &keys, &RarityConfig::default()).unwrap();
    let y = score_hybrid(
        &[&h, &r],
        &keys,
        &HybridConfig {
            weights: scoring::hybrid::HybridWeights {
                heuristic: 1.0,
                ensemble: 0.0,
                rarity: 1.0,
            },
            ..Default::default()
        },
    )
    .unwrap();
    let rep = build_report(&[&h, &r, &y], Some(&events), &ReportConfig::default()).unwrap();
    println!(
        "{n} scenarios generated in {gen_s:.1} s; {} transitions",
        keys.num_transitions()
    );
    for c in &rep.concentration {
        println!(
            "{:8} {:9}: top {:4} share {:.3} base {:.3} lift {:.2}",
            c.agent,
            c.level.name(),
            c.top,
            c.top_share,
            c.base_rate,
            c.lift.unwrap_or(f64::NAN)
        );
    }
    for c in &rep.correlations {
        println!(
            "{} vs {} ({}): pearson {:?} spearman {:?}",
            c.a,
            c.b,
            c.level.name(),
            c.pearson,
            c.spearman
        );
    }
    let lift = |agent: &str| {
        rep.concentration
            .iter()
            .find(|c| c.agent == agent)
            .and_then(|c| c.lift)
            .unwrap_or(0.0)
    };
    // Modest margins above the uniform base rate (lift 1), well below the measured lifts
    // (≈ 3–4 heuristic, 1.3–2 rarity across generator revisions) so that tuning the
    // generator does not make this test flaky.
    for (agent, min) in [
        ("CQL-HS", 1.5),
        ("CQL-H", 1.5),
        ("CQL-ARS", 1.2),
        ("CQL-AR", 1.1),
    ] {
        assert!(lift(agent) > min, "{agent} lift {} <= {min}", lift(agent));
    }
}
