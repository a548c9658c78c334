//! Corpus-level realism statistics: the per-scenario measurements of a corpus reduced to
//! one named value per statistic, in a fixed order, so two corpora line up row by row.

use super::scenario_stats::{ScenarioStats, DISTANCE_BIN_EDGES_M};
use crate::stats::quantile;
use serde::{Deserialize, Serialize};

/// One statistic of a corpus; `value` is None when the corpus has nothing to measure it on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Statistic {
    /// The statistic's name.
    pub name: String,
    /// Its unit.
    pub unit: &'static str,
    /// Its value.
    pub value: Option<f64>,
}

fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.retain(|x| x.is_finite());
    v.sort_by(f64::total_cmp);
    v
}

fn q(v: &[f64], level: f64) -> Option<f64> {
    (!v.is_empty()).then(|| quantile(v, level))
}

fn mean(v: impl IntoIterator<Item = f64>) -> Option<f64> {
    let (mut sum, mut n) = (0.0, 0usize);
    for x in v {
        sum += x;
        n += 1;
    }
    (n > 0).then(|| sum / n as f64)
}

fn share(flags: impl IntoIterator<Item = bool>) -> Option<f64> {
    mean(flags.into_iter().map(|b| b as u8 as f64))
}

/// Builds the rows; `push` keeps the order and the units next to the names.
struct Rows(Vec<Statistic>);

impl Rows {
    fn push(&mut self, name: impl Into<String>, unit: &'static str, value: Option<f64>) {
        self.0.push(Statistic {
            name: name.into(),
            unit,
            value,
        });
    }
    fn quantiles(&mut self, what: &str, unit: &'static str, v: &[f64], levels: &[f64]) {
        for &l in levels {
            self.push(format!("{what} p{}", (l * 100.0).round()), unit, q(v, l));
        }
    }
}

/// The statistics of a corpus, in report order.
pub fn summarize(stats: &[ScenarioStats]) -> Vec<Statistic> {
    let mut r = Rows(Vec::new());
    let n = stats.len();
    r.push("scenarios", "count", Some(n as f64));

    let speeds = sorted(stats.iter().flat_map(|s| s.sdc_speeds.clone()).collect());
    r.push("SDC speed mean", "m/s", mean(speeds.iter().copied()));
    r.quantiles("SDC speed", "m/s", &speeds, &[0.1, 0.25, 0.5, 0.75, 0.9]);
    r.push(
        "SDC steps below 0.5 m/s",
        "share",
        share(speeds.iter().map(|&v| v < super::STATIONARY_SPEED_MPS)),
    );

    let prog = sorted(stats.iter().filter_map(|s| s.progression_m).collect());
    r.push("progression mean", "m", mean(prog.iter().copied()));
    r.quantiles("progression", "m", &prog, &[0.1, 0.25, 0.5, 0.75, 0.9]);
    r.push(
        "progression below 5 m",
        "share",
        share(prog.iter().map(|&p| p < 5.0)),
    );
    r.push(
        "SDC below 0.5 m/s for >= 2 s",
        "share of scenarios",
        share(stats.iter().map(|s| s.stationary_for(2.0))),
    );

    let levels = [0.01, 0.05, 0.5, 0.95, 0.99];
    let acc = sorted(stats.iter().flat_map(|s| s.accels.clone()).collect());
    r.quantiles("acceleration", "m/s²", &acc, &levels);
    let curv = sorted(stats.iter().flat_map(|s| s.curvatures.clone()).collect());
    r.quantiles("curvature", "1/m", &curv, &levels);

    r.push(
        "stops per scenario",
        "mean",
        mean(stats.iter().map(|s| s.stop_durations_s.len() as f64)),
    );
    let stops = sorted(
        stats
            .iter()
            .flat_map(|s| s.stop_durations_s.clone())
            .collect(),
    );
    r.push("stop duration mean", "s", mean(stops.iter().copied()));
    r.push("stop duration p50", "s", q(&stops, 0.5));

    let total = |s: &ScenarioStats| s.objects_by_type.iter().sum::<usize>() as f64;
    r.push("tracks per scenario", "mean", mean(stats.iter().map(total)));
    let totals = sorted(stats.iter().map(total).collect());
    r.push("tracks per scenario p50", "count", q(&totals, 0.5));
    for t in [
        womd::ObjectType::Vehicle,
        womd::ObjectType::Pedestrian,
        womd::ObjectType::Cyclist,
        womd::ObjectType::Other,
    ] {
        r.push(
            format!("{} tracks per scenario", t.name()),
            "mean",
            mean(stats.iter().map(|s| s.objects_by_type[t as usize] as f64)),
        );
    }
    let mut lo = 0.0;
    for (b, hi) in DISTANCE_BIN_EDGES_M
        .iter()
        .map(Some)
        .chain([None])
        .enumerate()
    {
        let label = match hi {
            Some(h) => format!("objects {lo:.0}-{h:.0} m from the SDC at t=10"),
            None => format!("objects beyond {lo:.0} m from the SDC at t=10"),
        };
        r.push(
            label,
            "mean",
            mean(stats.iter().map(|s| s.objects_by_distance[b] as f64)),
        );
        lo = hi.copied().unwrap_or(lo);
    }
    r.push(
        format!(
            "pedestrians within {:.0} m at t=10",
            super::scenario_stats::NEAR_PEDESTRIAN_M
        ),
        "mean",
        mean(stats.iter().map(|s| s.pedestrians_near as f64)),
    );

    r.push(
        "controlled signal on the SDC's route",
        "share of scenarios",
        share(stats.iter().map(|s| s.signal_on_route)),
    );
    r.push(
        "red phase on the SDC's route",
        "share of scenarios",
        share(stats.iter().map(|s| s.red_on_route)),
    );
    r.push(
        "SDC lane changes per scenario",
        "mean",
        mean(
            stats
                .iter()
                .filter_map(|s| s.lane_changes.map(|c| c as f64)),
        ),
    );

    let lines = sorted(stats.iter().filter_map(|s| s.min_solid_line_m).collect());
    r.quantiles("min distance to a solid line", "m", &lines, &[0.1, 0.5]);
    let edges = sorted(stats.iter().filter_map(|s| s.min_road_edge_m).collect());
    r.quantiles("min distance to a road edge", "m", &edges, &[0.1, 0.5]);
    r.push(
        "SDC centre within 1 m of a road edge",
        "share of scenarios",
        share(edges.iter().map(|&d| d < 1.0)),
    );
    r.0
}
