//! The run-level analysis of an evaluation (`shared/docs/statistics.md`): the seed is the
//! unit of evidence, every agent is evaluated on the same scenarios, and agents are compared
//! by paired differences against a baseline.
//!
//! One hierarchical bootstrap serves every number: a resample draws seed indices with
//! replacement (one draw shared by all agents, so seed k of one agent pairs with seed k of
//! another, as in the sign-flip test) and scenario indices with replacement inside each
//! stratum (one draw shared by all agents and seeds, because the scenarios are shared).
//! Each estimate is recomputed on the drawn seeds × drawn scenarios; intervals are the
//! percentile intervals of the resampled estimates, so intervals of rates stay in [0, 100].
//!
//! Estimates: within a stratum, the pooled mean over the drawn (seed, scenario) cells where
//! the outcome counts ([`Outcome::value`]): for rates this is the mean over seeds of the
//! seed rates; for success-conditional means it pools the successes across seeds, so a seed
//! with few successes weighs accordingly. The total weights each stratum by its corpus
//! prevalence ([`Strata::prevalence`]). The IQM is over the seeds' own estimates.

use std::collections::BTreeMap;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::aggregate::Interval;
use crate::episode::EpisodeRecord;
use crate::metrics::Protocol;
use crate::outcome::Outcome;
use crate::stats;
use crate::strata::Strata;

/// The analysis' settings.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisConfig {
    /// Bootstrap resamples (≥ 2,000 for reported intervals).
    pub resamples: usize,
    /// Base seed of the resamples.
    pub seed: u64,
    /// Two-sided confidence level.
    pub level: f64,
    /// The agent every effect is measured against.
    pub baseline: String,
    /// The agents compared with the baseline (Holm's family), in table order.
    pub compared: Vec<String>,
    /// The primary endpoint and the protocol it is read under.
    pub primary: Outcome,
    /// The protocol the primary endpoint is read under.
    pub primary_protocol: Protocol,
    /// Significance level of the tests.
    pub alpha: f64,
    /// Power the minimum detectable difference is stated at.
    pub power: f64,
}

impl Default for AnalysisConfig {
    fn default() -> Self {
        Self {
            resamples: 2000,
            seed: 0,
            level: 0.95,
            baseline: "CQL+BC".into(),
            compared: ["CQL-H", "CQL-HS", "CQL-E", "CQL-ES", "CQL-AR", "CQL-ARS"]
                .map(String::from)
                .to_vec(),
            primary: Outcome::Metric(crate::metrics::Metric::CollisionRate),
            primary_protocol: Protocol::Study,
            alpha: 0.05,
            power: 0.8,
        }
    }
}

/// The episode outcomes of one protocol as a dense panel: agents × seeds × scenarios × outcomes.
#[derive(Debug, Clone)]
pub struct Panel {
    /// The protocol of every record in the panel.
    pub protocol: Protocol,
    /// Agents in first-appearance order.
    pub agents: Vec<String>,
    /// Each agent's seeds, sorted.
    pub seeds: Vec<Vec<u64>>,
    /// Every scenario id, sorted.
    pub scenarios: Vec<String>,
    /// Each scenario's stratum.
    pub stratum: Vec<usize>,
    /// Scenario indices of each stratum.
    pub by_stratum: Vec<Vec<usize>>,
    /// Prevalence weight of each stratum.
    pub prevalence: Vec<f64>,
    /// `values[agent][seed][outcome][scenario]`, NaN where the outcome does not count.
    values: Vec<Vec<Vec<Vec<f64>>>>,
    /// `cells[agent][seed][scenario]`: which episodes exist, failed, succeeded.
    cells: Vec<Vec<Vec<CellFlags>>>,
}

/// What an episode cell holds besides its outcomes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CellFlags {
    /// A record of the episode exists.
    pub present: bool,
    /// The episode failed (setup or policy).
    pub failed: bool,
    /// The episode counts as a success ([`EpisodeRecord::is_success`]).
    pub success: bool,
}

impl Panel {
    /// Builds the panel of `protocol` from the records. A missing (agent, seed, scenario)
    /// episode leaves every outcome of that cell undefined.
    pub fn build(records: &[EpisodeRecord], protocol: Protocol, strata: &Strata) -> Self {
        let recs: Vec<&EpisodeRecord> = records.iter().filter(|r| r.protocol == protocol).collect();
        let mut agents: Vec<String> = Vec::new();
        let mut seeds: BTreeMap<usize, std::collections::BTreeSet<u64>> = BTreeMap::new();
        let mut ids = std::collections::BTreeSet::new();
        for r in &recs {
            let a = match agents.iter().position(|x| *x == r.agent) {
                Some(a) => a,
                None => {
                    agents.push(r.agent.clone());
                    agents.len() - 1
                }
            };
            seeds.entry(a).or_default().insert(r.seed);
            ids.insert(r.scenario_id.as_str());
        }
        let scenarios: Vec<String> = ids.into_iter().map(String::from).collect();
        let seeds: Vec<Vec<u64>> = (0..agents.len())
            .map(|a| seeds[&a].iter().copied().collect())
            .collect();
        let j_of: std::collections::HashMap<&str, usize> = scenarios
            .iter()
            .enumerate()
            .map(|(j, s)| (s.as_str(), j))
            .collect();
        let n_out = Outcome::ALL.len();
        let mut values: Vec<Vec<Vec<Vec<f64>>>> = seeds
            .iter()
            .map(|s| vec![vec![vec![f64::NAN; scenarios.len()]; n_out]; s.len()])
            .collect();
        let mut cells: Vec<Vec<Vec<CellFlags>>> = seeds
            .iter()
            .map(|s| vec![vec![CellFlags::default(); scenarios.len()]; s.len()])
            .collect();
        for r in &recs {
            let a = agents.iter().position(|x| *x == r.agent).unwrap_or(0);
            let s = seeds[a].binary_search(&r.seed).unwrap_or(0);
            let j = j_of[r.scenario_id.as_str()];
            for o in Outcome::ALL {
                values[a][s][o.index()][j] = o.value(r, protocol).unwrap_or(f64::NAN);
            }
            cells[a][s][j] = CellFlags {
                present: true,
                failed: r.failure.is_some(),
                success: r.is_success(),
            };
        }
        let stratum: Vec<usize> = scenarios.iter().map(|id| strata.stratum_of(id)).collect();
        let mut by_stratum = vec![Vec::new(); strata.len()];
        for (j, &h) in stratum.iter().enumerate() {
            by_stratum[h].push(j);
        }
        Self {
            protocol,
            agents,
            seeds,
            scenarios,
            stratum,
            by_stratum,
            prevalence: strata.prevalence.clone(),
            values,
            cells,
        }
    }

    /// Episodes of one agent's seed in table slot `slot` (0 = all) whose flags pass `f`.
    pub fn seed_count(
        &self,
        a: usize,
        s: usize,
        slot: usize,
        f: impl Fn(&CellFlags) -> bool,
    ) -> usize {
        self.cells[a][s]
            .iter()
            .enumerate()
            .filter(|(j, c)| c.present && (slot == 0 || self.stratum[*j] == slot - 1) && f(c))
            .count()
    }

    /// Index of an agent.
    pub fn agent(&self, name: &str) -> Option<usize> {
        self.agents.iter().position(|a| a == name)
    }

    /// Per-stratum sums (Σ c_j·v, Σ c_j·[defined]) of one agent, seed and outcome under
    /// scenario multiplicities `counts`.
    fn stratum_sums(&self, a: usize, s: usize, o: usize, counts: &[u32]) -> Vec<(f64, f64)> {
        let v = &self.values[a][s][o];
        let mut sums = vec![(0.0, 0.0); self.by_stratum.len()];
        for (j, (&c, &x)) in counts.iter().zip(v).enumerate() {
            if c > 0 && !x.is_nan() {
                let e = &mut sums[self.stratum[j]];
                e.0 += c as f64 * x;
                e.1 += c as f64;
            }
        }
        sums
    }

    /// Estimates of every slot (0 = weighted total, 1.. = strata) from per-stratum sums over
    /// `n[h]` drawn cells; rates in percent.
    fn slot_estimates(&self, sums: &[(f64, f64)], n: &[f64], rate: bool) -> Vec<f64> {
        let scale = if rate { 100.0 } else { 1.0 };
        let ratio = |(sv, sd): (f64, f64)| if sd > 0.0 { scale * sv / sd } else { f64::NAN };
        if let [only] = sums {
            // One stratum: its pooled mean, without the prevalence weighting's round-off.
            return vec![ratio(*only)];
        }
        let mut out = Vec::with_capacity(1 + sums.len());
        let (mut num, mut den) = (0.0, 0.0);
        for (h, &(sv, sd)) in sums.iter().enumerate() {
            if n[h] > 0.0 {
                num += self.prevalence[h] * sv / n[h];
                den += self.prevalence[h] * sd / n[h];
            }
        }
        out.push(if den > 0.0 {
            scale * num / den
        } else {
            f64::NAN
        });
        out.extend(sums.iter().map(|&x| ratio(x)));
        out
    }

    /// Every estimate of one resample (or the point estimates: all multiplicities 1).
    fn estimate(&self, seed_draw: &[f64], counts: &[u32]) -> Resample {
        let n_slots = if self.by_stratum.len() > 1 {
            1 + self.by_stratum.len()
        } else {
            1
        };
        let mut n_h = vec![0.0; self.by_stratum.len()];
        for (j, &c) in counts.iter().enumerate() {
            n_h[self.stratum[j]] += c as f64;
        }
        let mut agent = Vec::with_capacity(self.agents.len());
        let mut per_seed = Vec::with_capacity(self.agents.len());
        for a in 0..self.agents.len() {
            let k = self.seeds[a].len();
            // Seed multiplicities: draw u → seed floor(u·k); all ones for the point estimate.
            let mut mult = vec![0u32; k];
            if seed_draw.is_empty() {
                mult.iter_mut().for_each(|m| *m = 1);
            } else {
                for &u in seed_draw {
                    mult[((u * k as f64) as usize).min(k - 1)] += 1;
                }
            }
            let drawn: f64 = mult.iter().map(|&m| m as f64).sum();
            let mut a_est = vec![vec![f64::NAN; n_slots]; Outcome::ALL.len()];
            let mut a_iqm = vec![vec![f64::NAN; n_slots]; Outcome::ALL.len()];
            let mut a_seed = vec![vec![vec![f64::NAN; n_slots]; Outcome::ALL.len()]; k];
            for o in Outcome::ALL {
                let oi = o.index();
                let mut pooled = vec![(0.0, 0.0); self.by_stratum.len()];
                for (s, seed_sums) in (0..k).map(|s| (s, self.stratum_sums(a, s, oi, counts))) {
                    a_seed[s][oi] = self.slot_estimates(&seed_sums, &n_h, o.is_rate());
                    for (p, (sv, sd)) in pooled.iter_mut().zip(&seed_sums) {
                        p.0 += mult[s] as f64 * sv;
                        p.1 += mult[s] as f64 * sd;
                    }
                }
                let n_pooled: Vec<f64> = n_h.iter().map(|n| n * drawn).collect();
                a_est[oi] = self.slot_estimates(&pooled, &n_pooled, o.is_rate());
                for slot in 0..n_slots {
                    let xs: Vec<f64> = (0..k)
                        .flat_map(|s| std::iter::repeat_n(a_seed[s][oi][slot], mult[s] as usize))
                        .collect();
                    a_iqm[oi][slot] = if xs.iter().any(|x| x.is_nan()) {
                        f64::NAN
                    } else {
                        stats::iqm(&xs).unwrap_or(f64::NAN)
                    };
                }
            }
            agent.push((a_est, a_iqm));
            per_seed.push(a_seed);
        }
        Resample { agent, per_seed }
    }
}

/// Estimates indexed `[outcome][slot]`.
type BySlot = Vec<Vec<f64>>;

/// The estimates of one resample: `agent[a] = (mean[o][slot], iqm[o][slot])`,
/// `per_seed[a][s][o][slot]`.
#[derive(Debug, Clone)]
struct Resample {
    agent: Vec<(BySlot, BySlot)>,
    per_seed: Vec<Vec<Vec<Vec<f64>>>>,
}

/// A point estimate with its interval; `None` parts where undefined.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Estimate {
    /// The point estimate (percent for rates).
    pub value: Option<f64>,
    /// Its interval at the configured level.
    pub interval: Option<Interval>,
}

/// One agent's summary of one outcome in one slot.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Mean over seeds (pooled cells) with the hierarchical-bootstrap interval.
    pub mean: Estimate,
    /// Interquartile mean over seeds, with its interval.
    pub iqm: Estimate,
    /// Each seed's own estimate with its interval (Wilson for rates, a scenario bootstrap
    /// within the seed otherwise), in seed order.
    pub per_seed: Vec<(u64, Estimate)>,
    /// Seeds whose estimate is defined.
    pub seeds_defined: usize,
}

/// A paired effect Δ = agent − baseline of one outcome in one slot.
#[derive(Debug, Clone, PartialEq)]
pub struct Effect {
    /// The agent compared with the baseline.
    pub agent: String,
    /// The outcome Δ is of.
    pub outcome: Outcome,
    /// The strata slot: 0 = the prevalence-weighted total, k = stratum k − 1.
    pub slot: usize,
    /// Δ with its hierarchical-bootstrap interval.
    pub delta: Estimate,
    /// Sign-flip p over the seeds both agents have (two-sided).
    pub p_sign_flip: Option<f64>,
    /// Holm-adjusted p across the compared agents (same outcome and slot).
    pub p_holm: Option<f64>,
    /// P(agent's seed better than a baseline seed), ties ½.
    pub prob_improvement: Option<f64>,
    /// Seeds paired.
    pub paired_seeds: usize,
    /// Minimum detectable |Δ| at the configured α and power (rates only, ≥ 2 seeds each).
    pub mde: Option<f64>,
}

/// Kendall's τ between the agents' ordering on the primary endpoint and a published one.
#[derive(Debug, Clone, PartialEq)]
pub struct RankAgreement {
    /// The agents ranked: those of the published list the panel holds, in the list's order.
    pub agents: Vec<String>,
    /// Kendall's τ-b with its bootstrap interval.
    pub tau: Estimate,
}

/// Everything the tables, effects and report of one protocol need.
#[derive(Debug, Clone)]
pub struct ProtocolAnalysis {
    /// The episode outcomes analysed.
    pub panel: Panel,
    /// `summaries[agent][outcome][slot]`.
    pub summaries: Vec<Vec<Vec<Summary>>>,
    /// Effects against the baseline, every compared agent × outcome × slot.
    pub effects: Vec<Effect>,
    /// Per-resample estimates of every agent's mean, `draws[b][agent][outcome][slot]`,
    /// kept for rank statistics.
    draws: Vec<Vec<Vec<Vec<f64>>>>,
}

fn resample_rng(cfg: &AnalysisConfig, protocol: Protocol, b: usize) -> ChaCha8Rng {
    let p = protocol as u64 + 1;
    ChaCha8Rng::seed_from_u64(
        cfg.seed
            ^ p.wrapping_mul(0x9e37_79b9_7f4a_7c15)
            ^ (b as u64).wrapping_mul(0xbf58_476d_1ce4_e5b9),
    )
}

/// Runs the analysis of one protocol.
pub fn analyse_protocol(
    records: &[EpisodeRecord],
    protocol: Protocol,
    strata: &Strata,
    cfg: &AnalysisConfig,
) -> ProtocolAnalysis {
    let panel = Panel::build(records, protocol, strata);
    let max_seeds = panel.seeds.iter().map(Vec::len).max().unwrap_or(0);
    let point = panel.estimate(&[], &vec![1; panel.scenarios.len()]);
    let resamples: Vec<Resample> = (0..cfg.resamples)
        .into_par_iter()
        .map(|b| {
            let mut rng = resample_rng(cfg, protocol, b);
            let seed_draw: Vec<f64> = (0..max_seeds).map(|_| rng.gen::<f64>()).collect();
            let mut counts = vec![0u32; panel.scenarios.len()];
            for members in &panel.by_stratum {
                for _ in 0..members.len() {
                    counts[members[rng.gen_range(0..members.len())]] += 1;
                }
            }
            panel.estimate(&seed_draw, &counts)
        })
        .collect();
    let interval = |mut d: Vec<f64>| -> Option<Interval> {
        d.retain(|x| x.is_finite());
        stats::percentile_interval(&mut d, cfg.level)
    };
    let defined = |x: f64| x.is_finite().then_some(x);
    let n_slots = strata.slots();
    let mut summaries = Vec::with_capacity(panel.agents.len());
    for a in 0..panel.agents.len() {
        let mut by_outcome = Vec::with_capacity(Outcome::ALL.len());
        for o in Outcome::ALL {
            let oi = o.index();
            let mut by_slot = Vec::with_capacity(n_slots);
            for slot in 0..n_slots {
                let mean = Estimate {
                    value: defined(point.agent[a].0[oi][slot]),
                    interval: interval(resamples.iter().map(|r| r.agent[a].0[oi][slot]).collect()),
                };
                let iqm = Estimate {
                    value: defined(point.agent[a].1[oi][slot]),
                    interval: interval(resamples.iter().map(|r| r.agent[a].1[oi][slot]).collect()),
                };
                let per_seed: Vec<(u64, Estimate)> = panel.seeds[a]
                    .iter()
                    .enumerate()
                    .map(|(s, &seed)| {
                        let value = defined(point.per_seed[a][s][oi][slot]);
                        let interval = if o.is_rate() {
                            value.and_then(|v| {
                                let n = panel.effective_n(a, s, oi, slot);
                                stats::wilson_pct(v / 100.0, n, stats::Z_95)
                            })
                        } else {
                            interval(
                                resamples
                                    .iter()
                                    .map(|r| r.per_seed[a][s][oi][slot])
                                    .collect(),
                            )
                        };
                        (seed, Estimate { value, interval })
                    })
                    .collect();
                let seeds_defined = per_seed.iter().filter(|(_, e)| e.value.is_some()).count();
                by_slot.push(Summary {
                    mean,
                    iqm,
                    per_seed,
                    seeds_defined,
                });
            }
            by_outcome.push(by_slot);
        }
        summaries.push(by_outcome);
    }
    let draws: Vec<Vec<Vec<Vec<f64>>>> = resamples
        .iter()
        .map(|r| r.agent.iter().map(|(m, _)| m.clone()).collect())
        .collect();
    let mut analysis = ProtocolAnalysis {
        panel,
        summaries,
        effects: Vec::new(),
        draws,
    };
    analysis.effects = effects(&analysis, cfg);
    analysis
}

impl Panel {
    /// The sample size a seed's rate in `slot` rests on: its counted episodes in a stratum,
    /// Kish's effective size of the prevalence weights for the total.
    fn effective_n(&self, a: usize, s: usize, o: usize, slot: usize) -> f64 {
        let v = &self.values[a][s][o];
        let counted = |j: &&usize| !v[**j].is_nan();
        if slot > 0 {
            return self.by_stratum[slot - 1].iter().filter(counted).count() as f64;
        }
        let weights = self.by_stratum.iter().enumerate().flat_map(|(h, members)| {
            let w = if members.is_empty() {
                0.0
            } else {
                self.prevalence[h] / members.len() as f64
            };
            members.iter().filter(counted).map(move |_| w)
        });
        stats::kish_n(weights)
    }
}

/// A linear contrast Σ w_k · est[agent_k] of one outcome in one slot.
#[derive(Debug, Clone, PartialEq)]
pub struct Contrast {
    /// Σ w·est with its hierarchical-bootstrap interval.
    pub estimate: Estimate,
    /// Sign-flip p over the seeds every agent of the contrast has.
    pub p_sign_flip: Option<f64>,
    /// The per-seed values of the contrast (seeds every agent has).
    pub per_seed: Vec<f64>,
}

impl ProtocolAnalysis {
    /// The contrast Σ w·est of `(agent, weight)` terms, with its interval over the shared
    /// resamples and its sign-flip test over the seeds all its agents have; `None` when an
    /// agent is missing.
    pub fn contrast(
        &self,
        terms: &[(&str, f64)],
        o: Outcome,
        slot: usize,
        level: f64,
    ) -> Option<Contrast> {
        let idx: Vec<(usize, f64)> = terms
            .iter()
            .map(|(name, w)| self.panel.agent(name).map(|a| (a, *w)))
            .collect::<Option<_>>()?;
        let oi = o.index();
        let combine =
            |est: &dyn Fn(usize) -> f64| idx.iter().map(|&(a, w)| w * est(a)).sum::<f64>();
        let value = combine(&|a| self.summaries[a][oi][slot].mean.value.unwrap_or(f64::NAN));
        let mut draws: Vec<f64> = self
            .draws
            .iter()
            .map(|r| combine(&|a| r[a][oi][slot]))
            .filter(|x| x.is_finite())
            .collect();
        let seed_value = |a: usize, seed: u64| {
            self.summaries[a][oi][slot]
                .per_seed
                .iter()
                .find(|(s, _)| *s == seed)
                .and_then(|(_, e)| e.value)
        };
        let per_seed: Vec<f64> = self.panel.seeds[idx[0].0]
            .iter()
            .filter_map(|&seed| {
                idx.iter()
                    .map(|&(a, w)| seed_value(a, seed).map(|v| w * v))
                    .sum::<Option<f64>>()
            })
            .collect();
        Some(Contrast {
            estimate: Estimate {
                value: value.is_finite().then_some(value),
                interval: stats::percentile_interval(&mut draws, level),
            },
            p_sign_flip: stats::sign_flip_p(&per_seed),
            per_seed,
        })
    }
}

/// The paired effects of every compared agent against the baseline.
fn effects(an: &ProtocolAnalysis, cfg: &AnalysisConfig) -> Vec<Effect> {
    let panel = &an.panel;
    let Some(base) = panel.agent(&cfg.baseline) else {
        return Vec::new();
    };
    let n_slots = an.summaries[base][0].len();
    let mut out = Vec::new();
    for o in Outcome::ALL {
        let oi = o.index();
        for slot in 0..n_slots {
            let first = out.len();
            for name in &cfg.compared {
                let Some(a) = panel.agent(name) else { continue };
                let Some(c) =
                    an.contrast(&[(name, 1.0), (&cfg.baseline, -1.0)], o, slot, cfg.level)
                else {
                    continue;
                };
                let seed_values = |agent: usize| -> Vec<f64> {
                    an.summaries[agent][oi][slot]
                        .per_seed
                        .iter()
                        .filter_map(|(_, e)| e.value)
                        .collect()
                };
                let (xs, ys) = (seed_values(a), seed_values(base));
                let j = panel.scenarios.len();
                let mde = if o.is_rate() {
                    stats::mean_rate_variance(&xs, j)
                        .zip(stats::mean_rate_variance(&ys, j))
                        .map(|(va, vb)| {
                            stats::min_detectable_difference(va, vb, cfg.alpha, cfg.power)
                        })
                } else {
                    None
                };
                out.push(Effect {
                    agent: name.clone(),
                    outcome: o,
                    slot,
                    delta: c.estimate,
                    p_sign_flip: c.p_sign_flip,
                    p_holm: None,
                    prob_improvement: stats::prob_improvement(&xs, &ys, o.lower_is_better()),
                    paired_seeds: c.per_seed.len(),
                    mde,
                });
            }
            let family: Vec<usize> = (first..out.len())
                .filter(|&i| out[i].p_sign_flip.is_some())
                .collect();
            let p: Vec<f64> = family
                .iter()
                .map(|&i| out[i].p_sign_flip.unwrap_or(1.0))
                .collect();
            for (&i, adjusted) in family.iter().zip(stats::holm_adjust(&p)) {
                out[i].p_holm = Some(adjusted);
            }
        }
    }
    out
}

impl ProtocolAnalysis {
    /// The summary of an agent's outcome in a slot.
    pub fn summary(&self, agent: &str, o: Outcome, slot: usize) -> Option<&Summary> {
        let a = self.panel.agent(agent)?;
        self.summaries[a][o.index()].get(slot)
    }

    /// The effects of one outcome in one slot, in the compared agents' order.
    pub fn effects_of(&self, o: Outcome, slot: usize) -> impl Iterator<Item = &Effect> {
        self.effects
            .iter()
            .filter(move |e| e.outcome == o && e.slot == slot)
    }

    /// The effect of an agent's outcome in a slot.
    pub fn effect(&self, agent: &str, o: Outcome, slot: usize) -> Option<&Effect> {
        self.effects
            .iter()
            .find(|e| e.agent == agent && e.outcome == o && e.slot == slot)
    }

    /// Kendall's τ-b between our ordering of `published` agents on outcome `o` (total slot)
    /// and the published values, with its bootstrap interval over the same resamples.
    pub fn rank_agreement(
        &self,
        o: Outcome,
        published: &[(String, f64)],
        level: f64,
    ) -> RankAgreement {
        let pairs: Vec<(usize, f64)> = published
            .iter()
            .filter_map(|(name, v)| self.panel.agent(name).map(|a| (a, *v)))
            .collect();
        let theirs: Vec<f64> = pairs.iter().map(|(_, v)| *v).collect();
        let ours_point: Vec<f64> = pairs
            .iter()
            .map(|(a, _)| {
                self.summaries[*a][o.index()][0]
                    .mean
                    .value
                    .unwrap_or(f64::NAN)
            })
            .collect();
        let tau_of = |xs: &[f64]| -> Option<f64> {
            if xs.iter().any(|x| !x.is_finite()) {
                return None;
            }
            stats::kendall_tau_b(xs, &theirs)
        };
        let mut draws: Vec<f64> = self
            .draws
            .iter()
            .filter_map(|r| {
                tau_of(
                    &pairs
                        .iter()
                        .map(|(a, _)| r[*a][o.index()][0])
                        .collect::<Vec<_>>(),
                )
            })
            .collect();
        RankAgreement {
            agents: pairs
                .iter()
                .map(|(a, _)| self.panel.agents[*a].clone())
                .collect(),
            tau: Estimate {
                value: tau_of(&ours_point),
                interval: stats::percentile_interval(&mut draws, level),
            },
        }
    }
}

/// Both protocols' analyses.
#[derive(Debug, Clone)]
pub struct Analysis {
    /// The strata the slots follow.
    pub strata: Strata,
    /// The settings the analysis ran with.
    pub config: AnalysisConfig,
    /// Waymax, then study.
    pub protocols: Vec<ProtocolAnalysis>,
}

impl Analysis {
    /// Analyses both protocols of `records`.
    pub fn run(records: &[EpisodeRecord], strata: &Strata, cfg: &AnalysisConfig) -> Self {
        let protocols = Protocol::ALL
            .iter()
            .map(|&p| analyse_protocol(records, p, strata, cfg))
            .filter(|a| !a.panel.agents.is_empty())
            .collect();
        Self {
            strata: strata.clone(),
            config: cfg.clone(),
            protocols,
        }
    }

    /// The analysis of one protocol.
    pub fn protocol(&self, p: Protocol) -> Option<&ProtocolAnalysis> {
        self.protocols.iter().find(|a| a.panel.protocol == p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::Metric;

    /// A record with a collision flag and a progression.
    fn rec(agent: &str, seed: u64, id: &str, collided: bool, progression: f64) -> EpisodeRecord {
        let mut values = [Some(0.0); 9];
        values[Metric::CollisionRate.index()] = Some(f64::from(u8::from(collided)));
        values[Metric::SuccessRate.index()] = Some(f64::from(u8::from(!collided)));
        values[Metric::Progression.index()] = Some(progression);
        EpisodeRecord {
            scenario_id: id.into(),
            agent: agent.into(),
            seed,
            protocol: Protocol::Waymax,
            values,
            failure: None,
            collision_at_fault: collided.then_some(true),
            offroad_clauses: None,
            failure_cause: None,
        }
    }

    const COLLISION: Outcome = Outcome::Metric(Metric::CollisionRate);

    #[test]
    fn point_estimates_by_hand() {
        // Agent A: seed 0 collides in 1 of 2 scenarios, seed 1 in 2 of 2 → seed rates 50,
        // 100; mean 75. Progression (all episodes count under waymax): (1+2+3+4)/4.
        let recs = vec![
            rec("A", 0, "x", true, 1.0),
            rec("A", 0, "y", false, 2.0),
            rec("A", 1, "x", true, 3.0),
            rec("A", 1, "y", true, 4.0),
        ];
        let cfg = AnalysisConfig {
            resamples: 200,
            ..AnalysisConfig::default()
        };
        let an = analyse_protocol(&recs, Protocol::Waymax, &Strata::single(), &cfg);
        let s = an.summary("A", COLLISION, 0).unwrap();
        assert_eq!(s.mean.value, Some(75.0));
        assert_eq!(s.per_seed[0].1.value, Some(50.0));
        assert_eq!(s.per_seed[1].1.value, Some(100.0));
        let p = an
            .summary("A", Outcome::Metric(Metric::Progression), 0)
            .unwrap();
        assert_eq!(p.mean.value, Some(2.5));
    }

    #[test]
    fn hierarchical_bootstrap_matches_the_enumerated_distribution() {
        // One agent, two seeds, two scenarios: seed 0 collides on x only, seed 1 on both.
        // A resample draws 2 seed indices and 2 scenario indices: 16 equally likely cases
        // (xy and 01 counting twice), enumerated in the assertions below.
        let recs = vec![
            rec("A", 0, "x", true, 0.0),
            rec("A", 0, "y", false, 0.0),
            rec("A", 1, "x", true, 0.0),
            rec("A", 1, "y", true, 0.0),
        ];
        let cfg = AnalysisConfig {
            resamples: 4000,
            ..AnalysisConfig::default()
        };
        let an = analyse_protocol(&recs, Protocol::Waymax, &Strata::single(), &cfg);
        let draws: Vec<f64> = an
            .draws
            .iter()
            .map(|r| r[0][COLLISION.index()][0])
            .collect();
        let share = |x: f64| {
            draws.iter().filter(|&&d| (d - x).abs() < 1e-9).count() as f64 / draws.len() as f64
        };
        // Exact probabilities: 100 → xx (4/16) + yy·11 (1/16) + xy·11 (2/16) = 7/16;
        // 75 → xy·{01,10} = 4/16; 50 → yy·{01,10} (2/16) + xy·00 (2/16) = 4/16; 0 → 1/16.
        for (x, p) in [
            (100.0, 7.0 / 16.0),
            (75.0, 4.0 / 16.0),
            (50.0, 4.0 / 16.0),
            (0.0, 1.0 / 16.0),
        ] {
            assert!((share(x) - p).abs() < 0.025, "P({x}) = {} vs {p}", share(x));
        }
        let iv = an
            .summary("A", COLLISION, 0)
            .unwrap()
            .mean
            .interval
            .unwrap();
        assert_eq!((iv.lo, iv.hi), (0.0, 100.0));
    }

    #[test]
    fn paired_effects_use_the_same_draws() {
        // CQL-E collides on one more scenario than CQL+BC on every seed: Δ = +25 pp, and
        // because both share every seed and scenario draw, Δ ≥ 0 in every resample.
        let mut recs = Vec::new();
        for seed in 0..5 {
            for (i, id) in ["p", "q", "r", "s"].iter().enumerate() {
                recs.push(rec("CQL+BC", seed, id, i == 0, 0.0));
                recs.push(rec("CQL-E", seed, id, i <= 1, 0.0));
            }
        }
        let cfg = AnalysisConfig {
            resamples: 500,
            ..AnalysisConfig::default()
        };
        let an = analyse_protocol(&recs, Protocol::Waymax, &Strata::single(), &cfg);
        let e = an.effect("CQL-E", COLLISION, 0).unwrap();
        assert_eq!(e.delta.value, Some(25.0));
        assert!(e.delta.interval.unwrap().lo >= 0.0);
        // Five seeds all +25: sign-flip p = 2/32; Holm over one agent leaves it.
        assert_eq!(e.p_sign_flip, Some(0.0625));
        assert_eq!(e.p_holm, Some(0.0625));
        assert_eq!(e.prob_improvement, Some(0.0));
        assert_eq!(e.paired_seeds, 5);
    }

    #[test]
    fn strata_are_weighted_by_prevalence() {
        // Event scenario e collides, mundane m does not; the corpus has 10 % events: the
        // total is 10 %, not the evaluation set's 50 %.
        let recs = vec![rec("A", 0, "e", true, 0.0), rec("A", 0, "m", false, 0.0)];
        let strata = Strata::from_events(
            [("e", "cut_in", "merge"), ("m", "none", "straight")],
            0.1,
            "t",
        );
        let cfg = AnalysisConfig {
            resamples: 100,
            ..AnalysisConfig::default()
        };
        let an = analyse_protocol(&recs, Protocol::Waymax, &strata, &cfg);
        let total = an.summary("A", COLLISION, 0).unwrap();
        assert!((total.mean.value.unwrap() - 10.0).abs() < 1e-9);
        assert_eq!(
            an.summary("A", COLLISION, 1).unwrap().mean.value,
            Some(100.0)
        );
        assert_eq!(an.summary("A", COLLISION, 2).unwrap().mean.value, Some(0.0));
        // Scenario draws stay inside each stratum, so the total never moves.
        let iv = total.mean.interval.unwrap();
        assert!((iv.lo - 10.0).abs() < 1e-9 && (iv.hi - 10.0).abs() < 1e-9);
    }

    #[test]
    fn rate_intervals_stay_inside_0_100_and_zero_of_n_is_not_a_point() {
        let recs: Vec<EpisodeRecord> = (0..50)
            .map(|i| rec("A", 0, &format!("s{i}"), false, 0.0))
            .collect();
        let an = analyse_protocol(
            &recs,
            Protocol::Waymax,
            &Strata::single(),
            &AnalysisConfig::default(),
        );
        let s = an.summary("A", COLLISION, 0).unwrap();
        let wilson = s.per_seed[0].1.interval.unwrap();
        assert_eq!(wilson.lo, 0.0);
        assert!(wilson.hi > 5.0 && wilson.hi < 10.0, "{wilson:?}");
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]
        /// Every interval of a rate (agent rows, seed rows, strata, totals) stays in [0, 100],
        /// whatever the flags; a seed's Wilson interval holds its rate.
        #[test]
        fn rate_intervals_never_leave_0_100(
            flags in proptest::collection::vec(proptest::bool::ANY, 3 * 8),
            share in 0.0f64..1.0,
        ) {
            let mut recs = Vec::new();
            for seed in 0..3u64 {
                for j in 0..8usize {
                    recs.push(rec("A", seed, &format!("s{j}"), flags[seed as usize * 8 + j], 1.0));
                }
            }
            // Two event scenarios, the other six unlabelled (mundane).
            let strata = Strata::from_events([("s0", "cut_in", ""), ("s1", "cut_in", "")], share, "t");
            let cfg = AnalysisConfig { resamples: 200, ..AnalysisConfig::default() };
            for st in [Strata::single(), strata] {
                let an = analyse_protocol(&recs, Protocol::Waymax, &st, &cfg);
                for o in Outcome::ALL.into_iter().filter(|o| o.is_rate()) {
                    for slot in 0..st.slots() {
                        let s = an.summary("A", o, slot).unwrap();
                        if let Some(iv) = s.mean.interval {
                            proptest::prop_assert!(0.0 <= iv.lo && iv.hi <= 100.0, "{iv:?}");
                        }
                        for (_, e) in &s.per_seed {
                            let (v, iv) = (e.value.unwrap(), e.interval.unwrap());
                            proptest::prop_assert!(0.0 <= iv.lo && iv.hi <= 100.0, "{iv:?}");
                            proptest::prop_assert!(iv.lo <= v + 1e-9 && v <= iv.hi + 1e-9, "{v} {iv:?}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn kendall_tau_against_a_published_order() {
        let mut recs = Vec::new();
        for (agent, k) in [("A", 1), ("B", 2), ("C", 3)] {
            for j in 0..4 {
                recs.push(rec(agent, 0, &format!("s{j}"), j < k, 0.0));
            }
        }
        let an = analyse_protocol(
            &recs,
            Protocol::Waymax,
            &Strata::single(),
            &AnalysisConfig::default(),
        );
        let published = [
            ("A".to_string(), 1.0),
            ("B".to_string(), 2.0),
            ("C".to_string(), 3.0),
        ];
        let r = an.rank_agreement(COLLISION, &published, 0.95);
        assert_eq!(r.tau.value, Some(1.0));
        assert_eq!(r.agents.len(), 3);
    }
}
