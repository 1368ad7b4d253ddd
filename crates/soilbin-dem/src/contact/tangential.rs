//! Mindlin no-slip tangential spring with Coulomb cap (contact-model.md §1.3).
//!
//! Per step (the decision of §1.3, LAMMPS `tangential mindlin` + DEM-Engine truncation):
//! 1. rotate the history into the new tangent plane and restore its magnitude (Luding 2008 eq. 17):
//!    ξ' = ξ − (ξ·n)n, ξ ← ξ'·|ξ|/|ξ'|;
//! 2. ξ ← ξ + v_t Δt;
//! 3. F_t = −S_t ξ − η_t v_t;
//! 4. if |F_t| > μ F_crit: F_t ← F_t μF_crit/|F_t|, and the spring is stored so that it holds the
//!    capped force: ξ = −F_t/S_t ([`SlipSpring::Elastic`], default, LIGGGHTS storage) or
//!    ξ = −(F_t + η_t v_t)/S_t ([`SlipSpring::WithDamping`], LAMMPS `mindlin` / DEM-Engine).
//!
//! Why the default differs from LAMMPS: when η_t|v_t| > μF_crit (fast slip with e < 1) the LAMMPS
//! storage points ξ against the force, and as S_t and η_t grow on loading the next trial force falls
//! below the cap, so a sliding contact transmits less than μF_n. Measured on Chung–Ooi test 7
//! (e = 0.5): 9 % less tangential impulse than the gross-sliding closed form; with the elastic
//! storage the error is below 0.5 % (tests/chung_ooi.rs runs both).

use glam::DVec3;

/// Rotates a history vector into the plane normal to `n`, keeping its length (rotate-and-rescale).
#[inline(always)]
pub fn rotate_into_plane(h: DVec3, n: DVec3) -> DVec3 {
    let hn = h.dot(n);
    if hn == 0.0 {
        return h;
    }
    let proj = h - hn * n;
    let p2 = proj.length_squared();
    if p2 > 0.0 {
        proj * (h.length_squared() / p2).sqrt()
    } else {
        DVec3::ZERO
    }
}

/// How the spring is stored when the Coulomb cap is active (contact-model.md §1.3 step 4, §7.6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum SlipSpring {
    /// ξ = −F_t/S_t: the spring alone holds the capped force (LIGGGHTS storage); default.
    #[default]
    Elastic,
    /// ξ = −(F_t + η_t v_t)/S_t (LAMMPS `mindlin`, DEM-Engine).
    WithDamping,
}

/// The tangential spring–dashpot state for one step.
#[derive(Debug, Clone, Copy)]
pub struct TangentialInput {
    /// Contact normal (unit).
    pub normal: DVec3,
    /// Tangential relative velocity at the contact.
    pub v_t: DVec3,
    /// Spring stiffness S_t (N/m).
    pub stiffness: f64,
    /// Dashpot coefficient η_t (N·s/m).
    pub damping: f64,
    /// Coulomb limit μ F_crit (N).
    pub limit: f64,
    /// Time-step length used for the history increment (0 during setup).
    pub dt: f64,
    /// Storage rule at the cap.
    pub slip: SlipSpring,
}

/// Advances the spring `xi` by one step and returns the tangential force on particle i.
#[inline(always)]
pub fn mindlin(xi: &mut DVec3, t: &TangentialInput) -> DVec3 {
    *xi = rotate_into_plane(*xi, t.normal) + t.v_t * t.dt;
    let mut f = -t.stiffness * *xi - t.damping * t.v_t;
    let f2 = f.length_squared();
    if f2 > t.limit * t.limit {
        if t.limit > 0.0 && f2 > 0.0 {
            f *= t.limit / f2.sqrt();
            *xi = match t.slip {
                SlipSpring::Elastic => -f / t.stiffness,
                SlipSpring::WithDamping => -(f + t.damping * t.v_t) / t.stiffness,
            };
        } else {
            f = DVec3::ZERO;
            *xi = DVec3::ZERO;
        }
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_keeps_length_and_removes_normal_part() {
        let h = DVec3::new(1.0, 2.0, 0.5);
        let n = DVec3::new(0.1, 0.2, 1.0).normalize();
        let r = rotate_into_plane(h, n);
        assert!(r.dot(n).abs() < 1e-14);
        assert!((r.length() - h.length()).abs() < 1e-14);
    }

    /// Coulomb limit: a large displacement gives exactly μF, and the stored spring reproduces it.
    #[test]
    fn coulomb_cap_stores_a_consistent_spring() {
        let mut xi = DVec3::new(1e-3, 0.0, 0.0);
        let t = TangentialInput {
            normal: DVec3::Z,
            v_t: DVec3::new(0.1, 0.0, 0.0),
            stiffness: 1e5,
            damping: 2.0,
            limit: 3.0,
            dt: 1e-5,
            slip: SlipSpring::WithDamping,
        };
        let f = mindlin(&mut xi, &t);
        assert!((f.length() - 3.0).abs() < 1e-12);
        assert!(f.x < 0.0);
        let again = -t.stiffness * xi - t.damping * t.v_t;
        assert!((again - f).length() < 1e-12);
        // elastic storage: the spring alone reproduces the capped force
        let mut xi2 = DVec3::new(1e-3, 0.0, 0.0);
        let f2 = mindlin(
            &mut xi2,
            &TangentialInput {
                slip: SlipSpring::Elastic,
                ..t
            },
        );
        assert!((-t.stiffness * xi2 - f2).length() < 1e-12);
        // below the cap the spring is linear
        let mut xi = DVec3::ZERO;
        let t2 = TangentialInput {
            v_t: DVec3::new(1e-3, 0.0, 0.0),
            limit: 1e9,
            damping: 0.0,
            ..t
        };
        let f = mindlin(&mut xi, &t2);
        assert!((f.x + 1e5 * 1e-3 * 1e-5).abs() < 1e-15);
    }
}
