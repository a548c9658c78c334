//! The trained CQL actor as an evaluation policy: observations in, one batched inference per
//! simulator step, actions out.

use eval::{ObservationPolicy, PolicyError};
use features::Observation;

pub struct CqlPolicy {
    pub agent: learn::Cql,
    pub name: String,
    /// Every inference runs on exactly this many rows (padded with copies of the first
    /// observation; their actions are dropped). A row's action then does not depend on which
    /// other episodes share its batch, so episodes evaluated in parts on other machines equal
    /// those of one run: matrix kernels may sum in another order for another row count.
    pub rows: usize,
}

impl CqlPolicy {
    pub fn new(agent: learn::Cql, name: &str, rows: usize) -> Self {
        Self {
            agent,
            name: name.to_string(),
            rows,
        }
    }
}

impl ObservationPolicy for CqlPolicy {
    fn act(&mut self, obs: &[Observation]) -> Result<Vec<[f32; 2]>, PolicyError> {
        let mut refs: Vec<&Observation> = obs.iter().collect();
        if let Some(&first) = refs.first() {
            let rows = self.rows.max(refs.len());
            refs.resize(rows, first);
        }
        let tensors = self
            .agent
            .normalizer
            .obs_from_observations(&refs, self.agent.device)?;
        let actions = self
            .agent
            .act(&tensors)
            .to_device(tch::Device::Cpu)
            .contiguous();
        let flat = Vec::<f32>::try_from(actions.flatten(0, -1))?;
        Ok(flat
            .chunks_exact(2)
            .take(obs.len())
            .map(|c| [c[0], c[1]])
            .collect())
    }
    fn name(&self) -> &str {
        &self.name
    }
}
