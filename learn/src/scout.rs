//! Scout behaviour-cloning models for the ensemble criticality scores (method.md §6.3):
//! the agent's encoder, an MLP, a tanh output on the action box, trained by MSE against the
//! expert actions (each dimension divided by the box width), keeping the best validation weights.

use std::collections::HashMap;

use features::sampler::Batch as FeatureBatch;
use features::store::Dataset;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use tch::nn::VarStore;
use tch::{Device, Kind, Tensor};

use crate::batch::Obs;
use crate::config::{ObsShape, ScoutConfig};
use crate::encoder::StateEncoder;
use crate::error::{LearnError, Result};
use crate::layers::Mlp;
use crate::nets::half_width;
use crate::normalize::{batch_from_features, ObsNormalizer};
use crate::optim::AdamW;

/// One scout network and its optimizer.
pub struct Scout {
    /// The scout's parameters (`encoder.*`, `head.*`).
    pub vs: VarStore,
    encoder: StateEncoder,
    head: Mlp,
    half: Tensor,
    opt: AdamW,
    /// Input normalisation of the training set, applied to every batch the scout sees.
    pub normalizer: ObsNormalizer,
}

/// Per-epoch record of a scout's training.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ScoutEpoch {
    /// 0-based epoch index.
    pub epoch: usize,
    /// Mean training loss over the epoch's draws (action error divided by the box width, squared).
    pub train_mse: f64,
    /// Validation loss after the epoch; NaN without validation scenarios.
    pub val_mse: f64,
}

impl Scout {
    /// A freshly initialised scout for the default observation shapes: weights seeded by `seed`,
    /// AdamW with `cfg`'s learning rate and weight decay.
    pub fn new(cfg: &ScoutConfig, seed: u64, normalizer: ObsNormalizer, device: Device) -> Self {
        let vs = VarStore::new(device);
        let shape = ObsShape::default();
        let (encoder, head) = crate::seeding::with_seed(seed, || {
            let encoder = StateEncoder::new(vs.root() / "encoder", &shape, &cfg.net);
            let head = Mlp::new(
                vs.root() / "head",
                encoder.output_dim(),
                &cfg.net.hidden,
                2,
                false,
            );
            (encoder, head)
        });
        let mut params: Vec<(String, Tensor)> = vs.variables().into_iter().collect();
        params.sort_by(|a, b| a.0.cmp(&b.0));
        let opt = AdamW::new(params, cfg.lr, cfg.weight_decay);
        Self {
            vs,
            encoder,
            head,
            half: half_width(device),
            opt,
            normalizer,
        }
    }

    /// Predicted actions [B, 2] in physical units.
    pub fn predict(&self, obs: &Obs) -> Tensor {
        self.head.forward(&self.encoder.forward(obs)).tanh() * &self.half
    }

    /// MSE with each dimension divided by the box width (2 · half-width).
    fn loss(&self, obs: &Obs, expert: &Tensor) -> Tensor {
        ((self.predict(obs) - expert) / (&self.half * 2.0))
            .square()
            .mean(Kind::Float)
    }

    fn step(&mut self, obs: &Obs, expert: &Tensor) -> f64 {
        let loss = self.loss(obs, expert);
        self.opt.zero_grad();
        loss.backward();
        self.opt.step();
        loss.double_value(&[])
    }

    fn snapshot(&self) -> HashMap<String, Tensor> {
        self.vs
            .variables()
            .into_iter()
            .map(|(k, t)| (k, t.detach().copy()))
            .collect()
    }

    fn restore(&mut self, snap: &HashMap<String, Tensor>) {
        tch::no_grad(|| {
            for (k, mut t) in self.vs.variables() {
                if let Some(s) = snap.get(&k) {
                    t.copy_(s);
                }
            }
        });
    }
}

fn gather(
    ds: &Dataset,
    indices: &[usize],
    norm: &ObsNormalizer,
    device: Device,
) -> Result<(Obs, Tensor)> {
    let mut host = FeatureBatch::new(indices.len());
    host.gather(ds, indices)
        .map_err(|e| LearnError::Config(format!("gathering scout batch: {e}")))?;
    let b = batch_from_features(norm, &host, device)?;
    Ok((b.obs, b.action))
}

fn transitions_of(ds: &Dataset, scenarios: &[usize]) -> Vec<usize> {
    scenarios
        .iter()
        .filter_map(|&s| ds.scenarios().get(s))
        .flat_map(|e| e.transitions.clone())
        .collect()
}

/// Mean validation loss over `indices`, in chunks.
fn validation_mse(scout: &Scout, ds: &Dataset, indices: &[usize], device: Device) -> Result<f64> {
    if indices.is_empty() {
        return Ok(f64::NAN);
    }
    let mut total = 0.0;
    for chunk in indices.chunks(1024) {
        let (obs, expert) = gather(ds, chunk, &scout.normalizer, device)?;
        total += tch::no_grad(|| scout.loss(&obs, &expert)).double_value(&[]) * chunk.len() as f64;
    }
    Ok(total / indices.len() as f64)
}

/// Trains one scout on `train` scenarios (indices into the dataset), selecting the epoch with
/// the lowest validation MSE on `validation` scenarios (the last epoch when there are none).
pub fn train_scout(
    ds: &Dataset,
    train: &[usize],
    validation: &[usize],
    cfg: &ScoutConfig,
    seed: u64,
    device: Device,
    progress: &dyn Fn(usize),
) -> Result<(Scout, Vec<ScoutEpoch>)> {
    let norm = ObsNormalizer::from_stats(&ds.normalization(), device)?;
    let mut scout = Scout::new(cfg, seed, norm, device);
    let per_scenario: Vec<std::ops::Range<usize>> = train
        .iter()
        .filter_map(|&s| ds.scenarios().get(s))
        .map(|e| e.transitions.clone())
        .filter(|r| !r.is_empty())
        .collect();
    if per_scenario.is_empty() {
        return Err(LearnError::Config(
            "scout training scenarios hold no transitions".into(),
        ));
    }
    let val_indices = transitions_of(ds, validation);
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5c07);
    let mut best: Option<(f64, HashMap<String, Tensor>)> = None;
    let mut log = Vec::with_capacity(cfg.epochs);
    for epoch in 0..cfg.epochs {
        let mut draws: Vec<usize> = per_scenario
            .iter()
            .flat_map(|r| {
                (0..cfg.samples_per_scenario)
                    .map(|_| rng.gen_range(r.clone()))
                    .collect::<Vec<_>>()
            })
            .collect();
        draws.shuffle(&mut rng);
        let (mut sum, mut n) = (0.0, 0usize);
        for chunk in draws.chunks(cfg.batch_size) {
            let (obs, expert) = gather(ds, chunk, &scout.normalizer, device)?;
            sum += scout.step(&obs, &expert) * chunk.len() as f64;
            n += chunk.len();
        }
        let val_mse = validation_mse(&scout, ds, &val_indices, device)?;
        log.push(ScoutEpoch {
            epoch,
            train_mse: sum / n.max(1) as f64,
            val_mse,
        });
        let better = match &best {
            None => true,
            Some((b, _)) => val_mse.is_nan() || val_mse < *b,
        };
        if better {
            best = Some((
                if val_mse.is_nan() {
                    f64::INFINITY
                } else {
                    val_mse
                },
                scout.snapshot(),
            ));
        }
        progress(epoch + 1);
    }
    if let Some((_, snap)) = &best {
        scout.restore(snap);
    }
    Ok((scout, log))
}

/// The scout's predicted actions for the given transitions, in order.
pub fn predict_transitions(
    scout: &Scout,
    ds: &Dataset,
    indices: &[usize],
    device: Device,
) -> Result<Vec<[f32; 2]>> {
    let mut out = Vec::with_capacity(indices.len());
    for chunk in indices.chunks(2048) {
        let (obs, _) = gather(ds, chunk, &scout.normalizer, device)?;
        let pred = tch::no_grad(|| scout.predict(&obs))
            .to_device(Device::Cpu)
            .contiguous();
        let flat = Vec::<f32>::try_from(pred.flatten(0, -1))?;
        out.extend(flat.chunks_exact(2).map(|c| [c[0], c[1]]));
    }
    Ok(out)
}
