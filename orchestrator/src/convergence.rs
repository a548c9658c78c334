//! Convergence and seed stability of an agent's training runs, read from the closed-loop
//! validation columns of each seed's `curves.csv`: the final validation rates, their spread
//! over seeds (and how much of it one seed's episode sampling alone would give), and the
//! plateau test: the seed-averaged collision rate of the last 10 % of training against the
//! 10 % before it.

use std::path::Path;

use anyhow::Context;

use crate::curves::AgentRuns;
use crate::validation::COLUMNS;

/// One closed-loop validation of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValidationPoint {
    /// Updates done.
    pub updates: f64,
    pub collision_pct: f64,
    pub offroad_pct: f64,
    pub success_pct: f64,
    pub progression_m: f64,
}

/// The closed-loop validations of a `curves.csv` text, in order (empty without the columns).
pub fn points(curves: &str) -> Vec<ValidationPoint> {
    let col = |name: &str| learn::train::curve_column(curves, name);
    let (c, o, s, p) = (
        col(COLUMNS[0]),
        col(COLUMNS[1]),
        col(COLUMNS[2]),
        col(COLUMNS[3]),
    );
    c.iter()
        .zip(&o)
        .zip(&s)
        .zip(&p)
        .map(|(((c, o), s), p)| ValidationPoint {
            // The curves' step column is 0-based; a validation at step k follows k + 1 updates.
            updates: c.0 + 1.0,
            collision_pct: c.1,
            offroad_pct: o.1,
            success_pct: s.1,
            progression_m: p.1,
        })
        .collect()
}

/// Reads a run folder's validations.
pub fn read_points(run: &Path) -> anyhow::Result<Vec<ValidationPoint>> {
    let path = run.join("curves.csv");
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    Ok(points(&text))
}

/// Share of training per plateau window.
pub const WINDOW: f64 = 0.1;

/// One agent's convergence over its seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct Convergence {
    pub agent: String,
    pub seeds: usize,
    /// Mean over seeds of the last validation's collision rate (%).
    pub final_collision_mean: f64,
    /// Sample SD over seeds of it (pp; NaN with one seed).
    pub final_collision_sd: f64,
    /// The SD one seed's episode sampling alone gives: sqrt(mean p(1−p)/n) in pp.
    pub episode_sd: f64,
    /// The worst seed's last collision rate (%).
    pub worst_collision: f64,
    pub final_success_mean: f64,
    /// Seed-averaged collision in the last window minus the window before (pp; NaN when a
    /// window holds no validation).
    pub plateau_delta: f64,
    /// 95 % t-interval of the plateau Δ over seeds (each seed's own Δ: its episode sampling
    /// and its seed-to-seed spread together); NaN with fewer than two seeds.
    pub plateau_interval: (f64, f64),
}

/// What the plateau Δ and its interval say against the ±[`PLATEAU_PP`] band.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plateau {
    /// The whole interval lies inside the band.
    Flat,
    /// The whole interval lies below the band: still improving.
    Falling,
    /// The whole interval lies above the band: getting worse.
    Rising,
    /// The interval reaches both inside and outside the band.
    NotResolved,
}

impl Plateau {
    pub fn of(interval: (f64, f64)) -> Option<Plateau> {
        let (lo, hi) = interval;
        if lo.is_nan() || hi.is_nan() {
            return None;
        }
        Some(if lo > -PLATEAU_PP && hi < PLATEAU_PP {
            Plateau::Flat
        } else if hi <= -PLATEAU_PP {
            Plateau::Falling
        } else if lo >= PLATEAU_PP {
            Plateau::Rising
        } else {
            Plateau::NotResolved
        })
    }

    pub fn name(self) -> &'static str {
        match self {
            Plateau::Flat => "flat",
            Plateau::Falling => "still falling",
            Plateau::Rising => "rising",
            Plateau::NotResolved => "not resolved",
        }
    }
}

/// One run's mean collision over its points whose updates fall in (lo, hi]; None when none do.
fn window_mean(run: &[ValidationPoint], lo: f64, hi: f64) -> Option<f64> {
    let v: Vec<f64> = run
        .iter()
        .filter(|p| p.updates > lo && p.updates <= hi)
        .map(|p| p.collision_pct)
        .collect();
    (!v.is_empty()).then(|| mean(&v))
}

/// Each run's plateau Δ over `steps` updates: last window minus the one before; None when a
/// run has no validation in one of them.
fn plateau_deltas(runs: &[Vec<ValidationPoint>], steps: f64) -> Option<Vec<f64>> {
    let (a, b, c) = (steps * (1.0 - 2.0 * WINDOW), steps * (1.0 - WINDOW), steps);
    runs.iter()
        .map(|r| Some(window_mean(r, b, c)? - window_mean(r, a, b)?))
        .collect()
}

/// 95 % t-interval of the mean of `v` (NaN with fewer than two values).
fn t_interval(v: &[f64]) -> (f64, f64) {
    if v.len() < 2 {
        return (f64::NAN, f64::NAN);
    }
    let half = eval::stats::student_t_quantile(0.975, (v.len() - 1) as f64) * sample_sd(v)
        / (v.len() as f64).sqrt();
    (mean(v) - half, mean(v) + half)
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn sample_sd(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return f64::NAN;
    }
    let m = mean(v);
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

/// The convergence of one agent's runs (each a seed's validations) of `steps` updates, each
/// validation rolling out `rollouts` episodes; `None` when a run has no validation.
pub fn of_runs(
    agent: &str,
    runs: &[Vec<ValidationPoint>],
    steps: u64,
    rollouts: usize,
) -> Option<Convergence> {
    let last: Vec<ValidationPoint> = runs
        .iter()
        .map(|r| r.last().copied())
        .collect::<Option<_>>()?;
    let collision: Vec<f64> = last.iter().map(|p| p.collision_pct).collect();
    let binomial: Vec<f64> = collision
        .iter()
        .map(|c| (c / 100.0) * (1.0 - c / 100.0) / rollouts.max(1) as f64)
        .collect();
    let deltas = plateau_deltas(runs, steps as f64).filter(|d| !d.is_empty());
    Some(Convergence {
        agent: agent.to_string(),
        seeds: runs.len(),
        final_collision_mean: mean(&collision),
        final_collision_sd: sample_sd(&collision),
        episode_sd: 100.0 * mean(&binomial).sqrt(),
        worst_collision: collision.iter().copied().fold(f64::MIN, f64::max),
        final_success_mean: mean(&last.iter().map(|p| p.success_pct).collect::<Vec<_>>()),
        plateau_delta: deltas.as_deref().map_or(f64::NAN, mean),
        plateau_interval: deltas.as_deref().map_or((f64::NAN, f64::NAN), t_interval),
    })
}

/// [`of_runs`] for each agent's run folders.
pub fn of_agents(
    agents: &[AgentRuns],
    steps: u64,
    rollouts: usize,
) -> anyhow::Result<Vec<Convergence>> {
    let mut out = Vec::new();
    for a in agents {
        let runs: Vec<Vec<ValidationPoint>> = a
            .runs
            .iter()
            .map(|(_, dir)| read_points(dir))
            .collect::<anyhow::Result<_>>()?;
        out.extend(of_runs(&a.agent, &runs, steps, rollouts));
    }
    Ok(out)
}

/// The plateau threshold of the acceptance (pp).
pub const PLATEAU_PP: f64 = 2.0;

/// A markdown table of `rows`.
pub fn markdown(rows: &[Convergence]) -> String {
    let mut s = String::from(
        "| agent | seeds | final val. collision (%) | seed SD (pp) | episode-sampling SD (pp) | worst seed (%) | final val. success (%) | plateau Δ (pp) | Δ 95 % CI over seeds | plateau |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let (lo, hi) = r.plateau_interval;
        let interval = if lo.is_nan() {
            "–".to_string()
        } else {
            format!("[{lo:+.1}, {hi:+.1}]")
        };
        let verdict = Plateau::of(r.plateau_interval).map_or("–", Plateau::name);
        let plateau = if r.plateau_delta.is_nan() {
            "–".to_string()
        } else {
            let mark = if r.plateau_delta.abs() < PLATEAU_PP {
                ""
            } else {
                " (not flat)"
            };
            format!("{:+.1}{mark}", r.plateau_delta)
        };
        s += &format!(
            "| {} | {} | {:.1} | {} | {:.1} | {:.1} | {:.1} | {plateau} | {interval} | {verdict} |\n",
            r.agent,
            r.seeds,
            r.final_collision_mean,
            if r.final_collision_sd.is_nan() {
                "–".to_string()
            } else {
                format!("{:.1}", r.final_collision_sd)
            },
            r.episode_sd,
            r.worst_collision,
            r.final_success_mean,
        );
    }
    s
}

/// The report section on convergence: the table and how to read it.
pub fn section(rows: &[Convergence], rollouts: usize) -> String {
    format!(
        "Closed-loop validation during training ({rollouts} validation scenarios, never evaluation ones; \
         study protocol). *Seed SD* is the spread of the last validation's collision rate over seeds; \
         *episode-sampling SD* is the part one seed's {rollouts} episodes alone give (binomial). \
         *Plateau Δ* is the seed-averaged collision rate of the last {w:.0} % of training minus that of \
         the {w:.0} % before; |Δ| < {PLATEAU_PP} pp counts as a plateau. Its interval is a t-interval \
         over the seeds' own Δs, so it holds the episode sampling of the validations as well as the \
         seed spread: *flat* when the whole interval lies within ±{PLATEAU_PP} pp, *still falling* \
         (or *rising*) when it lies wholly beyond, *not resolved* otherwise.\n\n{}",
        markdown(rows),
        w = 100.0 * WINDOW
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(updates: f64, collision_pct: f64) -> ValidationPoint {
        ValidationPoint {
            updates,
            collision_pct,
            offroad_pct: 0.0,
            success_pct: 100.0 - collision_pct,
            progression_m: 10.0,
        }
    }

    #[test]
    fn curves_columns_become_points_after_their_update_count() {
        let text = format!(
            "step,critic_loss,{}\n0,1,40,5,55,3.5\n5,0.5,,,,\n9,0.2,20,4,76,8\n",
            COLUMNS.join(",")
        );
        let p = points(&text);
        assert_eq!(p.len(), 2);
        assert_eq!(p[0].updates, 1.0);
        assert_eq!(p[1].updates, 10.0);
        assert_eq!(p[1].collision_pct, 20.0);
        assert_eq!(p[1].offroad_pct, 4.0);
        assert_eq!(p[1].success_pct, 76.0);
        assert_eq!(p[1].progression_m, 8.0);
        assert!(points("step,critic_loss\n0,1\n").is_empty());
    }

    #[test]
    fn hand_computed_seed_spread_and_plateau() {
        // 100 updates, validations at 1, 81, 91 and 100: windows (80, 90] and (90, 100].
        let runs = vec![
            vec![
                point(1.0, 50.0),
                point(81.0, 12.0),
                point(91.0, 10.0),
                point(100.0, 10.0),
            ],
            vec![
                point(1.0, 70.0),
                point(81.0, 18.0),
                point(91.0, 20.0),
                point(100.0, 30.0),
            ],
        ];
        let c = of_runs("CQL", &runs, 100, 100).unwrap();
        assert_eq!(c.seeds, 2);
        assert_eq!(c.final_collision_mean, 20.0);
        assert!((c.final_collision_sd - 200f64.sqrt()).abs() < 1e-12);
        assert_eq!(c.worst_collision, 30.0);
        // Last window: seed means 10 and 25 → 17.5; the one before: 12 and 18 → 15.
        assert!((c.plateau_delta - 2.5).abs() < 1e-12);
        // Per seed Δ = −2 and +7: mean 2.5, SD √40.5, t(0.975, 1) = 12.706.
        let half = 12.706_204_736 * 40.5f64.sqrt() / 2f64.sqrt();
        assert!((c.plateau_interval.0 - (2.5 - half)).abs() < 1e-6);
        assert!((c.plateau_interval.1 - (2.5 + half)).abs() < 1e-6);
        assert_eq!(Plateau::of(c.plateau_interval), Some(Plateau::NotResolved));
        // sqrt(mean(0.1·0.9, 0.3·0.7) / 100) = sqrt(0.0015).
        assert!((c.episode_sd - 100.0 * 0.0015f64.sqrt()).abs() < 1e-12);
        let table = markdown(&[c]);
        assert!(table.contains("+2.5 (not flat)"), "{table}");
        assert!(table.contains("| not resolved |"), "{table}");
        // A window without a validation in some seed gives no plateau figure.
        let sparse = vec![vec![point(1.0, 50.0), point(100.0, 10.0)]];
        assert!(of_runs("CQL", &sparse, 100, 100)
            .unwrap()
            .plateau_delta
            .is_nan());
        assert!(of_runs("CQL", &[vec![]], 100, 100).is_none());
    }

    #[test]
    fn plateau_verdict_reads_the_interval_against_the_band() {
        assert_eq!(Plateau::of((-1.9, 1.9)), Some(Plateau::Flat));
        assert_eq!(Plateau::of((-6.0, -2.0)), Some(Plateau::Falling));
        assert_eq!(Plateau::of((2.0, 3.0)), Some(Plateau::Rising));
        assert_eq!(Plateau::of((-3.0, 0.5)), Some(Plateau::NotResolved));
        assert_eq!(Plateau::of((f64::NAN, f64::NAN)), None);
    }
}
