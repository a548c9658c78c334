//! The six reward components of a transition and their weighted sum (method §5).

use serde::{Deserialize, Serialize};

use crate::layout::{Observation, EGO, GOAL, NUM_GOALS, TRAFFIC_LIGHTS};

/// Number of reward components.
pub const NUM_REWARD_COMPONENTS: usize = 6;
/// Component names in storage order.
pub const REWARD_COMPONENT_NAMES: [&str; NUM_REWARD_COMPONENTS] = [
    "progress",
    "safety",
    "accel_comfort",
    "jerk_comfort",
    "lane_adherence",
    "red_light",
];

/// Reward weights and normalisers; defaults are the study's appendix values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardConfig {
    /// Weight of progress: speed toward the last valid goal / `progress_speed_mps` (default 1).
    pub w_progress: f64,
    /// Weight of Σ relu(1 − d/`safety_radius_m`)² over the other valid objects (default −1).
    pub w_safety: f64,
    /// Weight of (a/`accel_norm_mps2`)², a the clipped acceleration action (default −0.1).
    pub w_accel: f64,
    /// Weight of (j/`jerk_norm_mps3`)², j the logged jerk (default −0.2).
    pub w_jerk: f64,
    /// Weight of (ego-frame y of the first valid goal point / `lane_norm_m`)² (default −0.5).
    pub w_lane: f64,
    /// Weight of the red-light penalty, decaying with distance to the stop point (default −5).
    pub w_red_light: f64,
    /// Speed normaliser of progress (m/s).
    pub progress_speed_mps: f64,
    /// Distance at which the safety penalty vanishes (m).
    pub safety_radius_m: f64,
    /// Acceleration normaliser (m/s²).
    pub accel_norm_mps2: f64,
    /// Jerk normaliser (m/s³).
    pub jerk_norm_mps3: f64,
    /// Lateral offset normaliser (m).
    pub lane_norm_m: f64,
    /// Decay distance of the red-light penalty (m).
    pub red_light_decay_m: f64,
    /// The red-light penalty applies above this speed (m/s).
    pub red_light_min_speed_mps: f64,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self {
            w_progress: 1.0,
            w_safety: -1.0,
            w_accel: -0.1,
            w_jerk: -0.2,
            w_lane: -0.5,
            w_red_light: -5.0,
            progress_speed_mps: 20.0,
            safety_radius_m: 3.0,
            accel_norm_mps2: 8.0,
            jerk_norm_mps3: 10.0,
            lane_norm_m: 1.5,
            red_light_decay_m: 10.0,
            red_light_min_speed_mps: 1.0,
        }
    }
}

/// What a reward needs beyond the observation at t.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardInputs<'a> {
    /// The observation of s_t.
    pub obs: &'a Observation,
    /// The transition's (clipped) acceleration action (m/s²).
    pub accel: f64,
    /// Logged jerk j_t (m/s³), 0 when step t−1 is invalid.
    pub jerk: f64,
    /// Centre distances (m) from the SDC to every valid other object at t.
    pub agent_distances: &'a [f64],
}

/// Weighted components (already multiplied by their weights) in [`REWARD_COMPONENT_NAMES`] order.
pub fn reward_components(cfg: &RewardConfig, inp: &RewardInputs) -> [f64; NUM_REWARD_COMPONENTS] {
    let obs = inp.obs;
    let v = obs.key(EGO)[0] as f64;
    let goals: Vec<[f64; 2]> = (0..NUM_GOALS)
        .filter(|&k| obs.is_valid(GOAL, k))
        .map(|k| {
            let g = obs.row(GOAL, k);
            [g[0] as f64, g[1] as f64]
        })
        .collect();

    let progress = goals
        .last()
        .map_or(0.0, |g| v * g[1].atan2(g[0]).cos() / cfg.progress_speed_mps);
    let safety: f64 = inp
        .agent_distances
        .iter()
        .map(|d| (1.0 - d / cfg.safety_radius_m).max(0.0).powi(2))
        .sum();
    let accel = (inp.accel / cfg.accel_norm_mps2).powi(2);
    let jerk = (inp.jerk / cfg.jerk_norm_mps3).powi(2);
    let lane = goals
        .first()
        .map_or(0.0, |g| (g[1] / cfg.lane_norm_m).powi(2));
    let red_light = if obs.is_valid(TRAFFIC_LIGHTS, 0) {
        let tl = obs.row(TRAFFIC_LIGHTS, 0);
        let (is_red, x) = (tl[0] as f64, tl[1] as f64);
        let moving = if v > cfg.red_light_min_speed_mps {
            1.0
        } else {
            0.0
        };
        is_red * moving * (-x.max(0.0) / cfg.red_light_decay_m).exp()
    } else {
        0.0
    };
    [
        cfg.w_progress * progress,
        cfg.w_safety * safety,
        cfg.w_accel * accel,
        cfg.w_jerk * jerk,
        cfg.w_lane * lane,
        cfg.w_red_light * red_light,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_components() {
        let mut obs = Observation::zeroed();
        obs.set_row(EGO, 0, &[10.0]);
        // First goal 10 m ahead 0.75 m left; last valid goal (3 s) at (30, 30): 45°.
        obs.set_row(GOAL, 0, &[10.0, 0.75]);
        obs.set_row(GOAL, 2, &[30.0, 30.0]);
        obs.set_row(TRAFFIC_LIGHTS, 0, &[1.0, 20.0]);
        let cfg = RewardConfig::default();
        let r = reward_components(
            &cfg,
            &RewardInputs {
                obs: &obs,
                accel: 4.0,
                jerk: 5.0,
                agent_distances: &[1.5, 10.0],
            },
        );
        let want = [
            10.0 * std::f64::consts::FRAC_1_SQRT_2 / 20.0,
            -0.25,
            -0.1 * 0.25,
            -0.2 * 0.25,
            -0.5 * 0.25,
            -5.0 * (-2.0f64).exp(),
        ];
        for (k, (a, b)) in r.iter().zip(want).enumerate() {
            assert!(
                (a - b).abs() < 1e-6,
                "{}: {a} vs {b}",
                REWARD_COMPONENT_NAMES[k]
            );
        }
    }

    #[test]
    fn no_goal_no_light_no_penalty() {
        let mut obs = Observation::zeroed();
        obs.set_row(EGO, 0, &[0.5]);
        obs.set_row(TRAFFIC_LIGHTS, 0, &[1.0, 5.0]);
        let r = reward_components(
            &RewardConfig::default(),
            &RewardInputs {
                obs: &obs,
                accel: 0.0,
                jerk: 0.0,
                agent_distances: &[],
            },
        );
        // Red light but below 1 m/s: no penalty.
        assert_eq!(r, [0.0; 6]);
    }
}
