//! The narrow-tine force model of Godwin & O'Dogherty (2007, "Integrated soil tillage force
//! prediction models", J. Terramechanics 44, 3–14; the form as its authors presented it at ISTVS
//! 2003): Reece's general equation on curved-failure factors, widened for the side crescents of
//! Godwin & Spoor (1977), with McKyes' (1985) inertial factor on its own effective width,
//!
//! H = [(γ d² N_γ + c d N_c) (w + d (m − (m − 1)/3)) + c_a d N_ca w + ρ v² d N_a (w + 0.6 d)] sin(α + δ),
//!
//! V = P cos(α + δ) − c_a w d (downward positive; the lift reported is −V), P the bracket.
//!
//! - N_γ, N_c, N_ca: Hettiaratchi & Reece's factors are those of a curved (characteristics) failure;
//!   soilbin computes the curved failure as the least log-spiral mechanism
//!   ([`crate::log_spiral::passive_2d`]), so the face must be vertical;
//! - m = r / d, the rupture distance ratio: the spiral's forward rupture distance over the depth
//!   (Godwin & Spoor take the crescent to reach as far forward as the centre's failure);
//! - N_a = (tan β + cot(β + φ)) / (D (1 + tan β cot α)), D = cos(α+δ) + sin(α+δ) cot(β+φ), at the
//!   planar wedge's β that minimises the static force ([`crate::tine::wedge_2d`]), held at every speed
//!   so that H = H₀ + k v² exactly; the effective width w + 0.6 d is the one Godwin & O'Dogherty give
//!   the inertial term (after Wheeler & Godwin 1996);
//! - no surcharge; the critical depth below which the soil flows round the tine (Godwin & Spoor
//!   1977) is not modelled: the face fails upward over its whole depth.

use crate::log_spiral::passive_2d;
use crate::tine::{wedge_2d, Factors, Tine, TineError, TineForces};
use crate::Soil;

/// The effective width of the static part, w + d (m − (m − 1)/3), with m the rupture distance ratio.
pub fn crescent_width_m(width_m: f64, depth_m: f64, rupture_ratio: f64) -> f64 {
    width_m + depth_m * (rupture_ratio - (rupture_ratio - 1.0) / 3.0)
}

/// The effective width of the inertial part, w + 0.6 d.
pub fn inertial_width_m(width_m: f64, depth_m: f64) -> f64 {
    width_m + 0.6 * depth_m
}

/// The forces on a vertical narrow tine at `speed_m_s` (module docs).
///
/// ```
/// use soilbin_soil::{godwin, Soil, Tine};
/// let s = Soil { cohesion_pa: 100.0, friction_angle_deg: 36.0, interface_angle_deg: 26.0,
///                adhesion_pa: 0.0, bulk_density_kg_m3: 1470.0 };
/// let t = Tine { width_m: 0.06, depth_m: 0.08, rake_deg: 90.0 };
/// let f = godwin::godwin_odogherty(&t, &s, 2.0, 9.81)?;
/// assert!((f.draft_n - (f.static_draft_n + 4.0 * f.speed2_coefficient)).abs() < 1e-9);
/// # Ok::<(), soilbin_soil::tine::TineError>(())
/// ```
pub fn godwin_odogherty(
    t: &Tine,
    s: &Soil,
    speed_m_s: f64,
    gravity_m_s2: f64,
) -> Result<TineForces, TineError> {
    if !(speed_m_s >= 0.0 && speed_m_s.is_finite()) {
        return Err(TineError::Input {
            what: "speed_m_s",
            value: speed_m_s,
            expected: "≥ 0",
        });
    }
    // the curved failure's factors (its errors name a rake other than vertical, or any input out
    // of range) and the planar wedge's β for the inertial factor
    let spiral = passive_2d(t, s, gravity_m_s2)?;
    let plane = wedge_2d(t, s, 0.0, gravity_m_s2)?;
    let (w, d) = (t.width_m, t.depth_m);
    let m = spiral.rupture_distance_m / d;
    let (w_s, w_a) = (crescent_width_m(w, d, m), inertial_width_m(w, d));
    let k2 = spiral.factors;
    let f = Factors {
        n_gamma: k2.n_gamma * w_s / w,
        n_c: k2.n_c * w_s / w,
        n_q: f64::NAN,
        n_ca: k2.n_ca,
        n_a: plane.factors.n_a * w_a / w,
    };
    let gamma = s.bulk_density_kg_m3 * gravity_m_s2;
    let p0 =
        w * (gamma * d * d * f.n_gamma + s.cohesion_pa * d * f.n_c + s.adhesion_pa * d * f.n_ca);
    let pa = w * s.bulk_density_kg_m3 * d * f.n_a;
    let p = p0 + pa * speed_m_s * speed_m_s;
    // a vertical face: sin(α + δ) = cos δ, cos(α + δ) = −sin δ
    let delta = s.interface_angle_deg.to_radians();
    Ok(TineForces {
        draft_n: p * delta.cos(),
        lift_n: p * delta.sin() + s.adhesion_pa * w * d,
        static_draft_n: p0 * delta.cos(),
        speed2_coefficient: pa * delta.cos(),
        rupture_angle_deg: plane.rupture_angle_deg,
        rupture_distance_m: spiral.rupture_distance_m,
        factors: f,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::log_spiral::narrow_tine;
    use crate::tine::mckyes_ali;

    fn vertical(width_m: f64, depth_m: f64) -> Tine {
        Tine {
            width_m,
            depth_m,
            rake_deg: 90.0,
        }
    }

    fn soil(phi: f64, delta: f64, c: f64) -> Soil {
        Soil {
            cohesion_pa: c,
            friction_angle_deg: phi,
            interface_angle_deg: delta,
            adhesion_pa: 0.25 * c,
            bulk_density_kg_m3: 1500.0,
        }
    }

    /// The closed forms: the static part is the plane-strain log spiral times w_s / w (adhesion on
    /// the face only), the speed² coefficient ρ d N_a (w + 0.6 d) cos δ with the planar wedge's N_a.
    #[test]
    fn the_parts_are_the_spiral_widened_and_the_wedges_inertia() {
        let s = soil(36.3, 26.1, 100.0);
        for (w, d) in [(0.06, 0.08), (0.03, 0.06), (0.5, 0.1)] {
            let t = vertical(w, d);
            let g = godwin_odogherty(&t, &s, 1.5, 9.81).unwrap();
            let sp = passive_2d(&t, &s, 9.81).unwrap();
            let m = sp.rupture_distance_m / d;
            let w_s = w + d * (2.0 * m + 1.0) / 3.0;
            let ca = s.adhesion_pa * w * d * sp.factors.n_ca * (26.1f64).to_radians().cos();
            let h0 = (sp.draft_n - ca) * w_s / w + ca;
            assert!((g.static_draft_n / h0 - 1.0).abs() < 1e-12, "{g:?} {h0}");
            let pl = wedge_2d(&t, &s, 0.0, 9.81).unwrap();
            let k = 1500.0 * d * pl.factors.n_a * (w + 0.6 * d) * (26.1f64).to_radians().cos();
            assert!((g.speed2_coefficient / k - 1.0).abs() < 1e-12);
            assert!((g.draft_n - g.static_draft_n - 2.25 * k).abs() < 1e-9 * g.draft_n);
            assert_eq!(g.rupture_angle_deg, pl.rupture_angle_deg);
        }
    }

    /// Godwin & Spoor's crescents reach d/3 wider than McKyes & Ali's on the same rupture distance
    /// (w + d(2m + 1)/3 against w + 2md/3), so the static draft exceeds the log-spiral tine's with
    /// McKyes & Ali's sides, and the inertial width w + 0.6 d is far below the crescents' w + r.
    #[test]
    fn against_the_other_sides() {
        let s = soil(36.3, 26.1, 0.0);
        let t = vertical(0.06, 0.078);
        let g = godwin_odogherty(&t, &s, 0.0, 9.81).unwrap();
        let n = narrow_tine(&t, &s, 9.81).unwrap();
        assert!(g.static_draft_n > n.draft_n, "{g:?} {n:?}");
        // cohesionless: the excess is exactly the widths' ratio
        let r = n.rupture_distance_m;
        let ratio = (0.06 + (2.0 * r + 0.078) / 3.0) / (0.06 + 2.0 * r / 3.0);
        assert!((g.static_draft_n / n.draft_n / ratio - 1.0).abs() < 1e-12);
        let mk = mckyes_ali(&t, &s, 0.0, 9.81).unwrap();
        assert!(
            g.speed2_coefficient < 0.5 * mk.speed2_coefficient,
            "{g:?} {mk:?}"
        );
    }

    #[test]
    fn inputs_out_of_range_are_named() {
        let s = soil(30.0, 20.0, 0.0);
        let raked = Tine {
            width_m: 0.05,
            depth_m: 0.1,
            rake_deg: 60.0,
        };
        let e = godwin_odogherty(&raked, &s, 1.0, 9.81).unwrap_err();
        assert!(e.to_string().contains("rake_deg"), "{e}");
        let t = vertical(0.05, 0.1);
        let e = godwin_odogherty(&t, &s, -1.0, 9.81).unwrap_err();
        assert!(e.to_string().contains("speed_m_s"), "{e}");
    }
}
