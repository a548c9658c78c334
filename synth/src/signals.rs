//! Fixed-time signal plans with split phasing (one approach at a time has green, so no two
//! green movements cross) and a pedestrian scramble phase.

use serde::{Deserialize, Serialize};
use womd::SignalState;

/// The aspect a vehicle sees.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Light {
    Green,
    Yellow,
    Red,
}

impl Light {
    /// WOMD state enum of this aspect (arrows for left-turn connectors).
    pub fn womd_state(self, arrow: bool) -> SignalState {
        match (self, arrow) {
            (Light::Green, false) => SignalState::Go,
            (Light::Yellow, false) => SignalState::Caution,
            (Light::Red, false) => SignalState::Stop,
            (Light::Green, true) => SignalState::ArrowGo,
            (Light::Yellow, true) => SignalState::ArrowCaution,
            (Light::Red, true) => SignalState::ArrowStop,
        }
    }
}

/// One phase: green (or walk) for one approach, then yellow, then all-red.
#[derive(Debug, Clone, PartialEq)]
pub struct Phase {
    /// Approach with right of way; `None` is the pedestrian scramble (all vehicles red).
    pub approach: Option<usize>,
    pub green_s: f64,
    pub yellow_s: f64,
    pub all_red_s: f64,
}

impl Phase {
    fn duration(&self) -> f64 {
        self.green_s + self.yellow_s + self.all_red_s
    }
}

/// A repeating cycle of phases with an offset: the plan is at `offset_s` into its cycle at t = 0.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalPlan {
    pub phases: Vec<Phase>,
    pub offset_s: f64,
}

impl SignalPlan {
    pub fn cycle_s(&self) -> f64 {
        self.phases.iter().map(Phase::duration).sum()
    }

    /// The phase active at time `t` and the time elapsed in it.
    fn phase_at(&self, t: f64) -> (usize, f64) {
        let cycle = self.cycle_s();
        let mut u = (t + self.offset_s).rem_euclid(cycle);
        for (i, p) in self.phases.iter().enumerate() {
            if u < p.duration() {
                return (i, u);
            }
            u -= p.duration();
        }
        (self.phases.len() - 1, 0.0)
    }

    /// The light shown to `approach` at time `t`.
    pub fn light(&self, approach: usize, t: f64) -> Light {
        let (i, u) = self.phase_at(t);
        let p = &self.phases[i];
        if p.approach != Some(approach) {
            return Light::Red;
        }
        if u < p.green_s {
            Light::Green
        } else if u < p.green_s + p.yellow_s {
            Light::Yellow
        } else {
            Light::Red
        }
    }

    /// Seconds of walk time left at `t`, if the scramble is in its walk interval.
    pub fn walk_remaining(&self, t: f64) -> Option<f64> {
        let (i, u) = self.phase_at(t);
        let p = &self.phases[i];
        (p.approach.is_none() && u < p.green_s).then_some(p.green_s - u)
    }

    /// Offset that puts the start of `approach`'s green at time `t_green` (in seconds).
    pub fn offset_for_green_start(&self, approach: usize, t_green: f64) -> f64 {
        let mut start = 0.0;
        for p in &self.phases {
            if p.approach == Some(approach) {
                break;
            }
            start += p.duration();
        }
        (start - t_green).rem_euclid(self.cycle_s())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> SignalPlan {
        SignalPlan {
            phases: vec![
                Phase {
                    approach: Some(0),
                    green_s: 10.0,
                    yellow_s: 3.0,
                    all_red_s: 1.0,
                },
                Phase {
                    approach: Some(1),
                    green_s: 8.0,
                    yellow_s: 3.0,
                    all_red_s: 1.0,
                },
                Phase {
                    approach: None,
                    green_s: 12.0,
                    yellow_s: 0.0,
                    all_red_s: 2.0,
                },
            ],
            offset_s: 0.0,
        }
    }

    #[test]
    fn cycle_goes_green_yellow_red_and_never_two_greens() {
        let p = plan();
        assert_eq!(p.cycle_s(), 40.0);
        assert_eq!(p.light(0, 5.0), Light::Green);
        assert_eq!(p.light(0, 11.0), Light::Yellow);
        assert_eq!(p.light(0, 13.5), Light::Red);
        assert_eq!(p.light(1, 15.0), Light::Green);
        assert_eq!(p.walk_remaining(30.0), Some(8.0));
        assert_eq!(p.walk_remaining(39.0), None);
        for k in 0..400 {
            let t = k as f64 * 0.1;
            let greens = (0..2).filter(|a| p.light(*a, t) != Light::Red).count();
            let walk = p.walk_remaining(t).is_some() as usize;
            assert!(greens + walk <= 1, "t = {t}");
        }
    }

    #[test]
    fn offset_puts_green_where_asked() {
        let mut p = plan();
        p.offset_s = p.offset_for_green_start(1, 2.0);
        assert_eq!(p.light(1, 1.9), Light::Red);
        assert_eq!(p.light(1, 2.05), Light::Green);
    }
}
