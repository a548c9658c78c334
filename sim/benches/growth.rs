//! How a simulator step grows with the number of objects N and of roadgraph points P:
//! reset + 80 steps of `sim::grid_scene` scenes (N vehicles on straight three-lane roads,
//! P map samples) with N ∈ {32, 128, 512} and P ∈ {5k, 20k, 80k}, all four metrics on
//! every object, and overlap and offroad alone, one thread, batch 1. Prints µs per step
//! (per-core, from the process's on-CPU time), each against the smallest scene, and the
//! fitted exponents: Waymax's overlap is O(N²) and its offroad O(N·P); here overlap
//! should grow about as N² only where boxes are close, offroad about as N·log P.
//!
//! Run: `cargo bench -p sim --bench growth`. GROWTH_OUT=DIR also writes DIR/sim-step.csv
//! and DIR/sim-step.png (log-log, one line per P).

use std::path::PathBuf;
use std::sync::Arc;

mod common;

use common::measure;
use sim::grid_scene::{
    grid_scene, steady_policy, GROWTH_OBJECTS as OBJECTS, GROWTH_POINTS as POINTS,
};
use sim::metrics::{MetricSet, SimMetric};
use sim::rollout::{rollout_sequential, RolloutConfig};

struct Row {
    metrics: &'static str,
    objects: usize,
    points: usize,
    us_per_step: f64,
}

fn time_step(objects: usize, points: usize, metrics: MetricSet) -> f64 {
    let scene = Arc::new(grid_scene(objects, points).expect("grid scene"));
    let cfg = RolloutConfig {
        metrics,
        ..RolloutConfig::default()
    };
    // The SDC keeps its lane and speed (its log); the others replay the log.
    let (wall, cpu) = measure(cfg.num_steps, || {
        rollout_sequential(Arc::clone(&scene), &mut steady_policy(), &cfg).expect("rollout");
    });
    1e6 / cpu.unwrap_or(wall)
}

fn exponent(rows: &[&Row], key: impl Fn(&Row) -> usize) -> String {
    let points: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (key(r) as f64, r.us_per_step))
        .collect();
    plot::log_log_slope(&points).map_or("n/a".into(), |b| format!("{b:.2}"))
}

fn main() -> std::io::Result<()> {
    let sets = [
        ("all", MetricSet::ALL),
        ("overlap", MetricSet::of(&[SimMetric::Overlap])),
        ("offroad", MetricSet::of(&[SimMetric::Offroad])),
    ];
    let mut rows = Vec::new();
    println!(
        "sim step growth: grid scenes, one thread, batch 1, median of 5 runs (µs per step on-CPU)"
    );
    println!(
        "{:<8} {:>6} {:>7} {:>12} {:>10}",
        "metrics", "N", "P", "µs/step", "÷ smallest"
    );
    for (name, set) in sets {
        let mut base = None;
        for &p in &POINTS {
            for &n in &OBJECTS {
                let us = time_step(n, p, set);
                let b = *base.get_or_insert(us);
                println!("{name:<8} {n:>6} {p:>7} {us:>12.1} {:>10.2}", us / b);
                rows.push(Row {
                    metrics: name,
                    objects: n,
                    points: p,
                    us_per_step: us,
                });
            }
        }
    }
    println!("fitted exponents (least squares of ln µs/step):");
    for (name, _) in sets {
        let of = |f: &dyn Fn(&Row) -> bool| {
            rows.iter()
                .filter(|r| r.metrics == name && f(r))
                .collect::<Vec<_>>()
        };
        let in_n: Vec<String> = POINTS
            .iter()
            .map(|&p| {
                format!(
                    "{} at P={p}",
                    exponent(&of(&|r| r.points == p), |r| r.objects)
                )
            })
            .collect();
        let in_p: Vec<String> = OBJECTS
            .iter()
            .map(|&n| {
                format!(
                    "{} at N={n}",
                    exponent(&of(&|r| r.objects == n), |r| r.points)
                )
            })
            .collect();
        println!("  {name:<8} in N: {}", in_n.join(", "));
        println!("  {name:<8} in P: {}", in_p.join(", "));
    }
    if let Some(dir) = std::env::var_os("GROWTH_OUT").map(PathBuf::from) {
        std::fs::create_dir_all(&dir)?;
        let mut csv = String::from("metrics,objects,roadgraph_points,us_per_step\n");
        for r in &rows {
            csv += &format!(
                "{},{},{},{:.3}\n",
                r.metrics, r.objects, r.points, r.us_per_step
            );
        }
        std::fs::write(dir.join("sim-step.csv"), csv)?;
        let series: Vec<plot::Series> = POINTS
            .iter()
            .map(|&p| plot::Series {
                name: format!("all metrics, P = {p}"),
                points: rows
                    .iter()
                    .filter(|r| r.metrics == "all" && r.points == p)
                    .map(|r| (r.objects as f64, r.us_per_step))
                    .collect(),
            })
            .collect();
        plot::log_log(
            &dir.join("sim-step.png"),
            "Simulator step (all metrics, one thread) against objects N",
            "objects N",
            "µs per step",
            &series,
        )
        .map_err(std::io::Error::other)?;
        println!("wrote {}", dir.join("sim-step.csv").display());
    }
    Ok(())
}
