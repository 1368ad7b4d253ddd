//! Rolling resistance models (contact-model.md §3).
//!
//! - [`RollingModel::Standard`] — EDEM Standard (Sakaguchi et al. 1993): on each body, a constant torque
//!   of magnitude μ_r F_n ℓ_i opposing its own spin. Applied per body by the limiter of §3.4 (see
//!   [`standard_torque`]) once every other torque on the body is known.
//! - [`RollingModel::StandardNoLimiter`] — the same torque applied in full along −ω̂_i every step, as
//!   EDEM publishes it ([`standard_torque_unlimited`]).
//! - [`RollingModel::RelativeSpin`] — EDEM RVD / LIGGGHTS `cdt`: τ = μ_r F_n R* ω̂_r,t on the relative
//!   tangential spin, i gets −τ, j gets +τ; capped so it cannot reverse ω_r,t within one step.
//! - [`RollingModel::Epsd`] — Ai et al. (2011) type C / LIGGGHTS `epsd`: spring k_r = 2.25 k_n μ_r² R*²,
//!   limit μ_r R* F_n, viscous damping η_r 2√(I_r k_r) while not mobilised, I_r = 1.4 m R² mixing.

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Which rolling resistance model applies.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum RollingModel {
    /// EDEM Standard constant directional torque, with the at-rest limiter (default).
    #[default]
    Standard,
    /// EDEM Standard as published, without the at-rest limiter: every step the full μ_r F_n ℓ_i along
    /// −ω̂_i, so a body at rest chatters about ω = 0 (kept to show what the limiter changes).
    StandardNoLimiter,
    /// EDEM RVD / LIGGGHTS CDT on the relative spin, with the no-reversal cap.
    RelativeSpin,
    /// Elastic–plastic spring–dashpot (type C / `epsd`) with the given viscous damping ratio η_r.
    Epsd {
        /// Damping ratio η_r (LIGGGHTS `coefficientRollingViscousDamping`), 0 ≤ η_r.
        damping_ratio: f64,
    },
}

/// The EDEM Standard rolling torque on one body (contact-model.md §3.4, own design).
///
/// `limit` = Σ μ_r F_n ℓ over the body's contacts; `omega` its angular velocity now; `torque_other`
/// every other torque; `inertia` its moment of inertia. Returns the rolling torque: the torque that
/// would stop the spin within the step if that is within the limit, else the limit along −ω̂_trial.
#[inline(always)]
pub fn standard_torque(
    limit: f64,
    omega: DVec3,
    torque_other: DVec3,
    inv_inertia: f64,
    dt: f64,
) -> DVec3 {
    if limit <= 0.0 {
        return DVec3::ZERO;
    }
    let trial = omega + dt * inv_inertia * torque_other;
    let need = -trial / (inv_inertia * dt);
    let n2 = need.length_squared();
    if n2 <= limit * limit {
        need
    } else {
        need * (limit / n2.sqrt())
    }
}

/// The EDEM Standard torque without the limiter: μ_r F_n ℓ along −ω̂, zero only when ω is exactly 0.
#[inline(always)]
pub fn standard_torque_unlimited(limit: f64, omega: DVec3) -> DVec3 {
    -limit * omega.normalize_or_zero()
}

/// Pairwise rolling torque on i (j gets the opposite) for the relative-spin and EPSD models.
#[derive(Debug, Clone, Copy)]
pub struct PairRollingInput {
    /// Contact normal.
    pub normal: DVec3,
    /// ω_i − ω_j (a wall: ω_i − ω_wall).
    pub omega_rel: DVec3,
    /// Friction load F_crit (N).
    pub load: f64,
    /// Effective radius R*.
    pub r_eff: f64,
    /// μ_r.
    pub mu: f64,
    /// Secant normal stiffness k_n = F_ne/δ (N/m), for EPSD.
    pub k_n: f64,
    /// 1/I_i + 1/I_j.
    pub inv_inertia_sum: f64,
    /// Time-step length (0 during setup for EPSD history).
    pub dt: f64,
    /// Time step used for the no-reversal cap.
    pub dt_cap: f64,
}

/// RVD / CDT torque on i.
#[inline(always)]
pub fn relative_spin_torque(r: &PairRollingInput) -> DVec3 {
    let w = r.omega_rel - r.omega_rel.dot(r.normal) * r.normal;
    let wl = w.length();
    if wl == 0.0 || r.mu == 0.0 {
        return DVec3::ZERO;
    }
    let mut tau = r.mu * r.load * r.r_eff;
    let cap = wl / (r.dt_cap * r.inv_inertia_sum);
    if tau > cap {
        tau = cap;
    }
    -w * (tau / wl)
}

/// EPSD (type C) torque on i; `spring` is the persistent elastic torque M_k.
#[inline(always)]
pub fn epsd_torque(spring: &mut DVec3, r: &PairRollingInput, damping_ratio: f64) -> DVec3 {
    let w = r.omega_rel - r.omega_rel.dot(r.normal) * r.normal;
    let k_r = 2.25 * r.k_n * r.mu * r.mu * r.r_eff * r.r_eff;
    *spring = super::tangential::rotate_into_plane(*spring, r.normal) + k_r * w * r.dt;
    let limit = r.mu * r.r_eff * r.load;
    let m2 = spring.length_squared();
    if m2 > limit * limit {
        *spring *= if m2 > 0.0 { limit / m2.sqrt() } else { 0.0 };
        -*spring
    } else {
        // I_r = 1.4 (m_i R_i² m_j R_j²)/(m_i R_i² + m_j R_j²) = 3.5 / (1/I_i + 1/I_j) for solid spheres.
        let i_r = 3.5 / r.inv_inertia_sum;
        -(*spring + damping_ratio * 2.0 * (i_r * k_r).sqrt() * w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standard_torque_stops_but_never_reverses() {
        let dt = 1e-4;
        let inv_i = 1.0 / 2e-9;
        let omega = DVec3::new(0.0, 1e-3, 0.0);
        // a large limit: exactly the torque that stops the body
        let t = standard_torque(1.0, omega, DVec3::ZERO, inv_i, dt);
        let after = omega + dt * inv_i * t;
        assert!(after.length() < 1e-18);
        // a small limit: the constant torque −limit ω̂
        let t = standard_torque(1e-9, DVec3::new(0.0, 10.0, 0.0), DVec3::ZERO, inv_i, dt);
        assert!((t - DVec3::new(0.0, -1e-9, 0.0)).length() < 1e-22);
    }

    #[test]
    fn relative_spin_cap_prevents_reversal() {
        let r = PairRollingInput {
            normal: DVec3::Z,
            omega_rel: DVec3::new(1e-6, 0.0, 5.0),
            load: 1.0,
            r_eff: 1e-3,
            mu: 0.5,
            k_n: 1e4,
            inv_inertia_sum: 1e9,
            dt: 1e-5,
            dt_cap: 1e-5,
        };
        let t = relative_spin_torque(&r);
        // the twist component (along n) is left alone; the rolling one is brought to rest, not reversed
        assert_eq!(t.z, 0.0);
        let after = r.omega_rel.x + r.dt * r.inv_inertia_sum * t.x;
        assert!(after.abs() < 1e-18, "{after}");
    }
}
