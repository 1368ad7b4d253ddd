//! Closed-form soil mechanics that soilbin's DEM is validated against (docs/validation.md): the
//! soil's Mohr–Coulomb strength as the shear box measures it ([`Soil`]) and the forces on a narrow
//! tine or flat blade pulled through it ([`tine`], [`log_spiral`], and the integrated model of
//! Godwin & O'Dogherty 2007, [`godwin`]). Pure functions of numbers: no files, no engine.
//!
//! ```
//! use soilbin_soil::{tine, Soil, Tine};
//! let soil = Soil { cohesion_pa: 0.0, friction_angle_deg: 30.0, interface_angle_deg: 0.0,
//!                   adhesion_pa: 0.0, bulk_density_kg_m3: 1600.0 };
//! // a wide vertical wall: Rankine's passive pressure, K_p γ d² / 2 per metre
//! let f = tine::wedge_2d(&Tine { width_m: 1.0, depth_m: 0.5, rake_deg: 90.0 }, &soil, 0.0, 9.81)?;
//! let kp = (45f64 + 15.0).to_radians().tan().powi(2);
//! assert!((f.draft_n / (0.5 * kp * 1600.0 * 9.81 * 0.25) - 1.0).abs() < 1e-6);
//! # Ok::<(), soilbin_soil::tine::TineError>(())
//! ```

pub mod godwin;
pub mod log_spiral;
pub mod tine;

pub use tine::{Tine, TineForces};

use serde::{Deserialize, Serialize};

/// A soil's strength and density, as the virtual soil tests measure them (SI, angles in degrees).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Soil {
    /// Mohr–Coulomb cohesion c (Pa).
    pub cohesion_pa: f64,
    /// Internal friction angle φ (deg).
    pub friction_angle_deg: f64,
    /// Soil–tool interface friction angle δ (deg).
    pub interface_angle_deg: f64,
    /// Soil–tool adhesion c_a (Pa).
    pub adhesion_pa: f64,
    /// Bulk density ρ (kg/m³).
    pub bulk_density_kg_m3: f64,
}

impl Soil {
    /// The strength a limit analysis of a **non-associated** soil is fed (Davis 1968): a granular
    /// soil dilates at ψ < φ, not at the φ an upper-bound mechanism assumes, and its collapse loads
    /// are those of an associated soil with
    ///
    /// tan φ* = sin φ cos ψ / (1 − sin φ sin ψ),  c* = c cos φ cos ψ / (1 − sin φ sin ψ),
    ///
    /// (ψ = φ gives the soil back; ψ = 0, the critical state's constant volume, tan φ* = sin φ). The
    /// interface angle and adhesion, a sliding boundary's, are kept but not above φ* and c*.
    ///
    /// ```
    /// use soilbin_soil::Soil;
    /// let s = Soil { cohesion_pa: 100.0, friction_angle_deg: 36.0, interface_angle_deg: 26.0,
    ///                adhesion_pa: 0.0, bulk_density_kg_m3: 1450.0 };
    /// let cv = s.non_associated(0.0);
    /// assert!((cv.friction_angle_deg.to_radians().tan() - 36f64.to_radians().sin()).abs() < 1e-12);
    /// assert_eq!(s.non_associated(36.0).friction_angle_deg, s.friction_angle_deg);
    /// ```
    pub fn non_associated(&self, dilatancy_deg: f64) -> Soil {
        let phi = self.friction_angle_deg.to_radians();
        let psi = dilatancy_deg
            .clamp(0.0, self.friction_angle_deg)
            .to_radians();
        let eta = psi.cos() / (1.0 - phi.sin() * psi.sin());
        let phi_star = if psi == phi {
            self.friction_angle_deg
        } else {
            (phi.sin() * eta).atan().to_degrees()
        };
        let c_star = self.cohesion_pa * phi.cos() * eta;
        Soil {
            cohesion_pa: c_star,
            friction_angle_deg: phi_star,
            interface_angle_deg: self.interface_angle_deg.min(phi_star),
            adhesion_pa: self.adhesion_pa.min(c_star),
            ..*self
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Soil;

    fn soil(c: f64, phi: f64, delta: f64) -> Soil {
        Soil {
            cohesion_pa: c,
            friction_angle_deg: phi,
            interface_angle_deg: delta,
            adhesion_pa: 0.5 * c,
            bulk_density_kg_m3: 1500.0,
        }
    }

    /// Davis's reduction: the associated soil at ψ = φ, tan φ* = sin φ and c* = c cos φ at ψ = 0,
    /// φ* rising with ψ between, and the interface capped.
    #[test]
    fn davis_reduction_closed_forms() {
        let s = soil(200.0, 36.3, 26.1);
        let same = s.non_associated(36.3);
        assert!((same.friction_angle_deg - 36.3).abs() < 1e-12);
        assert!((same.cohesion_pa - 200.0).abs() < 1e-9);
        let cv = s.non_associated(0.0);
        let phi = 36.3f64.to_radians();
        assert!((cv.friction_angle_deg.to_radians().tan() - phi.sin()).abs() < 1e-12);
        assert!((cv.cohesion_pa - 200.0 * phi.cos()).abs() < 1e-9);
        // 30.6°: the critical-state soil at 36.3° shears as an associated one of about 30.6°
        assert!((cv.friction_angle_deg - 30.63).abs() < 0.01, "{cv:?}");
        let mut last = cv.friction_angle_deg;
        for psi in [5.0, 10.0, 20.0, 30.0, 36.3] {
            let f = s.non_associated(psi).friction_angle_deg;
            assert!(f > last && f <= 36.3 + 1e-12, "ψ {psi}: {f}");
            last = f;
        }
        // a steep interface is capped at φ*; a gentle one is kept
        let steep = soil(0.0, 30.0, 29.0).non_associated(0.0);
        assert!((steep.interface_angle_deg - steep.friction_angle_deg).abs() < 1e-12);
        assert_eq!(
            soil(0.0, 30.0, 10.0)
                .non_associated(0.0)
                .interface_angle_deg,
            10.0
        );
    }
}
