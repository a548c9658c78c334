//! The trained CQL actor as an evaluation policy: observations in, one batched inference per
//! simulator step, actions out.

use eval::{ObservationPolicy, PolicyError};
use features::Observation;

pub struct CqlPolicy {
    pub agent: learn::Cql,
    pub name: String,
}

impl CqlPolicy {
    pub fn new(agent: learn::Cql, name: &str) -> Self {
        Self {
            agent,
            name: name.to_string(),
        }
    }
}

impl ObservationPolicy for CqlPolicy {
    fn act(&mut self, obs: &[&Observation]) -> Result<Vec<[f32; 2]>, PolicyError> {
        let tensors = self
            .agent
            .normalizer
            .obs_from_observations(obs, self.agent.device)?;
        let actions = self
            .agent
            .act(&tensors)
            .to_device(tch::Device::Cpu)
            .contiguous();
        let flat = Vec::<f32>::try_from(actions.flatten(0, -1))?;
        Ok(flat.chunks_exact(2).map(|c| [c[0], c[1]]).collect())
    }
    fn name(&self) -> &str {
        &self.name
    }
}
