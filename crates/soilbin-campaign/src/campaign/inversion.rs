//! Inverting response surfaces for the parameters that meet the targets.
//!
//! Each response is fitted by a full quadratic surface in the unit coordinates u of the design,
//! ŷ(u) = β₀ + Σ β_i u_i + Σ_{i≤j} β_ij u_i u_j, by least squares over the design points' seed means;
//! its residual standard error s (seed scatter and the surface's own misfit together) and the
//! prediction variance s² x(u)ᵀ(XᵀX)⁻¹x(u) enter the uncertainty. With at least as many targets as
//! parameters the calibrated point minimises χ²(u) = Σ (ŷ_r(u) − t_r)² / (σ_t,r² + s_r²) inside the
//! tested box (never outside: a minimum on the boundary says the range must be widened); its
//! covariance is (Jᵀ W J)⁻¹ with J = ∂ŷ/∂u and W the same weights (Gauss–Newton). With fewer targets
//! than parameters the targets fix a family of solutions, not a point: for two parameters and one
//! target the iso-response curve ŷ(u) = t is traced and reported, and the calibration says a second
//! response is needed.

use super::linalg::{inverse, least_squares};

/// A response's model over the design's unit coordinates, as the inversion uses it: the quadratic
/// [`Surface`] or the [`super::gp::GaussianProcess`].
pub trait ResponseModel {
    /// ŷ(u).
    fn value(&self, u: &[f64]) -> f64;
    /// ∂ŷ/∂u.
    fn gradient(&self, u: &[f64]) -> Vec<f64>;
    /// The scatter of a point about the model (the response's unit): seed scatter and misfit.
    fn noise_sd(&self) -> f64;
    /// The standard error of ŷ(u) as an estimate of the mean response.
    fn prediction_se(&self, u: &[f64]) -> f64;
    /// Coefficient of determination: the fit's for the quadratic, leave-one-out for the process.
    fn skill(&self) -> f64;
}

/// The terms of the full quadratic in k unit coordinates: 1, u_i, u_i u_j (i ≤ j).
pub fn quadratic_terms(u: &[f64]) -> Vec<f64> {
    let mut x = Vec::with_capacity(1 + u.len() * (u.len() + 3) / 2);
    x.push(1.0);
    x.extend_from_slice(u);
    for i in 0..u.len() {
        for j in i..u.len() {
            x.push(u[i] * u[j]);
        }
    }
    x
}

/// A fitted response surface.
#[derive(Debug, Clone, PartialEq)]
pub struct Surface {
    /// Coefficients of [`quadratic_terms`].
    pub beta: Vec<f64>,
    /// (XᵀX)⁻¹ of the fit.
    pub inv: Vec<Vec<f64>>,
    /// Residual standard error (the response's unit).
    pub s: f64,
    /// Coefficient of determination.
    pub r2: f64,
    /// Points fitted.
    pub n: usize,
}

impl Surface {
    /// Fits the quadratic to (u, y) points; None when they do not determine it (too few points, or
    /// a design that does not reach the curvature, like a 2-level grid).
    pub fn fit(points: &[(Vec<f64>, f64)]) -> Option<Surface> {
        Surface::fit_weighted(points, &vec![1.0; points.len()])
    }

    /// [`Surface::fit`] by weighted least squares, point i weighing `weights[i]`: a mean over n_i
    /// seeds weighs n_i / n_min (its variance is σ²/n_i), so a verification's seeds folded into
    /// the design (`campaign verify` after a failed test) count as that many trials, not one. `s`
    /// is then the scatter of a point of weight 1. Unit weights give the unweighted fit's bits.
    pub fn fit_weighted(points: &[(Vec<f64>, f64)], weights: &[f64]) -> Option<Surface> {
        if weights.len() != points.len() || weights.iter().any(|w| !(*w > 0.0 && w.is_finite())) {
            return None;
        }
        let root: Vec<f64> = weights.iter().map(|w| w.sqrt()).collect();
        let x: Vec<Vec<f64>> = points
            .iter()
            .zip(&root)
            .map(|(p, r)| quadratic_terms(&p.0).into_iter().map(|a| a * r).collect())
            .collect();
        let y: Vec<f64> = points.iter().zip(&root).map(|(p, r)| p.1 * r).collect();
        let p = x.first()?.len();
        if points.len() < p + 1 {
            return None;
        }
        let (beta, inv) = least_squares(&x, &y)?;
        if inv
            .iter()
            .enumerate()
            .any(|(i, r)| !(r[i].is_finite() && r[i] < 1e12))
        {
            return None;
        }
        let pred = |row: &Vec<f64>| row.iter().zip(&beta).map(|(a, b)| a * b).sum::<f64>();
        let ss: f64 = x.iter().zip(&y).map(|(r, yi)| (yi - pred(r)).powi(2)).sum();
        let w_sum: f64 = weights.iter().sum();
        let mean = points
            .iter()
            .zip(weights)
            .map(|(p, w)| w * p.1)
            .sum::<f64>()
            / w_sum;
        let st: f64 = points
            .iter()
            .zip(weights)
            .map(|(p, w)| w * (p.1 - mean).powi(2))
            .sum();
        Some(Surface {
            s: (ss / (points.len() - p) as f64).sqrt(),
            r2: if st > 0.0 { 1.0 - ss / st } else { 1.0 },
            beta,
            inv,
            n: points.len(),
        })
    }

    /// ŷ(u).
    pub fn value(&self, u: &[f64]) -> f64 {
        quadratic_terms(u)
            .iter()
            .zip(&self.beta)
            .map(|(a, b)| a * b)
            .sum()
    }

    /// ∂ŷ/∂u.
    pub fn gradient(&self, u: &[f64]) -> Vec<f64> {
        let k = u.len();
        let mut g: Vec<f64> = self.beta[1..=k].to_vec();
        let mut idx = 1 + k;
        for i in 0..k {
            for j in i..k {
                let b = self.beta[idx];
                if i == j {
                    g[i] += 2.0 * b * u[i];
                } else {
                    g[i] += b * u[j];
                    g[j] += b * u[i];
                }
                idx += 1;
            }
        }
        g
    }

    /// The standard error of ŷ(u) as an estimate of the mean response.
    pub fn prediction_se(&self, u: &[f64]) -> f64 {
        let x = quadratic_terms(u);
        let q: f64 = (0..x.len())
            .map(|i| {
                (0..x.len())
                    .map(|j| x[i] * self.inv[i][j] * x[j])
                    .sum::<f64>()
            })
            .sum();
        self.s * q.max(0.0).sqrt()
    }
}

impl ResponseModel for Surface {
    fn value(&self, u: &[f64]) -> f64 {
        Surface::value(self, u)
    }
    fn gradient(&self, u: &[f64]) -> Vec<f64> {
        Surface::gradient(self, u)
    }
    fn noise_sd(&self) -> f64 {
        self.s
    }
    fn prediction_se(&self, u: &[f64]) -> f64 {
        Surface::prediction_se(self, u)
    }
    fn skill(&self) -> f64 {
        self.r2
    }
}

/// One response to meet: its model, the target's value and its standard error.
#[derive(Clone)]
pub struct Goal<'a> {
    /// The response's model.
    pub surface: &'a dyn ResponseModel,
    /// The target.
    pub target: f64,
    /// The target's standard error (the lab mean's).
    pub target_se: f64,
}

impl Goal<'_> {
    fn weight(&self) -> f64 {
        1.0 / (self.target_se.powi(2) + self.surface.noise_sd().powi(2)).max(1e-300)
    }
}

/// χ²(u) of the goals.
pub(super) fn chi2(goals: &[Goal], u: &[f64]) -> f64 {
    goals
        .iter()
        .map(|g| (g.surface.value(u) - g.target).powi(2) * g.weight())
        .sum()
}

/// The calibrated point and its uncertainty, in unit coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Inverted {
    /// The point.
    pub u: Vec<f64>,
    /// Its covariance (unit coordinates).
    pub covariance: Vec<Vec<f64>>,
    /// χ² there.
    pub chi2: f64,
    /// Coordinates on the box's boundary (the range should be widened).
    pub on_boundary: Vec<usize>,
}

impl Inverted {
    /// The correlation of the estimates of parameters `i` and `j`: near ±1 when the targets barely
    /// tell them apart (their curves cross at a shallow angle), the values moving together along a
    /// ridge of χ². Unchanged by each parameter's scaling to its range.
    pub fn correlation(&self, i: usize, j: usize) -> f64 {
        let c = &self.covariance;
        c[i][j] / (c[i][i] * c[j][j]).max(1e-300).sqrt()
    }
}

/// Minimises χ² over [0, 1]^k: the best of a grid of starts, then a projected Gauss–Newton descent.
pub fn invert(goals: &[Goal], k: usize) -> Option<Inverted> {
    if goals.len() < k || k == 0 {
        return None;
    }
    let per = match k {
        1 => 201,
        2 => 41,
        3 => 13,
        _ => 5,
    };
    let mut best = (f64::INFINITY, vec![0.5; k]);
    let total = (per as u64).pow(k as u32);
    for n in 0..total {
        let mut m = n;
        let u: Vec<f64> = (0..k)
            .map(|_| {
                let c = (m % per as u64) as f64 / (per - 1) as f64;
                m /= per as u64;
                c
            })
            .collect();
        let c = chi2(goals, &u);
        if c < best.0 {
            best = (c, u);
        }
    }
    let mut u = best.1;
    let jacobian =
        |u: &[f64]| -> Vec<Vec<f64>> { goals.iter().map(|g| g.surface.gradient(u)).collect() };
    let normal = |u: &[f64]| -> (Vec<Vec<f64>>, Vec<f64>) {
        let j = jacobian(u);
        let mut a = vec![vec![0.0; k]; k];
        let mut b = vec![0.0; k];
        for (row, g) in j.iter().zip(goals) {
            let w = g.weight();
            let r = g.surface.value(u) - g.target;
            for p in 0..k {
                b[p] += w * row[p] * r;
                for q in 0..k {
                    a[p][q] += w * row[p] * row[q];
                }
            }
        }
        (a, b)
    };
    for _ in 0..100 {
        let (a, b) = normal(&u);
        let Some(step) = solve(&a, &b) else { break };
        let mut lambda = 1.0;
        let c0 = chi2(goals, &u);
        let improved = loop {
            let trial: Vec<f64> = u
                .iter()
                .zip(&step)
                .map(|(x, s)| (x - lambda * s).clamp(0.0, 1.0))
                .collect();
            if chi2(goals, &trial) <= c0 {
                break Some(trial);
            }
            lambda *= 0.5;
            if lambda < 1e-6 {
                break None;
            }
        };
        match improved {
            Some(t) if t.iter().zip(&u).any(|(a, b)| (a - b).abs() > 1e-12) => u = t,
            _ => break,
        }
    }
    let (a, _) = normal(&u);
    let covariance = inverse(&a).unwrap_or_else(|| vec![vec![f64::INFINITY; k]; k]);
    let on_boundary = (0..k)
        .filter(|&i| u[i] <= 1e-6 || u[i] >= 1.0 - 1e-6)
        .collect();
    Some(Inverted {
        chi2: chi2(goals, &u),
        u,
        covariance,
        on_boundary,
    })
}

/// Solves A x = b (Gaussian elimination, partial pivoting).
fn solve(a: &[Vec<f64>], b: &[f64]) -> Option<Vec<f64>> {
    let inv = inverse(a)?;
    Some(
        inv.iter()
            .map(|r| r.iter().zip(b).map(|(x, y)| x * y).sum())
            .collect(),
    )
}

/// The roots in [0, 1] of g along a line, from sign changes over `n` intervals refined by
/// bisection (exact to 1e-12 of the unit interval for a smooth g).
fn roots_on_line(g: impl Fn(f64) -> f64, n: usize) -> Vec<f64> {
    let mut out = Vec::new();
    let mut prev = (0.0, g(0.0));
    if prev.1 == 0.0 {
        out.push(0.0);
    }
    for i in 1..=n {
        let x = i as f64 / n as f64;
        let gx = g(x);
        if gx == 0.0 {
            out.push(x);
        } else if prev.1 * gx < 0.0 {
            let (mut a, mut b, mut ga) = (prev.0, x, prev.1);
            for _ in 0..60 {
                let m = 0.5 * (a + b);
                let gm = g(m);
                if gm * ga <= 0.0 {
                    b = m;
                } else {
                    a = m;
                    ga = gm;
                }
            }
            out.push(0.5 * (a + b));
        }
        prev = (x, gx);
    }
    out
}

/// The iso-response curve ŷ(u₁, u₂) = t of a two-parameter model, traced both ways (for u₁ on a
/// grid the u₂ that meet the target, and for u₂ on a grid the u₁), so that a curve steep in either
/// direction is sampled densely; (u₁, u₂) points sorted along u₁ then u₂.
pub fn iso_curve(surface: &dyn ResponseModel, target: f64, samples: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let f = |a: f64, b: f64| surface.value(&[a, b]) - target;
    for s in 0..=samples {
        let g = s as f64 / samples as f64;
        for u2 in roots_on_line(|x| f(g, x), 64) {
            out.push((g, u2));
        }
        for u1 in roots_on_line(|x| f(x, g), 64) {
            out.push((u1, g));
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    out.dedup();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points(f: impl Fn(&[f64]) -> f64, k: usize) -> Vec<(Vec<f64>, f64)> {
        let l: usize = 5;
        (0..l.pow(k as u32))
            .map(|mut n| {
                let u: Vec<f64> = (0..k)
                    .map(|_| {
                        let c = (n % l) as f64 / (l - 1) as f64;
                        n /= l;
                        c
                    })
                    .collect();
                let y = f(&u);
                (u, y)
            })
            .collect()
    }

    /// Two responses of two parameters meeting their targets at one point: found, with a small
    /// covariance.
    #[test]
    fn two_targets_pin_two_parameters() {
        let fa = |u: &[f64]| 30.0 + 10.0 * u[0] + 4.0 * u[1] - 3.0 * u[0] * u[0];
        let fb = |u: &[f64]| 1200.0 + 50.0 * u[0] + 300.0 * u[1] + 20.0 * u[1] * u[1];
        let (sa, sb) = (
            Surface::fit(&points(fa, 2)).unwrap(),
            Surface::fit(&points(fb, 2)).unwrap(),
        );
        assert!(sa.r2 > 0.999999 && sb.r2 > 0.999999);
        let truth = [0.3, 0.6];
        let goals = [
            Goal {
                surface: &sa,
                target: fa(&truth),
                target_se: 0.1,
            },
            Goal {
                surface: &sb,
                target: fb(&truth),
                target_se: 5.0,
            },
        ];
        let inv = invert(&goals, 2).unwrap();
        assert!(
            (inv.u[0] - 0.3).abs() < 1e-6 && (inv.u[1] - 0.6).abs() < 1e-6,
            "{inv:?}"
        );
        assert!(inv.on_boundary.is_empty());
        assert!(inv.covariance[0][0] > 0.0 && inv.covariance[0][0] < 1e-2);
    }

    /// Targets whose curves cross square on are told apart (correlation near 0); nearly parallel
    /// ones are not (near −1 for y₁ = u₀ + u₁, y₂ = u₀ + 1.1 u₁: (JᵀJ)⁻¹ ∝ [[2.21, −2.1], [−2.1, 2]],
    /// r = −2.1/√4.42 = −0.99887).
    #[test]
    fn the_correlation_says_how_well_two_targets_cross() {
        let corr = |fa: &dyn Fn(&[f64]) -> f64, fb: &dyn Fn(&[f64]) -> f64| {
            let truth = [0.4, 0.5];
            let fitted = [fa, fb].map(|f| Surface::fit(&points(f, 2)).map(|s| (s, f(&truth))));
            let [Some(a), Some(b)] = fitted else {
                panic!("a 5 × 5 grid determines a quadratic")
            };
            let goals = [&a, &b].map(|(s, t)| Goal {
                surface: s,
                target: *t,
                target_se: 0.01,
            });
            invert(&goals, 2).map(|inv| inv.correlation(0, 1))
        };
        let square = corr(&|u| u[0] + u[1], &|u| u[0] - u[1]);
        assert!(square.is_some_and(|r| r.abs() < 1e-6), "{square:?}");
        let shallow = corr(&|u| u[0] + u[1], &|u| u[0] + 1.1 * u[1]);
        assert!(
            shallow.is_some_and(|r| (r + 2.1 / 4.42f64.sqrt()).abs() < 1e-4),
            "{shallow:?}"
        );
    }

    /// One target of two parameters: no point, a curve; every point on it meets the target.
    #[test]
    fn one_target_of_two_parameters_is_a_curve() {
        let f = |u: &[f64]| 30.0 + 10.0 * u[0] + 8.0 * u[1];
        let s = Surface::fit(&points(f, 2)).unwrap();
        assert!(invert(
            &[Goal {
                surface: &s,
                target: 39.0,
                target_se: 0.1
            }],
            2
        )
        .is_none());
        let curve = iso_curve(&s, 39.0, 50);
        assert!(curve.len() > 20);
        for (a, b) in curve {
            assert!((f(&[a, b]) - 39.0).abs() < 1e-6);
        }
    }

    /// A two-level grid cannot show curvature: the quadratic is refused.
    #[test]
    fn two_levels_cannot_fit_a_quadratic() {
        let pts: Vec<(Vec<f64>, f64)> = [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0], [1.0, 1.0]]
            .iter()
            .map(|u| (u.to_vec(), u[0] + u[1]))
            .collect();
        assert!(Surface::fit(&pts).is_none());
    }

    /// A point that is the mean of four seeds weighs as four trials: the weighted fit of the means
    /// equals the plain fit of every trial (same coefficients to rounding), and a misfitting point's
    /// pull on the surface grows with its weight.
    #[test]
    fn a_mean_of_four_seeds_weighs_as_four_trials() {
        let f = |u: &[f64]| 30.0 + 10.0 * u[0] + 4.0 * u[1] - 3.0 * u[0] * u[0] + u[0] * u[1];
        let noise = [0.3, -0.2, 0.5, -0.1];
        let mut trials = points(f, 2);
        let centre = vec![0.4, 0.6];
        for e in noise {
            trials.push((centre.clone(), f(&centre) + 1.0 + e));
        }
        let mut means = points(f, 2);
        means.push((
            centre.clone(),
            f(&centre) + 1.0 + noise.iter().sum::<f64>() / 4.0,
        ));
        let mut w = vec![1.0; means.len()];
        w[means.len() - 1] = 4.0;
        let all = Surface::fit(&trials).unwrap();
        let weighted = Surface::fit_weighted(&means, &w).unwrap();
        for (a, b) in all.beta.iter().zip(&weighted.beta) {
            assert!(
                (a - b).abs() < 1e-9,
                "{:?} against {:?}",
                all.beta,
                weighted.beta
            );
        }
        let plain = Surface::fit(&means).unwrap();
        let (at_w, at_1) = (weighted.value(&centre), plain.value(&centre));
        assert!(
            at_w - f(&centre) > at_1 - f(&centre) + 0.05,
            "{at_w} {at_1}"
        );
        let unit = Surface::fit_weighted(&means, &vec![1.0; means.len()]).unwrap();
        assert_eq!(unit, plain, "unit weights, the same bits");
        assert!(Surface::fit_weighted(&means, &[1.0]).is_none());
    }
}
