//! Surface-energy calibration against angle-of-repose trials (spec `soil-and-repose.md` §3): the
//! statistics of the lab angles and of each level's trials, the fit of angle against surface energy
//! (linear, or quadratic when the linear residual is above the seed scatter), the bracket rule (no
//! extrapolation: add a level until the lab mean lies inside the tested range), the inversion and its
//! uncertainty propagated from the seed scatter through the least-squares fit.

/// Why the angles cannot be fitted or inverted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// Fewer than two levels with a trial.
    #[error("the fit needs at least two surface-energy levels, each with a trial")]
    TooFewLevels,
    /// The normal equations are singular.
    #[error("the levels do not determine a line")]
    Degenerate,
    /// The fitted angle falls with surface energy over the range.
    #[error("the angle does not rise with surface energy over {lo}–{hi} J/m² ({a_lo:.2}° → {a_hi:.2}°): the trials are too noisy or the range too narrow to calibrate")]
    NotRising {
        /// Lowest level (J/m²).
        lo: f64,
        /// Highest level (J/m²).
        hi: f64,
        /// Fitted angle there (deg).
        a_lo: f64,
        /// Fitted angle there (deg).
        a_hi: f64,
    },
    /// The target lies below the cohesionless angle.
    #[error("the lab angle {target:.2}° is below the cohesionless trial's {a_lo:.2}°: surface energy cannot lower it; lower the friction or rolling friction first")]
    BelowCohesionless {
        /// The lab mean (deg).
        target: f64,
        /// The fitted angle at γ = 0 (deg).
        a_lo: f64,
    },
    /// The fitted curve is not rising at the root.
    #[error("the fitted angle is not rising at {at:.3} J/m² (slope {slope:.3}°/(J/m²))")]
    SlopeNotRising {
        /// The root (J/m²).
        at: f64,
        /// The slope there (deg per J/m²).
        slope: f64,
    },
}

/// Two-sided 97.5 % quantile of Student's t for `df` degrees of freedom (df ≥ 1).
pub fn t975(df: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    match df {
        0 => f64::INFINITY,
        1..=30 => T[df - 1],
        _ => 1.96 + 2.4 / df as f64,
    }
}

/// Mean, sample standard deviation and the 95 % half-interval of the mean (Student's t).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stats {
    /// Number of values.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (n − 1); 0 for one value.
    pub sd: f64,
    /// Half-width of the 95 % interval of the mean; infinite for one value.
    pub ci95: f64,
}

/// The statistics of `v` (at least one value).
pub fn stats(v: &[f64]) -> Stats {
    let n = v.len();
    let mean = v.iter().sum::<f64>() / n.max(1) as f64;
    let sd = if n > 1 {
        (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    } else {
        0.0
    };
    let ci95 = if n > 1 {
        t975(n - 1) * sd / (n as f64).sqrt()
    } else {
        f64::INFINITY
    };
    Stats { n, mean, sd, ci95 }
}

/// One surface-energy level: its trials' angles (one mean angle per seed).
#[derive(Debug, Clone, PartialEq)]
pub struct Level {
    /// Surface energy γ (J/m²).
    pub surface_energy: f64,
    /// Mean angle of each trial (deg).
    pub angles: Vec<f64>,
}

/// Angle against surface energy, θ(γ) = c0 + c1 γ + c2 γ² (c2 = 0 for a linear fit).
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// Coefficients c0, c1, c2.
    pub coef: [f64; 3],
    /// Quadratic (true) or linear.
    pub quadratic: bool,
    /// RMS residual of the level means about the fit (deg).
    pub residual: f64,
    /// Pooled seed-to-seed SD of one trial (deg); 0 with one seed per level.
    pub seed_sd: f64,
    /// Covariance of the coefficients (deg², per unit of γ^(i+j)), from the larger of the seed
    /// scatter and the level means' scatter about the curve.
    pub covariance: [[f64; 3]; 3],
    /// The level means' misfit about the curve as the SD of one trial (deg), where the levels
    /// outnumber the coefficients; None for a curve through every level (its own error unknown).
    pub misfit_sd: Option<f64>,
    /// The tested range of γ.
    pub range: (f64, f64),
}

impl Fit {
    /// θ(γ) (deg).
    pub fn angle(&self, g: f64) -> f64 {
        self.coef[0] + self.coef[1] * g + self.coef[2] * g * g
    }
    /// dθ/dγ (deg per J/m²).
    pub fn slope(&self, g: f64) -> f64 {
        self.coef[1] + 2.0 * self.coef[2] * g
    }
    /// Standard deviation of the fitted curve at γ (deg), from the seed scatter and the misfit.
    pub fn sd_at(&self, g: f64) -> f64 {
        let x = [1.0, g, g * g];
        let k = if self.quadratic { 3 } else { 2 };
        let mut v = 0.0;
        for i in 0..k {
            for j in 0..k {
                v += x[i] * self.covariance[i][j] * x[j];
            }
        }
        v.max(0.0).sqrt()
    }
}

/// Solves the k×k system a x = b (Gaussian elimination with partial pivoting).
fn solve(mut a: [[f64; 3]; 3], mut b: [f64; 3], k: usize) -> Option<[f64; 3]> {
    for c in 0..k {
        let p = (c..k).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c].abs() < 1e-300 {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..k {
            let f = a[r][c] / a[c][c];
            let pivot = a[c];
            for (x, p) in a[r][c..k].iter_mut().zip(&pivot[c..k]) {
                *x -= f * p;
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; 3];
    for r in (0..k).rev() {
        let s: f64 = (r + 1..k).map(|c| a[r][c] * x[c]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    Some(x)
}

/// Least squares of the level means, degree 1 or 2, with the covariance from the seed scatter.
fn least_squares(levels: &[Level], degree: usize, seed_sd: f64) -> Option<Fit> {
    let k = degree + 1;
    let mut ata = [[0.0; 3]; 3];
    let mut atb = [0.0; 3];
    // weights: a level mean of n seeds has variance σ²/n
    for l in levels {
        let w = l.angles.len() as f64;
        let y = stats(&l.angles).mean;
        let x = [1.0, l.surface_energy, l.surface_energy.powi(2)];
        for i in 0..k {
            for j in 0..k {
                ata[i][j] += w * x[i] * x[j];
            }
            atb[i] += w * x[i] * y;
        }
    }
    let c = solve(ata, atb, k)?;
    let mut coef = [0.0; 3];
    coef[..k].copy_from_slice(&c[..k]);
    let fit = |g: f64| coef[0] + coef[1] * g + coef[2] * g * g;
    // the variance of one trial about the fitted curve: the seed scatter, or the weighted residual
    // variance of the level means when it is larger (the curve's own misfit), where the levels
    // outnumber the coefficients
    let weighted_ss: f64 = levels
        .iter()
        .map(|l| l.angles.len() as f64 * (stats(&l.angles).mean - fit(l.surface_energy)).powi(2))
        .sum();
    let misfit_var = (levels.len() > k).then(|| weighted_ss / (levels.len() - k) as f64);
    let var = seed_sd.powi(2).max(misfit_var.unwrap_or(0.0));
    // covariance σ² (AᵀWA)⁻¹, column by column
    let mut covariance = [[0.0; 3]; 3];
    for j in 0..k {
        let mut e = [0.0; 3];
        e[j] = 1.0;
        let col = solve(ata, e, k)?;
        for i in 0..k {
            covariance[i][j] = var * col[i];
        }
    }
    let residual = (levels
        .iter()
        .map(|l| (stats(&l.angles).mean - fit(l.surface_energy)).powi(2))
        .sum::<f64>()
        / levels.len() as f64)
        .sqrt();
    let lo = levels
        .iter()
        .map(|l| l.surface_energy)
        .fold(f64::INFINITY, f64::min);
    let hi = levels
        .iter()
        .map(|l| l.surface_energy)
        .fold(f64::NEG_INFINITY, f64::max);
    Some(Fit {
        coef,
        quadratic: degree == 2,
        residual,
        seed_sd,
        covariance,
        misfit_sd: misfit_var.map(f64::sqrt),
        range: (lo, hi),
    })
}

/// Pooled seed-to-seed SD of one trial over the levels with more than one seed.
pub fn pooled_seed_sd(levels: &[Level]) -> f64 {
    let (mut ss, mut df) = (0.0, 0usize);
    for l in levels.iter().filter(|l| l.angles.len() > 1) {
        let s = stats(&l.angles);
        ss += s.sd * s.sd * (s.n - 1) as f64;
        df += s.n - 1;
    }
    if df == 0 {
        0.0
    } else {
        (ss / df as f64).sqrt()
    }
}

/// Fits θ(γ) to the levels: linear, or quadratic when the linear residual is above the seed SD
/// and there are at least three levels.
pub fn fit(levels: &[Level]) -> Result<Fit, FitError> {
    let distinct = {
        let mut g: Vec<f64> = levels.iter().map(|l| l.surface_energy).collect();
        g.sort_by(f64::total_cmp);
        g.dedup();
        g.len()
    };
    if distinct < 2 || levels.iter().any(|l| l.angles.is_empty()) {
        return Err(FitError::TooFewLevels);
    }
    let sd = pooled_seed_sd(levels);
    let linear = least_squares(levels, 1, sd).ok_or(FitError::Degenerate)?;
    if distinct >= 3 && linear.residual > sd {
        if let Some(q) = least_squares(levels, 2, sd) {
            return Ok(q);
        }
    }
    Ok(linear)
}

/// What the campaign does next for a lab mean `target`.
#[derive(Debug, Clone, PartialEq)]
pub enum Next {
    /// The target lies inside the tested range: the calibrated γ and its standard uncertainty.
    Calibrated {
        /// γ (J/m²).
        surface_energy: f64,
        /// Its standard uncertainty from the seed scatter (J/m²).
        uncertainty: f64,
    },
    /// The target is outside the tested range: run this level and fit again.
    AddLevel(f64),
}

/// Inverts the fit for the lab mean, refusing to extrapolate: when the target lies beyond the tested
/// range the next level doubles the range on that side (below the lowest level it halves towards
/// 0). An angle below the cohesionless one cannot be reached with surface energy: that is an error.
pub fn invert(f: &Fit, target: f64) -> Result<Next, FitError> {
    let (lo, hi) = f.range;
    let (a_lo, a_hi) = (f.angle(lo), f.angle(hi));
    let rising = a_hi > a_lo;
    if !rising {
        return Err(FitError::NotRising { lo, hi, a_lo, a_hi });
    }
    if target > a_hi {
        return Ok(Next::AddLevel(hi + (hi - lo).max(0.5)));
    }
    if target < a_lo {
        if lo <= 0.0 {
            return Err(FitError::BelowCohesionless { target, a_lo });
        }
        return Ok(Next::AddLevel(0.5 * lo));
    }
    // bisection on the fitted curve inside the range (it may be quadratic)
    let (mut a, mut b) = (lo, hi);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if f.angle(m) < target {
            a = m;
        } else {
            b = m;
        }
    }
    let g = 0.5 * (a + b);
    let slope = f.slope(g);
    if slope <= 0.0 {
        return Err(FitError::SlopeNotRising { at: g, slope });
    }
    Ok(Next::Calibrated {
        surface_energy: g,
        uncertainty: f.sd_at(g) / slope,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lab_statistics_match_the_spec() {
        let lab = [
            38.81, 39.63, 38.85, 39.15, 38.73, 38.96, 37.92, 38.51, 38.49, 39.54,
        ];
        let s = stats(&lab);
        assert!((s.mean - 38.859).abs() < 1e-3, "{}", s.mean);
        assert!((s.sd - 0.51).abs() < 0.01, "{}", s.sd);
        assert!((s.ci95 - 0.36).abs() < 0.01, "{}", s.ci95);
    }

    #[test]
    fn linear_fit_inverts_exactly_and_propagates_the_scatter() {
        // θ = 30 + 4γ with a symmetric ±0.5° seed scatter
        let levels: Vec<Level> = [0.0, 1.5, 3.0]
            .iter()
            .map(|&g| Level {
                surface_energy: g,
                angles: vec![30.0 + 4.0 * g - 0.5, 30.0 + 4.0 * g, 30.0 + 4.0 * g + 0.5],
            })
            .collect();
        let f = fit(&levels).unwrap();
        assert!(!f.quadratic);
        assert!((f.coef[0] - 30.0).abs() < 1e-12 && (f.coef[1] - 4.0).abs() < 1e-12);
        assert!((f.seed_sd - 0.5).abs() < 1e-12);
        match invert(&f, 38.86).unwrap() {
            Next::Calibrated {
                surface_energy,
                uncertainty,
            } => {
                assert!(
                    (surface_energy - 8.86 / 4.0).abs() < 1e-9,
                    "{surface_energy}"
                );
                // σ of the line at γ over the slope: positive, below the seed SD / slope
                assert!(
                    uncertainty > 0.0 && uncertainty < 0.5 / 4.0,
                    "{uncertainty}"
                );
            }
            n => panic!("{n:?}"),
        }
        // beyond the range: a new level, never an extrapolation
        assert_eq!(invert(&f, 45.0).unwrap(), Next::AddLevel(6.0));
        assert!(invert(&f, 25.0)
            .unwrap_err()
            .to_string()
            .contains("cohesionless"));
    }

    #[test]
    fn curved_response_takes_a_quadratic() {
        // θ = 30 + 6γ − γ²: the line misses the middle level by far more than the seed scatter
        let levels: Vec<Level> = [0.0, 1.5, 3.0]
            .iter()
            .map(|&g| Level {
                surface_energy: g,
                angles: vec![30.0 + 6.0 * g - g * g - 0.1, 30.0 + 6.0 * g - g * g + 0.1],
            })
            .collect();
        let f = fit(&levels).unwrap();
        assert!(f.quadratic);
        assert!((f.coef[2] + 1.0).abs() < 1e-9);
        match invert(&f, 36.0).unwrap() {
            Next::Calibrated { surface_energy, .. } => {
                assert!((30.0 + 6.0 * surface_energy - surface_energy.powi(2) - 36.0).abs() < 1e-9)
            }
            n => panic!("{n:?}"),
        }
    }

    #[test]
    fn a_falling_response_is_refused() {
        let levels = vec![
            Level {
                surface_energy: 0.0,
                angles: vec![35.0],
            },
            Level {
                surface_energy: 1.0,
                angles: vec![34.0],
            },
        ];
        let f = fit(&levels).unwrap();
        assert!(invert(&f, 34.5)
            .unwrap_err()
            .to_string()
            .contains("does not rise"));
    }
}
