//! Particle factories: regions, radius distributions, amounts and schedules.
//!
//! A factory places spheres by random sequential addition: it draws a radius from its distribution,
//! then up to `attempts` uniformly random centres in its region (the whole sphere inside the region),
//! and keeps the first that overlaps no particle (existing or just placed) and no wall. Everything is
//! drawn from the factory's own xoshiro256++ stream seeded from its seed, so the same scene and seed
//! give the same particles, whatever the thread count. When a sphere finds no free place, an
//! all-at-once factory fails with the number that fitted; a rate factory carries the shortfall over to
//! its next insertion (the region may be full only until the particles fall away).

mod sampling;

pub use sampling::{RadiusDistribution, Region, Rng};

use crate::error::{DemError, DemResult};
use crate::material::MaterialId;
use crate::particles::ParticleSpec;
use crate::wall::Wall;
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::f64::consts::PI;

/// How much a factory inserts in all.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Amount {
    /// A number of particles.
    Count(u64),
    /// A total mass (kg).
    Mass(f64),
}

/// The solid fraction beyond which an all-at-once factory is refused before it runs: random close
/// packing of equal spheres, φ ≈ 0.64 (Scott & Kilgour 1969). Random sequential insertion, which a
/// factory does, jams well below it, near φ ≈ 0.38 (Torquato, Uche & Stillinger 2006), so a request
/// refused here could never be placed; one between the two is tried and may still run out of room.
pub const MAX_INSERTED_FRACTION: f64 = 0.64;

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

    /// Refuses, before anything is placed, an all-at-once request for more solid than
    /// [`MAX_INSERTED_FRACTION`] of the region; `density` is the material's (kg/m³).
    pub fn check_room(&self, density: f64) -> DemResult<()> {
        if !matches!(self.schedule, Schedule::AtOnce { .. }) {
            return Ok(());
        }
        let solid_volume = match self.amount {
            Amount::Count(n) => n as f64 * self.radius.mean_volume(),
            Amount::Mass(kg) => kg / density,
        };
        let region_volume = self.region.volume();
        if solid_volume > MAX_INSERTED_FRACTION * region_volume {
            return Err(DemError::Overfull {
                factory: self.name.clone(),
                requested: self.requested(),
                solid_volume,
                region_volume,
                max_fraction: MAX_INSERTED_FRACTION,
            });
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
