//! The StateEncoder (method.md §8): per-key embeddings, a goal-conditioned query attending
//! over agent and lane tokens, and the 4·D concatenation.

use tch::nn::Path;
use tch::{Kind, Tensor};

use crate::batch::Obs;
use crate::config::{NetConfig, ObsShape};
use crate::layers::{LayerNorm, Linear};

/// Logit given to padded keys; finite so that a fully padded row stays finite (it is zeroed after).
const MASKED_LOGIT: f64 = -1e9;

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
    pub fn forward(&self, query: &Tensor, tokens: &Tensor, mask: &Tensor) -> Tensor {
        let size = tokens.size();
        let (b, n, d) = (size[0], size[1], size[2]);
        let dh = d / self.heads;
        let q = self.q.forward(query).view([b, self.heads, 1, dh]);
        let k = self
            .k
            .forward(tokens)
            .view([b, n, self.heads, dh])
            .transpose(1, 2);
        let v = self
            .v
            .forward(tokens)
            .view([b, n, self.heads, dh])
            .transpose(1, 2);
        let logits = q.matmul(&k.transpose(-2, -1)) / (dh as f64).sqrt();
        let padded = mask.eq(0.0).view([b, 1, 1, n]);
        let weights = logits
            .masked_fill(&padded, MASKED_LOGIT)
            .softmax(-1, Kind::Float);
        let ctx = weights.matmul(&v).view([b, d]);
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

    pub fn output_dim(&self) -> i64 {
        4 * self.dim
    }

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
