//! The goal-conditioned CQL agent (method.md §8): configuration, networks, one update,
//! inference, and checkpoints, in that order.

use std::collections::HashMap;
use std::path::Path as FsPath;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::Serialize;
use tch::nn::VarStore;
use tch::{Device, Kind, Tensor};

use crate::amp::LossScaler;
use crate::batch::{Batch, Obs};
use crate::config::{CqlConfig, ObsShape};
use crate::error::{LearnError, Result};
use crate::nets::{half_width, Actor, Critic};
use crate::normalize::ObsNormalizer;
use crate::optim::{AdamW, PolyakTarget};

/// The random draws of one update, made on the host from (seed, step) so that an update is
/// reproducible, a resumed run continues exactly, and a reference implementation can be fed
/// the same numbers.
#[derive(Debug)]
pub struct UpdateNoise {
    /// [B, N, 2] uniform in [-1, 1] (scaled by the half-width into the box).
    pub uniform: Tensor,
    /// [B, N, 2] standard normal (scaled by `policy_noise` · half-width).
    pub gaussian: Tensor,
}

impl UpdateNoise {
    /// The noise of update `step` for `batch` states and `n` actions of each kind, drawn from a
    /// `ChaCha8Rng` seeded from `seed` on stream `step`.
    pub fn for_step(seed: u64, step: u64, batch: i64, n: i64, device: Device) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_c01d_0000_0000);
        rng.set_stream(step);
        let len = (batch * n * 2) as usize;
        let uniform: Vec<f32> = (0..len).map(|_| rng.gen_range(-1.0f32..1.0)).collect();
        let gaussian: Vec<f32> = (0..len)
            .map(|_| rng.sample::<f32, _>(StandardNormal))
            .collect();
        let dims = [batch, n, 2];
        Self {
            uniform: Tensor::from_slice(&uniform).reshape(dims).to_device(device),
            gaussian: Tensor::from_slice(&gaussian)
                .reshape(dims)
                .to_device(device),
        }
    }
}

/// What one update did, for the training curves.
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct StepLog {
    /// Index of the update (the number of updates done before it).
    pub step: u64,
    /// `td_loss + cql_loss`.
    pub critic_loss: f64,
    /// Σ_i MSE(Q_i(s, a), y) over both Q heads.
    pub td_loss: f64,
    /// Conservative term α·Σ_i mean(logsumexp_j Q_i(s, a_j) − Q_i(s, a)).
    pub cql_loss: f64,
    /// λ·(−`q_policy`) + (1 − λ)·`bc_mse` with the BC auxiliary, −`q_policy` without.
    pub actor_loss: f64,
    /// Mean (Q1 + Q2) / 2 of the dataset actions, before the critic step.
    pub q_data: f64,
    /// Mean min(Q1, Q2)(s, π(s)) under the freshly updated critic.
    pub q_policy: f64,
    /// λ of this update (1 without the BC auxiliary).
    pub bc_lambda: f64,
    /// MSE of π(s) against the dataset action, both divided by the box half-widths.
    pub bc_mse: f64,
    /// Global L2 norm of the (unscaled) critic gradient before clipping.
    pub critic_grad_norm: f64,
    /// Global L2 norm of the (unscaled) actor gradient before clipping.
    pub actor_grad_norm: f64,
}

/// Actor, critic, target critic and their optimizers.
pub struct Cql {
    /// Hyper-parameters the agent was built with.
    pub config: CqlConfig,
    /// Observation shapes the encoders expect.
    pub shape: ObsShape,
    /// Fixes the initial weights and every update's noise.
    pub seed: u64,
    /// Where the networks and their tensors live.
    pub device: Device,
    /// The actor's parameters (its own encoder unless shared, and its head).
    pub actor_vs: VarStore,
    /// The critic's parameters (encoder and both Q heads).
    pub critic_vs: VarStore,
    /// The target critic's parameters, Polyak-averaged towards `critic_vs`.
    pub target_vs: VarStore,
    actor: Actor,
    critic: Critic,
    target: Critic,
    actor_opt: AdamW,
    critic_opt: AdamW,
    /// The target critic's weights as one buffer laid out like the critic optimizer's.
    target_flat: PolyakTarget,
    half: Tensor,
    /// Input normalisation the agent was trained with (saved in its checkpoints).
    pub normalizer: ObsNormalizer,
    /// Updates done so far.
    pub step: u64,
    /// Loss scale for float16 training; inert unless mixed precision runs on CUDA.
    pub scaler: LossScaler,
}

fn named_trainables(vs: &VarStore) -> Vec<(String, Tensor)> {
    let mut v: Vec<(String, Tensor)> = vs.variables().into_iter().collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    v
}

fn mse(a: &Tensor, b: &Tensor) -> Tensor {
    (a - b).square().mean(Kind::Float)
}

impl Cql {
    /// Builds freshly initialised networks; `seed` fixes the initial weights and every update's noise.
    pub fn new(config: CqlConfig, shape: ObsShape, seed: u64, device: Device) -> Result<Self> {
        config.validate()?;
        let actor_vs = VarStore::new(device);
        let critic_vs = VarStore::new(device);
        let mut target_vs = VarStore::new(device);
        let share = config.net.share_encoder;
        let (actor, critic, target) = crate::seeding::with_seed(seed, || {
            (
                Actor::new(actor_vs.root(), &shape, &config.net, !share),
                Critic::new(critic_vs.root(), &shape, &config.net),
                Critic::new(target_vs.root(), &shape, &config.net),
            )
        });
        target_vs.copy(&critic_vs)?;
        let actor_opt = AdamW::new(
            named_trainables(&actor_vs),
            config.actor_lr,
            config.weight_decay,
        );
        let critic_opt = AdamW::new(
            named_trainables(&critic_vs),
            config.critic_lr,
            config.weight_decay,
        );
        let target_flat = PolyakTarget::bind(named_trainables(&target_vs));
        Ok(Self {
            half: half_width(device),
            scaler: LossScaler::new(config.mixed_precision && device.is_cuda()),
            config,
            shape,
            seed,
            device,
            actor_vs,
            critic_vs,
            target_vs,
            actor,
            critic,
            target,
            actor_opt,
            critic_opt,
            target_flat,
            normalizer: ObsNormalizer::identity(device),
            step: 0,
        })
    }

    /// Deterministic policy actions for a batch of observations (no gradient), [B, 2].
    pub fn act(&self, obs: &Obs) -> Tensor {
        tch::no_grad(|| self.actor.act(obs, &self.critic.encoder))
    }

    /// Both critics' Q values of given actions (no gradient).
    pub fn q_values(&self, obs: &Obs, action: &Tensor) -> (Tensor, Tensor) {
        tch::no_grad(|| self.critic.q(&self.critic.encoder.forward(obs), action))
    }

    fn clip_to_box(&self, a: &Tensor) -> Tensor {
        a.maximum(&(-&self.half)).minimum(&self.half)
    }

    /// One CQL update with noise drawn from (seed, step).
    pub fn update(&mut self, batch: &Batch) -> Result<StepLog> {
        let noise = UpdateNoise::for_step(
            self.seed,
            self.step,
            batch.obs.batch_size(),
            self.config.num_sampled_actions,
            self.device,
        );
        self.update_with_noise(batch, &noise)
    }

    /// One CQL update with given noise: critic step (TD + conservative term), actor step
    /// (Q maximisation with the BC auxiliary), Polyak averaging of the target critic.
    pub fn update_with_noise(&mut self, batch: &Batch, noise: &UpdateNoise) -> Result<StepLog> {
        let cfg = &self.config;
        let lambda = cfg.bc_lambda(self.step);
        // Autocast (float16 matmuls) acts on CUDA only; losses are formed in float32.
        let amp = self.scaler.active;

        // Each state is encoded once; every action is evaluated on that encoding.
        let (enc, policy, q1, q2, td_loss, cql_loss) = tch::autocast(amp, || {
            let enc = self.critic.encoder.forward(&batch.obs);
            let policy = match &self.actor.encoder {
                Some(own) => self.actor.act_encoded(&own.forward(&batch.obs)),
                None => self.actor.act_encoded(&enc.detach()),
            };
            let target_q = tch::no_grad(|| {
                let next_action = self.actor.act(&batch.next_obs, &self.critic.encoder);
                let next_enc = self.target.encoder.forward(&batch.next_obs);
                let (t1, t2) = self.target.q(&next_enc, &next_action);
                &batch.reward + (1.0 - &batch.done) * t1.minimum(&t2) * cfg.gamma
            });
            let (q1, q2) = self.critic.q(&enc, &batch.action);
            let td_loss = mse(&q1, &target_q) + mse(&q2, &target_q);

            let uniform = &noise.uniform * &self.half;
            let jitter = &noise.gaussian * &self.half * cfg.policy_noise;
            let centred = self.clip_to_box(&(policy.detach().unsqueeze(1) + jitter));
            let sampled = Tensor::cat(&[uniform, centred], 1);
            let (s1, s2) = self.critic.q_many(&enc, &sampled);
            let cql_loss = ((s1.logsumexp([1i64].as_slice(), false) - &q1).mean(Kind::Float)
                + (s2.logsumexp([1i64].as_slice(), false) - &q2).mean(Kind::Float))
                * cfg.alpha;
            (enc, policy, q1, q2, td_loss, cql_loss)
        });
        let critic_loss = &td_loss + &cql_loss;
        self.critic_opt.zero_grad();
        self.scaler.scale_loss(&critic_loss).backward();
        let critic_grad = self.critic_opt.gradient();
        let critic_overflow = self.scaler.unscale(std::slice::from_ref(&critic_grad));
        let critic_grad_norm = AdamW::clip(&critic_grad, cfg.grad_clip_norm);
        if !critic_overflow {
            self.critic_opt.step_with(&critic_grad);
        }

        // The actor is judged by the freshly updated Q heads on the same (detached) encoding.
        // Its loss needs gradients through the heads' inputs only: with the critic frozen while
        // this graph is built, backward skips the heads' weight gradients.
        self.critic_vs.freeze();
        let (q_policy, bc_mse, actor_loss) = tch::autocast(amp, || {
            let (p1, p2) = self.critic.q(&enc.detach(), &policy);
            let q_policy = p1.minimum(&p2).mean(Kind::Float);
            let bc_mse = mse(&(&policy / &self.half), &(&batch.action / &self.half));
            let actor_loss = if cfg.bc {
                -&q_policy * lambda + &bc_mse * (1.0 - lambda)
            } else {
                -&q_policy
            };
            (q_policy, bc_mse, actor_loss)
        });
        self.critic_vs.unfreeze();
        self.actor_opt.zero_grad();
        self.scaler.scale_loss(&actor_loss).backward();
        let actor_grad = self.actor_opt.gradient();
        let actor_overflow = self.scaler.unscale(std::slice::from_ref(&actor_grad));
        let actor_grad_norm = AdamW::clip(&actor_grad, cfg.grad_clip_norm);
        if !actor_overflow {
            self.actor_opt.step_with(&actor_grad);
        }
        self.scaler.update(critic_overflow || actor_overflow);

        self.polyak();
        let log = StepLog {
            step: self.step,
            critic_loss: critic_loss.double_value(&[]),
            td_loss: td_loss.double_value(&[]),
            cql_loss: cql_loss.double_value(&[]),
            actor_loss: actor_loss.double_value(&[]),
            q_data: ((&q1 + &q2) / 2.0).mean(Kind::Float).double_value(&[]),
            q_policy: q_policy.double_value(&[]),
            bc_lambda: lambda,
            bc_mse: bc_mse.double_value(&[]),
            critic_grad_norm,
            actor_grad_norm,
        };
        if !log.critic_loss.is_finite() || !log.actor_loss.is_finite() {
            return Err(LearnError::NonFinite {
                what: "loss",
                step: self.step,
            });
        }
        self.step += 1;
        Ok(log)
    }

    fn polyak(&mut self) {
        let source = self.critic_opt.flat_params();
        self.target_flat.update(source, self.config.tau);
    }

    /// Every tensor of the agent's state by name: weights, target weights, optimizer moments.
    pub fn state_tensors(&self) -> Vec<(String, Tensor)> {
        let mut out = Vec::new();
        for (prefix, vs) in [
            ("actor", &self.actor_vs),
            ("critic", &self.critic_vs),
            ("target", &self.target_vs),
        ] {
            for (name, t) in named_trainables(vs) {
                out.push((format!("{prefix}.{name}"), t));
            }
        }
        out.extend(self.actor_opt.state_tensors("optim.actor"));
        out.extend(self.critic_opt.state_tensors("optim.critic"));
        out.push((
            "train.step".to_string(),
            Tensor::from_slice(&[self.step as i64]),
        ));
        out.extend(self.normalizer.tensors());
        out.extend(self.scaler.state_tensors());
        out
    }

    /// Writes the whole state as one safetensors file (loadable by PyTorch's `safetensors.torch`).
    pub fn save(&self, path: &FsPath) -> Result<()> {
        let tensors: Vec<(String, Tensor)> = self
            .state_tensors()
            .into_iter()
            .map(|(n, t)| (n, t.to_device(Device::Cpu).contiguous()))
            .collect();
        let tmp = path.with_extension("safetensors.tmp");
        Tensor::write_safetensors(&tensors, &tmp)?;
        std::fs::rename(&tmp, path).map_err(|source| LearnError::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Restores a state written by `save` into an agent built with the same config.
    pub fn load(&mut self, path: &FsPath) -> Result<()> {
        let err = |message: String| LearnError::Checkpoint {
            path: path.to_path_buf(),
            message,
        };
        let mut map: HashMap<String, Tensor> =
            Tensor::read_safetensors(path)?.into_iter().collect();
        for (prefix, vs) in [
            ("actor", &self.actor_vs),
            ("critic", &self.critic_vs),
            ("target", &self.target_vs),
        ] {
            for (name, mut t) in vs.variables() {
                let key = format!("{prefix}.{name}");
                let src = map
                    .remove(&key)
                    .ok_or_else(|| err(format!("missing tensor `{key}`")))?;
                if src.size() != t.size() {
                    return Err(err(format!(
                        "`{key}` has shape {:?}, the agent expects {:?}",
                        src.size(),
                        t.size()
                    )));
                }
                tch::no_grad(|| t.f_copy_(&src.to_device(self.device)))?;
            }
        }
        let device = self.device;
        let mut get = |k: &str| map.remove(k).map(|t| t.to_device(device));
        self.actor_opt
            .load_state("optim.actor", &mut get)
            .map_err(err)?;
        self.critic_opt
            .load_state("optim.critic", &mut get)
            .map_err(err)?;
        self.scaler.load_state(&mut get);
        let step = get("train.step").ok_or_else(|| err("missing `train.step`".into()))?;
        self.step = step.int64_value(&[0]) as u64;
        let (mean, std) = (get("norm.mean"), get("norm.std"));
        let (Some(mean), Some(std)) = (mean, std) else {
            return Err(err("missing `norm.mean` / `norm.std`".into()));
        };
        self.normalizer = ObsNormalizer::from_tensors(&mean, &std, self.device)?;
        Ok(())
    }
}
