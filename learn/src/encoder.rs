//! The StateEncoder (method.md §8): per-key embeddings, a goal-conditioned query attending
//! over agent and lane tokens, and the 4·D concatenation.

use tch::nn::Path;
use tch::{Kind, Tensor};

use crate::batch::Obs;
use crate::config::{NetConfig, ObsShape};
use crate::layers::{LayerNorm, Linear};

/// Multi-head attention of one query vector over a padded token set.
#[derive(Debug)]
pub struct CrossAttention {
    q: Linear,
    k: Linear,
    v: Linear,
    out: Linear,
    heads: i64,
}

impl CrossAttention {
    /// Query, key, value and output projections of width `dim` under `p`, split over `heads`
    /// heads (`heads` must divide `dim`).
    pub fn new(p: Path<'_>, dim: i64, heads: i64) -> Self {
        Self {
            q: Linear::new(&p / "q", dim, dim),
            k: Linear::new(&p / "k", dim, dim),
            v: Linear::new(&p / "v", dim, dim),
            out: Linear::new(&p / "out", dim, dim),
            heads,
        }
    }

    /// `query` [B, D], `tokens` [B, N, D], `mask` [B, N] (1 = valid) → [B, D].
    ///
    /// With one query per row, the key and value projections move to the query side, so no
    /// token is projected: for head h, q_h·(W_k,h x_j + b_k,h) = (W_k,hᵀ q_h)·x_j + q_h·b_k,h,
    /// whose last term is the same for every key and cancels in the softmax; and
    /// Σ_j a_hj (W_v,h x_j + b_v,h) = W_v,h (Σ_j a_hj x_j) + b_v,h because the weights sum to one.
    /// The same function as projecting every token (the tests check it against that form),
    /// with ~5× fewer multiply-adds at D = 64 and 80 tokens.
    pub fn forward(&self, query: &Tensor, tokens: &Tensor, mask: &Tensor) -> Tensor {
        let size = tokens.size();
        let (b, n, d) = (size[0], size[1], size[2]);
        let dh = d / self.heads;
        let q = self.q.forward(query).view([b, self.heads, dh]);
        let w_k = self.k.weight.view([self.heads, dh, d]);
        let w_v = self.v.weight.view([self.heads, dh, d]);
        let q_tokens = Tensor::einsum("bhe,hed->bhd", &[&q, &w_k], None::<&[i64]>);
        // The key-bias term changes no softmax weight, but keeping it gives b_k its (zero in exact
        // arithmetic) gradient as in the textbook form, so every parameter has a gradient.
        let key_bias = (&q * self.k.bias.view([1, self.heads, dh])).sum_dim_intlist(
            [-1i64].as_slice(),
            true,
            None::<Kind>,
        );
        let logits =
            (q_tokens.bmm(&tokens.transpose(1, 2)) + key_bias) * (1.0 / (dh as f64).sqrt());
        // A row with no valid key would make the softmax NaN: such a row attends to every
        // key instead, and the encoder zeroes its output afterwards.
        let valid = mask.gt(0.0);
        let any_valid = valid.any_dim(1, true);
        let ignored = valid
            .logical_or(&any_valid.logical_not())
            .logical_not()
            .view([b, 1, n]);
        let weights = logits
            .masked_fill(&ignored, f64::NEG_INFINITY)
            .softmax(-1, None::<Kind>);
        let summaries = weights.to_kind(tokens.kind()).bmm(tokens);
        let ctx = Tensor::einsum("bhd,hed->bhe", &[&summaries, &w_v], None::<&[i64]>)
            .reshape([b, d])
            + &self.v.bias;
        self.out.forward(&ctx)
    }
}

/// Encodes an observation into a [B, 4·D] vector.
#[derive(Debug)]
pub struct StateEncoder {
    ego: Linear,
    agent: Linear,
    lane: Linear,
    traffic_light: Linear,
    goal: Linear,
    attention: CrossAttention,
    norm: LayerNorm,
    dim: i64,
}

impl StateEncoder {
    /// The per-key embeddings of width `net.embed_dim` for `shape`'s keys, the cross-attention
    /// with `net.heads` heads and its LayerNorm, under `p`.
    pub fn new(p: Path<'_>, shape: &ObsShape, net: &NetConfig) -> Self {
        let d = net.embed_dim;
        Self {
            ego: Linear::new(&p / "ego", shape.ego_dim(), d),
            agent: Linear::new(&p / "agent", shape.agent_dim, d),
            lane: Linear::new(&p / "lane", shape.lane_dim, d),
            traffic_light: Linear::new(&p / "traffic_light", shape.tl_dim(), d),
            goal: Linear::new(&p / "goal", shape.goal_dim(), d),
            attention: CrossAttention::new(&p / "attention", d, net.heads),
            norm: LayerNorm::new(&p / "norm", d),
            dim: d,
        }
    }

    /// Width of the encoding, 4·D.
    pub fn output_dim(&self) -> i64 {
        4 * self.dim
    }

    /// Encodes `obs` into [B, 4·D]: concat(ego embedding, attended agent and lane context, mean
    /// valid goal embedding, traffic-light embedding); the context is zero where no token is valid.
    pub fn forward(&self, obs: &Obs) -> Tensor {
        let ego = self.ego.forward(&obs.ego).relu();
        let agents = self.agent.forward(&obs.agents).relu();
        let lanes = self.lane.forward(&obs.map).relu();
        let tl = self.traffic_light.forward(&obs.traffic_lights).relu();
        let goals = self.goal.forward(&obs.goal).relu();
        let gm = obs.goal_mask.unsqueeze(-1);
        // Mean of the valid goal embeddings; zero when none is valid.
        let goal_summary = (&goals * &gm).sum_dim_intlist([1i64].as_slice(), false, Kind::Float)
            / gm.sum_dim_intlist([1i64].as_slice(), false, Kind::Float)
                .clamp_min(1.0);
        let query = &ego + &goal_summary;
        let tokens = Tensor::cat(&[agents, lanes], 1);
        let mask = Tensor::cat(&[&obs.agents_mask, &obs.map_mask], 1);
        let any_valid = mask
            .amax([1i64].as_slice(), true)
            .gt(0.0)
            .to_kind(Kind::Float);
        let attended = self
            .norm
            .forward(&self.attention.forward(&query, &tokens, &mask))
            * any_valid;
        Tensor::cat(&[ego, attended, goal_summary, tl], 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tch::nn::VarStore;
    use tch::Device;

    fn attention() -> (VarStore, CrossAttention) {
        tch::manual_seed(3);
        let vs = VarStore::new(Device::Cpu);
        let att = CrossAttention::new(vs.root() / "att", 8, 2);
        (vs, att)
    }

    /// Softmax attention written out for one row and one head at a time, with plain loops
    /// over keys: the fused kernel must agree with it on valid keys only.
    #[test]
    fn attention_matches_an_explicit_softmax_over_valid_keys() {
        let (_vs, att) = attention();
        let opts = (Kind::Float, Device::Cpu);
        let query = Tensor::randn([3, 8], opts);
        let tokens = Tensor::randn([3, 5, 8], opts);
        let mask =
            Tensor::from_slice(&[1f32, 0., 1., 1., 0., 1., 1., 1., 1., 1., 0., 0., 0., 1., 0.])
                .view([3, 5]);
        let got = tch::no_grad(|| att.forward(&query, &tokens, &mask));
        let q = att.q.forward(&query);
        let k = att.k.forward(&tokens);
        let v = att.v.forward(&tokens);
        let mut ctx = vec![0f32; 3 * 8];
        for b in 0..3i64 {
            for h in 0..2i64 {
                let cols = h * 4..h * 4 + 4;
                let dot = |j: i64| -> f64 {
                    cols.clone()
                        .map(|c| q.double_value(&[b, c]) * k.double_value(&[b, j, c]))
                        .sum::<f64>()
                        / 2.0
                };
                let valid: Vec<i64> = (0..5)
                    .filter(|&j| mask.double_value(&[b, j]) > 0.0)
                    .collect();
                let logits: Vec<f64> = valid.iter().map(|&j| dot(j)).collect();
                let top = logits.iter().cloned().fold(f64::MIN, f64::max);
                let z: f64 = logits.iter().map(|l| (l - top).exp()).sum();
                for c in cols.clone() {
                    let mut acc = 0.0;
                    for (&j, l) in valid.iter().zip(&logits) {
                        acc += (l - top).exp() / z * v.double_value(&[b, j, c]);
                    }
                    ctx[(b * 8 + c) as usize] = acc as f32;
                }
            }
        }
        let want = tch::no_grad(|| att.out.forward(&Tensor::from_slice(&ctx).view([3, 8])));
        let diff = (&got - &want).abs().max().double_value(&[]);
        assert!(diff < 1e-5, "max difference {diff}");
    }

    #[test]
    fn a_fully_padded_row_gives_a_finite_zero_attention_and_finite_gradients() {
        let vs = VarStore::new(Device::Cpu);
        let shape = ObsShape::default();
        let net = NetConfig {
            embed_dim: 8,
            heads: 2,
            hidden: vec![16],
            share_encoder: false,
        };
        let encoder = StateEncoder::new(vs.root() / "enc", &shape, &net);
        let batch = crate::Batch::random(4, &shape, Device::Cpu);
        // Row 1 has no valid agent and no valid lane; row 3 has no valid goal either.
        for row in [1i64, 3] {
            let _ = batch.obs.agents_mask.get(row).fill_(0.0);
            let _ = batch.obs.map_mask.get(row).fill_(0.0);
        }
        let _ = batch.obs.goal_mask.get(3).fill_(0.0);
        let out = encoder.forward(&batch.obs);
        assert_eq!(out.size(), vec![4, 32]);
        assert!(bool::try_from(out.isfinite().all()).unwrap());
        for row in [1i64, 3] {
            let attended = out.get(row).narrow(0, 8, 8);
            assert_eq!(attended.abs().max().double_value(&[]), 0.0, "row {row}");
        }
        out.square().sum(Kind::Float).backward();
        for (name, p) in vs.variables() {
            let g = p.grad();
            assert!(
                bool::try_from(g.isfinite().all()).unwrap(),
                "gradient of {name}"
            );
        }
    }
}
