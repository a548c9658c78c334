//! The trained CQL actor as an evaluation policy: observations in, one batched inference per
//! simulator step, actions out. It owns the agent (evaluation) or borrows it (closed-loop
//! validation during training).

use std::borrow::Borrow;

use eval::{ObservationPolicy, PolicyError};
use features::Observation;

pub struct CqlPolicy<A = learn::Cql> {
    pub agent: A,
    pub name: String,
}

impl<A: Borrow<learn::Cql>> CqlPolicy<A> {
    pub fn new(agent: A, name: &str) -> Self {
        Self {
            agent,
            name: name.to_string(),
        }
    }
}

impl<A: Borrow<learn::Cql>> ObservationPolicy for CqlPolicy<A> {
    fn act(&mut self, obs: &[&Observation]) -> Result<Vec<[f32; 2]>, PolicyError> {
        let agent = self.agent.borrow();
        let tensors = agent.normalizer.obs_from_observations(obs, agent.device)?;
        let actions = agent.act(&tensors).to_device(tch::Device::Cpu).contiguous();
        let flat = Vec::<f32>::try_from(actions.flatten(0, -1))?;
        Ok(flat.chunks_exact(2).map(|c| [c[0], c[1]]).collect())
    }
    fn name(&self) -> &str {
        &self.name
    }
}
