//! AdamW over one flat parameter buffer, with its moments held as named tensors so a
//! checkpoint carries the optimizer state and a resumed run continues exactly; global
//! gradient-norm clipping; the flat buffer also serves the target network's Polyak average.
//! The update is PyTorch's `torch.optim.AdamW` (decoupled weight decay, bias correction).
//!
//! Every parameter is rebound as a view into one contiguous buffer (`FlatParams`), so a
//! step is a handful of whole-buffer operations instead of a dozen per tensor: on the CPU
//! that saves the per-operation overhead of ~100 small tensors, on CUDA ~2,000 kernel
//! launches per update.

use tch::Tensor;

/// Parameters rebound as views of one flat buffer, in a fixed (name-sorted) order.
#[derive(Debug)]
pub struct FlatParams {
    /// [total] — every parameter's data, one after another.
    pub flat: Tensor,
    params: Vec<(String, Tensor)>,
    /// (offset, length) of each parameter in `flat`.
    spans: Vec<(i64, i64)>,
}

impl FlatParams {
    /// Copies the parameters into one buffer and makes each of them a view of it (the
    /// tensors keep their identity, gradient requirement and names).
    pub fn bind(params: Vec<(String, Tensor)>) -> Self {
        let mut spans = Vec::with_capacity(params.len());
        let mut total = 0i64;
        for (_, p) in &params {
            let n = p.numel() as i64;
            spans.push((total, n));
            total += n;
        }
        let (kind, device) = params
            .first()
            .map(|(_, p)| (p.kind(), p.device()))
            .unwrap_or((tch::Kind::Float, tch::Device::Cpu));
        let flat = Tensor::zeros([total], (kind, device));
        tch::no_grad(|| {
            for ((_, p), &(off, n)) in params.iter().zip(&spans) {
                flat.narrow(0, off, n).copy_(&p.reshape([-1]));
                let mut rebound = p.shallow_clone();
                rebound.set_data(&flat.narrow(0, off, n).view(p.size().as_slice()));
            }
        });
        Self {
            flat,
            params,
            spans,
        }
    }

    /// A buffer of the same layout as `flat` with `of(param)` for each parameter.
    fn gather(&self, of: impl Fn(&Tensor) -> Tensor) -> Tensor {
        let parts: Vec<Tensor> = self
            .params
            .iter()
            .map(|(_, p)| of(p).reshape([-1]))
            .collect();
        Tensor::cat(&parts, 0)
    }

    /// Named views of `buffer` (laid out like `flat`) shaped as the parameters.
    fn views<'a>(&'a self, buffer: &'a Tensor) -> impl Iterator<Item = (&'a str, Tensor)> + 'a {
        self.params
            .iter()
            .zip(&self.spans)
            .map(move |((name, p), &(off, n))| {
                (
                    name.as_str(),
                    buffer.narrow(0, off, n).view(p.size().as_slice()),
                )
            })
    }
}

/// One AdamW optimizer over a fixed list of named parameters.
#[derive(Debug)]
pub struct AdamW {
    /// Learning rate.
    pub lr: f64,
    /// Decoupled weight decay: each step multiplies the parameters by 1 − lr·weight_decay.
    pub weight_decay: f64,
    /// Decay of the first-moment average (0.9).
    pub beta1: f64,
    /// Decay of the second-moment average (0.999).
    pub beta2: f64,
    /// Added to the bias-corrected √(second moment) in the denominator (1e-8).
    pub eps: f64,
    /// Number of steps taken.
    pub step: i64,
    params: FlatParams,
    exp_avg: Tensor,
    exp_avg_sq: Tensor,
}

impl AdamW {
    /// Binds `params` into one flat buffer ([`FlatParams::bind`]) with zero moments, β = (0.9,
    /// 0.999) and ε = 1e-8.
    pub fn new(params: Vec<(String, Tensor)>, lr: f64, weight_decay: f64) -> Self {
        let params = FlatParams::bind(params);
        Self {
            lr,
            weight_decay,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            step: 0,
            exp_avg: params.flat.zeros_like(),
            exp_avg_sq: params.flat.zeros_like(),
            params,
        }
    }

    /// The flat parameter buffer (for the Polyak average of a target network).
    pub fn flat_params(&self) -> &Tensor {
        &self.params.flat
    }

    /// Zeroes every parameter gradient that exists.
    pub fn zero_grad(&mut self) {
        for (_, p) in &self.params.params {
            let mut g = p.grad();
            if g.defined() {
                let _ = g.zero_();
            }
        }
    }

    /// The current gradients as one flat buffer laid out like the parameters. Every
    /// parameter of this learner's losses receives a gradient; one without a gradient
    /// counts as zero (PyTorch would leave it out of the step).
    pub fn gradient(&self) -> Tensor {
        tch::no_grad(|| {
            self.params.gather(|p| {
                let g = p.grad();
                if g.defined() {
                    g
                } else {
                    p.zeros_like()
                }
            })
        })
    }

    /// Scales `grad` in place so its L2 norm is at most `max_norm`; returns the norm before
    /// (torch.nn.utils.clip_grad_norm_: coefficient max / (norm + 1e-6), applied when below 1).
    pub fn clip(grad: &Tensor, max_norm: f64) -> f64 {
        let total = grad.norm().double_value(&[]);
        let coef = max_norm / (total + 1e-6);
        if coef < 1.0 {
            tch::no_grad(|| {
                let mut g = grad.shallow_clone();
                g *= coef;
            });
        }
        total
    }

    /// One AdamW step with the current gradients.
    pub fn step(&mut self) {
        let grad = self.gradient();
        self.step_with(&grad);
    }

    /// One AdamW step with a flat gradient from `gradient` (possibly clipped or unscaled).
    pub fn step_with(&mut self, grad: &Tensor) {
        self.step += 1;
        let bc1 = 1.0 - self.beta1.powi(self.step as i32);
        let bc2 = 1.0 - self.beta2.powi(self.step as i32);
        let step_size = self.lr / bc1;
        let bc2_sqrt = bc2.sqrt();
        tch::no_grad(|| {
            let p = &mut self.params.flat;
            *p *= 1.0 - self.lr * self.weight_decay;
            let _ = self.exp_avg.lerp_(grad, 1.0 - self.beta1);
            self.exp_avg_sq *= self.beta2;
            let _ = self.exp_avg_sq.addcmul_(&(grad * (1.0 - self.beta2)), grad);
            let mut denom = self.exp_avg_sq.sqrt();
            denom /= bc2_sqrt;
            denom += self.eps;
            let _ = p.addcdiv_(&(&self.exp_avg * -step_size), &denom);
        });
    }

    /// Moments by parameter name, for checkpoints: `<prefix>.<name>.exp_avg` / `.exp_avg_sq`.
    pub fn state_tensors(&self, prefix: &str) -> Vec<(String, Tensor)> {
        let mut out = Vec::with_capacity(2 * self.params.params.len() + 1);
        for ((name, m), (_, v)) in self
            .params
            .views(&self.exp_avg)
            .zip(self.params.views(&self.exp_avg_sq))
        {
            out.push((format!("{prefix}.{name}.exp_avg"), m));
            out.push((format!("{prefix}.{name}.exp_avg_sq"), v));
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
        for (buffer, suffix) in [(&self.exp_avg, "exp_avg"), (&self.exp_avg_sq, "exp_avg_sq")] {
            for (name, mut slot) in self.params.views(buffer) {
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

/// The target network's parameters as one flat buffer, averaged towards a source buffer
/// of the same layout: `target ← (1 − τ)·target + τ·source`.
#[derive(Debug)]
pub struct PolyakTarget {
    params: FlatParams,
}

impl PolyakTarget {
    /// Binds the target's parameters into one flat buffer; pass them in the source's order
    /// (name-sorted, as [`AdamW`] holds them).
    pub fn bind(params: Vec<(String, Tensor)>) -> Self {
        Self {
            params: FlatParams::bind(params),
        }
    }

    /// target ← (1 − τ)·target + τ·`source`, in place; `source` is laid out like the target's
    /// buffer.
    pub fn update(&mut self, source: &Tensor, tau: f64) {
        tch::no_grad(|| {
            let _ = self.params.flat.lerp_(source, tau);
        });
    }
}
