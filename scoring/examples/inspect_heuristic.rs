//! Prints the heuristic components per step of the scenarios in TFRecord files:
//! `cargo run -p scoring --example inspect_heuristic -- FILE...` (set `DEBUG_LANES=1` to also
//! list the lanes near the SDC at a few steps).

use std::path::PathBuf;

use scoring::heuristic::{score_scenario, HeuristicConfig};
use womd::{read_scenarios, ReadOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let paths: Vec<PathBuf> = std::env::args().skip(1).map(PathBuf::from).collect();
    let cfg = HeuristicConfig::default();
    for r in read_scenarios(&paths, ReadOptions::default()) {
        let (_, s) = r?;
        if std::env::var_os("DEBUG_LANES").is_some() {
            debug_lanes(&s);
        }
        let h = score_scenario(&s, &cfg)?;
        println!(
            "scenario {} ({:?}): HS = {:.4}, aggregates {:?}",
            s.id, s.payload, h.scenario_score, h.aggregates
        );
        let o = &s.objects;
        for (t, c) in h.steps.iter().enumerate() {
            let i = o.idx(s.sdc_index, t);
            let v = (o.vel_x[i] as f64).hypot(o.vel_y[i] as f64);
            match c {
                Some(c) => println!(
                    "t {t:2} x {:9.2} y {:9.2} v {v:5.2}  vol {:.3} inter {:.3} off {:.3} lane {:.3} dens {:.3}  H {:.4}",
                    o.x[i], o.y[i], c[0], c[1], c[2], c[3], c[4], h.step_scores[t]
                ),
                None => println!("t {t:2} SDC invalid"),
            }
        }
    }
    Ok(())
}

fn debug_lanes(s: &womd::Scenario) {
    use scoring::grid::{nearest_brute_force, segments_of};
    let segs = segments_of(&s.map_features, |f| {
        matches!(f.kind, womd::FeatureKind::Lane(_))
    });
    let o = &s.objects;
    for t in [9usize, 21, 33, 51] {
        let i = o.idx(s.sdc_index, t);
        let p = [o.x[i], o.y[i]];
        let d = nearest_brute_force(&segs, p);
        let near: Vec<_> = s
            .map_features
            .iter()
            .filter(|f| matches!(f.kind, womd::FeatureKind::Lane(_)))
            .filter(|f| {
                f.points
                    .iter()
                    .any(|q| (q[0] - p[0]).hypot(q[1] - p[1]) < 8.0)
            })
            .map(|f| {
                (
                    f.id,
                    f.points.len(),
                    f.points
                        .iter()
                        .map(|q| (q[0] - p[0]).hypot(q[1] - p[1]))
                        .fold(f64::INFINITY, f64::min),
                )
            })
            .collect();
        println!("t {t}: nearest lane seg {d:?}; lanes within 8 m: {near:?}");
    }
}
