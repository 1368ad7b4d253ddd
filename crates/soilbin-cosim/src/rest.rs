//! A run that ends when its heap has come to rest: the spec's stopping rule for an angle-of-repose
//! trial (`soil-and-repose.md` §3) as part of any run, so a funnel trial is an ordinary scene that a
//! campaign plans, runs, checkpoints, resumes and submits to Slurm like any other.
//!
//! The rule, checked every `check_every` seconds of simulated time (at its multiples, as every
//! record of a run) once the time is past `after`: while every particle is slower than `speed`, the
//! heap is measured; the run ends once the angle has moved less than `angle_change_deg` over `window`
//! seconds of rest (or the heap cannot be measured at rest: the measurement at the end says why).
//! A particle faster than `speed` clears the history. The history is part of the run's checkpoint,
//! so a trial resumed from a checkpoint stops at the step the uninterrupted one stops at.
//!
//! ```
//! use soilbin_cosim::rest::{RestRule, RestState};
//! let rule = RestRule { window: 0.1, check_every: 0.05, ..RestRule::default() };
//! let mut state = RestState::default();
//! // a heap at rest whose angle no longer moves: the third check closes a window of 0.1 s
//! assert!(!state.observe(&rule, 0.90, 0.0, Some(38.20)));
//! assert!(!state.observe(&rule, 0.95, 0.0, Some(38.25)));
//! assert!(state.observe(&rule, 1.00, 0.0, Some(38.27)));
//! // a particle that moves again clears the history
//! let mut state = RestState::default();
//! state.observe(&rule, 0.90, 0.0, Some(38.2));
//! state.observe(&rule, 0.95, 0.5, Some(38.2));
//! assert!(!state.observe(&rule, 1.00, 0.0, Some(38.2)));
//! ```

use crate::repose::{measure, ReposeOptions};
use crate::trial::spheres;
use serde::{Deserialize, Serialize};
use soilbin_dem::Simulation;

/// The stopping rule of a heap at rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestRule {
    /// The rule is not checked before this time (s): the gate has opened and the heap is forming.
    pub after: f64,
    /// Every particle slower than this (m/s).
    pub speed: f64,
    /// The angle may change by less than this over the window (deg).
    pub angle_change_deg: f64,
    /// The window (s).
    pub window: f64,
    /// The rule is checked every this many seconds.
    pub check_every: f64,
    /// The angle's measurement.
    pub measure: ReposeOptions,
}

impl Default for RestRule {
    /// The spec's rule: 1 mm/s, 0.2° over 0.5 s, checked every 0.05 s, from t = 0.
    fn default() -> Self {
        RestRule {
            after: 0.0,
            speed: 1e-3,
            angle_change_deg: 0.2,
            window: 0.5,
            check_every: 0.05,
            measure: ReposeOptions::default(),
        }
    }
}

/// Where the rule stands: the checks since the particles last moved, and whether it has been met.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RestState {
    /// (time, angle) at each check while at rest; `None` where the heap could not be measured.
    pub history: Vec<(f64, Option<f64>)>,
    /// True once the rule is met: the run ends.
    pub at_rest: bool,
}

impl RestState {
    /// One check at time `now` with the fastest particle's speed and the angle measured (if it
    /// could be); true when the rule is met.
    pub fn observe(&mut self, rule: &RestRule, now: f64, fastest: f64, angle: Option<f64>) -> bool {
        if fastest >= rule.speed {
            self.history.clear();
            return false;
        }
        self.history.push((now, angle));
        // the window's start only: older checks are never read again
        let horizon = now - rule.window + 0.5 * rule.check_every;
        let keep_from = self
            .history
            .iter()
            .rposition(|h| h.0 <= horizon)
            .unwrap_or(0);
        self.history.drain(..keep_from);
        let met = match self.history.first() {
            Some(b) if b.0 <= horizon => match (angle, b.1) {
                (Some(a), Some(a0)) => (a - a0).abs() < rule.angle_change_deg,
                (None, _) => true,
                _ => false,
            },
            _ => false,
        };
        self.at_rest |= met;
        met
    }

    /// One check of `sim` (the fastest particle, then the angle only when every one is slow).
    pub fn check(&mut self, rule: &RestRule, sim: &Simulation) -> bool {
        let fastest = sim
            .particles()
            .velocity
            .iter()
            .map(|v| v.length_squared())
            .fold(0.0, f64::max)
            .sqrt();
        let angle = if fastest < rule.speed {
            measure(&spheres(sim), &rule.measure)
                .ok()
                .map(|r| r.mean_deg)
        } else {
            None
        };
        self.observe(rule, sim.time(), fastest, angle)
    }
}
