//! Closed-form soil mechanics that soilbin's DEM is validated against (docs/validation.md): the
//! soil's Mohr–Coulomb strength as the shear box measures it ([`Soil`]) and the forces on a narrow
//! tine or flat blade pulled through it ([`tine`]). Pure functions of numbers: no files, no engine.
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
