//! Scores a freshly generated synthetic corpus and writes the score files and the report
//! (markdown, JSON with histogram bins, PNG histograms):
//! `cargo run --release -p scoring --example synth_report -- N OUT_DIR [SEED]`.
//! The ensemble needs trained scouts and is left out; the hybrid combines heuristic and rarity.

use std::path::PathBuf;

use rayon::prelude::*;
use scoring::events::{EventLabel, EventTable};
use scoring::hybrid::HybridWeights;
use scoring::rarity::actions_from_scenario;
use scoring::report::{build_report, write_report, ReportConfig};
use scoring::*;

fn main() -> std::result::Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = args.first().map(|s| s.parse()).transpose()?.unwrap_or(500);
    let out = PathBuf::from(
        args.get(1)
            .cloned()
            .unwrap_or_else(|| "scoring-report".into()),
    );
    let seed: u64 = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(0);
    let cfg = synth::SynthConfig {
        scenarios: n,
        seed,
        ..Default::default()
    };
    let gen: Vec<synth::GeneratedScenario> = (0..n)
        .into_par_iter()
        .map(|i| synth::generate_scenario(&cfg, i))
        .collect::<std::result::Result<_, _>>()?;
    let mut events = EventTable::default();
    for g in &gen {
        events.insert(
            &g.scenario.id,
            EventLabel {
                map_family: g.family.name().into(),
                event: g.event.name().into(),
                event_step: g.event_step.map(|s| s as usize),
            },
        )?;
    }
    let scenarios: Vec<womd::Scenario> = gen.into_iter().map(|g| g.scenario).collect();
    // Every fifth scenario is held out, as a user's split would.
    let held_out: std::collections::HashSet<String> =
        scenarios.iter().step_by(5).map(|s| s.id.clone()).collect();
    let keys = TransitionKeys::from_scenarios(&scenarios, |id| !held_out.contains(id))?;
    let h = score_heuristic(
        scenarios.iter().cloned().map(Ok),
        &keys,
        &HeuristicConfig::default(),
    )?;
    let actions: Vec<ActionRow> = scenarios
        .iter()
        .map(actions_from_scenario)
        .collect::<Result<Vec<_>>>()?
        .concat();
    let (r, _) = score_rarity(&actions, &keys, &RarityConfig::default())?;
    let y = score_hybrid(
        &[&h, &r],
        &keys,
        &HybridConfig {
            weights: HybridWeights {
                ensemble: 0.0,
                ..Default::default()
            },
            ..Default::default()
        },
    )?;
    for set in [&h, &r, &y] {
        write_score_set(set, &out)?;
    }
    let rep = build_report(&[&h, &r, &y], Some(&events), &ReportConfig::default())?;
    for p in write_report(&rep, &out, true)? {
        println!("wrote {}", p.display());
    }
    println!(
        "{}",
        rep.markdown.split("## Top keys").next().unwrap_or_default()
    );
    Ok(())
}
