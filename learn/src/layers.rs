//! The few layers the networks are made of, with PyTorch's parameter names and default
//! initialisation, so weights move between tch and PyTorch by name.

use tch::nn::{Init, Path};
use tch::Tensor;

/// `y = x Wᵀ + b`, weight [out, in] initialised U(±1/√in) like `torch.nn.Linear`.
#[derive(Debug)]
pub struct Linear {
    /// `[out, in]`.
    pub weight: Tensor,
    /// `[out]`.
    pub bias: Tensor,
}

impl Linear {
    /// Registers `weight` and `bias` under `p`, mapping `input` features to `output`.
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
    /// `x Wᵀ + b` over the last dimension of `x`.
    pub fn forward(&self, x: &Tensor) -> Tensor {
        x.linear(&self.weight, Some(&self.bias))
    }
}

/// Layer normalisation over the last dimension (weight 1, bias 0, eps 1e-5).
#[derive(Debug)]
pub struct LayerNorm {
    /// `[dim]` scale, initialised to 1.
    pub weight: Tensor,
    /// `[dim]` shift, initialised to 0.
    pub bias: Tensor,
    dim: i64,
}

/// ε added to the variance (PyTorch's default).
pub const LAYER_NORM_EPS: f64 = 1e-5;

impl LayerNorm {
    /// Registers `weight` and `bias` of width `dim` under `p`.
    pub fn new(p: Path<'_>, dim: i64) -> Self {
        Self {
            weight: p.var("weight", &[dim], Init::Const(1.0)),
            bias: p.var("bias", &[dim], Init::Const(0.0)),
            dim,
        }
    }
    /// Normalises `x` over its last dimension, which must be `dim` wide.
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
    /// Maps `input` features through the `hidden` widths (`fc{i}`, plus `ln{i}` when `layer_norm`)
    /// to `output` (`out`). `hidden` must be non-empty: the forward passes panic otherwise.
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
    /// [..., input] → [..., output].
    pub fn forward(&self, x: &Tensor) -> Tensor {
        let (first, _) = &self.layers[0];
        self.forward_from_first(first.forward(x))
    }

    /// The MLP of `concat(shared[b], item[b, k])` for K items per row, [B, D] and [B, K, E]
    /// → [B, K, out], without materialising the K copies of `shared`: the first layer's
    /// weight is split by input columns, so its `shared` part is one product per row.
    /// Equal to `forward` on the concatenation up to float rounding.
    pub fn forward_shared_first(&self, shared: &Tensor, item: &Tensor) -> Tensor {
        let (first, _) = &self.layers[0];
        let d = shared.size()[1];
        let e = item.size()[2];
        let w_shared = first.weight.narrow(1, 0, d);
        let w_item = first.weight.narrow(1, d, e);
        let per_row = shared.linear(&w_shared, Some(&first.bias)).unsqueeze(1);
        self.forward_from_first(item.linear(&w_item, None::<Tensor>) + per_row)
    }

    /// The rest of the MLP from the first layer's pre-activation.
    fn forward_from_first(&self, pre: Tensor) -> Tensor {
        let mut h = pre;
        for (i, (lin, ln)) in self.layers.iter().enumerate() {
            if i > 0 {
                h = lin.forward(&h);
            }
            if let Some(ln) = ln {
                h = ln.forward(&h);
            }
            h = h.relu();
        }
        self.out.forward(&h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tch::nn::VarStore;
    use tch::{Device, Kind};

    #[test]
    fn shared_first_layer_equals_the_mlp_of_the_concatenation() {
        tch::manual_seed(5);
        let vs = VarStore::new(Device::Cpu);
        let mlp = Mlp::new(vs.root() / "m", 6 + 2, &[16, 8], 1, false);
        let opts = (Kind::Float, Device::Cpu);
        let shared = Tensor::randn([4, 6], opts);
        let items = Tensor::randn([4, 3, 2], opts);
        let concat = Tensor::cat(
            &[
                shared.unsqueeze(1).expand([4, 3, 6], false),
                items.shallow_clone(),
            ],
            -1,
        );
        let want = mlp.forward(&concat);
        let got = mlp.forward_shared_first(&shared, &items);
        assert_eq!(got.size(), vec![4, 3, 1]);
        let diff = (&got - &want).abs().max().double_value(&[]);
        assert!(diff < 1e-5, "max difference {diff}");
        // And the gradients of the first layer's weight agree.
        let grad_of = |y: Tensor| {
            let w = &mlp.layers[0].0.weight;
            let mut g = w.grad();
            if g.defined() {
                let _ = g.zero_();
            }
            y.sum(Kind::Float).backward();
            w.grad().copy()
        };
        let g_want = grad_of(mlp.forward(&concat));
        let g_got = grad_of(mlp.forward_shared_first(&shared, &items));
        assert!((&g_got - &g_want).abs().max().double_value(&[]) < 1e-5);
    }
}
