//! The simulation: an immutable [`Model`] (law, mixed table, step, gravity) and the mutable state
//! (particles, walls, contact lists, time), advanced by [`Simulation::step`].

use crate::contact::ContactLaw;
use crate::error::{DemError, DemResult, Instability, InstabilityCause};
use crate::factory::{Factory, FactoryState};
use crate::material::{effective_youngs, MaterialSet, PairTable};
use crate::neighbor::Neighbours;
use crate::particles::{ParticleSpec, Particles};
use crate::step::{self, ForceContext};
use crate::timestep::{self, TimeStep, TimeStepInfo};
use crate::wall::{Motion, Pose, Wall, Wrench};
use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

/// Everything that does not change during a run.
#[derive(Debug, Clone)]
pub struct Model {
    /// Materials and interactions as given.
    pub materials: MaterialSet,
    /// Mixed pair parameters.
    pub table: PairTable,
    /// Contact law.
    pub law: ContactLaw,
    /// Gravity (m/s²).
    pub gravity: DVec3,
    /// The time step and what it was derived from.
    pub time_step: TimeStepInfo,
    /// Largest accepted overlap / smaller radius before the run is declared unstable.
    pub overlap_bound: f64,
}

/// Wall-clock time spent in each stage of [`Simulation::step`].
#[derive(Debug, Clone, Copy, Default)]
pub struct StageTimes {
    /// First half kick and drift.
    pub kick_drift: Duration,
    /// Neighbour rebuilds (sort, reorder, lists).
    pub rebuild: Duration,
    /// Particle–particle forces.
    pub pair_forces: Duration,
    /// Particle–wall forces and wall wrenches.
    pub wall_forces: Duration,
    /// Gather and second half kick.
    pub gather_kick: Duration,
}

impl StageTimes {
    /// Total of all stages.
    pub fn total(&self) -> Duration {
        self.kick_drift + self.rebuild + self.pair_forces + self.wall_forces + self.gather_kick
    }
}

/// Sums over all particles (deterministic order).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Diagnostics {
    /// Translational kinetic energy Σ ½ m v² (J).
    pub kinetic_translational: f64,
    /// Rotational kinetic energy Σ ½ I ω² (J).
    pub kinetic_rotational: f64,
    /// Linear momentum Σ m v (kg·m/s).
    pub momentum: DVec3,
    /// Angular momentum about the origin Σ (x × m v + I ω) (kg·m²/s).
    pub angular_momentum: DVec3,
    /// Largest speed (m/s).
    pub max_speed: f64,
    /// Mean speed (m/s).
    pub mean_speed: f64,
}

impl Diagnostics {
    /// Total kinetic energy (J).
    pub fn kinetic(&self) -> f64 {
        self.kinetic_translational + self.kinetic_rotational
    }
}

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
        }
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

    /// Validates and builds; evaluates the initial forces.
    pub fn build(self) -> DemResult<Simulation> {
        let mut particles = Particles::default();
        for s in &self.particles {
            particles.push(s, &self.materials)?;
        }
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
            if let Motion::Prescribed(m) = &w.motion {
                m.validate()
                    .map_err(|e| e.within(&format!("wall '{}'", w.name)))?;
            }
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
        let table = self.materials.mix_for(&used, &wall_used)?;
        if let RollingModelCheck::Bad(reason) = check_law(&self.law) {
            return Err(DemError::InvalidParameter {
                what: "contact law".into(),
                value: f64::NAN,
                reason,
            });
        }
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

        // Time step: the smallest Rayleigh time and Hertz contact time over the particles and every
        // radius a factory may insert.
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
        let time_step = if sizes.is_empty() {
            let dt = match self.time_step {
                TimeStep::Fixed(dt) => dt,
                TimeStep::Rayleigh { .. } => 1e-5,
            };
            TimeStepInfo {
                dt,
                rayleigh_time: f64::INFINITY,
                rayleigh_fraction: 0.0,
                contact_time: f64::INFINITY,
                reference_speed: self.reference_speed,
            }
        } else {
            timestep::resolve(self.time_step, t_r, t_c, self.reference_speed)?
        };

        let (gap_pair, gap_wall) = jkr_reach(&self.law, &table, r_max);
        let skin = self.skin.unwrap_or(0.4 * r_max);
        if !(sizes.is_empty() || skin > 0.0 && skin.is_finite()) {
            return Err(DemError::InvalidParameter {
                what: "skin".into(),
                value: skin,
                reason: "the Verlet skin must be positive (m)".into(),
            });
        }
        let nb = Neighbours::new(skin, gap_pair, gap_wall);
        let model = Model {
            materials: self.materials,
            table,
            law: self.law,
            gravity: self.gravity,
            time_step,
            overlap_bound: self.overlap_bound,
        };
        let mut sim = Simulation {
            model,
            particles,
            walls: self.walls,
            wall_wrench: Vec::new(),
            feature_forces: Vec::new(),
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
        };
        sim.wall_wrench = vec![Wrench::default(); sim.walls.len()];
        sim.feature_forces = sim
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
        sim.move_walls(0.0);
        sim.insert_due(0.0)?;
        sim.rebuild_neighbours();
        sim.evaluate_forces(0.0)?;
        Ok(sim)
    }
}

/// Largest JKR reach beyond contact (pair, wall) for particles up to `r_max`, with a 0.1 % margin;
/// entries of unused material pairs are non-cohesive fillers and add nothing.
fn jkr_reach(law: &ContactLaw, table: &PairTable, r_max: f64) -> (f64, f64) {
    let (mut pair, mut wall): (f64, f64) = (0.0, 0.0);
    for p in table.iter() {
        pair = pair.max(law.max_gap(0.5 * r_max, p));
        wall = wall.max(law.max_gap(r_max, p));
    }
    (pair * 1.001, wall * 1.001)
}

enum RollingModelCheck {
    Ok,
    Bad(String),
}

fn check_law(law: &ContactLaw) -> RollingModelCheck {
    if let crate::contact::RollingModel::Epsd { damping_ratio } = law.rolling {
        if !(damping_ratio >= 0.0 && damping_ratio.is_finite()) {
            return RollingModelCheck::Bad(format!(
                "EPSD rolling damping ratio {damping_ratio} must be finite and ≥ 0"
            ));
        }
    }
    RollingModelCheck::Ok
}

/// The moving part of a wall, as a checkpoint holds it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WallState {
    /// The wall's name (checked against the scene on restore).
    pub name: String,
    /// Current pose.
    pub pose: Pose,
    /// Velocity of the body origin (m/s).
    pub velocity: DVec3,
    /// Angular velocity (rad/s).
    pub angular_velocity: DVec3,
    /// Pose at time 0 (prescribed motions are evaluated from it).
    pub reference_pose: Pose,
}

/// Everything that changes during a run — what a checkpoint holds. Restoring it into a simulation
/// built from the same scene continues bit for bit: the particle arrays in their current order, the
/// contact lists with their histories and last outputs, the wall states, the factories' progress and
/// random streams, time and step.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SimState {
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// Particles, in the engine's current order.
    pub particles: Particles,
    /// Neighbour and contact lists with history.
    pub neighbours: Neighbours,
    /// Wall states, in wall order.
    pub walls: Vec<WallState>,
    /// Wall poses at the last neighbour rebuild.
    pub wall_ref: Vec<Pose>,
    /// Factory progress, in factory order.
    pub factories: Vec<FactoryState>,
    /// Last wrenches.
    pub wall_wrench: Vec<Wrench>,
    /// Last per-feature totals.
    pub feature_forces: Vec<Vec<DVec3>>,
    /// Last Standard rolling torques.
    pub rolling: Vec<(DVec3, f64)>,
    /// Last largest overlap ratio.
    pub max_overlap: f64,
}

/// A running DEM simulation.
#[derive(Debug, Clone)]
pub struct Simulation {
    model: Model,
    particles: Particles,
    walls: Vec<Wall>,
    wall_wrench: Vec<Wrench>,
    feature_forces: Vec<Vec<DVec3>>,
    /// Wall poses at the last neighbour rebuild.
    wall_ref: Vec<Pose>,
    factories: Vec<Factory>,
    factory_state: Vec<FactoryState>,
    /// Standard rolling torque applied to each particle at the last step and its total limit.
    rolling: Vec<(DVec3, f64)>,
    /// Largest radius present or to come from a factory (m).
    r_max: f64,
    /// Largest overlap / radius at the last evaluation.
    max_overlap: f64,
    nb: Neighbours,
    time: f64,
    steps: u64,
    times: StageTimes,
}

impl Simulation {
    /// The immutable model.
    pub fn model(&self) -> &Model {
        &self.model
    }
    /// The particles (arrays in the engine's current order; use `id` for identity).
    pub fn particles(&self) -> &Particles {
        &self.particles
    }
    /// Mutable access to particle state between steps (velocities, positions); the lists are rebuilt
    /// at the next step if positions changed beyond the skin.
    pub fn particles_mut(&mut self) -> &mut Particles {
        &mut self.particles
    }
    /// The walls.
    pub fn walls(&self) -> &[Wall] {
        &self.walls
    }
    /// Mutable walls (velocity fields, torque points) between steps. Moving a wall by more than half
    /// the skin this way needs [`Simulation::rebuild_neighbours`]; prefer
    /// [`Simulation::set_wall_state`], which checks.
    pub fn walls_mut(&mut self) -> &mut [Wall] {
        &mut self.walls
    }
    /// Wrench of the particles on wall `k` at the last step (torque about its torque point; use
    /// [`Wrench::about`] for any other point).
    pub fn wall_wrench(&self, k: usize) -> Wrench {
        self.wall_wrench[k]
    }
    /// Force of the particles on each feature (triangle) of wall `k` at the last step, when the wall
    /// keeps per-feature totals.
    pub fn wall_feature_forces(&self, k: usize) -> Option<&[DVec3]> {
        self.feature_forces
            .get(k)
            .filter(|f| !f.is_empty())
            .map(|f| &f[..])
    }
    /// Sets the pose, origin velocity and angular velocity of wall `k` for the coming step's force
    /// evaluation (time t + Δt): the seam for a wall driven by a multibody model. Errors for a wall with
    /// a prescribed motion (which would overwrite it) and for non-finite values.
    pub fn set_wall_state(
        &mut self,
        k: usize,
        pose: Pose,
        velocity: DVec3,
        angular_velocity: DVec3,
    ) -> DemResult<()> {
        let len = self.walls.len();
        let w = self.walls.get_mut(k).ok_or(DemError::UnknownIndex {
            what: "wall",
            index: k,
            len,
        })?;
        if let Motion::Prescribed(_) = w.motion {
            return Err(DemError::InvalidParameter {
                what: format!("wall '{}' state", w.name),
                value: f64::NAN,
                reason: "the wall has a prescribed motion; give it Motion::Driven".into(),
            });
        }
        let finite = pose.translation.is_finite()
            && pose.rotation.is_finite()
            && velocity.is_finite()
            && angular_velocity.is_finite();
        if !finite || (pose.rotation.length() - 1.0).abs() > 1e-6 {
            return Err(DemError::InvalidParameter {
                what: format!("wall '{}' state", w.name),
                value: f64::NAN,
                reason: "pose, velocity and angular velocity must be finite, the rotation a unit \
                         quaternion"
                    .into(),
            });
        }
        w.pose = Pose::new(pose.rotation, pose.translation);
        w.velocity = velocity;
        w.angular_velocity = angular_velocity;
        Ok(())
    }
    /// Largest overlap divided by the (smaller) radius at the last step, over pairs and walls.
    pub fn max_overlap_ratio(&self) -> f64 {
        self.max_overlap
    }
    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Steps taken.
    pub fn step_count(&self) -> u64 {
        self.steps
    }
    /// Time step (s).
    pub fn dt(&self) -> f64 {
        self.model.time_step.dt
    }
    /// Neighbour structures (pair and wall lists with histories).
    pub fn neighbours(&self) -> &Neighbours {
        &self.nb
    }
    /// Time spent per stage so far.
    pub fn stage_times(&self) -> StageTimes {
        self.times
    }
    /// Resets the stage timers.
    pub fn reset_stage_times(&mut self) {
        self.times = StageTimes::default();
    }
    /// Replaces the contact law (e.g. switching cohesion on in a settled bed). The neighbour reach is
    /// recomputed and the lists rebuilt.
    pub fn set_law(&mut self, law: ContactLaw) -> DemResult<()> {
        if let RollingModelCheck::Bad(reason) = check_law(&law) {
            return Err(DemError::InvalidParameter {
                what: "contact law".into(),
                value: f64::NAN,
                reason,
            });
        }
        self.model.law = law;
        self.refresh_reach();
        Ok(())
    }
    /// Replaces the interactions (mixing again), e.g. to switch surface energy on after settling.
    pub fn set_materials(&mut self, materials: MaterialSet) -> DemResult<()> {
        let mut used = vec![false; materials.len()];
        let mut wall_used = vec![false; materials.len()];
        for &m in &self.particles.material {
            if m as usize >= used.len() {
                return Err(DemError::UnknownIndex {
                    what: "material",
                    index: m as usize,
                    len: used.len(),
                });
            }
            used[m as usize] = true;
        }
        for w in &self.walls {
            if w.material.0 as usize >= used.len() {
                return Err(DemError::UnknownIndex {
                    what: "wall material",
                    index: w.material.0 as usize,
                    len: used.len(),
                });
            }
            wall_used[w.material.0 as usize] = true;
        }
        for f in &self.factories {
            if let Some(u) = used.get_mut(f.material.0 as usize) {
                *u = true;
            }
        }
        self.model.table = materials.mix_for(&used, &wall_used)?;
        self.model.materials = materials;
        self.refresh_reach();
        Ok(())
    }

    fn refresh_reach(&mut self) {
        let r_max = self.r_max;
        (self.nb.gap_pair, self.nb.gap_wall) = jkr_reach(&self.model.law, &self.model.table, r_max);
        self.rebuild_neighbours();
    }

    /// Rebuilds the neighbour lists now (sorting the particles again), carrying every contact history.
    /// Call after moving particles or walls by more than half the skin between steps.
    pub fn rebuild_neighbours(&mut self) {
        self.nb.rebuild(&mut self.particles, &self.walls);
        self.wall_ref.clear();
        self.wall_ref.extend(self.walls.iter().map(|w| w.pose));
    }

    /// Puts every wall with a prescribed motion at its pose and velocity for time `t`.
    fn move_walls(&mut self, t: f64) {
        for w in &mut self.walls {
            if let Motion::Prescribed(m) = &w.motion {
                let (pose, v, omega) = m.state(&w.reference_pose, t);
                w.pose = pose;
                w.velocity = v;
                w.angular_velocity = omega;
            }
        }
    }

    /// True when some wall surface moved more than half the skin since the last rebuild.
    fn walls_moved(&self) -> bool {
        let limit = 0.5 * self.nb.skin;
        self.walls
            .iter()
            .zip(&self.wall_ref)
            .any(|(w, r)| w.displacement_bound(r, &w.pose) > limit)
    }

    /// A copy of everything that changes during a run (for checkpoints).
    pub fn state(&self) -> SimState {
        SimState {
            time: self.time,
            steps: self.steps,
            particles: self.particles.clone(),
            neighbours: self.nb.clone(),
            walls: self
                .walls
                .iter()
                .map(|w| WallState {
                    name: w.name.clone(),
                    pose: w.pose,
                    velocity: w.velocity,
                    angular_velocity: w.angular_velocity,
                    reference_pose: w.reference_pose,
                })
                .collect(),
            wall_ref: self.wall_ref.clone(),
            factories: self.factory_state.clone(),
            wall_wrench: self.wall_wrench.clone(),
            feature_forces: self.feature_forces.clone(),
            rolling: self.rolling.clone(),
            max_overlap: self.max_overlap,
        }
    }

    /// Continues from a saved state. The simulation must have been built with the same walls (by
    /// name, in order) and factories; material and interaction values may differ (the contact reach is
    /// then recomputed and the lists rebuilt, histories carried).
    pub fn restore(&mut self, state: SimState) -> DemResult<()> {
        let bad = |what: &str, reason: String| DemError::InvalidParameter {
            what: format!("checkpoint {what}"),
            value: f64::NAN,
            reason,
        };
        let names: Vec<&str> = self.walls.iter().map(|w| w.name.as_str()).collect();
        let saved: Vec<&str> = state.walls.iter().map(|w| w.name.as_str()).collect();
        // the saved walls must come first, by name; walls after them are new in this run (a
        // mechanism's arm entering a settled bed) and keep their built state
        if saved.len() > names.len() || names[..saved.len()] != saved[..] {
            return Err(bad(
                "geometries",
                format!("the checkpoint has {saved:?}, the scene {names:?}"),
            ));
        }
        if state.factories.len() != self.factories.len() {
            return Err(bad(
                "factories",
                format!(
                    "the checkpoint has {} factories, the scene {}",
                    state.factories.len(),
                    self.factories.len()
                ),
            ));
        }
        let nm = self.model.materials.len();
        if let Some(&m) = state.particles.material.iter().find(|&&m| m as usize >= nm) {
            return Err(bad(
                "materials",
                format!("a particle has material {m}; the scene has {nm} materials"),
            ));
        }
        let n = state.particles.len();
        let consistent = state.neighbours.x_ref.len() == n
            && state.neighbours.pairs.row_start.len() == n + 1
            && state.neighbours.walls.start.len() == n + 1
            && state.rolling.len() == n
            && state.wall_ref.len() == state.walls.len()
            && state.wall_wrench.len() == state.walls.len();
        if !consistent {
            return Err(bad(
                "contents",
                "the saved arrays do not fit together (a damaged or foreign checkpoint)".into(),
            ));
        }
        for (w, s) in self.walls.iter_mut().zip(&state.walls) {
            w.pose = s.pose;
            w.velocity = s.velocity;
            w.angular_velocity = s.angular_velocity;
            w.reference_pose = s.reference_pose;
        }
        let added = self.walls.len() - state.walls.len();
        self.time = state.time;
        self.steps = state.steps;
        self.particles = state.particles;
        self.nb = state.neighbours;
        self.wall_ref = state.wall_ref;
        self.factory_state = state.factories;
        self.wall_wrench = state.wall_wrench;
        self.feature_forces = state.feature_forces;
        self.rolling = state.rolling;
        self.max_overlap = state.max_overlap;
        for w in &self.walls[self.walls.len() - added..] {
            self.wall_ref.push(w.pose);
            self.wall_wrench.push(Wrench::default());
            self.feature_forces.push(if w.feature_totals {
                vec![DVec3::ZERO; w.shape.feature_count()]
            } else {
                Vec::new()
            });
        }
        let r = self.particles.radius.iter().copied().fold(0.0, f64::max);
        self.r_max = self.r_max.max(r);
        let (gp, gw) = jkr_reach(&self.model.law, &self.model.table, self.r_max);
        if gp != self.nb.gap_pair || gw != self.nb.gap_wall || added > 0 {
            // the contact law changed (e.g. cohesion switched on) or walls were added: new reach,
            // lists rebuilt, histories carried
            self.nb.gap_pair = gp;
            self.nb.gap_wall = gw;
            self.rebuild_neighbours();
        }
        Ok(())
    }

    /// The factories and what each has inserted so far.
    pub fn factories(&self) -> impl Iterator<Item = (&Factory, &FactoryState)> {
        self.factories.iter().zip(&self.factory_state)
    }

    /// Runs every factory due at time `t`; returns how many particles were inserted. New particles
    /// start with the force of gravity (they touch nothing).
    fn insert_due(&mut self, t: f64) -> DemResult<usize> {
        let mut added = 0;
        for k in 0..self.factories.len() {
            if self.factory_state[k].done {
                continue;
            }
            let f = &self.factories[k];
            let density = self
                .model
                .materials
                .get(f.material)
                .map(|m| m.density)
                .unwrap_or(f64::NAN);
            let specs = crate::factory::insert(
                f,
                &mut self.factory_state[k],
                t,
                density,
                (&self.particles.position, &self.particles.radius),
                &self.walls,
            )?;
            for spec in &specs {
                self.particles.push(spec, &self.model.materials)?;
                let i = self.particles.len() - 1;
                self.particles.force[i] = self.model.gravity / self.particles.inv_mass[i];
            }
            added += specs.len();
        }
        Ok(added)
    }

    /// Advances one step. On instability the state is left as detected and the error says which particle.
    pub fn step(&mut self) -> DemResult<()> {
        let dt = self.model.time_step.dt;
        if self.factory_state.iter().any(|s| !s.done) && self.insert_due(self.time)? > 0 {
            self.rebuild_neighbours();
        }
        let t0 = Instant::now();
        let drift = step::kick_drift(
            &mut self.particles,
            &self.nb.x_ref,
            dt,
            self.model.overlap_bound,
        );
        let disp2 = drift.disp2;
        let t1 = Instant::now();
        self.times.kick_drift += t1 - t0;
        self.time += dt;
        self.steps += 1;
        if disp2.is_nan() {
            return Err(self.non_finite());
        }
        if let Some(i) = drift.runaway {
            let speed = self.particles.velocity[i].length();
            let limit = self.model.overlap_bound * self.particles.radius[i] / dt;
            return Err(self.instability(i, InstabilityCause::Runaway { speed, limit }));
        }
        self.move_walls(self.time);
        if disp2 > self.nb.trigger_squared() || self.walls_moved() {
            self.rebuild_neighbours();
        }
        self.times.rebuild += t1.elapsed();
        self.evaluate_forces(dt)
    }

    /// Advances `n` steps.
    pub fn run(&mut self, n: u64) -> DemResult<()> {
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// Forces at the current positions; `history_dt` = 0 evaluates without advancing histories (setup).
    fn evaluate_forces(&mut self, history_dt: f64) -> DemResult<()> {
        let dt = self.model.time_step.dt;
        let ctx = ForceContext {
            law: &self.model.law,
            table: &self.model.table,
            dt,
            history_dt,
        };
        let t0 = Instant::now();
        let pair_peak = step::pair_forces(ctx, &self.particles, &mut self.nb);
        let t1 = Instant::now();
        let wall_peak = step::wall_forces(ctx, &self.particles, &self.walls, &mut self.nb);
        let t2 = Instant::now();
        self.rolling
            .resize(self.particles.len(), (DVec3::ZERO, 0.0));
        let bad = step::gather_kick(
            &mut self.particles,
            &self.nb,
            self.model.gravity,
            dt,
            &mut self.rolling,
        );
        let t3 = Instant::now();
        step::wall_wrenches(
            &self.walls,
            &self.nb,
            &self.rolling,
            &mut self.wall_wrench,
            &mut self.feature_forces,
        );
        self.times.wall_forces += t3.elapsed();
        self.times.pair_forces += t1 - t0;
        self.times.wall_forces += t2 - t1;
        self.times.gather_kick += t3 - t2;
        if bad.is_some() {
            return Err(self.non_finite());
        }
        self.max_overlap = pair_peak.relative.max(wall_peak.relative).max(0.0);
        let bound = self.model.overlap_bound;
        if pair_peak.relative > bound {
            let k = pair_peak.index;
            let (i, j) = (
                self.nb.pairs.first[k] as usize,
                self.nb.pairs.second[k] as usize,
            );
            return Err(self.instability(
                i,
                InstabilityCause::Overlap {
                    other_id: self.particles.id[j],
                    relative_overlap: pair_peak.relative,
                    bound,
                },
            ));
        }
        if wall_peak.relative > bound {
            let k = wall_peak.index;
            let i = self.nb.walls.particle[k] as usize;
            let wall = self.nb.walls.wall[k] as usize;
            return Err(self.instability(
                i,
                InstabilityCause::WallOverlap {
                    wall,
                    relative_overlap: wall_peak.relative,
                    bound,
                },
            ));
        }
        Ok(())
    }

    fn instability(&self, i: usize, cause: InstabilityCause) -> DemError {
        let x = self.particles.position[i];
        DemError::Unstable(Instability {
            time: self.time,
            step: self.steps,
            particle_id: self.particles.id[i],
            position: x.to_array(),
            cause,
        })
    }

    fn non_finite(&self) -> DemError {
        let p = &self.particles;
        let i = (0..p.len())
            .find(|&i| {
                !(p.position[i].is_finite()
                    && p.velocity[i].is_finite()
                    && p.angular_velocity[i].is_finite())
            })
            .unwrap_or(0);
        self.instability(i, InstabilityCause::NonFinite)
    }

    /// Energies and momenta (deterministic: fixed chunks summed in order). Velocities are the full-step
    /// values v^n between steps.
    pub fn diagnostics(&self) -> Diagnostics {
        let p = &self.particles;
        let chunks: Vec<Diagnostics> = (0..p.len().div_ceil(crate::neighbor::ROW_CHUNK))
            .into_par_iter()
            .map(|ch| {
                let mut d = Diagnostics::default();
                let lo = ch * crate::neighbor::ROW_CHUNK;
                let hi = (lo + crate::neighbor::ROW_CHUNK).min(p.len());
                for i in lo..hi {
                    let m = 1.0 / p.inv_mass[i];
                    let inertia = 1.0 / p.inv_inertia[i];
                    let (v, w) = (p.velocity[i], p.angular_velocity[i]);
                    d.kinetic_translational += 0.5 * m * v.length_squared();
                    d.kinetic_rotational += 0.5 * inertia * w.length_squared();
                    d.momentum += m * v;
                    d.angular_momentum += p.position[i].cross(m * v) + inertia * w;
                    let s = v.length();
                    d.max_speed = d.max_speed.max(s);
                    d.mean_speed += s;
                }
                d
            })
            .collect();
        let mut d = Diagnostics::default();
        for c in chunks {
            d.kinetic_translational += c.kinetic_translational;
            d.kinetic_rotational += c.kinetic_rotational;
            d.momentum += c.momentum;
            d.angular_momentum += c.angular_momentum;
            d.max_speed = d.max_speed.max(c.max_speed);
            d.mean_speed += c.mean_speed;
        }
        if !p.is_empty() {
            d.mean_speed /= p.len() as f64;
        }
        d
    }

    /// Number of particle pairs in contact (including JKR pairs across a gap) at the last step.
    pub fn contact_count(&self) -> usize {
        self.nb
            .pairs
            .history
            .iter()
            .filter(|h| h.radius != 0.0 || h.jkr_root != 0.0)
            .count()
    }

    /// Number of particle–wall contacts at the last step.
    pub fn wall_contact_count(&self) -> usize {
        self.nb
            .walls
            .out
            .iter()
            .filter(|o| **o != crate::neighbor::WallOutput::default())
            .count()
    }

    /// Bytes of engine memory per particle (particle arrays, lists with history, buffers).
    pub fn bytes_per_particle(&self) -> f64 {
        let n = self.particles.len().max(1);
        (Particles::bytes_per_particle() * n + self.nb.bytes()) as f64 / n as f64
    }

    /// Array index of the particle with stable id `id`.
    pub fn index_of(&self, id: u32) -> Option<usize> {
        self.particles.index_of(id)
    }
}
