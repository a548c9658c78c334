//! The run-suite config: one serde type with a section per stage, unknown fields rejected,
//! cross-field checks in `validate`. Presets are YAML files in `configs/`.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use serde::{Deserialize, Serialize};

/// How the scenarios are split. The evaluation set is drawn first (a seeded sample of the
/// sorted ids), then the validation set from the rest; the remaining scenarios train.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SplitConfig {
    pub eval_fraction: f64,
    /// At most this many evaluation episodes (the study states 1,000).
    pub max_eval: usize,
    pub validation_fraction: f64,
}

/// The learner's schedule and logging.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainSection {
    pub cql: learn::CqlConfig,
    pub log_every: u64,
    pub validate_every: u64,
    pub checkpoint_every: u64,
    pub validation_transitions: usize,
    /// `auto` (CUDA when present), `cpu` or `cuda`.
    pub device: learn::device::DeviceChoice,
    /// At most this many validation scenarios (the first by sorted id) are rolled out in
    /// closed loop with the metrics of evaluation, with the held-out metrics; 0: none.
    #[serde(
        default = "default_validation_rollouts",
        skip_serializing_if = "is_default_validation_rollouts"
    )]
    pub validation_rollouts: usize,
}

/// The closed-loop validation scenarios of a run when the config does not say.
pub const DEFAULT_VALIDATION_ROLLOUTS: usize = 64;

fn default_validation_rollouts() -> usize {
    DEFAULT_VALIDATION_ROLLOUTS
}

// Like `eval.backend`: the default is left out of the serialised config so the stage cache
// keys of existing runs stay put.
fn is_default_validation_rollouts(n: &usize) -> bool {
    *n == DEFAULT_VALIDATION_ROLLOUTS
}

/// Closed-loop evaluation settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvalSection {
    /// `log_replay` (the study's protocol) or `idm`.
    pub sim_agents: eval::SimAgentsChoice,
    pub batch_size: usize,
    pub bootstrap_resamples: usize,
    /// Episodes (the first ones by sorted id) written as MCAP rollout logs and filmstrips.
    pub log_episodes: usize,
    /// A second evaluation of the same agents with the other objects driven this way
    /// (`idm` or `log_replay`), reported as a sensitivity run beside the main one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensitivity_sim_agents: Option<eval::SimAgentsChoice>,
    /// Who steps the episodes: `native` (default) or `waymax` (the real Waymax, embedded).
    #[serde(default, skip_serializing_if = "is_native")]
    pub backend: eval::backend::BackendKind,
    /// Which weights of each run are evaluated: `final` (default; the method as specified)
    /// or `best_validation` (the closed-loop validation with the highest success rate).
    #[serde(default, skip_serializing_if = "is_final")]
    pub checkpoint: learn::train::Checkpoint,
    /// A second evaluation of the same agents with the other checkpoint, reported beside
    /// the main one like the sim-agents sensitivity run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensitivity_checkpoint: Option<learn::train::Checkpoint>,
}

fn is_final(c: &learn::train::Checkpoint) -> bool {
    *c == learn::train::Checkpoint::Final
}

// The native default is left out of the serialised config so stage cache keys stay put.
fn is_native(b: &eval::backend::BackendKind) -> bool {
    *b == eval::backend::BackendKind::Native
}

/// A synthetic evaluation corpus generated from its own seed, with its events over-sampled so
/// the long-tail strata hold enough episodes; the results weight the strata back to the
/// training corpus' prevalence. With it, every scenario of the training corpus trains or
/// validates. Built-in corpus only.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvalCorpusConfig {
    pub scenarios: usize,
    pub seed: u64,
    /// Share of its scenarios that hold an event (the training mix scaled to this total).
    pub event_share: f64,
    /// The run refuses to start when the generated corpus holds fewer event scenarios.
    pub min_event_scenarios: usize,
}

impl EvalCorpusConfig {
    /// The generator config of the evaluation corpus: the training corpus' families and
    /// event mix, the mix scaled to `event_share`.
    pub fn synth_config(&self, train: &synth::SynthConfig) -> synth::SynthConfig {
        let mut cfg = train.clone();
        cfg.scenarios = self.scenarios;
        cfg.seed = self.seed;
        let total = train.events.total();
        if total > 0.0 {
            let k = self.event_share / total;
            let e = &mut cfg.events;
            for p in [
                &mut e.lead_hard_brake,
                &mut e.cut_in,
                &mut e.merge_conflict,
                &mut e.pedestrian_step_out,
                &mut e.red_light_runner,
                &mut e.stalled_vehicle,
            ] {
                *p *= k;
            }
        }
        cfg
    }
}

/// How the results compare agents (`docs/evaluation.md`, Statistics).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AnalysisSection {
    /// The agent every effect is measured against.
    pub baseline: scoring::Agent,
    /// The primary endpoint: a `table.csv` metric column (Holm-corrected across the curated agents).
    #[serde(with = "by_name")]
    pub primary_endpoint: eval::Outcome,
    /// The protocol the primary endpoint is read under: `study` or `waymax`.
    #[serde(with = "by_name")]
    pub primary_protocol: eval::Protocol,
    /// Significance level and the power the minimum detectable difference is stated at.
    pub alpha: f64,
    pub power: f64,
}

impl Default for AnalysisSection {
    fn default() -> Self {
        Self {
            baseline: scoring::Agent::CqlBc,
            primary_endpoint: eval::Outcome::Metric(eval::Metric::CollisionRate),
            primary_protocol: eval::Protocol::Study,
            alpha: 0.05,
            power: 0.8,
        }
    }
}

impl AnalysisSection {
    /// The analysis settings, with the bootstrap's resamples and seed.
    pub fn to_config(&self, resamples: usize, seed: u64) -> anyhow::Result<eval::AnalysisConfig> {
        if !(self.alpha > 0.0 && self.alpha < 1.0 && self.power > 0.0 && self.power < 1.0) {
            bail!("config: analysis.alpha and analysis.power must lie in (0, 1)");
        }
        let compared = scoring::Agent::ALL
            .into_iter()
            .filter(|&a| a != self.baseline && a != scoring::Agent::Cql)
            .map(|a| a.name().to_string())
            .collect();
        Ok(eval::AnalysisConfig {
            resamples,
            seed,
            baseline: self.baseline.name().to_string(),
            compared,
            primary: self.primary_endpoint,
            primary_protocol: self.primary_protocol,
            alpha: self.alpha,
            power: self.power,
            ..eval::AnalysisConfig::default()
        })
    }
}

/// Serde by name for closed sets whose types keep their own serde form (a protocol, an
/// outcome column): written as the name, an unknown name refused with the allowed ones.
mod by_name {
    use serde::{de::Error, Deserialize, Deserializer, Serializer};

    pub trait Named: Copy + 'static {
        fn all() -> Vec<Self>;
        fn name(self) -> &'static str;
    }

    impl Named for eval::Protocol {
        fn all() -> Vec<Self> {
            eval::Protocol::ALL.to_vec()
        }
        fn name(self) -> &'static str {
            eval::Protocol::name(self)
        }
    }

    impl Named for eval::Outcome {
        fn all() -> Vec<Self> {
            eval::Outcome::ALL.to_vec()
        }
        fn name(self) -> &'static str {
            self.column()
        }
    }

    pub fn serialize<T: Named, S: Serializer>(v: &T, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(v.name())
    }

    pub fn deserialize<'de, T: Named, D: Deserializer<'de>>(d: D) -> Result<T, D::Error> {
        let text = String::deserialize(d)?;
        T::all()
            .into_iter()
            .find(|v| v.name() == text)
            .ok_or_else(|| {
                let names: Vec<&str> = T::all().into_iter().map(T::name).collect();
                D::Error::custom(format!(
                    "unknown value `{text}`, expected one of {}",
                    names.join(", ")
                ))
            })
    }
}

/// Everything `run-suite` does, resolved; written beside every output it makes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteConfig {
    pub name: String,
    pub seed: u64,
    /// Training seeds per agent.
    pub seeds: usize,
    /// The built-in corpus, used when no `--data` is given.
    pub synth: synth::SynthConfig,
    pub split: SplitConfig,
    pub featurize: features::store::StoreConfig,
    pub scoring: scoring::ScoringConfig,
    pub scouts: learn::ScoutConfig,
    pub train: TrainSection,
    pub eval: EvalSection,
    /// A separate, stratified synthetic evaluation corpus (`None`: evaluate on the split).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eval_corpus: Option<EvalCorpusConfig>,
    #[serde(default)]
    pub analysis: AnalysisSection,
    /// The failure gallery under the results (`results/<name>/gallery/`).
    #[serde(default)]
    pub gallery: crate::gallery::GallerySection,
    /// Extra evaluation sets (real WOMD scenes, say), each under `results/<name>/<set>/`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub eval_sets: Vec<crate::eval_sets::EvalSetConfig>,
}

impl SuiteConfig {
    /// The training seeds of every agent: `seeds` of them counting up from `seed`.
    pub fn seed_list(&self) -> Vec<u64> {
        (0..self.seeds as u64).map(|k| self.seed + k).collect()
    }

    pub fn validate(&self) -> anyhow::Result<()> {
        crate::eval_sets::validate_sets(&self.eval_sets)?;
        self.gallery.validate()?;
        if self.seeds == 0 {
            bail!("config: seeds must be at least 1");
        }
        let s = &self.split;
        if !(0.0..1.0).contains(&s.eval_fraction) || !(0.0..1.0).contains(&s.validation_fraction) {
            bail!("config: split fractions must lie in [0, 1)");
        }
        if s.eval_fraction + s.validation_fraction >= 1.0 {
            bail!("config: eval and validation fractions leave no training scenarios");
        }
        if self.featurize.train_scenarios.is_some() {
            bail!("config: featurize.train_scenarios is set by the split, not by the config");
        }
        let best = learn::train::Checkpoint::BestValidation;
        if self.eval.sensitivity_checkpoint == Some(self.eval.checkpoint) {
            bail!("config: eval.sensitivity_checkpoint must differ from eval.checkpoint");
        }
        if (self.eval.checkpoint == best || self.eval.sensitivity_checkpoint == Some(best))
            && self.train.validation_rollouts == 0
        {
            bail!(
                "config: the best_validation checkpoint needs closed-loop validation (train.validation_rollouts > 0)"
            );
        }
        if self.eval.sensitivity_sim_agents == Some(self.eval.sim_agents) {
            bail!(
                "config: eval.sensitivity_sim_agents must differ from eval.sim_agents ({})",
                self.eval.sim_agents
            );
        }
        if self.train.log_every == 0
            || self.train.checkpoint_every == 0
            || self.train.validate_every == 0
        {
            bail!("config: train.log_every, validate_every and checkpoint_every must be positive");
        }
        self.analysis
            .to_config(self.eval.bootstrap_resamples, self.seed)?;
        if let Some(ec) = &self.eval_corpus {
            if ec.min_event_scenarios > ec.scenarios || !(0.0..=1.0).contains(&ec.event_share) {
                bail!("config: eval_corpus needs event_share in [0, 1] and min_event_scenarios ≤ scenarios");
            }
            ec.synth_config(&self.synth).validate()?;
        }
        self.train.cql.validate()?;
        self.scoring.validate()?;
        self.synth.validate()?;
        Ok(())
    }

    pub fn from_file(path: &Path) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("reading config {}", path.display()))?;
        let cfg: Self = yaml_serde::from_str(&text)
            .with_context(|| format!("parsing config {}", path.display()))?;
        cfg.validate()
            .with_context(|| format!("checking config {}", path.display()))?;
        Ok(cfg)
    }
}

/// The folder holding the presets: `configs/` of the working directory, else of the source tree.
pub fn configs_dir() -> PathBuf {
    let here = PathBuf::from("configs");
    if here.is_dir() {
        return here;
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../configs")
}

/// Loads `configs/<preset>.yaml`.
pub fn preset(name: &str) -> anyhow::Result<SuiteConfig> {
    let path = configs_dir().join(format!("{name}.yaml"));
    if !path.exists() {
        bail!(
            "no preset `{name}`: {} does not exist (presets: smoke, quick, study-cpu, paper)",
            path.display()
        );
    }
    SuiteConfig::from_file(&path)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The message `text` is refused with when parsed as a `T`.
    pub(crate) fn parse_error<T: serde::de::DeserializeOwned>(text: &str) -> String {
        yaml_serde::from_str::<T>(text)
            .map(|_| ())
            .unwrap_err()
            .to_string()
    }

    fn tiny() -> SuiteConfig {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/suite-tiny.yaml");
        SuiteConfig::from_file(&path).unwrap()
    }

    #[test]
    fn validation_rollouts_default_is_unwritten_and_other_values_are_kept() {
        let mut cfg = tiny();
        assert_eq!(cfg.train.validation_rollouts, DEFAULT_VALIDATION_ROLLOUTS);
        let yaml = yaml_serde::to_string(&cfg).unwrap();
        assert!(!yaml.contains("validation_rollouts"), "{yaml}");
        cfg.train.validation_rollouts = 8;
        let yaml = yaml_serde::to_string(&cfg).unwrap();
        let back: SuiteConfig = yaml_serde::from_str(&yaml).unwrap();
        assert_eq!(back.train.validation_rollouts, 8);
    }

    #[test]
    fn eval_backend_native_is_the_unwritten_default() {
        let mut cfg = tiny();
        assert_eq!(cfg.eval.backend, eval::backend::BackendKind::Native);
        // The default is not serialised, so stage cache keys of existing runs stay valid.
        let yaml = yaml_serde::to_string(&cfg).unwrap();
        assert!(!yaml.contains("backend"), "{yaml}");
        let back: SuiteConfig = yaml_serde::from_str(&yaml).unwrap();
        assert_eq!(back.eval.backend, eval::backend::BackendKind::Native);
        cfg.eval.backend = eval::backend::BackendKind::Waymax;
        cfg.validate().unwrap();
        assert!(yaml_serde::to_string(&cfg)
            .unwrap()
            .contains("backend: waymax"));
    }

    /// `tiny`'s YAML with `from` replaced by `to` (the text must hold `from`), or with `to`
    /// appended when `from` is empty.
    fn tiny_yaml_with(from: &str, to: &str) -> String {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/suite-tiny.yaml");
        let text = std::fs::read_to_string(path).unwrap();
        if from.is_empty() {
            return format!("{text}\n{to}\n");
        }
        assert!(text.contains(from), "suite-tiny.yaml holds `{from}`");
        text.replace(from, to)
    }

    #[test]
    fn an_unknown_field_is_refused_with_its_name_and_its_line_and_column() {
        // Line 45 of suite-tiny.yaml becomes `  devise: cpu` (the train section).
        let text = tiny_yaml_with("  device: auto\n", "  device: auto\n  devise: cpu\n");
        assert_eq!(text.lines().nth(44), Some("  devise: cpu"));
        let err = parse_error::<SuiteConfig>(&text);
        assert!(err.contains("unknown field `devise`"), "{err}");
        assert!(err.contains("line 45 column 3"), "{err}");
        let synth =
            synth::SynthConfig::from_yaml_str("scenarios: 10\nseeed: 3\n", Path::new("s.yaml"))
                .unwrap_err()
                .to_string();
        assert!(
            synth.contains("s.yaml")
                && synth.contains("unknown field `seeed`")
                && synth.contains("line 2 column 1"),
            "{synth}"
        );
    }

    #[test]
    fn closed_choices_serialise_by_their_names_and_unknown_ones_are_refused_with_the_allowed_values(
    ) {
        // The names stage cache keys were computed from stay what they were.
        let yaml = yaml_serde::to_string(&tiny()).unwrap();
        for line in [
            "device: auto",
            "sim_agents: log_replay",
            "primary_protocol: study",
        ] {
            assert!(yaml.contains(line), "{line} in {yaml}");
        }
        assert!(
            yaml.contains("primary_endpoint: collision_rate_pct"),
            "{yaml}"
        );
        for (from, to, allowed) in [
            ("device: auto", "device: gpu", vec!["auto", "cpu", "cuda"]),
            (
                "sim_agents: log_replay",
                "sim_agents: idmm",
                vec!["log_replay", "idm"],
            ),
            ("backend: native", "backend: jax", vec!["native", "waymax"]),
            (
                "",
                "analysis: { primary_protocol: planning }",
                vec!["waymax", "study"],
            ),
            (
                "",
                "analysis: { primary_endpoint: collisions }",
                vec!["collision_rate_pct", "at_fault_collision_pct"],
            ),
        ] {
            let text = tiny_yaml_with(from, to);
            let err = parse_error::<SuiteConfig>(&text);
            for name in allowed {
                assert!(err.contains(name), "{to}: `{name}` not in {err}");
            }
        }
    }

    #[test]
    fn analysis_and_sensitivity_settings_are_checked() {
        let cfg = tiny();
        let a = cfg.analysis.to_config(2000, 0).unwrap();
        assert_eq!(a.baseline, "CQL+BC");
        assert_eq!(a.compared.len(), 6, "the six curated agents");
        assert!(!a.compared.iter().any(|x| x == "CQL" || x == "CQL+BC"));
        // An unknown baseline is refused where the config is read.
        let text = tiny_yaml_with("", "analysis: { baseline: CQL+B }");
        let err = parse_error::<SuiteConfig>(&text);
        assert!(
            err.contains("unknown agent `CQL+B`") && err.contains("CQL-ARS"),
            "{err}"
        );
        let mut cfg = tiny();
        cfg.eval.sensitivity_sim_agents = Some(eval::SimAgentsChoice::LogReplay);
        assert!(cfg.validate().unwrap_err().to_string().contains("differ"));
        cfg.eval.sensitivity_sim_agents = Some(eval::SimAgentsChoice::Idm);
        cfg.validate().unwrap();
        // Naming a sensitivity run leaves the main evaluation's stage key alone.
        let runs = Vec::new();
        let key = |c: &SuiteConfig| {
            crate::stages::evaluate::eval_stage(Path::new("w"), "s", c, &runs, "native").unwrap()
        };
        assert_eq!(key(&cfg), key(&tiny()));
    }

    #[test]
    fn an_eval_corpus_scales_the_event_mix_to_its_share() {
        let cfg = tiny();
        let ec = cfg
            .eval_corpus
            .clone()
            .expect("tiny has an evaluation corpus");
        let s = ec.synth_config(&cfg.synth);
        assert!((s.events.total() - ec.event_share).abs() < 1e-9);
        assert_eq!((s.scenarios, s.seed), (ec.scenarios, ec.seed));
        let mut bad = cfg.clone();
        bad.eval_corpus = Some(EvalCorpusConfig {
            min_event_scenarios: ec.scenarios + 1,
            ..ec
        });
        assert!(bad.validate().is_err());
    }
}
