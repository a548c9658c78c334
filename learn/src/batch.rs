//! Batches as tensors: the learner's view of what the featurizer's samplers assemble.

use tch::{Device, Kind, Tensor};

use crate::config::ObsShape;
use crate::error::{LearnError, Result};

/// Observations of B states, already normalised; masks are 1.0 for valid entries.
#[derive(Debug)]
pub struct Obs {
    /// [B, 1]
    pub ego: Tensor,
    /// [B, NA, 10] and [B, NA]
    pub agents: Tensor,
    /// [B, NA], 1.0 where the slot holds an agent.
    pub agents_mask: Tensor,
    /// [B, NL, 20] and [B, NL]
    pub map: Tensor,
    /// [B, NL], 1.0 where the slot holds a lane.
    pub map_mask: Tensor,
    /// [B, 2]
    pub traffic_lights: Tensor,
    /// [B, NG, 2] and [B, NG]
    pub goal: Tensor,
    /// [B, NG], 1.0 where the goal point is logged.
    pub goal_mask: Tensor,
}

/// Host-side observation arrays, row-major, one state after another.
#[derive(Debug, Clone, Copy)]
pub struct ObsSlices<'a> {
    /// B × 1 values: the SDC speed.
    pub ego: &'a [f32],
    /// B × NA × `agent_dim` values: the agent tokens.
    pub agents: &'a [f32],
    /// B × NA values, 1.0 for valid agent tokens.
    pub agents_mask: &'a [f32],
    /// B × NL × `lane_dim` values: the lane tokens.
    pub map: &'a [f32],
    /// B × NL values, 1.0 for valid lane tokens.
    pub map_mask: &'a [f32],
    /// B × 2 values: is_red and the ego-frame x of the stop point.
    pub traffic_lights: &'a [f32],
    /// B × NG × 2 values: goal points (x, y) in the SDC frame.
    pub goal: &'a [f32],
    /// B × NG values, 1.0 for valid goal points.
    pub goal_mask: &'a [f32],
}

fn tensor(field: &'static str, data: &[f32], dims: &[i64], device: Device) -> Result<Tensor> {
    let expected: i64 = dims.iter().product();
    if data.len() as i64 != expected {
        return Err(LearnError::BatchShape {
            field,
            expected: expected as usize,
            got: data.len(),
        });
    }
    Ok(Tensor::from_slice(data).reshape(dims).to_device(device))
}

impl Obs {
    /// Copies host arrays of `b` states into tensors on `device`, checking every length.
    pub fn from_slices(
        s: &ObsSlices<'_>,
        b: i64,
        shape: &ObsShape,
        device: Device,
    ) -> Result<Self> {
        Ok(Self {
            ego: tensor("ego", s.ego, &[b, shape.ego_dim()], device)?,
            agents: tensor(
                "agents",
                s.agents,
                &[b, shape.num_agents, shape.agent_dim],
                device,
            )?,
            agents_mask: tensor("agents_mask", s.agents_mask, &[b, shape.num_agents], device)?,
            map: tensor("map", s.map, &[b, shape.num_lanes, shape.lane_dim], device)?,
            map_mask: tensor("map_mask", s.map_mask, &[b, shape.num_lanes], device)?,
            traffic_lights: tensor(
                "traffic_lights",
                s.traffic_lights,
                &[b, shape.tl_dim()],
                device,
            )?,
            goal: tensor(
                "goal",
                s.goal,
                &[b, shape.num_goals, shape.goal_dim()],
                device,
            )?,
            goal_mask: tensor("goal_mask", s.goal_mask, &[b, shape.num_goals], device)?,
        })
    }
    /// Number of states B (the leading dimension of `ego`).
    pub fn batch_size(&self) -> i64 {
        self.ego.size()[0]
    }
    /// Every field in a fixed order, for saving and comparing.
    pub fn named(&self) -> [(&'static str, &Tensor); 8] {
        [
            ("ego", &self.ego),
            ("agents", &self.agents),
            ("agents_mask", &self.agents_mask),
            ("map", &self.map),
            ("map_mask", &self.map_mask),
            ("traffic_lights", &self.traffic_lights),
            ("goal", &self.goal),
            ("goal_mask", &self.goal_mask),
        ]
    }
    /// Rebuilds from `named()` order (e.g. after reading a safetensors file).
    pub fn from_named(mut get: impl FnMut(&str) -> Result<Tensor>) -> Result<Self> {
        Ok(Self {
            ego: get("ego")?,
            agents: get("agents")?,
            agents_mask: get("agents_mask")?,
            map: get("map")?,
            map_mask: get("map_mask")?,
            traffic_lights: get("traffic_lights")?,
            goal: get("goal")?,
            goal_mask: get("goal_mask")?,
        })
    }
    /// Random observations with random masks (tests and benchmarks).
    pub fn random(b: i64, shape: &ObsShape, device: Device) -> Self {
        let opts = (Kind::Float, device);
        let mask = |n: i64| Tensor::rand([b, n], opts).gt(0.3).to_kind(Kind::Float);
        Self {
            ego: Tensor::randn([b, 1], opts),
            agents: Tensor::randn([b, shape.num_agents, shape.agent_dim], opts),
            agents_mask: mask(shape.num_agents),
            map: Tensor::randn([b, shape.num_lanes, shape.lane_dim], opts),
            map_mask: mask(shape.num_lanes),
            traffic_lights: Tensor::randn([b, 2], opts),
            goal: Tensor::randn([b, shape.num_goals, 2], opts),
            goal_mask: mask(shape.num_goals),
        }
    }
}

/// One training batch of transitions (s, a, r, s', done).
#[derive(Debug)]
pub struct Batch {
    /// Normalised observations of the states s.
    pub obs: Obs,
    /// [B, 2] expert (dataset) actions in physical units.
    pub action: Tensor,
    /// [B]
    pub reward: Tensor,
    /// Normalised observations of the successor states s'.
    pub next_obs: Obs,
    /// [B], 1.0 on the last transition of a scenario.
    pub done: Tensor,
}

impl Batch {
    /// Random transitions (tests and benchmarks): actions uniform in the box.
    pub fn random(b: i64, shape: &ObsShape, device: Device) -> Self {
        let opts = (Kind::Float, device);
        let half = Tensor::from_slice(&crate::config::ACTION_HALF_WIDTH.map(|v| v as f32))
            .to_device(device);
        Self {
            obs: Obs::random(b, shape, device),
            action: (Tensor::rand([b, 2], opts) * 2.0 - 1.0) * half,
            reward: Tensor::randn([b], opts),
            next_obs: Obs::random(b, shape, device),
            done: Tensor::rand([b], opts).gt(0.9).to_kind(Kind::Float),
        }
    }
}
