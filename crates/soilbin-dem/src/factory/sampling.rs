//! What a factory draws from: its random stream, the region particles are placed in and the
//! distribution their radii come from.

use crate::error::{DemError, DemResult};
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The xoshiro256++ generator (Blackman & Vigna 2019), seeded through SplitMix64.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// A generator from a 64-bit seed.
    pub fn new(seed: u64) -> Self {
        let mut z = seed;
        let mut next = || {
            z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut x = z;
            x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            x ^ (x >> 31)
        };
        Rng {
            s: [next(), next(), next(), next()],
        }
    }
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = (s[0].wrapping_add(s[3])).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Standard normal (Box–Muller, one of the pair).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform(); // (0, 1]
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
}

/// Where a factory places particles (world frame).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Region {
    /// An axis-aligned box.
    Box {
        /// Lower corner (m).
        min: DVec3,
        /// Upper corner (m).
        max: DVec3,
    },
    /// A solid cylinder from `base` along `axis` for `height`.
    Cylinder {
        /// Centre of the base disc (m).
        base: DVec3,
        /// Axis direction (normalised when used).
        axis: DVec3,
        /// Radius (m).
        radius: f64,
        /// Height (m).
        height: f64,
    },
}

impl Region {
    /// A random centre for a sphere of radius `r` lying wholly inside, or `None` if it cannot fit.
    pub(crate) fn sample(&self, r: f64, rng: &mut Rng) -> Option<DVec3> {
        match *self {
            Region::Box { min, max } => {
                let (lo, hi) = (min + DVec3::splat(r), max - DVec3::splat(r));
                if lo.cmpgt(hi).any() {
                    return None;
                }
                Some(DVec3::new(
                    lo.x + (hi.x - lo.x) * rng.uniform(),
                    lo.y + (hi.y - lo.y) * rng.uniform(),
                    lo.z + (hi.z - lo.z) * rng.uniform(),
                ))
            }
            Region::Cylinder {
                base,
                axis,
                radius,
                height,
            } => {
                let (rr, hh) = (radius - r, height - 2.0 * r);
                if rr < 0.0 || hh < 0.0 {
                    return None;
                }
                let a = axis.normalize();
                let (e1, e2) = a.any_orthonormal_pair();
                let rho = rr * rng.uniform().sqrt();
                let phi = 2.0 * PI * rng.uniform();
                let h = r + hh * rng.uniform();
                Some(base + a * h + rho * (phi.cos() * e1 + phi.sin() * e2))
            }
        }
    }

    /// The region's volume (m³).
    pub fn volume(&self) -> f64 {
        match *self {
            Region::Box { min, max } => {
                let d = max - min;
                d.x * d.y * d.z
            }
            Region::Cylinder { radius, height, .. } => PI * radius * radius * height,
        }
    }

    pub(crate) fn bounds(&self) -> (DVec3, DVec3) {
        match *self {
            Region::Box { min, max } => (min, max),
            Region::Cylinder {
                base,
                axis,
                radius,
                height,
            } => {
                let top = base + axis.normalize() * height;
                (
                    base.min(top) - DVec3::splat(radius),
                    base.max(top) + DVec3::splat(radius),
                )
            }
        }
    }

    pub(crate) fn validate(&self) -> DemResult<()> {
        let bad = |what: &str, v: f64, reason: &str| {
            Err(DemError::invalid(
                format!("factory region {what}"),
                v,
                reason,
            ))
        };
        match *self {
            Region::Box { min, max } => {
                if !(min.is_finite() && max.is_finite()) {
                    return bad("box", f64::NAN, "the corners must be finite (m)");
                }
                let extent = max - min;
                if let Some(k) = (0..3).find(|&k| extent[k] <= 0.0) {
                    let axis = ["x", "y", "z"][k];
                    return bad(
                        &format!("box {axis} extent (max − min)"),
                        extent[k],
                        &format!(
                            "max must exceed min on every axis (m); on {axis} min is {} and max {}",
                            min[k], max[k]
                        ),
                    );
                }
            }
            Region::Cylinder {
                base,
                axis,
                radius,
                height,
            } => {
                if !(base.is_finite() && axis.is_finite() && axis.length() > 0.0) {
                    return bad(
                        "cylinder axis",
                        axis.length(),
                        "must be a finite non-zero vector",
                    );
                }
                if !(radius > 0.0 && radius.is_finite()) {
                    return bad("cylinder radius", radius, "must be positive (m)");
                }
                if !(height > 0.0 && height.is_finite()) {
                    return bad("cylinder height", height, "must be positive (m)");
                }
            }
        }
        Ok(())
    }
}

/// Particle radius distribution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum RadiusDistribution {
    /// Every particle the same radius (m).
    Fixed(f64),
    /// Uniform in [min, max] (m).
    Uniform {
        /// Smallest radius (m).
        min: f64,
        /// Largest radius (m).
        max: f64,
    },
    /// Normal of `mean` and `std_dev`, truncated to [min, max] (m).
    TruncatedNormal {
        /// Mean (m).
        mean: f64,
        /// Standard deviation (m).
        std_dev: f64,
        /// Smallest radius (m).
        min: f64,
        /// Largest radius (m).
        max: f64,
    },
    /// Radius classes with their fraction of the mass, (radius m, mass fraction); the fractions sum to 1.
    MassFractions(Vec<(f64, f64)>),
}

impl RadiusDistribution {
    /// The mean volume of one sphere drawn from the distribution (m³): (4/3)π E[r³], by number.
    pub fn mean_volume(&self) -> f64 {
        let cube = match self {
            RadiusDistribution::Fixed(r) => r.powi(3),
            RadiusDistribution::Uniform { min, max } if max > min => {
                (max.powi(4) - min.powi(4)) / (4.0 * (max - min))
            }
            RadiusDistribution::Uniform { min, .. } => min.powi(3),
            // the truncation moves E[r³] little for the narrow distributions of soil; the untruncated
            // moments are an upper bound of the count's error
            RadiusDistribution::TruncatedNormal { mean, std_dev, .. } => {
                mean.powi(3) + 3.0 * mean * std_dev * std_dev
            }
            RadiusDistribution::MassFractions(t) => {
                // classes by number ∝ fraction / r³: E[r³] = Σ f / Σ (f / r³)
                let n: f64 = t.iter().map(|c| c.1 / c.0.powi(3)).sum();
                t.iter().map(|c| c.1).sum::<f64>() / n.max(1e-300)
            }
        };
        4.0 / 3.0 * PI * cube
    }

    /// Smallest and largest radius it can produce (m).
    pub fn range(&self) -> (f64, f64) {
        match self {
            RadiusDistribution::Fixed(r) => (*r, *r),
            RadiusDistribution::Uniform { min, max }
            | RadiusDistribution::TruncatedNormal { min, max, .. } => (*min, *max),
            RadiusDistribution::MassFractions(t) => t
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &(r, _)| {
                    (a.min(r), b.max(r))
                }),
        }
    }

    pub(crate) fn validate(&self) -> DemResult<()> {
        let bad = |what: &str, v: f64, reason: &str| {
            Err(DemError::invalid(
                format!("radius distribution {what}"),
                v,
                reason,
            ))
        };
        let (lo, hi) = self.range();
        if !(lo > 0.0 && hi.is_finite() && hi >= lo) {
            return bad(
                "range",
                lo,
                "radii must be positive and finite, max ≥ min (m)",
            );
        }
        match self {
            RadiusDistribution::TruncatedNormal {
                mean,
                std_dev,
                min,
                max,
            } => {
                if !(*std_dev > 0.0 && std_dev.is_finite() && mean.is_finite()) {
                    return bad("std_dev", *std_dev, "must be positive and finite (m)");
                }
                if *min > mean + 4.0 * std_dev || *max < mean - 4.0 * std_dev {
                    return bad(
                        "bounds",
                        *min,
                        "[min, max] lies more than 4 standard deviations from the mean",
                    );
                }
            }
            RadiusDistribution::MassFractions(t) => {
                let sum: f64 = t.iter().map(|c| c.1).sum();
                if t.is_empty()
                    || t.iter().any(|c| c.1.is_nan() || c.1 < 0.0)
                    || (sum - 1.0).abs() > 1e-6
                {
                    return bad(
                        "mass fractions",
                        sum,
                        "fractions must be ≥ 0 and sum to 1 (within 1e-6)",
                    );
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// Draws one radius.
    pub(crate) fn draw(&self, rng: &mut Rng) -> f64 {
        match self {
            RadiusDistribution::Fixed(r) => *r,
            RadiusDistribution::Uniform { min, max } => min + (max - min) * rng.uniform(),
            RadiusDistribution::TruncatedNormal {
                mean,
                std_dev,
                min,
                max,
            } => {
                for _ in 0..10_000 {
                    let r = mean + std_dev * rng.normal();
                    if (*min..=*max).contains(&r) {
                        return r;
                    }
                }
                min + (max - min) * rng.uniform()
            }
            RadiusDistribution::MassFractions(t) => {
                // number fraction of class k ∝ (mass fraction)/r³
                let total: f64 = t.iter().map(|&(r, f)| f / (r * r * r)).sum();
                let mut u = rng.uniform() * total;
                for &(r, f) in t {
                    u -= f / (r * r * r);
                    if u < 0.0 {
                        return r;
                    }
                }
                t.last().map(|c| c.0).unwrap_or(0.0)
            }
        }
    }
}
