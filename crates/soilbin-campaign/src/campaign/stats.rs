//! The statistics a calibration is defended with: Student's t distribution (by the regularised
//! incomplete beta function), the two one-sided tests of equivalence (TOST, Schuirmann 1987) with
//! Welch's degrees of freedom, and the number of seeds that gives a TOST its power.

/// ln Γ(x), Lanczos (g = 7, 9 terms), for x > 0.
fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let t = x + 7.5;
    let mut a = C[0];
    for (k, c) in C.iter().enumerate().skip(1) {
        a += c / (x + k as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The continued fraction of the incomplete beta function (Lentz's method).
fn beta_cf(a: f64, b: f64, x: f64) -> f64 {
    let tiny = 1e-300;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < tiny {
        d = tiny;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..300 {
        let m = m as f64;
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 + aa * d;
        d = if d.abs() < tiny { tiny } else { d };
        c = 1.0 + aa / c;
        c = if c.abs() < tiny { tiny } else { c };
        d = 1.0 / d;
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 + aa * d;
        d = if d.abs() < tiny { tiny } else { d };
        c = 1.0 + aa / c;
        c = if c.abs() < tiny { tiny } else { c };
        d = 1.0 / d;
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < 1e-15 {
            break;
        }
    }
    h
}

/// The regularised incomplete beta function I_x(a, b).
pub fn incomplete_beta(a: f64, b: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    let front = ln_front.exp();
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_cf(a, b, x) / a
    } else {
        1.0 - front * beta_cf(b, a, 1.0 - x) / b
    }
}

/// The cumulative distribution of Student's t with `df` degrees of freedom.
pub fn t_cdf(t: f64, df: f64) -> f64 {
    let x = df / (df + t * t);
    let tail = 0.5 * incomplete_beta(0.5 * df, 0.5, x);
    if t >= 0.0 {
        1.0 - tail
    } else {
        tail
    }
}

/// The quantile of Student's t: the t with P(T ≤ t) = `p`.
pub fn t_quantile(p: f64, df: f64) -> f64 {
    let (mut lo, mut hi) = (-1e4, 1e4);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if t_cdf(mid, df) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The standard normal quantile (the t quantile of many degrees of freedom).
pub fn z_quantile(p: f64) -> f64 {
    t_quantile(p, 1e7)
}

/// A sample's size, mean and standard deviation (n − 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Size.
    pub n: f64,
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub sd: f64,
}

impl Sample {
    /// The sample of `v`.
    pub fn of(v: &[f64]) -> Sample {
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n.max(1.0);
        let sd = if v.len() > 1 {
            (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
        } else {
            0.0
        };
        Sample { n, mean, sd }
    }
}

/// The verdict of two one-sided tests of equivalence of a simulated and a measured sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tost {
    /// Simulated mean − measured mean.
    pub difference: f64,
    /// The equivalence margin δ.
    pub margin: f64,
    /// Welch's degrees of freedom.
    pub df: f64,
    /// The larger of the two one-sided p values.
    pub p: f64,
    /// The (1 − 2α) confidence interval of the difference.
    pub interval: (f64, f64),
    /// Equivalent at level α: the interval lies inside ±δ.
    pub equivalent: bool,
}

/// TOST (Schuirmann 1987) with Welch's standard error and degrees of freedom: H0 |μ_s − μ_m| ≥ δ is
/// rejected at level `alpha` when both one-sided tests reject.
pub fn tost(sim: Sample, measured: Sample, margin: f64, alpha: f64) -> Tost {
    let (vs, vm) = (
        sim.sd * sim.sd / sim.n,
        measured.sd * measured.sd / measured.n,
    );
    let se = (vs + vm).sqrt().max(1e-300);
    let df = if vs + vm > 0.0 {
        (vs + vm).powi(2)
            / (vs * vs / (sim.n - 1.0).max(1.0) + vm * vm / (measured.n - 1.0).max(1.0))
    } else {
        f64::INFINITY
    };
    let d = sim.mean - measured.mean;
    let p_low = 1.0 - t_cdf((d + margin) / se, df);
    let p_high = 1.0 - t_cdf((margin - d) / se, df);
    let t = t_quantile(1.0 - alpha, df.min(1e7));
    let interval = (d - t * se, d + t * se);
    Tost {
        difference: d,
        margin,
        df,
        p: p_low.max(p_high),
        interval,
        equivalent: p_low < alpha && p_high < alpha,
    }
}

/// The simulated seeds a TOST needs for `power` at level `alpha` when the true difference is 0: the
/// smallest n with (s²/n + s_m²/n_m) ≤ (δ / (z₁₋α + z₁₋β/₂))², normal approximation (Chow, Shao &
/// Wang 2008, §3.2). `None` when the measured sample's own scatter already uses up the margin.
pub fn seeds_for_power(
    sim_sd: f64,
    measured: Sample,
    margin: f64,
    alpha: f64,
    power: f64,
) -> Option<u32> {
    let z = z_quantile(1.0 - alpha) + z_quantile(1.0 - (1.0 - power) / 2.0);
    let room = (margin / z).powi(2) - measured.sd * measured.sd / measured.n;
    if room <= 0.0 {
        return None;
    }
    Some(((sim_sd * sim_sd / room).ceil() as u32).max(2))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Quantiles against the tables (e.g. Abramowitz & Stegun 26.7).
    #[test]
    fn t_quantiles_match_the_tables() {
        for (p, df, want) in [
            (0.975, 9.0, 2.262),
            (0.95, 9.0, 1.833),
            (0.975, 1.0, 12.706),
            (0.95, 30.0, 1.697),
            (0.975, 1e7, 1.960),
        ] {
            let t = t_quantile(p, df);
            assert!((t - want).abs() < 1e-3, "t({p}, {df}) = {t}, table {want}");
        }
        assert!((t_cdf(0.0, 5.0) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn tost_separates_equivalent_from_different() {
        let lab = Sample::of(&[
            38.81, 39.63, 38.85, 39.15, 38.73, 38.96, 37.92, 38.51, 38.49, 39.54,
        ]);
        let close = Sample {
            n: 8.0,
            mean: 39.1,
            sd: 0.6,
        };
        let far = Sample {
            n: 8.0,
            mean: 42.07,
            sd: 0.6,
        };
        assert!(tost(close, lab, 1.0, 0.05).equivalent);
        let f = tost(far, lab, 1.0, 0.05);
        assert!(!f.equivalent && f.p > 0.5, "{f:?}");
        // too few seeds with a large scatter cannot show equivalence even at no difference
        let noisy = Sample {
            n: 2.0,
            mean: lab.mean,
            sd: 3.0,
        };
        assert!(!tost(noisy, lab, 1.0, 0.05).equivalent);
        let n = seeds_for_power(2.5, lab, 1.0, 0.05, 0.8).unwrap();
        assert!((60..=120).contains(&n), "{n} seeds for SD 2.5° against ±1°");
    }
}
