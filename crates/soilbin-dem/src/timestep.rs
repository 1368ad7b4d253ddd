//! Time-step rules (contact-model.md §4).
//!
//! - Rayleigh time T_R = π R √(ρ/G) / (0.1631ν + 0.8766), R the smallest radius (EDEM, LIGGGHTS
//!   `fix_check_timestep_gran.cpp`).
//! - Hertz contact duration t_c = 2.87 (m*²/(R* E*² v))^{1/5} (same sources).
//! - Decision: Δt = min(f T_R, t_c(v_ref)/20) with f = 0.2 by default; a step above 0.4 T_R is refused.

use crate::error::{DemError, DemResult};
use serde::{Deserialize, Serialize};

/// Largest fraction of the Rayleigh time accepted.
pub const MAX_RAYLEIGH_FRACTION: f64 = 0.4;

/// How the time step is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum TimeStep {
    /// A fixed step (s), checked against 0.4 T_R.
    Fixed(f64),
    /// A fraction of the Rayleigh time, also limited to t_c(v_ref)/20.
    Rayleigh {
        /// Fraction f of T_R (0 < f ≤ 0.4; 0.2 is EDEM's advice for dense packings).
        fraction: f64,
    },
}

impl Default for TimeStep {
    fn default() -> Self {
        TimeStep::Rayleigh { fraction: 0.2 }
    }
}

/// Rayleigh time of a sphere of radius `r` (s).
pub fn rayleigh_time(radius: f64, density: f64, shear_modulus: f64, poisson: f64) -> f64 {
    std::f64::consts::PI * radius * (density / shear_modulus).sqrt() / (0.1631 * poisson + 0.8766)
}

/// Hertz contact duration at impact speed `v` (s).
pub fn hertz_contact_time(m_eff: f64, r_eff: f64, e_star: f64, v: f64) -> f64 {
    2.87 * (m_eff * m_eff / (r_eff * e_star * e_star * v)).powf(0.2)
}

/// What the time-step rule derived.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TimeStepInfo {
    /// The step used (s).
    pub dt: f64,
    /// Smallest Rayleigh time over the particles (s).
    pub rayleigh_time: f64,
    /// dt / T_R.
    pub rayleigh_fraction: f64,
    /// Hertz contact time of the smallest particle pair at the reference speed (s).
    pub contact_time: f64,
    /// The reference impact speed used (m/s).
    pub reference_speed: f64,
}

impl TimeStepInfo {
    /// Steps per Hertz contact at the reference speed (EDEM advises ≥ 10).
    pub fn steps_per_contact(&self) -> f64 {
        self.contact_time / self.dt
    }
}

/// Resolves a rule given the Rayleigh and contact times of the model.
pub fn resolve(
    rule: TimeStep,
    rayleigh: f64,
    contact_time: f64,
    reference_speed: f64,
) -> DemResult<TimeStepInfo> {
    let dt = match rule {
        TimeStep::Fixed(dt) => {
            if !(dt > 0.0 && dt.is_finite()) {
                return Err(DemError::TimeStep {
                    step: dt,
                    reason: "the step must be positive and finite".into(),
                });
            }
            if dt > MAX_RAYLEIGH_FRACTION * rayleigh {
                return Err(DemError::TimeStep {
                    step: dt,
                    reason: format!(
                        "it is {:.3} of the Rayleigh time T_R = {rayleigh:.4e} s of the smallest particle; \
                         above {MAX_RAYLEIGH_FRACTION} T_R Rayleigh waves cross a particle within one step and \
                         the explicit integration is not stable (use at most {:.4e} s; 0.2 T_R is advised)",
                        dt / rayleigh,
                        MAX_RAYLEIGH_FRACTION * rayleigh
                    ),
                });
            }
            dt
        }
        TimeStep::Rayleigh { fraction } => {
            if !(fraction > 0.0 && fraction <= MAX_RAYLEIGH_FRACTION) {
                return Err(DemError::TimeStep {
                    step: fraction * rayleigh,
                    reason: format!(
                        "Rayleigh fraction {fraction} must lie in (0, {MAX_RAYLEIGH_FRACTION}]"
                    ),
                });
            }
            (fraction * rayleigh).min(contact_time / 20.0)
        }
    };
    Ok(TimeStepInfo {
        dt,
        rayleigh_time: rayleigh,
        rayleigh_fraction: dt / rayleigh,
        contact_time,
        reference_speed,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rayleigh_matches_spec_examples() {
        // contact-model.md §4: R = 2 mm, ρ = 2650, G = 10 MPa, ν = 0.3 ⇒ T_R = 1.105e-4 s
        let t = rayleigh_time(2e-3, 2650.0, 1e7, 0.3);
        assert!((t / 1.105e-4 - 1.0).abs() < 2e-3, "{t}");
        // peers: R_min = 2.25 mm ⇒ 1.243e-4 s
        assert!((rayleigh_time(2.25e-3, 2650.0, 1e7, 0.3) / 1.243e-4 - 1.0).abs() < 1e-3);
        // Test 3: Al oxide R = 2.5 mm ⇒ 1.383 µs
        let g = 3.8e11 / (2.0 * 1.23);
        assert!((rayleigh_time(2.5e-3, 4000.0, g, 0.23) / 1.383e-6 - 1.0).abs() < 1e-3);
    }

    #[test]
    fn contact_time_forms_agree() {
        // t_c = 2.87 (m*²/(R* E*² v))^{1/5} and 2.9432 δ_max/v are the same law
        let (m, r, e, v) = (1e-3, 2e-3, 1e8, 1.0);
        let h = crate::contact::hertz::impact(e, r, m, v);
        assert!((hertz_contact_time(m, r, e, v) / h.duration - 1.0).abs() < 2e-3);
    }

    #[test]
    fn fixed_step_above_limit_is_refused_with_reason() {
        let e = resolve(TimeStep::Fixed(5e-5), 1e-4, 1e-3, 1.0).unwrap_err();
        let s = e.to_string();
        assert!(s.contains("0.500 of the Rayleigh time"), "{s}");
        assert!(resolve(TimeStep::Fixed(4e-5), 1e-4, 1e-3, 1.0).is_ok());
        let r = resolve(TimeStep::default(), 1e-4, 1e-4, 5.0).unwrap();
        assert!(
            (r.dt - 5e-6).abs() < 1e-18,
            "contact-time limit applies: {}",
            r.dt
        );
    }
}
