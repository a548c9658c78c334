//! The outputs of the run-level analysis: `summary.csv` (per agent, stratum and metric: the
//! per-seed values, mean and IQM with intervals), `effects.csv` (paired effects against the
//! baseline), and the report's sections on effects, power, the published comparison and the
//! findings. Every verdict follows one rule ([`verdict`]).

use std::fmt::Write as _;
use std::path::Path;

use crate::error::Result;
use crate::metrics::Protocol;
use crate::outcome::Outcome;
use crate::stats;
use crate::study_stats::{Analysis, Contrast, Effect, Estimate, ProtocolAnalysis};
use crate::table::{csv_field, num, write_file, PublishedRow};

/// Writes `summary.csv`.
pub fn write_summary(path: &Path, an: &Analysis) -> Result<()> {
    let mut s = String::from(
        "protocol,agent,stratum,metric,seeds,seeds_defined,mean,mean_lo,mean_hi,iqm,iqm_lo,iqm_hi,per_seed\n",
    );
    for pa in &an.protocols {
        for (a, agent) in pa.panel.agents.iter().enumerate() {
            for o in Outcome::ALL {
                for (slot, sm) in pa.summaries[a][o.index()].iter().enumerate() {
                    let per_seed: Vec<String> = sm
                        .per_seed
                        .iter()
                        .map(|(seed, e)| format!("{seed}:{}", num(e.value)))
                        .collect();
                    let iv = |e: &Estimate| {
                        (num(e.interval.map(|i| i.lo)), num(e.interval.map(|i| i.hi)))
                    };
                    let (mlo, mhi) = iv(&sm.mean);
                    let (ilo, ihi) = iv(&sm.iqm);
                    let _ = writeln!(
                        s,
                        "{},{},{},{},{},{},{},{mlo},{mhi},{},{ilo},{ihi},{}",
                        pa.panel.protocol.name(),
                        csv_field(agent),
                        csv_field(an.strata.slot_name(slot)),
                        o.column(),
                        sm.per_seed.len(),
                        sm.seeds_defined,
                        num(sm.mean.value),
                        num(sm.iqm.value),
                        per_seed.join(";"),
                    );
                }
            }
        }
    }
    write_file(path, &s)
}

/// Published Δ = published[agent] − published[baseline] of an outcome, when both exist.
pub fn published_delta(
    published: &[PublishedRow],
    agent: &str,
    baseline: &str,
    o: Outcome,
) -> Option<f64> {
    let Outcome::Metric(m) = o else { return None };
    let get = |name: &str| published.iter().find(|p| p.agent == name)?.values[m.index()];
    Some(get(agent)? - get(baseline)?)
}

/// Writes `effects.csv`: every compared agent × protocol × stratum × outcome.
pub fn write_effects(path: &Path, an: &Analysis, published: &[PublishedRow]) -> Result<()> {
    let mut s = String::from(
        "protocol,agent,baseline,stratum,metric,primary,delta,delta_lo,delta_hi,p_sign_flip,p_holm,prob_improvement,paired_seeds,mde,verdict,published_delta\n",
    );
    let cfg = &an.config;
    for pa in &an.protocols {
        for e in &pa.effects {
            let primary = e.outcome == cfg.primary && pa.panel.protocol == cfg.primary_protocol;
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                pa.panel.protocol.name(),
                csv_field(&e.agent),
                csv_field(&cfg.baseline),
                csv_field(an.strata.slot_name(e.slot)),
                e.outcome.column(),
                u8::from(primary),
                num(e.delta.value),
                num(e.delta.interval.map(|i| i.lo)),
                num(e.delta.interval.map(|i| i.hi)),
                num(e.p_sign_flip),
                num(e.p_holm),
                num(e.prob_improvement),
                e.paired_seeds,
                num(e.mde),
                verdict(e, cfg.alpha).name(),
                num(published_delta(
                    published,
                    &e.agent,
                    &cfg.baseline,
                    e.outcome
                )),
            );
        }
    }
    write_file(path, &s)
}

/// What an effect supports about "the agent is better than the baseline".
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Better: the interval excludes 0 on the better side and the seed-level test rejects.
    Better,
    /// Worse: the same on the worse side.
    Worse,
    /// Neither: the run cannot tell.
    NotResolved,
}

impl Verdict {
    /// The name written in `effects.csv`'s `verdict` column.
    pub fn name(self) -> &'static str {
        match self {
            Self::Better => "better",
            Self::Worse => "worse",
            Self::NotResolved => "not_resolved",
        }
    }
}

/// The verdict of an effect: resolved only when its hierarchical interval excludes 0 and
/// its Holm-adjusted sign-flip p (the raw p outside Holm's family) is at most `alpha`.
pub fn verdict(e: &Effect, alpha: f64) -> Verdict {
    let p = e.p_holm.or(e.p_sign_flip);
    contrast_verdict(&e.delta, p, alpha, e.outcome.lower_is_better())
}

fn contrast_verdict(d: &Estimate, p: Option<f64>, alpha: f64, lower_is_better: bool) -> Verdict {
    let (Some(iv), Some(p)) = (d.interval, p) else {
        return Verdict::NotResolved;
    };
    if p > alpha {
        return Verdict::NotResolved;
    }
    match (iv.hi < 0.0, iv.lo > 0.0) {
        (true, _) if lower_is_better => Verdict::Better,
        (true, _) => Verdict::Worse,
        (_, true) if lower_is_better => Verdict::Worse,
        (_, true) => Verdict::Better,
        _ => Verdict::NotResolved,
    }
}

fn fmt_est(e: &Estimate, unit: &str) -> String {
    match (e.value, e.interval) {
        (Some(v), Some(i)) => format!("{v:+.2}{unit} [{:+.2}, {:+.2}]", i.lo, i.hi),
        (Some(v), None) => format!("{v:+.2}{unit}"),
        _ => "–".into(),
    }
}

fn fmt_p(p: Option<f64>) -> String {
    p.map_or("–".into(), |p| format!("{p:.3}"))
}

/// The report's section on the paired effects of the primary endpoint, per stratum, with
/// the power statement.
pub fn effects_markdown(an: &Analysis, published: &[PublishedRow]) -> String {
    let cfg = &an.config;
    let Some(pa) = an.protocol(cfg.primary_protocol) else {
        return String::new();
    };
    let o = cfg.primary;
    let unit = if o.is_rate() { " pp" } else { "" };
    let seeds = pa
        .panel
        .agent(&cfg.baseline)
        .map_or(0, |b| pa.panel.seeds[b].len());
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Primary endpoint: {} under the `{}` protocol. Δ = agent − {} on the same scenarios and seeds; \
         95 % hierarchical-bootstrap interval ({} resamples of seeds, then scenarios within each stratum, \
         the same draws for every agent); p = sign-flip permutation test over the {} paired seeds, \
         Holm-adjusted across the {} compared agents; P(better) = probability that a seed of the agent \
         beats a seed of the baseline. MDE = the smallest |Δ| this run detects at α = {} with power {:.0} %, \
         from its own seed and episode variance. With {seeds} seeds the smallest attainable p is {:.3}{}.\n",
        o.label(),
        cfg.primary_protocol.name(),
        cfg.baseline,
        cfg.resamples,
        seeds,
        cfg.compared.len(),
        cfg.alpha,
        100.0 * cfg.power,
        stats::sign_flip_min_p(seeds),
        if stats::sign_flip_min_p(seeds) > cfg.alpha {
            ": this run cannot reject at α whatever the effect"
        } else {
            ""
        },
    );
    for slot in 0..an.strata.slots() {
        let _ = writeln!(s, "### Stratum `{}`\n", an.strata.slot_name(slot));
        s.push_str("| agent | Δ [95 % CI] | p (sign-flip) | p (Holm) | P(better) | MDE | verdict | published Δ |\n|---|---|---|---|---|---|---|---|\n");
        for e in pa.effects_of(o, slot) {
            let v = verdict(e, cfg.alpha);
            let below = match (e.delta.value, e.mde) {
                (Some(d), Some(m)) if d.abs() < m && v == Verdict::NotResolved => " (|Δ| < MDE)",
                _ => "",
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {}{below} | {} |",
                e.agent,
                fmt_est(&e.delta, unit),
                fmt_p(e.p_sign_flip),
                fmt_p(e.p_holm),
                e.prob_improvement.map_or("–".into(), |p| format!("{p:.2}")),
                e.mde.map_or("–".into(), |m| format!("{m:.2}{unit}")),
                v.name().replace('_', " "),
                published_delta(published, &e.agent, &cfg.baseline, o)
                    .map_or("–".into(), |d| format!("{d:+.2}")),
            );
        }
        s.push('\n');
    }
    s
}

/// The comparison with the published table: Kendall's τ of our ordering of the eight
/// agents on each rate against the published one, with a bootstrap interval.
pub fn rank_markdown(an: &Analysis, published: &[PublishedRow]) -> String {
    let cfg = &an.config;
    let Some(pa) = an.protocol(Protocol::Study) else {
        return String::new();
    };
    let mut s = String::from(
        "Kendall's τ-b between our ordering of the agents (prevalence-weighted total, `study` protocol) and the \
         published one; 95 % interval over the same hierarchical resamples. τ = 1: the same order; 0: unrelated.\n\n\
         | metric | agents | τ [95 % CI] |\n|---|---|---|\n",
    );
    for o in Outcome::ALL
        .into_iter()
        .filter(|o| matches!(o, Outcome::Metric(_)))
    {
        let Outcome::Metric(m) = o else { continue };
        let pubs: Vec<(String, f64)> = published
            .iter()
            .filter_map(|p| p.values[m.index()].map(|v| (p.agent.clone(), v)))
            .collect();
        let r = pa.rank_agreement(o, &pubs, cfg.level);
        let tau = match (r.tau.value, r.tau.interval) {
            (Some(t), Some(i)) => format!("{t:+.2} [{:+.2}, {:+.2}]", i.lo, i.hi),
            (Some(t), None) => format!("{t:+.2}"),
            _ => "–".into(),
        };
        let _ = writeln!(s, "| {} | {} | {tau} |", o.label(), r.agents.len());
    }
    s
}

/// One line of the findings: a claim, the contrast that tests it, and what the run says.
fn finding(claim: &str, c: Option<Contrast>, alpha: f64, unit: &str, mde: Option<f64>) -> String {
    let Some(c) = c else {
        return format!("{claim}: cannot be assessed (an agent is missing).\n");
    };
    let v = contrast_verdict(&c.estimate, c.p_sign_flip, alpha, true);
    let said = match v {
        Verdict::Better => "**supported**",
        Verdict::Worse => "**refuted** (the opposite holds)",
        Verdict::NotResolved => "**not resolved**",
    };
    let below = match (c.estimate.value, mde) {
        (Some(d), Some(m)) if v == Verdict::NotResolved && d.abs() < m => {
            format!("; |Δ| is below the MDE of {m:.2}{unit}")
        }
        _ => String::new(),
    };
    format!(
        "{claim}: {said}: Δ = {}, sign-flip p = {} over {} seeds{below}.\n",
        fmt_est(&c.estimate, unit),
        fmt_p(c.p_sign_flip),
        c.per_seed.len(),
    )
}

/// The findings: what the run supports, refutes and cannot resolve about the study's
/// claims, each with its effect, interval and (corrected) p-value.
pub fn findings_markdown(an: &Analysis) -> String {
    let cfg = &an.config;
    let Some(pa) = an.protocol(cfg.primary_protocol) else {
        return String::new();
    };
    let o = cfg.primary;
    let unit = if o.is_rate() { " pp" } else { "" };
    let base = cfg.baseline.as_str();
    let mut s = format!(
        "Each claim is tested on {} (`{}` protocol), lower is better; a claim is supported only when its \
         95 % interval excludes 0 and its seed-level test rejects at α = {} (Holm-adjusted across the {} \
         curated agents for claim 1).\n\n",
        o.label(),
        cfg.primary_protocol.name(),
        cfg.alpha,
        cfg.compared.len()
    );
    for slot in 0..an.strata.slots() {
        let _ = writeln!(s, "**Stratum `{}`**\n", an.strata.slot_name(slot));
        s.push_str("1. Curated sampling cuts collisions against CQL+BC:\n");
        for e in pa.effects_of(o, slot) {
            let v = verdict(e, cfg.alpha);
            let said = match v {
                Verdict::Better => "**supported**".to_string(),
                Verdict::Worse => "**refuted** (worse than the baseline)".to_string(),
                Verdict::NotResolved => match (e.delta.value, e.mde) {
                    (Some(d), Some(m)) if d.abs() < m => {
                        format!("**not resolved** (|Δ| below the MDE of {m:.2}{unit})")
                    }
                    _ => "**not resolved**".to_string(),
                },
            };
            let _ = writeln!(
                s,
                "   - {}: {said}: Δ = {}, Holm p = {}.",
                e.agent,
                fmt_est(&e.delta, unit),
                fmt_p(e.p_holm),
            );
        }
        let families = scoring::agents::families();
        let scale_terms: Vec<(&str, f64)> = families
            .iter()
            .flat_map(|(_, t, sc)| [(*t, 1.0 / 3.0), (*sc, -1.0 / 3.0)])
            .collect();
        s.push_str(&finding(
            "2. The timestep scale beats the scenario scale (mean over the three families of timestep − scenario)",
            pa.contrast(&scale_terms, o, slot, cfg.level),
            cfg.alpha,
            unit,
            None,
        ));
        let mut family_effects: Vec<(&str, Option<f64>)> = families
            .iter()
            .map(|(f, t, sc)| {
                let c = pa.contrast(&[(t, 0.5), (sc, 0.5), (base, -1.0)], o, slot, cfg.level);
                (*f, c.and_then(|c| c.estimate.value))
            })
            .collect();
        family_effects.sort_by(|a, b| {
            a.1.unwrap_or(f64::INFINITY)
                .total_cmp(&b.1.unwrap_or(f64::INFINITY))
        });
        if let [(best, Some(_)), (second, Some(_)), ..] = family_effects.as_slice() {
            let agents = |f: &str| families.iter().find(|x| x.0 == f).map(|x| (x.1, x.2));
            if let (Some((bt, bs)), Some((st, ss))) = (agents(best), agents(second)) {
                let ordering: Vec<String> = family_effects
                    .iter()
                    .map(|(f, d)| {
                        format!("{f} {}", d.map_or("–".into(), |d| format!("{d:+.2}{unit}")))
                    })
                    .collect();
                s.push_str(&finding(
                    &format!(
                        "3. The {best} family helps most (family Δ vs {base}: {}); tested against the runner-up, {second}",
                        ordering.join(", ")
                    ),
                    pa.contrast(&[(bt, 0.5), (bs, 0.5), (st, -0.5), (ss, -0.5)], o, slot, cfg.level),
                    cfg.alpha,
                    unit,
                    None,
                ));
            }
        }
        s.push('\n');
    }
    s
}

/// The per-seed values of the primary endpoint (total slot), for the performance profile.
pub fn per_seed_primary(pa: &ProtocolAnalysis, o: Outcome) -> Vec<(String, Vec<f64>)> {
    pa.panel
        .agents
        .iter()
        .enumerate()
        .map(|(a, name)| {
            let vals = pa.summaries[a][o.index()][0]
                .per_seed
                .iter()
                .filter_map(|(_, e)| e.value)
                .collect();
            (name.clone(), vals)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aggregate::Interval;

    fn effect(lo: f64, hi: f64, p: f64) -> Effect {
        Effect {
            agent: "A".into(),
            outcome: Outcome::Metric(crate::metrics::Metric::CollisionRate),
            slot: 0,
            delta: Estimate {
                value: Some((lo + hi) / 2.0),
                interval: Some(Interval { lo, hi }),
            },
            p_sign_flip: Some(p),
            p_holm: Some(p),
            prob_improvement: None,
            paired_seeds: 5,
            mde: Some(3.0),
        }
    }

    #[test]
    fn verdicts_need_both_the_interval_and_the_test() {
        assert_eq!(verdict(&effect(-5.0, -1.0, 0.03), 0.05), Verdict::Better);
        assert_eq!(verdict(&effect(1.0, 5.0, 0.03), 0.05), Verdict::Worse);
        // The interval excludes 0 but 3 seeds cannot reject: not resolved.
        assert_eq!(
            verdict(&effect(-5.0, -1.0, 0.25), 0.05),
            Verdict::NotResolved
        );
        assert_eq!(
            verdict(&effect(-5.0, 1.0, 0.01), 0.05),
            Verdict::NotResolved
        );
    }
}
