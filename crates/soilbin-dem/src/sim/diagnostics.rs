//! Energies and momenta of the particles, summed in a fixed order (the same bits for any thread
//! count).

use super::Simulation;
use glam::DVec3;
use rayon::prelude::*;

/// Sums over all particles (deterministic order).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Diagnostics {
    /// Translational kinetic energy Σ ½ m v² (J).
    pub kinetic_translational: f64,
    /// Rotational kinetic energy Σ ½ I ω² (J).
    pub kinetic_rotational: f64,
    /// Linear momentum Σ m v (kg·m/s).
    pub momentum: DVec3,
    /// Angular momentum about the origin Σ (x × m v + I ω) (kg·m²/s).
    pub angular_momentum: DVec3,
    /// Largest speed (m/s).
    pub max_speed: f64,
    /// Mean speed (m/s).
    pub mean_speed: f64,
}

impl Diagnostics {
    /// Total kinetic energy (J).
    pub fn kinetic(&self) -> f64 {
        self.kinetic_translational + self.kinetic_rotational
    }
}

impl Simulation {
    /// Energies and momenta (deterministic: fixed chunks summed in order). Velocities are the full-step
    /// values v^n between steps.
    pub fn diagnostics(&self) -> Diagnostics {
        let p = &self.particles;
        let chunks: Vec<Diagnostics> = (0..p.len().div_ceil(crate::neighbor::ROW_CHUNK))
            .into_par_iter()
            .map(|ch| {
                let mut d = Diagnostics::default();
                let lo = ch * crate::neighbor::ROW_CHUNK;
                let hi = (lo + crate::neighbor::ROW_CHUNK).min(p.len());
                for i in lo..hi {
                    let m = 1.0 / p.inv_mass[i];
                    let inertia = 1.0 / p.inv_inertia[i];
                    let (v, w) = (p.velocity[i], p.angular_velocity[i]);
                    d.kinetic_translational += 0.5 * m * v.length_squared();
                    d.kinetic_rotational += 0.5 * inertia * w.length_squared();
                    d.momentum += m * v;
                    d.angular_momentum += p.position[i].cross(m * v) + inertia * w;
                    let s = v.length();
                    d.max_speed = d.max_speed.max(s);
                    d.mean_speed += s;
                }
                d
            })
            .collect();
        let mut d = Diagnostics::default();
        for c in chunks {
            d.kinetic_translational += c.kinetic_translational;
            d.kinetic_rotational += c.kinetic_rotational;
            d.momentum += c.momentum;
            d.angular_momentum += c.angular_momentum;
            d.max_speed = d.max_speed.max(c.max_speed);
            d.mean_speed += c.mean_speed;
        }
        if !p.is_empty() {
            d.mean_speed /= p.len() as f64;
        }
        d
    }
}
