//! The report's figures, drawn with the `plot` crate: safety bars (collision and off-road
//! rates of the `all` rows with their intervals, each seed's value as a dot over its
//! bar), safety versus planning (success rate against progression), a radar of
//! normalised metrics, the forest plot of paired effects, and performance profiles
//! (the fraction of an agent's runs whose metric is ≤ x, with a bootstrap band).

use std::path::Path;

use plot::{Bar, BarMarks, LabelledPoint, StepCurve};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub use plot::ForestRow;

use crate::aggregate::{quantile, AggregateRow, SeedLabel};
use crate::error::{EvalError, Result};
use crate::metrics::{Metric, Protocol};

fn all_rows(rows: &[AggregateRow], protocol: Protocol) -> Vec<&AggregateRow> {
    rows.iter()
        .filter(|r| r.seed == SeedLabel::All && r.protocol == protocol)
        .collect()
}

/// The defined values of `m` in the seed rows of `agent` under `protocol`, by seed.
pub fn seed_values(rows: &[AggregateRow], agent: &str, protocol: Protocol, m: Metric) -> Vec<f64> {
    let mut seeds: Vec<(u64, f64)> = rows
        .iter()
        .filter(|r| r.agent == agent && r.protocol == protocol)
        .filter_map(|r| match r.seed {
            SeedLabel::Seed(s) => Some((s, r.metric(m).value?)),
            SeedLabel::All => None,
        })
        .collect();
    seeds.sort_by_key(|&(s, _)| s);
    seeds.into_iter().map(|(_, v)| v).collect()
}

/// The bar of `m` for the `all` row `r`, with the values of its seeds in `rows`.
fn bar(rows: &[AggregateRow], r: &AggregateRow, m: Metric, label: &str) -> Bar {
    let s = r.metric(m);
    Bar {
        label: label.to_string(),
        value: s.value.unwrap_or(0.0),
        interval: s.interval.map(|i| (i.lo, i.hi)),
        points: seed_values(rows, &r.agent, r.protocol, m),
    }
}

/// What the safety bars' dots and whiskers are.
const SAFETY_MARKS: BarMarks<'static> = BarMarks {
    points: "one seed",
    interval: "95 % interval",
};

/// Collision and off-road rate per agent (the `all` row) with interval whiskers and a
/// dot per seed, agents as rows named on the left.
pub fn safety_bars(path: &Path, rows: &[AggregateRow], protocol: Protocol) -> Result<()> {
    let groups: Vec<(String, Vec<Bar>)> = all_rows(rows, protocol)
        .into_iter()
        .map(|r| {
            (
                r.agent.clone(),
                vec![
                    bar(rows, r, Metric::CollisionRate, "Collision"),
                    bar(rows, r, Metric::OffroadRate, "Off-road"),
                ],
            )
        })
        .collect();
    plot::grouped_bars(
        path,
        &format!("Safety ({} protocol)", protocol.name()),
        "rate (%)",
        &groups,
        &SAFETY_MARKS,
    )?;
    Ok(())
}

/// Success rate (safety) against progression (planning), one labelled point per agent.
pub fn safety_vs_planning(path: &Path, rows: &[AggregateRow], protocol: Protocol) -> Result<()> {
    let points: Vec<LabelledPoint> = all_rows(rows, protocol)
        .into_iter()
        .filter_map(|r| {
            Some(LabelledPoint {
                label: r.agent.clone(),
                x: r.metric(Metric::SuccessRate).value?,
                y: r.metric(Metric::Progression).value?,
            })
        })
        .collect();
    plot::labelled_scatter(
        path,
        &format!("Safety vs planning ({} protocol)", protocol.name()),
        "success rate (%)",
        "progression (m)",
        &points,
    )?;
    Ok(())
}

/// Per metric, the agents' values mapped to [0, 1] with 1 = best (min-max over agents,
/// costs inverted); all agents get 1 where they tie, 0 where undefined.
pub fn normalised(rows: &[&AggregateRow]) -> Vec<Vec<f64>> {
    let mut out = vec![vec![0.0; Metric::ALL.len()]; rows.len()];
    for m in Metric::ALL {
        let vals: Vec<Option<f64>> = rows.iter().map(|r| r.metric(m).value).collect();
        let defined = vals.iter().flatten();
        let lo = defined.clone().fold(f64::INFINITY, |a, &b| a.min(b));
        let hi = defined.fold(f64::NEG_INFINITY, |a, &b| a.max(b));
        for (k, v) in vals.iter().enumerate() {
            out[k][m.index()] = match v {
                None => 0.0,
                Some(_) if hi - lo < 1e-12 => 1.0,
                Some(v) if m.higher_is_better() => (v - lo) / (hi - lo),
                Some(v) => (hi - v) / (hi - lo),
            };
        }
    }
    out
}

/// Radar chart of the nine metrics, normalised with [`normalised`].
pub fn radar(path: &Path, rows: &[AggregateRow], protocol: Protocol) -> Result<()> {
    let rs = all_rows(rows, protocol);
    let norm = normalised(&rs);
    let axes: Vec<String> = Metric::ALL.iter().map(|m| m.label().to_string()).collect();
    let series: Vec<(String, Vec<f64>)> = rs
        .iter()
        .zip(norm)
        .map(|(r, v)| (r.agent.clone(), v))
        .collect();
    plot::radar(
        path,
        &format!(
            "Normalised metrics ({} protocol, 1 = best)",
            protocol.name()
        ),
        &axes,
        &series,
    )?;
    Ok(())
}

/// Forest plot of paired effects: one line per [`ForestRow`] (a dot at Δ, a whisker over
/// its interval) under a heading per group (e.g. a stratum), a vertical line at Δ = 0,
/// and each effect written out on the right. The canvas grows taller with the rows.
pub fn forest_plot(path: &Path, title: &str, x_label: &str, rows: &[ForestRow]) -> Result<()> {
    plot::forest(path, title, x_label, rows)?;
    Ok(())
}

/// One agent's runs: the metric of each run (e.g. per-seed collision rate, %).
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileCurve {
    /// The agent's name.
    pub agent: String,
    /// One value per run; non-finite values are not counted as runs.
    pub values: Vec<f64>,
}

/// The bootstrap band of a performance profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandConfig {
    /// Resamples of the runs (1,000).
    pub resamples: usize,
    /// Seed of the resampling generator (every curve's generator starts from it).
    pub seed: u64,
    /// Pointwise two-sided level of the band (0.95).
    pub level: f64,
}

impl Default for BandConfig {
    fn default() -> Self {
        Self {
            resamples: 1000,
            seed: 0,
            level: 0.95,
        }
    }
}

/// A pointwise band around a profile: `lo[i]..hi[i]` at `xs[i]`.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileBand {
    /// Lower end of the band at each x (a fraction in [0, 1]).
    pub lo: Vec<f64>,
    /// Upper end of the band at each x (a fraction in [0, 1]).
    pub hi: Vec<f64>,
}

/// The finite values, sorted.
fn sorted_finite(values: &[f64]) -> Vec<f64> {
    let mut finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    finite.sort_by(f64::total_cmp);
    finite
}

/// At each x of `sorted` runs, the fraction of runs ≤ x.
fn fractions_at_or_below(sorted: &[f64], xs: &[f64]) -> Vec<f64> {
    let n = sorted.len() as f64;
    xs.iter()
        .map(|&x| sorted.partition_point(|&v| v <= x) as f64 / n)
        .collect()
}

/// The performance profile of `values` at each of `xs`: F(x) = the fraction of runs with
/// value ≤ x (Agarwal et al. 2021). Non-finite values are not runs (they count in neither
/// numerator nor denominator); with no finite value every F(x) is NaN.
pub fn profile_points(values: &[f64], xs: &[f64]) -> Vec<f64> {
    fractions_at_or_below(&sorted_finite(values), xs)
}

/// The pointwise percentile bootstrap band of the profile of `values` at each of `xs`:
/// `band.resamples` times, the finite runs are resampled with replacement (a ChaCha8
/// generator seeded with `band.seed`) and the profile recomputed; at each x the band is
/// the (1 − level)/2 and (1 + level)/2 quantiles of the resampled F(x).
pub fn profile_band(values: &[f64], xs: &[f64], band: &BandConfig) -> Result<ProfileBand> {
    if band.resamples == 0 || !(band.level > 0.0 && band.level < 1.0) {
        return Err(EvalError::Input(format!(
            "a profile band needs resamples ≥ 1 and a level in (0, 1), got {} and {}",
            band.resamples, band.level
        )));
    }
    let runs = sorted_finite(values);
    if runs.is_empty() {
        return Err(EvalError::Input(
            "a profile band needs at least one finite value".into(),
        ));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(band.seed);
    let mut draws_at_x: Vec<Vec<f64>> = vec![Vec::with_capacity(band.resamples); xs.len()];
    let mut resample = vec![0.0; runs.len()];
    for _ in 0..band.resamples {
        for slot in resample.iter_mut() {
            *slot = runs[rng.gen_range(0..runs.len())];
        }
        resample.sort_by(f64::total_cmp);
        let fractions = fractions_at_or_below(&resample, xs);
        for (draws, f) in draws_at_x.iter_mut().zip(fractions) {
            draws.push(f);
        }
    }
    let alpha = (1.0 - band.level) / 2.0;
    let (mut lo, mut hi) = (Vec::with_capacity(xs.len()), Vec::with_capacity(xs.len()));
    for draws in &mut draws_at_x {
        draws.sort_by(f64::total_cmp);
        // Never None: every x holds `resamples` ≥ 1 draws.
        lo.push(quantile(draws, alpha).unwrap_or(f64::NAN));
        hi.push(quantile(draws, 1.0 - alpha).unwrap_or(f64::NAN));
    }
    Ok(ProfileBand { lo, hi })
}

/// Where every profile of `curves` may step: the distinct finite values of all curves,
/// sorted, after a start 5 % of their span below the smallest (where every F is 0).
pub fn profile_grid(curves: &[ProfileCurve]) -> Vec<f64> {
    let mut values = sorted_finite(
        &curves
            .iter()
            .flat_map(|c| c.values.iter().copied())
            .collect::<Vec<_>>(),
    );
    values.dedup();
    let (Some(&first), Some(&last)) = (values.first(), values.last()) else {
        return values;
    };
    let lead_in = if last > first {
        0.05 * (last - first)
    } else {
        0.5
    };
    std::iter::once(first - lead_in).chain(values).collect()
}

/// The y axis of a performance profile.
const PROFILE_Y_LABEL: &str = "fraction of runs ≤ x";

/// The step curve of one agent's profile over `xs`, with its band when asked for.
fn profile_curve(curve: &ProfileCurve, xs: &[f64], band: Option<&BandConfig>) -> Result<StepCurve> {
    let fractions = profile_points(&curve.values, xs);
    let band = band
        .map(|b| profile_band(&curve.values, xs, b))
        .transpose()?
        .map(|b| b.lo.into_iter().zip(b.hi).collect());
    Ok(StepCurve {
        name: curve.agent.clone(),
        knots: xs.iter().copied().zip(fractions).collect(),
        band,
    })
}

/// Performance profiles: per agent, the step curve of the fraction of its runs with
/// value ≤ x ([`profile_points`]). Without a band, all curves on one chart with a
/// legend; with one, a panel per agent: its curve and bootstrap band ([`profile_band`])
/// shaded in its colour over the other agents' curves in grey, on shared axes (a few
/// runs per agent give bands too wide to overlay legibly). Every curve needs a finite
/// value.
pub fn performance_profile(
    path: &Path,
    title: &str,
    x_label: &str,
    curves: &[ProfileCurve],
    band: Option<BandConfig>,
) -> Result<()> {
    if curves.is_empty() {
        return Err(EvalError::Input(
            "a performance profile needs a curve".into(),
        ));
    }
    if let Some(empty) = curves
        .iter()
        .find(|c| !c.values.iter().any(|v| v.is_finite()))
    {
        return Err(EvalError::Input(format!(
            "performance profile: {} has no finite value",
            empty.agent
        )));
    }
    let xs = profile_grid(curves);
    let steps = curves
        .iter()
        .map(|c| profile_curve(c, &xs, band.as_ref()))
        .collect::<Result<Vec<_>>>()?;
    let draw = match band {
        Some(_) => plot::step_curve_panels,
        None => plot::step_curves,
    };
    draw(path, title, x_label, PROFILE_Y_LABEL, &steps)?;
    Ok(())
}

/// One profile curve per agent with an `all` row under `protocol`, in the rows' order:
/// the defined values of `m` of its seeds ([`seed_values`]). Agents without a defined
/// seed value are left out.
pub fn seed_curves(rows: &[AggregateRow], protocol: Protocol, m: Metric) -> Vec<ProfileCurve> {
    all_rows(rows, protocol)
        .into_iter()
        .map(|r| ProfileCurve {
            agent: r.agent.clone(),
            values: seed_values(rows, &r.agent, protocol, m),
        })
        .filter(|c| !c.values.is_empty())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aggregate::{Interval, IntervalKind, MetricSummary};

    fn row(agent: &str, seed: SeedLabel, collision: f64) -> AggregateRow {
        let mut outcomes = [MetricSummary::default(); 10];
        outcomes[Metric::CollisionRate.index()] = MetricSummary {
            value: Some(collision),
            // Wider than the axis on purpose: the drawing must clip it.
            interval: Some(Interval {
                lo: collision - 20.0,
                hi: collision + 20.0,
            }),
            seeds: 1,
        };
        outcomes[Metric::OffroadRate.index()].value = Some(collision / 2.0);
        AggregateRow {
            agent: agent.into(),
            protocol: Protocol::Study,
            seed,
            stratum: crate::strata::ALL_STRATUM.into(),
            episodes: 200,
            failures: 0,
            successes: 100,
            seeds: 1,
            interval_kind: IntervalKind::Hierarchical,
            outcomes,
        }
    }

    /// Two agents: CQL+BC over three seeds, Constant velocity over one.
    fn rows() -> Vec<AggregateRow> {
        vec![
            row("Constant velocity", SeedLabel::Seed(0), 36.0),
            row("Constant velocity", SeedLabel::All, 36.0),
            row("CQL+BC", SeedLabel::Seed(2), 70.0),
            row("CQL+BC", SeedLabel::Seed(0), 20.0),
            row("CQL+BC", SeedLabel::Seed(1), 44.0),
            row("CQL+BC", SeedLabel::All, 44.7),
        ]
    }

    #[test]
    fn profile_points_by_hand() {
        let values = [10.0, 20.0, 20.0, 40.0];
        let xs = [0.0, 10.0, 15.0, 20.0, 50.0];
        assert_eq!(
            profile_points(&values, &xs),
            vec![0.0, 0.25, 0.25, 0.75, 1.0]
        );
    }

    #[test]
    fn profile_points_ignore_undefined_runs() {
        assert_eq!(profile_points(&[f64::NAN, 1.0, 3.0], &[2.0]), vec![0.5]);
        assert!(profile_points(&[f64::NAN], &[2.0])[0].is_nan());
    }

    #[test]
    fn a_band_of_identical_runs_is_the_profile_itself() {
        let band = profile_band(&[5.0; 4], &[4.0, 5.0, 6.0], &BandConfig::default()).unwrap();
        assert_eq!(band.lo, vec![0.0, 1.0, 1.0]);
        assert_eq!(band.hi, vec![0.0, 1.0, 1.0]);
    }

    #[test]
    fn a_band_of_two_runs_by_hand() {
        // Resampling [0, 1] twice gives F(0) = 0, ½, 1 with probabilities ¼, ½, ¼, so the
        // 95 % band is [0, 1] and the 40 % band (30th to 70th percentile) is [½, ½].
        let xs = [-1.0, 0.0, 1.0];
        let wide = profile_band(&[0.0, 1.0], &xs, &BandConfig::default()).unwrap();
        assert_eq!(
            (wide.lo, wide.hi),
            (vec![0.0, 0.0, 1.0], vec![0.0, 1.0, 1.0])
        );
        let narrow = BandConfig {
            resamples: 4000,
            level: 0.4,
            ..BandConfig::default()
        };
        let narrow = profile_band(&[0.0, 1.0], &xs, &narrow).unwrap();
        assert_eq!((narrow.lo[1], narrow.hi[1]), (0.5, 0.5));
    }

    #[test]
    fn the_band_is_deterministic_in_its_seed_and_contains_the_profile() {
        let values = [3.0, 9.0, 14.0, 14.0, 30.0, 41.0];
        let xs: Vec<f64> = (0..50).map(f64::from).collect();
        let cfg = BandConfig {
            seed: 7,
            ..BandConfig::default()
        };
        let a = profile_band(&values, &xs, &cfg).unwrap();
        assert_eq!(a, profile_band(&values, &xs, &cfg).unwrap());
        let f = profile_points(&values, &xs);
        for i in 0..xs.len() {
            assert!(a.lo[i] <= f[i] && f[i] <= a.hi[i], "x = {}", xs[i]);
            assert!((0.0..=1.0).contains(&a.lo[i]) && (0.0..=1.0).contains(&a.hi[i]));
        }
        assert!(
            a.lo.windows(2).all(|w| w[0] <= w[1]),
            "a band of CDFs rises"
        );
    }

    #[test]
    fn bad_band_settings_and_empty_runs_are_input_errors() {
        let zero = BandConfig {
            resamples: 0,
            ..BandConfig::default()
        };
        let whole = BandConfig {
            level: 1.0,
            ..BandConfig::default()
        };
        for cfg in [zero, whole] {
            assert!(matches!(
                profile_band(&[1.0], &[1.0], &cfg),
                Err(EvalError::Input(_))
            ));
        }
        let none = profile_band(&[f64::NAN], &[1.0], &BandConfig::default());
        assert!(matches!(none, Err(EvalError::Input(_))));
    }

    #[test]
    fn the_grid_starts_below_every_run_and_holds_each_value_once() {
        let curves = [
            ProfileCurve {
                agent: "A".into(),
                values: vec![20.0, 10.0, f64::NAN],
            },
            ProfileCurve {
                agent: "B".into(),
                values: vec![30.0, 10.0],
            },
        ];
        assert_eq!(profile_grid(&curves), vec![9.0, 10.0, 20.0, 30.0]);
    }

    #[test]
    fn seed_values_come_from_the_seed_rows_in_seed_order() {
        let rows = rows();
        let got = seed_values(&rows, "CQL+BC", Protocol::Study, Metric::CollisionRate);
        assert_eq!(got, vec![20.0, 44.0, 70.0]);
        assert!(seed_values(&rows, "CQL+BC", Protocol::Waymax, Metric::CollisionRate).is_empty());
        let curves = seed_curves(&rows, Protocol::Study, Metric::CollisionRate);
        let agents: Vec<&str> = curves.iter().map(|c| c.agent.as_str()).collect();
        assert_eq!(agents, ["Constant velocity", "CQL+BC"]);
    }

    #[test]
    fn every_new_figure_writes_a_png_of_its_size() {
        let dir = tempfile::tempdir().unwrap();
        let rows = rows();
        let bars = dir.path().join("bars.png");
        safety_bars(&bars, &rows, Protocol::Study).unwrap();
        let profile = dir.path().join("profile.png");
        let curves = seed_curves(&rows, Protocol::Study, Metric::CollisionRate);
        let band = Some(BandConfig::default());
        performance_profile(&profile, "profile", "collision (%)", &curves, band).unwrap();
        let forest = dir.path().join("forest.png");
        let effects = vec![ForestRow {
            label: "CQL-E".into(),
            group: "all".into(),
            delta: -27.7,
            lo: -66.5,
            hi: -4.2,
        }];
        forest_plot(&forest, "effects", "Δ collision (pp)", &effects).unwrap();
        let overlay = dir.path().join("overlay.png");
        performance_profile(&overlay, "profile", "collision (%)", &curves, None).unwrap();
        for p in [&bars, &profile, &forest, &overlay] {
            assert_eq!(plot::png_size(p).unwrap(), plot::SIZE, "{}", p.display());
            assert!(
                p.metadata().unwrap().len() > 5000,
                "{} is blank",
                p.display()
            );
        }
        let panels = std::fs::read(&profile).unwrap();
        assert_ne!(
            panels,
            std::fs::read(&overlay).unwrap(),
            "a band draws panels"
        );
    }

    #[test]
    fn a_profile_needs_a_finite_run_per_curve() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("never.png");
        let empty = [ProfileCurve {
            agent: "A".into(),
            values: vec![f64::NAN],
        }];
        assert!(performance_profile(&p, "t", "x", &empty, None).is_err());
        assert!(performance_profile(&p, "t", "x", &[], None).is_err());
        assert!(!p.exists());
    }
}
