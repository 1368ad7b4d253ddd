//! Building a [`Simulation`]: the inputs checked, the materials mixed for the pairs that can meet,
//! the time step derived from the smallest particle, the neighbour reach from the cohesive pairs, and
//! the initial forces evaluated.

use super::{Model, Simulation, StageTimes};
use crate::contact::PairTable;
use crate::contact::{ContactLaw, PairKernel};
use crate::error::{DemError, DemResult};
use crate::factory::{Factory, FactoryState};
use crate::material::{effective_youngs, MaterialSet};
use crate::neighbor::Neighbours;
use crate::particles::{ParticleSpec, Particles};
use crate::timestep::{self, TimeStep, TimeStepInfo};
use crate::wall::{Motion, Wall, Wrench};
use glam::DVec3;

/// Builds a [`Simulation`].
#[derive(Debug, Clone)]
pub struct SimulationBuilder {
    materials: MaterialSet,
    law: ContactLaw,
    gravity: DVec3,
    time_step: TimeStep,
    reference_speed: f64,
    skin: Option<f64>,
    overlap_bound: f64,
    particles: Vec<ParticleSpec>,
    walls: Vec<Wall>,
    factories: Vec<Factory>,
    memory_limit: Option<u64>,
    insert_at_start: bool,
}

/// Engine memory a particle takes, lists and buffers included, for planning (B): the reference bed
/// measures about 1,500 (`benches/reference_bed.rs`); this leaves room for denser packings.
pub const PLANNED_BYTES_PER_PARTICLE: f64 = 2000.0;

/// What a simulation will hold, known before anything is allocated or inserted.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildPlan {
    /// Particles the scene will hold once every factory has inserted (by count, or its mass over the
    /// distribution's mean particle mass).
    pub particles: u64,
    /// Of those, from factories.
    pub from_factories: u64,
    /// Engine memory they need (B), at [`PLANNED_BYTES_PER_PARTICLE`].
    pub bytes: f64,
    /// The time step and what it was derived from.
    pub time_step: TimeStepInfo,
}

impl SimulationBuilder {
    /// Starts a model with these materials, the default law, no gravity and a 0.2 T_R step.
    pub fn new(materials: MaterialSet) -> Self {
        SimulationBuilder {
            materials,
            law: ContactLaw::default(),
            gravity: DVec3::ZERO,
            time_step: TimeStep::default(),
            reference_speed: 1.0,
            skin: None,
            overlap_bound: 0.5,
            particles: Vec::new(),
            walls: Vec::new(),
            factories: Vec::new(),
            memory_limit: None,
            insert_at_start: true,
        }
    }
    /// Builds for a restore: the factories due at t = 0 do not insert (the checkpoint holds their
    /// particles and their progress).
    pub fn restoring(mut self) -> Self {
        self.insert_at_start = false;
        self
    }
    /// Refuses to build a simulation that would need more engine memory than `bytes`.
    pub fn memory_limit(mut self, bytes: u64) -> Self {
        self.memory_limit = Some(bytes);
        self
    }
    /// Sets the contact law.
    pub fn law(mut self, law: ContactLaw) -> Self {
        self.law = law;
        self
    }
    /// Sets gravity (m/s²).
    pub fn gravity(mut self, g: DVec3) -> Self {
        self.gravity = g;
        self
    }
    /// Sets the time-step rule.
    pub fn time_step(mut self, t: TimeStep) -> Self {
        self.time_step = t;
        self
    }
    /// Impact speed for the Hertz contact-time check (default 1 m/s).
    pub fn reference_speed(mut self, v: f64) -> Self {
        self.reference_speed = v;
        self
    }
    /// Verlet skin (m); default 0.4 × the largest radius (0.2 diameters).
    pub fn skin(mut self, skin: f64) -> Self {
        self.skin = Some(skin);
        self
    }
    /// Largest overlap / smaller radius before the run stops as unstable (default 0.5).
    pub fn overlap_bound(mut self, b: f64) -> Self {
        self.overlap_bound = b;
        self
    }
    /// Adds one particle.
    pub fn particle(mut self, p: ParticleSpec) -> Self {
        self.particles.push(p);
        self
    }
    /// Adds particles.
    pub fn particles(mut self, ps: impl IntoIterator<Item = ParticleSpec>) -> Self {
        self.particles.extend(ps);
        self
    }
    /// Adds a wall.
    pub fn wall(mut self, w: Wall) -> Self {
        self.walls.push(w);
        self
    }
    /// Adds a particle factory (an all-at-once factory due at time 0 inserts during `build`).
    pub fn factory(mut self, f: Factory) -> Self {
        self.factories.push(f);
        self
    }

    /// What the simulation will hold and its time step, with everything but the insertion checked:
    /// no particle is allocated and no factory runs.
    pub fn plan(&self) -> DemResult<BuildPlan> {
        for f in &self.factories {
            f.validate()?;
        }
        let mut from_factories = 0.0f64;
        for f in &self.factories {
            let rho = self
                .materials
                .get(f.material)
                .map(|m| m.density)
                .unwrap_or(f64::NAN);
            from_factories += match f.amount {
                crate::factory::Amount::Count(n) => n as f64,
                crate::factory::Amount::Mass(kg) => (kg / (rho * f.radius.mean_volume())).ceil(),
            };
        }
        let particles = self.particles.len() as f64 + from_factories;
        let bytes = particles * PLANNED_BYTES_PER_PARTICLE;
        if let Some(limit) = self.memory_limit {
            if bytes > limit as f64 {
                return Err(DemError::Resources {
                    particles: particles as u64,
                    bytes_needed: bytes,
                    bytes_available: limit,
                    bytes_per_particle: PLANNED_BYTES_PER_PARTICLE as u64,
                });
            }
        }
        for f in &self.factories {
            let rho = self
                .materials
                .get(f.material)
                .map_or(f64::NAN, |m| m.density);
            f.check_room(rho)?;
        }
        let mut sizes = Particles::default();
        for s in &self.particles {
            sizes.push(s, &self.materials)?;
        }
        let (time_step, _) = self.time_step_for(&sizes)?;
        Ok(BuildPlan {
            particles: particles as u64,
            from_factories: from_factories as u64,
            bytes,
            time_step,
        })
    }

    /// Validates and builds; evaluates the initial forces. Checks the plan first (the memory the
    /// scene needs against [`SimulationBuilder::memory_limit`], the room each factory asks for),
    /// before anything is allocated or inserted.
    pub fn build(self) -> DemResult<Simulation> {
        self.plan()?;
        let self_insert = self.insert_at_start;
        let mut particles = Particles::default();
        for s in &self.particles {
            particles.push(s, &self.materials)?;
        }
        let table = self.mix(&particles)?;
        self.law.validate()?;
        if self.overlap_bound.is_nan() || self.overlap_bound <= 0.0 {
            return Err(DemError::InvalidParameter {
                what: "overlap_bound".into(),
                value: self.overlap_bound,
                reason: "must be positive".into(),
            });
        }
        if !self.gravity.is_finite() {
            return Err(DemError::InvalidParameter {
                what: "gravity".into(),
                value: f64::NAN,
                reason: "must be finite".into(),
            });
        }
        let (time_step, r_max) = self.time_step_for(&particles)?;
        let (gap_pair, gap_wall) = jkr_reach(&self.law, &table, r_max);
        let skin = self.skin.unwrap_or(0.4 * r_max);
        if !(r_max == 0.0 || skin > 0.0 && skin.is_finite()) {
            return Err(DemError::InvalidParameter {
                what: "skin".into(),
                value: skin,
                reason: "the Verlet skin must be positive (m)".into(),
            });
        }
        let mut nb = Neighbours::new(skin, gap_pair, gap_wall);
        nb.keep_rolling_springs(super::keeps_rolling_springs(&self.law));
        let model = Model {
            materials: self.materials,
            table,
            law: self.law,
            gravity: self.gravity,
            time_step,
            overlap_bound: self.overlap_bound,
        };
        let wall_wrench = vec![Wrench::default(); self.walls.len()];
        let feature_forces = self
            .walls
            .iter()
            .map(|w| {
                if w.feature_totals {
                    vec![DVec3::ZERO; w.shape.feature_count()]
                } else {
                    Vec::new()
                }
            })
            .collect();
        let mut sim = Simulation {
            model,
            particles,
            walls: self.walls,
            wall_wrench,
            feature_forces,
            wall_ref: Vec::new(),
            factory_state: self.factories.iter().map(FactoryState::new).collect(),
            factories: self.factories,
            rolling: Vec::new(),
            r_max,
            max_overlap: 0.0,
            nb,
            time: 0.0,
            steps: 0,
            times: StageTimes::default(),
            pair_kernel: PairKernel::Auto,
        };
        sim.move_walls(0.0, 0.0);
        if self_insert {
            sim.insert_due(0.0)?;
        }
        sim.rebuild_neighbours();
        sim.evaluate_forces(0.0)?;
        Ok(sim)
    }

    /// Checks the walls and factories against the materials and mixes the table for the pairs
    /// that can meet.
    fn mix(&self, particles: &Particles) -> DemResult<PairTable> {
        let nm = self.materials.len();
        let mut used = vec![false; nm];
        for &m in &particles.material {
            used[m as usize] = true;
        }
        let mut wall_used = vec![false; nm];
        for w in &self.walls {
            if w.material.0 as usize >= nm {
                return Err(DemError::UnknownIndex {
                    what: "wall material",
                    index: w.material.0 as usize,
                    len: nm,
                });
            }
            wall_used[w.material.0 as usize] = true;
            let checked = match &w.motion {
                Motion::Prescribed(m) => m.validate(),
                Motion::Servo(s) => s.validate(),
                Motion::Fixed | Motion::Driven => Ok(()),
            };
            checked.map_err(|e| e.within(&format!("wall '{}'", w.name)))?;
        }
        for f in &self.factories {
            f.validate()?;
            let m = f.material.0 as usize;
            if m >= nm {
                return Err(DemError::UnknownIndex {
                    what: "factory material",
                    index: m,
                    len: nm,
                });
            }
            used[m] = true;
        }
        if self.walls.len() > u16::MAX as usize {
            return Err(DemError::InvalidParameter {
                what: "wall count".into(),
                value: self.walls.len() as f64,
                reason: "at most 65535 walls".into(),
            });
        }
        self.materials.mix_for(&used, &wall_used)
    }

    /// The time step from the smallest Rayleigh time and Hertz contact time over the particles and
    /// every radius a factory may insert, and the largest radius (0 with no particles to come).
    fn time_step_for(&self, particles: &Particles) -> DemResult<(TimeStepInfo, f64)> {
        let mut sizes: Vec<(f64, u16)> = (0..particles.len())
            .map(|i| (particles.radius[i], particles.material[i]))
            .collect();
        for f in &self.factories {
            let (lo, hi) = f.radius.range();
            sizes.push((lo, f.material.0));
            sizes.push((hi, f.material.0));
        }
        let (mut t_r, mut t_c) = (f64::INFINITY, f64::INFINITY);
        let mut r_max: f64 = 0.0;
        for &(r, mat) in &sizes {
            let m = self
                .materials
                .get(crate::MaterialId(mat))
                .copied()
                .unwrap_or(crate::Material::rigid(0.0));
            r_max = r_max.max(r);
            t_r = t_r.min(timestep::rayleigh_time(
                r,
                m.density,
                m.shear_modulus(),
                m.poisson,
            ));
            let e = effective_youngs(&m, &m);
            let mass = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) * m.density;
            t_c = t_c.min(timestep::hertz_contact_time(
                0.5 * mass,
                0.5 * r,
                e,
                self.reference_speed,
            ));
        }
        if sizes.is_empty() {
            let dt = match self.time_step {
                TimeStep::Fixed(dt) => dt,
                TimeStep::Rayleigh { .. } => 1e-5,
            };
            let info = TimeStepInfo {
                dt,
                rayleigh_time: f64::INFINITY,
                rayleigh_fraction: 0.0,
                contact_time: f64::INFINITY,
                reference_speed: self.reference_speed,
            };
            return Ok((info, r_max));
        }
        let info = timestep::resolve(self.time_step, t_r, t_c, self.reference_speed)?;
        Ok((info, r_max))
    }
}

/// Largest JKR reach beyond contact (pair, wall) for particles up to `r_max`, with a 0.1 % margin;
/// entries of unused material pairs are non-cohesive fillers and add nothing.
pub(super) fn jkr_reach(law: &ContactLaw, table: &PairTable, r_max: f64) -> (f64, f64) {
    let (mut pair, mut wall): (f64, f64) = (0.0, 0.0);
    for p in table.iter() {
        pair = pair.max(law.max_gap(0.5 * r_max, p));
        wall = wall.max(law.max_gap(r_max, p));
    }
    (pair * 1.001, wall * 1.001)
}
