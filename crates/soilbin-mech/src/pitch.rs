//! The modified (deformed, 变性) elliptical pitch curve (spec `mechanism.md` §1.1–1.5).
//!
//! r(θ) = a(1 − k²) / (1 − k cos ψ(u)), u = nθ mod 2π, with the piecewise re-mapping
//! ψ = m u on 0 ≤ u ≤ π/m and ψ = (m u + 2(m − 1)π)/(2m − 1) on π/m < u ≤ 2π; θ is measured from the
//! far vertex, r(0) = a(1 + k).

use crate::error::{bad, MechResult};
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// A modified elliptical pitch curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PitchCurve {
    /// Semi-major axis a of the base ellipse (m).
    pub a: f64,
    /// Eccentricity k.
    pub k: f64,
    /// Deformation coefficient m (1 = the plain ellipse).
    pub m: f64,
    /// Order n (lobes per revolution).
    pub n: u32,
}

impl PitchCurve {
    /// A pitch curve; refuses a ≤ 0, k outside [0, 1), m ≤ 1/2, n = 0, and a curve that is not convex
    /// (a concave stretch of pitch curve undercuts the teeth).
    pub fn new(a: f64, k: f64, m: f64, n: u32) -> MechResult<Self> {
        if !(a > 0.0 && a.is_finite()) {
            return Err(bad("semi_major_axis", a, "must be positive (m)"));
        }
        if !(0.0..1.0).contains(&k) {
            return Err(bad("eccentricity", k, "must lie in [0, 1)"));
        }
        if !(m > 0.5 && m.is_finite()) {
            return Err(bad(
                "deformation",
                m,
                "must exceed 1/2 (at m = 1/2 the stretched half of the ellipse would need an infinite angle)",
            ));
        }
        if n == 0 {
            return Err(bad("order", 0.0, "must be at least 1"));
        }
        let c = PitchCurve { a, k, m, n };
        let (kappa, at) = c.min_curvature(20_000);
        if kappa <= 0.0 {
            return Err(bad(
                "pitch curve",
                kappa,
                &format!(
                    "is not convex (curvature {kappa:.4} 1/m at θ = {:.2}°): the teeth would undercut; \
                     lower the eccentricity or the deformation",
                    at.to_degrees()
                ),
            ));
        }
        Ok(c)
    }

    /// The base-ellipse angle ψ and dψ/dθ at θ.
    #[inline]
    pub fn psi(&self, theta: f64) -> (f64, f64) {
        let n = self.n as f64;
        let u = (n * theta).rem_euclid(TAU);
        let m = self.m;
        if u <= PI / m {
            (m * u, n * m)
        } else {
            (
                (m * u + 2.0 * (m - 1.0) * PI) / (2.0 * m - 1.0),
                n * m / (2.0 * m - 1.0),
            )
        }
    }

    /// Semi-latus rectum p = a(1 − k²) (m).
    pub fn p(&self) -> f64 {
        self.a * (1.0 - self.k * self.k)
    }

    /// r(θ) (m).
    #[inline]
    pub fn radius(&self, theta: f64) -> f64 {
        let (psi, _) = self.psi(theta);
        self.p() / (1.0 - self.k * psi.cos())
    }

    /// dr/dθ (m/rad).
    #[inline]
    pub fn radius_derivative(&self, theta: f64) -> f64 {
        let (psi, dpsi) = self.psi(theta);
        let d = 1.0 - self.k * psi.cos();
        -self.p() * self.k * psi.sin() / (d * d) * dpsi
    }

    /// d²r/dθ² (m/rad²); ψ is linear on each branch, so this jumps at the two junctions.
    #[inline]
    pub fn radius_second_derivative(&self, theta: f64) -> f64 {
        let (psi, dpsi) = self.psi(theta);
        let (s, c) = psi.sin_cos();
        let d = 1.0 - self.k * c;
        -self.p() * self.k * (c * d - 2.0 * self.k * s * s) / (d * d * d) * dpsi * dpsi
    }

    /// Curvature of the polar curve κ = (r² + 2r′² − r r″)/(r² + r′²)^{3/2} (1/m).
    pub fn curvature(&self, theta: f64) -> f64 {
        let (r, d1, d2) = (
            self.radius(theta),
            self.radius_derivative(theta),
            self.radius_second_derivative(theta),
        );
        (r * r + 2.0 * d1 * d1 - r * d2) / (r * r + d1 * d1).powf(1.5)
    }

    /// Smallest curvature over `samples` angles, and where.
    pub fn min_curvature(&self, samples: usize) -> (f64, f64) {
        (0..samples)
            .map(|i| {
                let t = TAU * i as f64 / samples as f64;
                (self.curvature(t), t)
            })
            .fold((f64::INFINITY, 0.0), |a, b| if b.0 < a.0 { b } else { a })
    }

    /// Largest radius a(1 + k) (m).
    pub fn r_max(&self) -> f64 {
        self.a * (1.0 + self.k)
    }
    /// Smallest radius a(1 − k) (m).
    pub fn r_min(&self) -> f64 {
        self.a * (1.0 - self.k)
    }

    /// The angles where ψ's branch changes within [0, 2π): smooth pieces lie between them.
    pub fn junctions(&self) -> Vec<f64> {
        let n = self.n as f64;
        let mut v = Vec::new();
        for lobe in 0..self.n {
            let base = TAU * lobe as f64 / n;
            v.push(base);
            v.push(base + PI / (self.m * n));
        }
        v
    }

    /// ∫ f over [lo, hi], split at the curve's junctions so every piece is smooth (Gauss–Legendre, 5
    /// points on `panels` panels per piece).
    pub fn integrate(&self, lo: f64, hi: f64, panels: usize, f: impl Fn(f64) -> f64) -> f64 {
        let mut cuts = vec![lo];
        let period = TAU / self.n as f64;
        let j = self.junctions();
        let first = (lo / period).floor() as i64 - 1;
        let last = (hi / period).ceil() as i64 + 1;
        for rev in first..=last {
            for &x in &j[..2.min(j.len())] {
                let t = x + rev as f64 * period;
                if t > lo && t < hi {
                    cuts.push(t);
                }
            }
        }
        cuts.push(hi);
        cuts.sort_by(|a, b| a.total_cmp(b));
        cuts.windows(2)
            .map(|w| gauss_legendre(w[0], w[1], panels, &f))
            .sum()
    }
}

/// Composite 5-point Gauss–Legendre quadrature.
pub fn gauss_legendre(lo: f64, hi: f64, panels: usize, f: &impl Fn(f64) -> f64) -> f64 {
    const X: [f64; 5] = [
        0.0,
        -0.538_469_310_105_683_1,
        0.538_469_310_105_683_1,
        -0.906_179_845_938_664,
        0.906_179_845_938_664,
    ];
    const W: [f64; 5] = [
        0.568_888_888_888_888_9,
        0.478_628_670_499_366_5,
        0.478_628_670_499_366_5,
        0.236_926_885_056_189_1,
        0.236_926_885_056_189_1,
    ];
    let panels = panels.max(1);
    let h = (hi - lo) / panels as f64;
    let mut sum = 0.0;
    for p in 0..panels {
        let c = lo + (p as f64 + 0.5) * h;
        for q in 0..5 {
            sum += W[q] * f(c + 0.5 * h * X[q]);
        }
    }
    0.5 * h * sum
}

/// The centre distance A closing a mate of `ratio` = z2/z1 teeth ratio:
/// ∫₀^{2π} r/(A − r) dθ = 2π·ratio (spec §1.5), by bisection on A ∈ (r_max, 20 r_max).
pub fn closure_center_distance(c: &PitchCurve, ratio: f64) -> MechResult<f64> {
    if !(ratio > 0.0 && ratio.is_finite()) {
        return Err(bad("gear ratio", ratio, "must be positive"));
    }
    let f = |a_c: f64| {
        c.integrate(0.0, TAU, 64, |t| {
            let r = c.radius(t);
            r / (a_c - r)
        }) - TAU * ratio
    };
    let (mut lo, mut hi) = (c.r_max() * (1.0 + 1e-12), 20.0 * c.r_max());
    if f(hi) > 0.0 {
        return Err(bad(
            "gear ratio",
            ratio,
            "too small: no centre distance up to 20 r_max closes the mate",
        ));
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// The closure residual of a given centre distance: the mate's turn per driver revolution minus
/// 2π·ratio (rad). Errors when the distance cannot span the curves (A ≤ r_max).
pub fn closure_residual(c: &PitchCurve, center_distance: f64, ratio: f64) -> MechResult<f64> {
    if center_distance.is_nan() || center_distance <= c.r_max() {
        return Err(bad(
            "center distance",
            center_distance,
            &format!(
                "cannot span the pitch curves: it must exceed the largest radius {:.6} m",
                c.r_max()
            ),
        ));
    }
    Ok(c.integrate(0.0, TAU, 64, |t| {
        let r = c.radius(t);
        r / (center_distance - r)
    }) - TAU * ratio)
}
