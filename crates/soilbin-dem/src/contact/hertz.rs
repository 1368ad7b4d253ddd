//! Hertz normal contact and EDEM restitution damping (contact-model.md §1.2).
//!
//! - F_ne = (4/3) E* √R* δ^{3/2}
//! - S_n = 2 E* √(R* δ)      (tangent stiffness dF_ne/dδ)
//! - η_n = −2 √(5/6) β √(S_n m*),  F_nd = −η_n v_n
//!
//! Sources: EDEM "Hertz-Mindlin (no slip)"; LIGGGHTS `normal_model_hertz.h`.

/// Hertz contact radius a = √(R* δ) for δ > 0, else 0.
#[inline(always)]
pub fn contact_radius(r_eff: f64, overlap: f64) -> f64 {
    if overlap > 0.0 {
        (r_eff * overlap).sqrt()
    } else {
        0.0
    }
}

/// Elastic normal force F_ne = (4/3) E* a δ with a = √(R* δ).
#[inline(always)]
pub fn elastic_force(e_star: f64, radius: f64, overlap: f64) -> f64 {
    (4.0 / 3.0) * e_star * radius * overlap
}

/// Normal tangent stiffness S_n = 2 E* a.
#[inline(always)]
pub fn normal_stiffness(e_star: f64, radius: f64) -> f64 {
    2.0 * e_star * radius
}

/// Tangential stiffness S_t = 8 G* a (Mindlin).
#[inline(always)]
pub fn tangential_stiffness(g_star: f64, radius: f64) -> f64 {
    8.0 * g_star * radius
}

/// Viscous coefficient η = c √(S m*), with c = −2√(5/6)β from [`crate::PairParams::damping`].
#[inline(always)]
pub fn damping_coefficient(damping: f64, stiffness: f64, m_eff: f64) -> f64 {
    damping * (stiffness * m_eff).sqrt()
}

/// Closed-form Hertz impact figures for an impact at speed `v` (contact-model.md §6, common formulas).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HertzImpact {
    /// Peak overlap δ_max = (5 m* v² / (4K))^{2/5}, K = (4/3)E*√R* (m).
    pub max_overlap: f64,
    /// Peak force F_max = K δ_max^{3/2} (N).
    pub max_force: f64,
    /// Contact duration t_c = 2.9432 δ_max / v (s).
    pub duration: f64,
}

/// Closed-form elastic Hertz impact of effective modulus, radius and mass at relative normal speed `v`.
pub fn impact(e_star: f64, r_eff: f64, m_eff: f64, v: f64) -> HertzImpact {
    let k = (4.0 / 3.0) * e_star * r_eff.sqrt();
    let max_overlap = (5.0 * m_eff * v * v / (4.0 * k)).powf(0.4);
    HertzImpact {
        max_overlap,
        max_force: k * max_overlap.powf(1.5),
        duration: 2.9432 * max_overlap / v,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stiffness_is_the_derivative_of_the_force() {
        let (e, r) = (1.4e7, 1.25e-3);
        let d = 3.0e-6;
        let h = 1e-12;
        let f = |x: f64| elastic_force(e, contact_radius(r, x), x);
        let numeric = (f(d + h) - f(d - h)) / (2.0 * h);
        let s = normal_stiffness(e, contact_radius(r, d));
        assert!((numeric / s - 1.0).abs() < 1e-6, "{numeric} vs {s}");
    }

    #[test]
    fn impact_energy_balance() {
        // ½ m* v² = (2/5) F_max δ_max (contact-model.md §6).
        let (e, r, m, v) = (2.0e10, 5e-3, 1e-2, 3.0);
        let h = impact(e, r, m, v);
        assert!((0.5 * m * v * v / (0.4 * h.max_force * h.max_overlap) - 1.0).abs() < 1e-12);
    }
}
