//! Mixed precision on CUDA: float16 autocast for the forward passes and a dynamic loss
//! scale so that small float16 gradients do not flush to zero (the recipe of PyTorch's
//! `GradScaler`). On the CPU the scaler is inert and the update runs in float32.
//!
//! The scale is a power of two, so scaling a loss and unscaling its gradients is exact in
//! float32: an update with the scaler active equals one without it unless a gradient
//! overflows, in which case the optimizer step is skipped and the scale halves.

use tch::{Kind, Tensor};

/// The dynamic loss scale and its bookkeeping (checkpointed with the agent).
#[derive(Debug, Clone, PartialEq)]
pub struct LossScaler {
    /// Whether losses are scaled at all (false on the CPU).
    pub active: bool,
    /// Factor losses are multiplied by before `backward`: a power of two, 1 when inactive.
    pub scale: f64,
    /// Consecutive steps without an overflow since the scale last changed.
    pub good_steps: i64,
    /// Clean steps after which the scale doubles (2,000).
    pub growth_interval: i64,
}

/// PyTorch's GradScaler defaults: initial scale 2^16, ×2 after 2,000 clean steps, ×½ on overflow.
const INITIAL_SCALE: f64 = 65_536.0;
const GROWTH_INTERVAL: i64 = 2_000;

impl LossScaler {
    /// A scaler at PyTorch's initial scale 2^16 when `active`; an inert one (scale 1) otherwise.
    pub fn new(active: bool) -> Self {
        Self {
            active,
            scale: if active { INITIAL_SCALE } else { 1.0 },
            good_steps: 0,
            growth_interval: GROWTH_INTERVAL,
        }
    }

    /// The loss to call `backward` on.
    pub fn scale_loss(&self, loss: &Tensor) -> Tensor {
        if self.active {
            loss * self.scale
        } else {
            loss.shallow_clone()
        }
    }

    /// Divides the gradients by the scale in place; returns true when any is not finite
    /// (the caller then skips its optimizer step).
    pub fn unscale(&self, grads: &[Tensor]) -> bool {
        if !self.active {
            return false;
        }
        let inv = 1.0 / self.scale;
        tch::no_grad(|| {
            let mut found = Vec::with_capacity(grads.len());
            for g in grads {
                let mut g = g.shallow_clone();
                g *= inv;
                found.push(g.isfinite().logical_not().any().to_kind(Kind::Int64));
            }
            found.iter().any(|f| f.int64_value(&[]) != 0)
        })
    }

    /// Adjusts the scale once per update after all of its optimizer steps.
    pub fn update(&mut self, overflowed: bool) {
        if !self.active {
            return;
        }
        if overflowed {
            self.scale *= 0.5;
            self.good_steps = 0;
        } else {
            self.good_steps += 1;
            if self.good_steps >= self.growth_interval {
                self.scale *= 2.0;
                self.good_steps = 0;
            }
        }
    }

    /// Checkpoint tensors: `amp.scale`, `amp.good_steps`.
    pub fn state_tensors(&self) -> Vec<(String, Tensor)> {
        vec![
            ("amp.scale".into(), Tensor::from_slice(&[self.scale])),
            (
                "amp.good_steps".into(),
                Tensor::from_slice(&[self.good_steps]),
            ),
        ]
    }

    /// Restores from `state_tensors`; a checkpoint without them (written before mixed
    /// precision existed, or on a CPU run) keeps the fresh scale.
    pub fn load_state(&mut self, mut get: impl FnMut(&str) -> Option<Tensor>) {
        if let Some(s) = get("amp.scale") {
            if self.active {
                self.scale = s.double_value(&[0]);
            }
        }
        if let Some(g) = get("amp.good_steps") {
            if self.active {
                self.good_steps = g.int64_value(&[0]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tch::Device;

    #[test]
    fn overflow_halves_the_scale_and_clean_steps_grow_it() {
        let mut s = LossScaler::new(true);
        s.growth_interval = 3;
        s.update(true);
        assert_eq!(s.scale, 32_768.0);
        for _ in 0..3 {
            s.update(false);
        }
        assert_eq!(s.scale, 65_536.0);
        assert_eq!(s.good_steps, 0);
    }

    #[test]
    fn unscale_divides_exactly_and_flags_non_finite_gradients() {
        let s = LossScaler::new(true);
        let g = Tensor::from_slice(&[65_536.0f32 * 0.3, -65_536.0 * 1e-7]).to_device(Device::Cpu);
        assert!(!s.unscale(&[g.shallow_clone()]));
        assert_eq!(Vec::<f32>::try_from(&g).unwrap(), vec![0.3f32, -1e-7]);
        let bad = Tensor::from_slice(&[1.0f32, f32::INFINITY]);
        assert!(s.unscale(&[g, bad]));
    }

    #[test]
    fn an_inactive_scaler_changes_nothing() {
        let mut s = LossScaler::new(false);
        let loss = Tensor::from_slice(&[2.5f32]);
        assert_eq!(s.scale_loss(&loss).double_value(&[0]), 2.5);
        assert!(!s.unscale(&[Tensor::from_slice(&[f32::NAN])]));
        s.update(true);
        assert_eq!(s.scale, 1.0);
    }
}
