//! The deterministic tanh actor and the double critic on one shared encoder (method.md §8).

use tch::nn::Path;
use tch::{Device, Kind, Tensor};

use crate::batch::Obs;
use crate::config::{NetConfig, ObsShape, ACTION_HALF_WIDTH};
use crate::encoder::StateEncoder;
use crate::layers::Mlp;

/// [2] tensor of the action box half-widths on `device`.
pub fn half_width(device: Device) -> Tensor {
    Tensor::from_slice(&ACTION_HALF_WIDTH.map(|v| v as f32)).to_device(device)
}

/// Actor: its own encoder (unless shared), MLP with LayerNorm and ReLU, tanh scaled to the box.
#[derive(Debug)]
pub struct Actor {
    /// The actor's own encoder; `None` when it uses the critic's (`share_encoder`).
    pub encoder: Option<StateEncoder>,
    head: Mlp,
    half: Tensor,
}

impl Actor {
    /// `own_encoder = false` builds the head only; it then needs an encoding from outside.
    pub fn new(p: Path<'_>, shape: &ObsShape, net: &NetConfig, own_encoder: bool) -> Self {
        let encoder = own_encoder.then(|| StateEncoder::new(&p / "encoder", shape, net));
        let enc_dim = 4 * net.embed_dim;
        let half = half_width(p.device());
        Self {
            encoder,
            head: Mlp::new(&p / "head", enc_dim, &net.hidden, 2, true),
            half,
        }
    }
    /// Action from an encoding [B, 4D] → [B, 2] in physical units.
    pub fn act_encoded(&self, encoding: &Tensor) -> Tensor {
        // Float32 out of the head whatever autocast computed it in.
        self.head.forward(encoding).to_kind(Kind::Float).tanh() * &self.half
    }
    /// Action from an observation; a shared-encoder actor uses the critic's encoder, detached.
    pub fn act(&self, obs: &Obs, critic_encoder: &StateEncoder) -> Tensor {
        let encoding = match &self.encoder {
            Some(own) => own.forward(obs),
            None => critic_encoder.forward(obs).detach(),
        };
        self.act_encoded(&encoding)
    }
}

/// Double critic: one encoder, two Q heads on concat(encoding, action / half-width).
#[derive(Debug)]
pub struct Critic {
    /// The encoder both Q heads read.
    pub encoder: StateEncoder,
    q1: Mlp,
    q2: Mlp,
    half: Tensor,
}

impl Critic {
    /// An encoder and two Q heads (ReLU MLPs of `net.hidden` from 4·D + 2 inputs to one) under `p`.
    pub fn new(p: Path<'_>, shape: &ObsShape, net: &NetConfig) -> Self {
        let enc_dim = 4 * net.embed_dim;
        Self {
            encoder: StateEncoder::new(&p / "encoder", shape, net),
            q1: Mlp::new(&p / "q1", enc_dim + 2, &net.hidden, 1, false),
            q2: Mlp::new(&p / "q2", enc_dim + 2, &net.hidden, 1, false),
            half: half_width(p.device()),
        }
    }
    /// Both Q values for encodings [B, 4D] and one action each [B, 2] → ([B], [B]).
    pub fn q(&self, encoding: &Tensor, action: &Tensor) -> (Tensor, Tensor) {
        let (q1, q2) = self.q_many(encoding, &action.unsqueeze(1));
        (q1.squeeze_dim(1), q2.squeeze_dim(1))
    }

    /// Both Q values of K actions per state, encodings [B, 4D] and actions [B, K, 2] →
    /// ([B, K], [B, K]); each encoding enters the first layer once, not K times.
    pub fn q_many(&self, encoding: &Tensor, actions: &Tensor) -> (Tensor, Tensor) {
        let scaled = actions / &self.half;
        (
            self.q1
                .forward_shared_first(encoding, &scaled)
                .squeeze_dim(-1)
                .to_kind(Kind::Float),
            self.q2
                .forward_shared_first(encoding, &scaled)
                .squeeze_dim(-1)
                .to_kind(Kind::Float),
        )
    }
}
