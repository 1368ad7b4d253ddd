//! Particle factories: regions, radius distributions, amounts and schedules.
//!
//! A factory places spheres by random sequential addition: it draws a radius from its distribution,
//! then up to `attempts` uniformly random centres in its region (the whole sphere inside the region),
//! and keeps the first that overlaps no particle (existing or just placed) and no wall. Everything is
//! drawn from the factory's own xoshiro256++ stream seeded from its seed, so the same scene and seed
//! give the same particles, whatever the thread count. When a sphere finds no free place, an
//! all-at-once factory fails with the number that fitted; a rate factory carries the shortfall over to
//! its next insertion (the region may be full only until the particles fall away).

use crate::error::{DemError, DemResult};
use crate::material::MaterialId;
use crate::particles::ParticleSpec;
use crate::wall::Wall;
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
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
    fn sample(&self, r: f64, rng: &mut Rng) -> Option<DVec3> {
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

    fn bounds(&self) -> (DVec3, DVec3) {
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

    fn validate(&self) -> DemResult<()> {
        let bad = |what: &str, v: f64, reason: &str| {
            Err(DemError::invalid(
                format!("factory region {what}"),
                v,
                reason,
            ))
        };
        match *self {
            Region::Box { min, max } => {
                if !(min.is_finite() && max.is_finite() && max.cmpgt(min).all()) {
                    return bad("box", f64::NAN, "max must exceed min on every axis (m)");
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

    fn validate(&self) -> DemResult<()> {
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
    fn draw(&self, rng: &mut Rng) -> f64 {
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

/// How much a factory inserts in all.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Amount {
    /// A number of particles.
    Count(u64),
    /// A total mass (kg).
    Mass(f64),
}

/// When a factory inserts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Schedule {
    /// Everything at `time` (s).
    AtOnce {
        /// Insertion time (s).
        time: f64,
    },
    /// From `start` (s) at `per_second` (particles/s for a count, kg/s for a mass).
    Rate {
        /// First insertion time (s).
        start: f64,
        /// Insertion rate (1/s or kg/s).
        per_second: f64,
    },
}

/// A particle factory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Factory {
    /// Name, for messages.
    pub name: String,
    /// Material of the particles.
    pub material: MaterialId,
    /// Where they go.
    pub region: Region,
    /// Their radii.
    pub radius: RadiusDistribution,
    /// How many.
    pub amount: Amount,
    /// When.
    pub schedule: Schedule,
    /// Initial velocity (m/s).
    pub velocity: DVec3,
    /// Seed of the factory's random stream.
    pub seed: u64,
    /// Random centres tried per particle before giving up.
    pub attempts: u32,
}

impl Factory {
    /// A factory inserting `amount` of `radius` particles into `region` all at once at time 0.
    pub fn new(
        name: &str,
        material: MaterialId,
        region: Region,
        radius: RadiusDistribution,
        amount: Amount,
    ) -> Self {
        Factory {
            name: name.into(),
            material,
            region,
            radius,
            amount,
            schedule: Schedule::AtOnce { time: 0.0 },
            velocity: DVec3::ZERO,
            seed: 0,
            attempts: 2000,
        }
    }
    /// Sets the schedule.
    pub fn with_schedule(mut self, s: Schedule) -> Self {
        self.schedule = s;
        self
    }
    /// Sets the seed.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    /// Sets the initial velocity (m/s).
    pub fn with_velocity(mut self, v: DVec3) -> Self {
        self.velocity = v;
        self
    }

    /// Checks every parameter.
    pub fn validate(&self) -> DemResult<()> {
        let owner = format!("factory '{}'", self.name);
        self.region.validate().map_err(|e| e.within(&owner))?;
        self.radius.validate().map_err(|e| e.within(&owner))?;
        let bad = |what: &str, v: f64, reason: &str| {
            Err(DemError::invalid(what, v, reason).within(&owner))
        };
        if let Amount::Mass(m) = self.amount {
            if !(m > 0.0 && m.is_finite()) {
                return bad("mass", m, "must be positive (kg)");
            }
        }
        match self.schedule {
            Schedule::AtOnce { time } if !(time >= 0.0 && time.is_finite()) => {
                return bad("time", time, "must be ≥ 0 (s)");
            }
            Schedule::Rate { start, per_second } => {
                if !(start >= 0.0 && start.is_finite()) {
                    return bad("start", start, "must be ≥ 0 (s)");
                }
                if !(per_second > 0.0 && per_second.is_finite()) {
                    return bad("rate", per_second, "must be positive (1/s or kg/s)");
                }
            }
            _ => {}
        }
        if !self.velocity.is_finite() {
            return bad("velocity", f64::NAN, "must be finite (m/s)");
        }
        if self.attempts == 0 {
            return bad("attempts", 0.0, "must be at least 1");
        }
        Ok(())
    }

    fn requested(&self) -> String {
        match self.amount {
            Amount::Count(n) => format!("{n} particles"),
            Amount::Mass(m) => format!("{m} kg"),
        }
    }

    /// The amount due by time `t` (count or kg), and whether that is everything.
    fn due(&self, t: f64) -> (f64, bool) {
        let total = match self.amount {
            Amount::Count(n) => n as f64,
            Amount::Mass(m) => m,
        };
        match self.schedule {
            Schedule::AtOnce { time } => {
                if t >= time {
                    (total, true)
                } else {
                    (0.0, false)
                }
            }
            Schedule::Rate { start, per_second } => {
                if t < start {
                    (0.0, false)
                } else {
                    let d = per_second * (t - start);
                    if d >= total {
                        (total, true)
                    } else {
                        (d, false)
                    }
                }
            }
        }
    }
}

/// What a factory has done so far (saved in checkpoints).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FactoryState {
    /// Its random stream.
    pub rng: Rng,
    /// Particles inserted.
    pub count: u64,
    /// Mass inserted (kg).
    pub mass: f64,
    /// Everything asked for has been inserted.
    pub done: bool,
}

impl FactoryState {
    /// The state of a factory that has not started.
    pub fn new(f: &Factory) -> Self {
        FactoryState {
            rng: Rng::new(f.seed),
            count: 0,
            mass: 0.0,
            done: false,
        }
    }
}

/// Occupied spheres near a region, in a hash grid (built once per insertion, not per step).
struct Occupancy {
    h: f64,
    cells: HashMap<[i64; 3], Vec<(DVec3, f64)>>,
}

impl Occupancy {
    fn key(&self, x: DVec3) -> [i64; 3] {
        let c = (x / self.h).floor();
        [c.x as i64, c.y as i64, c.z as i64]
    }
    fn insert(&mut self, x: DVec3, r: f64) {
        let k = self.key(x);
        self.cells.entry(k).or_default().push((x, r));
    }
    fn free(&self, x: DVec3, r: f64) -> bool {
        let k = self.key(x);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(v) = self.cells.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                        for &(y, ry) in v {
                            let d = r + ry;
                            if (y - x).length_squared() < d * d {
                                return false;
                            }
                        }
                    }
                }
            }
        }
        true
    }
}

/// True when a sphere at `x` of radius `r` touches no wall.
fn clear_of_walls(walls: &[Wall], x: DVec3, r: f64, buf: &mut Vec<u32>) -> bool {
    for w in walls {
        buf.clear();
        w.candidates(x, r, buf);
        for &f in buf.iter() {
            if let Some(sp) = w.closest(f, x) {
                if sp.distance < r {
                    return false;
                }
            }
        }
    }
    true
}

/// The particles factory `f` inserts at time `t` given the existing particles (centres, radii) and
/// walls; updates `state`. `density` is the particle material's (kg/m³).
pub(crate) fn insert(
    f: &Factory,
    state: &mut FactoryState,
    t: f64,
    density: f64,
    existing: (&[DVec3], &[f64]),
    walls: &[Wall],
) -> DemResult<Vec<ParticleSpec>> {
    if state.done {
        return Ok(Vec::new());
    }
    let (due, all) = f.due(t);
    let by_mass = matches!(f.amount, Amount::Mass(_));
    let have = if by_mass {
        state.mass
    } else {
        state.count as f64
    };
    if due <= have || (!by_mass && (due.floor() as u64) <= state.count) {
        return Ok(Vec::new());
    }
    let (_, r_max_new) = f.radius.range();
    let (lo, hi) = f.region.bounds();
    let r_max_old = existing.1.iter().copied().fold(0.0, f64::max);
    let h = 2.0 * r_max_new.max(r_max_old);
    let mut occ = Occupancy {
        h,
        cells: HashMap::new(),
    };
    let margin = DVec3::splat(r_max_new + r_max_old);
    for (x, r) in existing.0.iter().zip(existing.1) {
        if x.cmpge(lo - margin).all() && x.cmple(hi + margin).all() {
            occ.insert(*x, *r);
        }
    }
    let mut out = Vec::new();
    let mut buf = Vec::new();
    loop {
        let have = if by_mass {
            state.mass
        } else {
            state.count as f64
        };
        let more = if by_mass {
            have < due
        } else {
            have + 1.0 <= due + 1e-9
        };
        if !more {
            break;
        }
        let r = f.radius.draw(&mut state.rng);
        let mut placed = None;
        for _ in 0..f.attempts {
            let Some(x) = f.region.sample(r, &mut state.rng) else {
                return Err(DemError::Insertion {
                    factory: f.name.clone(),
                    requested: f.requested(),
                    fitted: state.count,
                    fitted_mass: state.mass,
                    reason: format!("a sphere of radius {r} m does not fit in the region"),
                });
            };
            if occ.free(x, r) && clear_of_walls(walls, x, r, &mut buf) {
                placed = Some(x);
                break;
            }
        }
        let Some(x) = placed else {
            if matches!(f.schedule, Schedule::AtOnce { .. }) {
                return Err(DemError::Insertion {
                    factory: f.name.clone(),
                    requested: f.requested(),
                    fitted: state.count,
                    fitted_mass: state.mass,
                    reason: format!(
                        "no free place for the next sphere (radius {r:.4e} m) in {} random tries: \
                         the region is full; enlarge it or ask for less",
                        f.attempts
                    ),
                });
            }
            break; // a rate factory tries again at its next insertion
        };
        occ.insert(x, r);
        state.count += 1;
        state.mass += 4.0 / 3.0 * PI * r * r * r * density;
        out.push(ParticleSpec {
            material: f.material,
            radius: r,
            position: x,
            velocity: f.velocity,
            angular_velocity: DVec3::ZERO,
        });
    }
    if all && (by_mass && state.mass >= due || !by_mass && state.count as f64 >= due) {
        state.done = true;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rng_is_reproducible_and_uniform() {
        let (mut a, mut b) = (Rng::new(7), Rng::new(7));
        for _ in 0..100 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
        let n = 200_000;
        let mean: f64 = (0..n).map(|_| a.uniform()).sum::<f64>() / n as f64;
        assert!((mean - 0.5).abs() < 3e-3, "{mean}");
        let m2: f64 = (0..n).map(|_| a.normal().powi(2)).sum::<f64>() / n as f64;
        assert!((m2 - 1.0).abs() < 1.5e-2, "{m2}");
    }

    #[test]
    fn mass_fractions_hold_by_mass() {
        let d = RadiusDistribution::MassFractions(vec![(1e-3, 0.5), (2e-3, 0.5)]);
        d.validate().unwrap();
        let mut rng = Rng::new(1);
        let (mut m1, mut m2) = (0.0, 0.0);
        for _ in 0..90_000 {
            let r: f64 = d.draw(&mut rng);
            if r < 1.5e-3 {
                m1 += r.powi(3);
            } else {
                m2 += r.powi(3);
            }
        }
        assert!((m1 / (m1 + m2) - 0.5).abs() < 0.02, "{}", m1 / (m1 + m2));
        assert!(RadiusDistribution::MassFractions(vec![(1e-3, 0.7)])
            .validate()
            .is_err());
    }
}
