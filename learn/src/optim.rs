//! AdamW with its moments held as named tensors, so a checkpoint carries the optimizer
//! state and a resumed run continues exactly; and global gradient-norm clipping.
//! The update is PyTorch's `torch.optim.AdamW` (decoupled weight decay, bias correction).

use tch::Tensor;

/// One AdamW optimizer over a fixed list of named parameters.
#[derive(Debug)]
pub struct AdamW {
    pub lr: f64,
    pub weight_decay: f64,
    pub beta1: f64,
    pub beta2: f64,
    pub eps: f64,
    /// Number of steps taken.
    pub step: i64,
    params: Vec<(String, Tensor)>,
    exp_avg: Vec<Tensor>,
    exp_avg_sq: Vec<Tensor>,
}

impl AdamW {
    pub fn new(params: Vec<(String, Tensor)>, lr: f64, weight_decay: f64) -> Self {
        let exp_avg = params.iter().map(|(_, p)| p.zeros_like()).collect();
        let exp_avg_sq = params.iter().map(|(_, p)| p.zeros_like()).collect();
        Self {
            lr,
            weight_decay,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            step: 0,
            params,
            exp_avg,
            exp_avg_sq,
        }
    }

    pub fn zero_grad(&mut self) {
        for (_, p) in &mut self.params {
            let mut g = p.grad();
            if g.defined() {
                let _ = g.zero_();
            }
        }
    }

    /// The parameters' current gradients (those that have one).
    pub fn gradients(&self) -> Vec<Tensor> {
        self.params
            .iter()
            .map(|(_, p)| p.grad())
            .filter(|g| g.defined())
            .collect()
    }

    /// Scales gradients so their global L2 norm is at most `max_norm`; returns the norm before.
    pub fn clip_grad_norm(&mut self, max_norm: f64) -> f64 {
        let grads = self.gradients();
        if grads.is_empty() {
            return 0.0;
        }
        let norms: Vec<Tensor> = grads.iter().map(|g| g.norm().unsqueeze(0)).collect();
        let total = Tensor::cat(&norms, 0).norm().double_value(&[]);
        // torch.nn.utils.clip_grad_norm_: coefficient max / (norm + 1e-6), applied when below 1.
        let coef = max_norm / (total + 1e-6);
        if coef < 1.0 {
            tch::no_grad(|| {
                for mut g in grads {
                    g *= coef;
                }
            });
        }
        total
    }

    /// One AdamW step on the current gradients (parameters without a gradient are left alone).
    pub fn step(&mut self) {
        self.step += 1;
        let bc1 = 1.0 - self.beta1.powi(self.step as i32);
        let bc2 = 1.0 - self.beta2.powi(self.step as i32);
        let step_size = self.lr / bc1;
        let bc2_sqrt = bc2.sqrt();
        tch::no_grad(|| {
            for ((_, p), (m, v)) in self
                .params
                .iter_mut()
                .zip(self.exp_avg.iter_mut().zip(self.exp_avg_sq.iter_mut()))
            {
                let g = p.grad();
                if !g.defined() {
                    continue;
                }
                *p *= 1.0 - self.lr * self.weight_decay;
                *m *= self.beta1;
                *m += &g * (1.0 - self.beta1);
                *v *= self.beta2;
                *v += &g * &g * (1.0 - self.beta2);
                let denom = v.sqrt() / bc2_sqrt + self.eps;
                *p -= &*m / denom * step_size;
            }
        });
    }

    /// Moments by parameter name, for checkpoints: `<prefix>.<name>.exp_avg` / `.exp_avg_sq`.
    pub fn state_tensors(&self, prefix: &str) -> Vec<(String, Tensor)> {
        let mut out = Vec::with_capacity(2 * self.params.len() + 1);
        for ((name, _), (m, v)) in self
            .params
            .iter()
            .zip(self.exp_avg.iter().zip(&self.exp_avg_sq))
        {
            out.push((format!("{prefix}.{name}.exp_avg"), m.shallow_clone()));
            out.push((format!("{prefix}.{name}.exp_avg_sq"), v.shallow_clone()));
        }
        out.push((format!("{prefix}.step"), Tensor::from_slice(&[self.step])));
        out
    }

    /// Restores moments and the step counter written by `state_tensors`.
    pub fn load_state(
        &mut self,
        prefix: &str,
        mut get: impl FnMut(&str) -> Option<Tensor>,
    ) -> Result<(), String> {
        for ((name, _), (m, v)) in self
            .params
            .iter()
            .zip(self.exp_avg.iter_mut().zip(self.exp_avg_sq.iter_mut()))
        {
            for (suffix, slot) in [("exp_avg", &mut *m), ("exp_avg_sq", &mut *v)] {
                let key = format!("{prefix}.{name}.{suffix}");
                let t = get(&key).ok_or_else(|| format!("missing `{key}`"))?;
                tch::no_grad(|| slot.f_copy_(&t)).map_err(|e| format!("`{key}`: {e}"))?;
            }
        }
        let key = format!("{prefix}.step");
        let t = get(&key).ok_or_else(|| format!("missing `{key}`"))?;
        self.step = t.int64_value(&[0]);
        Ok(())
    }
}
