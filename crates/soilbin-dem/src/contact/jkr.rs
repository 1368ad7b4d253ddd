//! JKR cohesion: force law, contact radius, and the three contact lifecycles (contact-model.md §2).
//!
//! With γ the surface energy per surface (EDEM / LAMMPS convention; work of adhesion w = 2γ):
//! - F(a) = 4E*a³/(3R*) − 4√(πγE*) a^{3/2}
//! - δ(a) = a²/R* − √(4πγa/E*)
//! - length scale L = (R*γ²/E*²)^{1/3}
//!
//! The contact radius a(δ) is the largest real root of a⁴ − 2R*δa² − (4πγR*²/E*)a + R*²δ² = 0. A new
//! contact takes it in closed form (LAMMPS `gran_normal_jkr_contact_radius`) polished by one Newton
//! step on f(a) = a²/R* − 2√(πγa/E*) − δ; a contact that existed last step is solved by Newton from
//! last step's root in s = √a ([`contact_root_from`]: no cube root, no square root, one division per
//! iteration, usually one or two iterations), converged to the same root to rounding.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// When a JKR contact exists (contact-model.md §2.5, "Decision").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum JkrLifecycle {
    /// EDEM "Hertz-Mindlin with JKR" V1: no hysteresis, attraction also before contact, down to the
    /// overlap δ_c = −2.5449 L (zero force below).
    #[default]
    EdemV1,
    /// LAMMPS `jkr`: forms at δ > 0, breaks at the force minimum δ = −(3π²/16)^{1/3} L = −1.2277 L.
    Lammps,
    /// Displacement-controlled JKR (EDEM V2 default here): forms at δ > 0, breaks where dδ/da = 0,
    /// δ = −(3/4)(4π²)^{1/3} L = −2.5538 L.
    Displacement,
}

impl JkrLifecycle {
    /// True when the contact remembers whether it has touched (hysteresis).
    pub fn is_hysteretic(self) -> bool {
        !matches!(self, JkrLifecycle::EdemV1)
    }

    /// The overlap (negative) at which the contact is lost, in units of L.
    pub fn break_overlap_over_l(self) -> f64 {
        match self {
            JkrLifecycle::EdemV1 => EDEM_CUTOFF_OVER_L,
            JkrLifecycle::Lammps => -PULLOFF_OVERLAP_OVER_L,
            JkrLifecycle::Displacement => -DISPLACEMENT_LIMIT_OVER_L,
        }
    }
}

/// (3π²/16)^{1/3}: |δ|/L at the force minimum.
pub const PULLOFF_OVERLAP_OVER_L: f64 = 1.227_722_850_784_288_8;
/// (3/4)(4π²)^{1/3}: |δ|/L at the displacement-controlled limit dδ/da = 0.
pub const DISPLACEMENT_LIMIT_OVER_L: f64 = 2.553_766_441_107_566;
/// δ_c / L of EDEM V1 (computed from a_c below and checked in tests).
pub const EDEM_CUTOFF_OVER_L: f64 = -2.544_925_779_418_464_5;

/// Length scale L = (R* γ² / E*²)^{1/3}.
#[inline]
pub fn length_scale(r_eff: f64, gamma: f64, e_star: f64) -> f64 {
    (r_eff * gamma * gamma / (e_star * e_star)).cbrt()
}

/// EDEM V1 cut-off radius a_c = [(9πγR*²/(2E*))(3/4 − 1/√2)]^{1/3}.
pub fn edem_cutoff_radius(r_eff: f64, gamma: f64, e_star: f64) -> f64 {
    (9.0 * PI * gamma * r_eff * r_eff / (2.0 * e_star) * (0.75 - std::f64::consts::FRAC_1_SQRT_2))
        .cbrt()
}

/// δ(a) = a²/R* − √(4πγa/E*).
#[inline]
pub fn overlap_of_radius(a: f64, r_eff: f64, gamma: f64, e_star: f64) -> f64 {
    a * a / r_eff - (4.0 * PI * gamma * a / e_star).sqrt()
}

/// The per-pair JKR constants, derived once at mixing from γ and E*.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JkrConstants {
    /// Surface energy γ (J/m², per surface).
    pub surface_energy: f64,
    /// √(πγ/E*) (m^½), the root solver's constant.
    pub sqrt_c: f64,
    /// 4√(πγE*) (N/m^{3/2}), the adhesive term of the force.
    pub adhesion: f64,
    /// γ²/E*² (m²), so that the length scale is L³ = R* × this.
    pub l3_per_radius: f64,
}

impl JkrConstants {
    /// The constants of surface energy `gamma` (> 0) against effective modulus `e_star`.
    pub fn new(gamma: f64, e_star: f64) -> Self {
        JkrConstants {
            surface_energy: gamma,
            sqrt_c: (PI * gamma / e_star).sqrt(),
            adhesion: 4.0 * (PI * gamma * e_star).sqrt(),
            l3_per_radius: gamma * gamma / (e_star * e_star),
        }
    }

    /// The force F(a) = 4E*a³/(3R*) − 4√(πγE*) a^{3/2} and its repulsive (Hertz-like) part
    /// 4E*a³/(3R*), for s = √a on the root of overlap δ. On the root a²/R* = 2√(πγ/E*) √a + δ,
    /// so the repulsive part is (4/3) E* a (2√(πγ/E*) s + δ): no division by R*.
    #[inline(always)]
    pub fn forces_on_root(&self, s: f64, overlap: f64, e_star: f64) -> (f64, f64) {
        let a = s * s;
        let repulsive = (4.0 / 3.0) * e_star * a * (2.0 * self.sqrt_c * s + overlap);
        (repulsive - self.adhesion * a * s, repulsive)
    }
}

/// Contact radius on the stable branch for overlap δ (closed form + one Newton polish).
///
/// Valid for δ ≥ −2.5538 L; below that no real root exists and the value returned is the radius at
/// the limit.
#[inline]
pub fn contact_radius(overlap: f64, r_eff: f64, gamma: f64, e_star: f64) -> f64 {
    let r2 = r_eff * r_eff;
    let dr = overlap * r_eff;
    let dr2 = dr * dr;
    let t0 = gamma * gamma * r2 * r2 * e_star;
    let t1 = 27.0 * PI * PI * t0;
    let t2 = 8.0 * dr * dr2 * e_star * e_star * e_star;
    let t3 = 4.0 * dr2 * e_star;
    let s1 = (t0 * (t1 + 2.0 * t2)).max(0.0);
    let t4 = (t1 + t2 + 3.0 * 3f64.sqrt() * PI * s1.sqrt()).cbrt();
    let t5 = t3 / t4 + t4 / e_star;
    let t6 = (2.0 * dr + t5).max(0.0).sqrt();
    let s3 = (4.0 * dr - t5 + 6.0 * 6f64.sqrt() * gamma * PI * r2 / (e_star * t6)).max(0.0);
    let mut a = (t6 + s3.sqrt()) / 6f64.sqrt();
    // One Newton polish on f(a) = a²/R − 2√(πγa/E) − δ; f' = 2a/R − √(πγ/(E a)).
    let c = PI * gamma / e_star;
    let root = (c * a).sqrt();
    let f = a * a / r_eff - 2.0 * root - overlap;
    let fp = 2.0 * a / r_eff - root / a;
    if fp > 1e-3 * a / r_eff {
        let next = a - f / fp;
        if next > 0.0 {
            a = next;
        }
    }
    a
}

/// True when a gap overlap δ ≤ 0 lies within the lifecycle's reach k·L (k = [`JkrLifecycle::break_overlap_over_l`]
/// < 0), decided without a cube root: (−δ)³ against (−k)³ L³ with L³ = R* γ²/E*² (`l3_per_radius`).
/// `inclusive` keeps δ = kL itself (EDEM V1); the hysteretic lifecycles break there.
#[inline(always)]
pub fn within_reach(overlap: f64, r_eff: f64, l3_per_radius: f64, k: f64, inclusive: bool) -> bool {
    let d3 = -overlap * overlap * overlap; // (−δ)³ ≥ 0
    let reach3 = -k * k * k * r_eff * l3_per_radius;
    if inclusive {
        d3 <= reach3
    } else {
        d3 < reach3
    }
}

/// Largest number of Newton iterations [`contact_root_from`] takes before it gives up.
pub const ROOT_ITERATIONS: usize = 8;

/// √a of the stable-branch contact radius for overlap δ, iterated from `s_prev` (last step's √a).
///
/// With s = √a the radius solves G(s) = s⁴ − k s − δR* = 0, k = 2√(πγ/E*) R* (`sqrt_c` = √(πγ/E*)).
/// G′ = 4s³ − k does not depend on δ and G is convex, so from any s on the stable branch (G′ > 0) the
/// iterates reach the root. Each iteration takes one division. With u = G/G′ and c₂ = G″/(2G′) = 6s²/G′:
/// - where |c₂u| ≤ 0.1, a third-order (Chebyshev) step s ← s − u(1 + c₂u). Its error keeps its sign
///   (2c₂² − G‴/(6G′) > 0 on the stable branch) and is about 2c₂²|u|³; once that is below 1e-16 s
///   the iteration stops;
/// - elsewhere (a long way from the root, or near the fold), a Newton step s ← s − u.
///
/// Returns `None` when an iterate reaches the fold G′ ≤ 0 (no root: δ below the displacement limit),
/// or when it does not settle in [`ROOT_ITERATIONS`] steps; the caller then falls back to the
/// closed form. In the settled reference bed this takes 2.0 iterations per contact per step, against
/// 2.7 for Newton stopped at the same accuracy.
#[inline(always)]
pub fn contact_root_from(s_prev: f64, overlap: f64, r_eff: f64, sqrt_c: f64) -> Option<f64> {
    let k = 2.0 * sqrt_c * r_eff;
    let dr = overlap * r_eff;
    let mut s = s_prev;
    for _ in 0..ROOT_ITERATIONS {
        let s2 = s * s;
        let s3 = s2 * s;
        let slope = 4.0 * s3 - k;
        if slope.is_nan() || slope <= 0.0 {
            return None;
        }
        let inv = 1.0 / slope;
        let u = (s3 * s - k * s - dr) * inv;
        let cu = 6.0 * s2 * inv * u;
        if cu.abs() <= 0.1 {
            s -= u * (1.0 + cu);
            if 2.0 * cu * cu * u.abs() <= 1e-16 * s {
                return Some(s);
            }
        } else {
            s -= u;
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed-form force F(a) = 4E*a³/(3R*) − 4√(πγE*) a^{3/2} (positive = repulsive): the
    /// oracle the kernel's root form is checked against.
    fn force(a: f64, r_eff: f64, gamma: f64, e_star: f64) -> f64 {
        let a32 = a * a.sqrt();
        repulsive_force(a, r_eff, e_star) - 4.0 * (PI * gamma * e_star).sqrt() * a32
    }

    /// The Hertz-like repulsive part 4E*a³/(3R*) (EDEM's friction load, contact-model.md §2.1).
    fn repulsive_force(a: f64, r_eff: f64, e_star: f64) -> f64 {
        4.0 * e_star * a * a * a / (3.0 * r_eff)
    }

    /// Bisection reference root of δ(a) = δ on the stable branch.
    fn reference_root(delta: f64, r: f64, g: f64, e: f64) -> f64 {
        let a_min = (PI * g * r * r / (4.0 * e)).cbrt();
        let (mut lo, mut hi) = (
            a_min,
            a_min.max((r * delta.abs()).sqrt()) * 4.0 + 10.0 * a_min,
        );
        for _ in 0..300 {
            let mid = 0.5 * (lo + hi);
            if overlap_of_radius(mid, r, g, e) < delta {
                lo = mid
            } else {
                hi = mid
            }
        }
        0.5 * (lo + hi)
    }

    #[test]
    fn constants_match_their_definitions() {
        assert!((PULLOFF_OVERLAP_OVER_L - (3.0 * PI * PI / 16.0).cbrt()).abs() < 1e-14);
        assert!((DISPLACEMENT_LIMIT_OVER_L - 0.75 * (4.0 * PI * PI).cbrt()).abs() < 1e-14);
        let (r, g, e) = (1.25e-3, 1.43, 1.4286e7);
        let l = length_scale(r, g, e);
        let dc = overlap_of_radius(edem_cutoff_radius(r, g, e), r, g, e);
        assert!((dc / l - EDEM_CUTOFF_OVER_L).abs() < 1e-12, "{}", dc / l);
    }

    /// JKR check (e): a(δ) against the quartic, relative residual < 1e-12 over δ ∈ [−2.55 L, 10⁴ L].
    #[test]
    fn contact_radius_solves_the_quartic() {
        for &(r, g, e) in &[
            (1.25e-3, 1.43, 1.4286e7),
            (0.7, 0.4, 3.0),
            (5e-3, 0.05, 5e9),
        ] {
            let l = length_scale(r, g, e);
            let mut worst: f64 = 0.0;
            let n = 4000;
            for k in 0..=n {
                // log-spaced on the positive side, linear on the negative side
                let delta = if k < n / 4 {
                    -2.55 * l * (1.0 - k as f64 / (n / 4) as f64)
                } else {
                    l * 10f64.powf(-6.0 + 10.0 * (k - n / 4) as f64 / (3 * n / 4) as f64)
                };
                let a = contact_radius(delta, r, g, e);
                let quartic = a.powi(4) - 2.0 * r * delta * a * a - 4.0 * PI * g * r * r / e * a
                    + r * r * delta * delta;
                let scale = a.powi(4)
                    + (2.0 * r * delta * a * a).abs()
                    + 4.0 * PI * g * r * r / e * a
                    + r * r * delta * delta;
                worst = worst.max(quartic.abs() / scale);
                let a_ref = reference_root(delta, r, g, e);
                assert!(
                    (a / a_ref - 1.0).abs() < 1e-7,
                    "δ/L = {} a = {a} ref {a_ref}",
                    delta / l
                );
            }
            assert!(worst < 1e-12, "worst relative quartic residual {worst:e}");
        }
    }

    /// The warm start finds the closed form's root: along slow overlap paths (loading and unloading
    /// into the gap, down to the displacement limit) it always succeeds, and whenever it succeeds
    /// (fast paths, jumps across the whole range) it agrees with the closed form to 1e-13; below the
    /// displacement limit it gives up (the closed form then takes the limit radius).
    #[test]
    fn warm_start_reaches_the_closed_form_root() {
        let (r, g, e) = (1.25e-3, 1.43, 1.4286e7);
        let l = length_scale(r, g, e);
        let sqrt_c = (PI * g / e).sqrt();
        let mut solved = 0;
        for &(from, to, n, slow) in &[
            (10.0, -2.55, 20_000, true), // slow unloading into the gap, 6e-4 L per step
            (-2.55, 10.0, 20_000, true), // slow loading out of the gap
            (1.0, 1e4, 20_000, true),    // slow loading, deep
            (-2.55, 1e3, 400, false),    // fast loading
            (1e4, -2.5, 3, false),       // jumps
            (-2.5, 1e4, 3, false),
        ] {
            let mut s = contact_radius(from * l, r, g, e).sqrt();
            for k in 1..=n {
                let delta = l * (from + (to - from) * k as f64 / n as f64);
                let cold = contact_radius(delta, r, g, e);
                match contact_root_from(s, delta, r, sqrt_c) {
                    Some(warm) => {
                        assert!(
                            (warm * warm / cold - 1.0).abs() < 1e-13,
                            "δ/L = {}: warm {} closed form {cold}",
                            delta / l,
                            warm * warm
                        );
                        solved += 1;
                    }
                    None => assert!(!slow, "no root from {s} at δ/L = {}", delta / l),
                }
                s = cold.sqrt();
            }
        }
        assert!(solved >= 60_000, "{solved}");
        let s = contact_radius(-2.5 * l, r, g, e).sqrt();
        assert_eq!(contact_root_from(s, -2.6 * l, r, sqrt_c), None);
    }

    #[test]
    fn reach_without_a_cube_root() {
        let (r, g, e) = (1.25e-3, 1.43, 1.4286e7);
        let l = length_scale(r, g, e);
        let l3r = g * g / (e * e);
        let k = EDEM_CUTOFF_OVER_L;
        assert!(within_reach(0.999 * k * l, r, l3r, k, true));
        assert!(!within_reach(1.001 * k * l, r, l3r, k, true));
        assert!(within_reach(0.0, r, l3r, k, false));
    }

    #[test]
    fn universal_points_of_the_curve() {
        let (r, g, e) = (1.25e-3, 1.43, 1.4286e7);
        let l = length_scale(r, g, e);
        let pgr = PI * g * r;
        // (a) F(δ = 0) = −(8/3) π γ R*
        let f0 = force(contact_radius(0.0, r, g, e), r, g, e);
        assert!((f0 / pgr + 8.0 / 3.0).abs() < 1e-9, "{}", f0 / pgr);
        // (b) zero force at δ0 = a0²/(3R*), a0³ = 9πγR*²/E*; δ0 = 3.0937 L
        let a0 = (9.0 * PI * g * r * r / e).cbrt();
        let d0 = a0 * a0 / (3.0 * r);
        assert!((d0 / l - 3.0937).abs() < 1e-4);
        assert!(force(contact_radius(d0, r, g, e), r, g, e).abs() < 1e-9 * pgr);
        // force minimum −3πγR* at −1.2277 L
        let fm = force(
            contact_radius(-PULLOFF_OVERLAP_OVER_L * l, r, g, e),
            r,
            g,
            e,
        );
        assert!((fm / pgr + 3.0).abs() < 1e-6, "{}", fm / pgr);
        // displacement limit: −(5/3) πγR*
        let fd = force(
            contact_radius(-DISPLACEMENT_LIMIT_OVER_L * l * (1.0 - 1e-12), r, g, e),
            r,
            g,
            e,
        );
        assert!((fd / pgr + 5.0 / 3.0).abs() < 1e-3, "{}", fd / pgr);
        // stable branch at EDEM δ_c: −1.832 πγR*
        let fc = force(contact_radius(EDEM_CUTOFF_OVER_L * l, r, g, e), r, g, e);
        assert!((fc / pgr + 1.832).abs() < 1e-3, "{}", fc / pgr);
    }

    #[test]
    fn forces_on_the_root_equal_the_closed_forms() {
        let (r, g, e) = (1.25e-3, 1.43, 1.4286e7);
        let j = JkrConstants::new(g, e);
        let l = length_scale(r, g, e);
        for delta in [-2.0 * l, -0.5 * l, 0.0, 3.0 * l, 40.0 * l] {
            let a = contact_radius(delta, r, g, e);
            let (f, rep) = j.forces_on_root(a.sqrt(), delta, e);
            let scale = 3.0 * PI * g * r;
            assert!((f - force(a, r, g, e)).abs() < 1e-9 * scale, "{delta}");
            assert!(
                (rep - repulsive_force(a, r, e)).abs() < 1e-9 * scale,
                "{delta}"
            );
        }
    }
}
