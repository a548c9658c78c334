//! The few layers the networks are made of, with PyTorch's parameter names and default
//! initialisation, so weights move between tch and PyTorch by name.

use tch::nn::{Init, Path};
use tch::Tensor;

/// `y = x Wᵀ + b`, weight [out, in] initialised U(±1/√in) like `torch.nn.Linear`.
#[derive(Debug)]
pub struct Linear {
    pub weight: Tensor,
    pub bias: Tensor,
}

impl Linear {
    pub fn new(p: Path<'_>, input: i64, output: i64) -> Self {
        let bound = 1.0 / (input as f64).sqrt();
        let init = Init::Uniform {
            lo: -bound,
            up: bound,
        };
        Self {
            weight: p.var("weight", &[output, input], init),
            bias: p.var("bias", &[output], init),
        }
    }
    pub fn forward(&self, x: &Tensor) -> Tensor {
        x.linear(&self.weight, Some(&self.bias))
    }
}

/// Layer normalisation over the last dimension (weight 1, bias 0, eps 1e-5).
#[derive(Debug)]
pub struct LayerNorm {
    pub weight: Tensor,
    pub bias: Tensor,
    dim: i64,
}

pub const LAYER_NORM_EPS: f64 = 1e-5;

impl LayerNorm {
    pub fn new(p: Path<'_>, dim: i64) -> Self {
        Self {
            weight: p.var("weight", &[dim], Init::Const(1.0)),
            bias: p.var("bias", &[dim], Init::Const(0.0)),
            dim,
        }
    }
    pub fn forward(&self, x: &Tensor) -> Tensor {
        x.layer_norm(
            [self.dim],
            Some(&self.weight),
            Some(&self.bias),
            LAYER_NORM_EPS,
            false,
        )
    }
}

/// Hidden layers `Linear → [LayerNorm] → ReLU` then a final `Linear`.
#[derive(Debug)]
pub struct Mlp {
    layers: Vec<(Linear, Option<LayerNorm>)>,
    out: Linear,
}

impl Mlp {
    pub fn new(p: Path<'_>, input: i64, hidden: &[i64], output: i64, layer_norm: bool) -> Self {
        let mut layers = Vec::with_capacity(hidden.len());
        let mut width = input;
        for (i, &h) in hidden.iter().enumerate() {
            let lin = Linear::new(&p / format!("fc{i}"), width, h);
            let ln = layer_norm.then(|| LayerNorm::new(&p / format!("ln{i}"), h));
            layers.push((lin, ln));
            width = h;
        }
        Self {
            layers,
            out: Linear::new(&p / "out", width, output),
        }
    }
    pub fn forward(&self, x: &Tensor) -> Tensor {
        let mut h = x.shallow_clone();
        for (lin, ln) in &self.layers {
            h = lin.forward(&h);
            if let Some(ln) = ln {
                h = ln.forward(&h);
            }
            h = h.relu();
        }
        self.out.forward(&h)
    }
}
