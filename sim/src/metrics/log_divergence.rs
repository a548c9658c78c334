//! `log_divergence` (Waymax `LogDivergenceMetric`): the L2 xy distance between the
//! simulated and the logged position at the current step; valid where both are valid.

use super::MetricResult;
use crate::state::Trajectory;

/// Log divergence of every object at step `t`.
pub fn log_divergence(sim: &Trajectory, log: &Trajectory, t: usize) -> MetricResult {
    let n = sim.num_objects;
    let mut out = MetricResult {
        value: Vec::with_capacity(n),
        valid: Vec::with_capacity(n),
    };
    for o in 0..n {
        let i = sim.idx(o, t);
        let j = log.idx(o, t);
        let dx = sim.x[i] - log.x[j];
        let dy = sim.y[i] - log.y[j];
        out.value.push((dx * dx + dy * dy).sqrt());
        out.valid.push(sim.valid[i] && log.valid[j]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_four_five() {
        let mut sim = Trajectory::filled_invalid(2, 1);
        let mut log = Trajectory::filled_invalid(2, 1);
        sim.x[0] = 3.0;
        sim.y[0] = 4.0;
        sim.valid[0] = true;
        log.x[0] = 0.0;
        log.y[0] = 0.0;
        log.valid[0] = true;
        let r = log_divergence(&sim, &log, 0);
        assert_eq!(r.value, vec![5.0, 0.0]);
        assert_eq!(r.valid, vec![true, false]);
    }
}
