//! The simulation: an immutable [`Model`] (law, mixed table, step, gravity) and the mutable state
//! (particles, walls, contact lists, time), advanced by [`Simulation::step`]. Built by
//! [`SimulationBuilder`] ([`builder`]), saved and restored through [`SimState`] ([`state`]),
//! summed up by [`Diagnostics`] ([`diagnostics`]).

mod builder;
mod diagnostics;
mod legacy;
mod state;

pub use builder::{BuildPlan, SimulationBuilder, PLANNED_BYTES_PER_PARTICLE};
pub use diagnostics::Diagnostics;
pub use legacy::{LegacySimState, SimStateV6, SimStateV7};
pub use state::{SimState, WallState};

use crate::contact::PairTable;
use crate::contact::{ContactLaw, PairKernel};
use crate::error::{DemError, DemResult, Instability, InstabilityCause};
use crate::factory::{Factory, FactoryState};
use crate::material::MaterialSet;
use crate::neighbor::{Neighbours, RebuildTrigger};
use crate::particles::Particles;
use crate::step::{self, ForceContext};
use crate::timestep::TimeStepInfo;
use crate::wall::{Motion, Pose, Wall, WallId, Wrench};
use builder::jkr_reach;
use glam::DVec3;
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
    /// Moving the walls and deciding whether the lists still hold (the walls' travel, the movers'
    /// check of [`RebuildTrigger::CheckedMovers`]), every step.
    pub rebuild_check: Duration,
    /// Full neighbour rebuilds (sort, reorder, lists).
    pub rebuild: Duration,
    /// Rebuilds of the particle–wall list alone (a tool moved, the particles did not).
    pub wall_rebuild: Duration,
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
        self.kick_drift
            + self.rebuild_check
            + self.rebuild
            + self.wall_rebuild
            + self.pair_forces
            + self.wall_forces
            + self.gather_kick
    }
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
    /// How the pair law is evaluated (the same bits whichever).
    pair_kernel: PairKernel,
}

impl Simulation {
    /// How the particle pairs' law is evaluated ([`PairKernel::Auto`] unless set).
    pub fn pair_kernel(&self) -> PairKernel {
        self.pair_kernel
    }
    /// Chooses how the particle pairs' law is evaluated; every kernel gives the same bits, so a run
    /// may change it at any step (tests and benches compare them).
    pub fn set_pair_kernel(&mut self, kernel: PairKernel) {
        self.pair_kernel = kernel;
    }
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
    /// The handle of the wall named `name` (walls are numbered in the order they were added: the
    /// k-th has `WallId(k)`).
    pub fn wall_id(&self, name: &str) -> Option<WallId> {
        self.walls
            .iter()
            .position(|w| w.name == name)
            .map(|k| WallId(k as u16))
    }
    /// The wall behind a handle.
    pub fn wall(&self, id: WallId) -> Option<&Wall> {
        self.walls.get(id.index())
    }
    /// Wrench of the particles on wall `id` at the last step (torque about its torque point; use
    /// [`Wrench::about`] for any other point).
    ///
    /// # Panics
    /// When `id` is not a wall of this simulation.
    pub fn wall_wrench(&self, id: WallId) -> Wrench {
        self.wall_wrench[id.index()]
    }
    /// Force of the particles on each feature (triangle) of wall `id` at the last step, when the wall
    /// keeps per-feature totals.
    pub fn wall_feature_forces(&self, id: WallId) -> Option<&[DVec3]> {
        self.feature_forces
            .get(id.index())
            .filter(|f| !f.is_empty())
            .map(|f| &f[..])
    }
    /// Sets the pose, origin velocity and angular velocity of wall `id` for the coming step's force
    /// evaluation (time t + Δt): the seam for a wall driven by a multibody model. Errors for a wall with
    /// a prescribed motion (which would overwrite it) and for non-finite values.
    pub fn set_wall_state(
        &mut self,
        id: WallId,
        pose: Pose,
        velocity: DVec3,
        angular_velocity: DVec3,
    ) -> DemResult<()> {
        let len = self.walls.len();
        let w = self
            .walls
            .get_mut(id.index())
            .ok_or(DemError::UnknownIndex {
                what: "wall",
                index: id.index(),
                len,
            })?;
        if let Motion::Prescribed(_) | Motion::Servo(_) = w.motion {
            return Err(DemError::InvalidParameter {
                what: format!("wall '{}' state", w.name),
                value: f64::NAN,
                reason: "the wall has a prescribed motion (or a servo); give it Motion::Driven"
                    .into(),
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
        law.validate()?;
        self.model.law = law;
        self.nb.keep_rolling_springs(keeps_rolling_springs(&law));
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
        self.note_wall_poses();
    }

    /// The walls' poses at a rebuild of their lists, against which [`Simulation::walls_moved`]
    /// measures.
    fn note_wall_poses(&mut self) {
        self.wall_ref.clear();
        self.wall_ref.extend(self.walls.iter().map(|w| w.pose));
    }

    /// Puts every wall with a prescribed motion at its pose and velocity for time `t`, and moves
    /// every servo wall one step (`dt`) at the speed its last force asks for.
    fn move_walls(&mut self, t: f64, dt: f64) {
        for (w, wrench) in self.walls.iter_mut().zip(&self.wall_wrench) {
            match &w.motion {
                Motion::Prescribed(m) => {
                    let (pose, v, omega) = m.state(&w.reference_pose, t);
                    w.pose = pose;
                    w.velocity = v;
                    w.angular_velocity = omega;
                }
                Motion::Servo(s) => {
                    let v = s.speed(t, wrench.force);
                    w.pose.translation += s.direction * (v * dt);
                    w.velocity = s.direction * v;
                    w.angular_velocity = DVec3::ZERO;
                }
                Motion::Fixed | Motion::Driven => {}
            }
        }
    }

    /// The farthest any wall surface has moved since the last build of the wall list (m).
    fn walls_travel(&self) -> f64 {
        self.walls
            .iter()
            .zip(&self.wall_ref)
            .map(|(w, r)| w.displacement_bound(r, &w.pose))
            .fold(0.0, f64::max)
    }

    /// True when some wall surface moved more than half the skin since the last rebuild.
    fn walls_moved(&self) -> bool {
        let limit = 0.5 * self.nb.skin;
        self.walls
            .iter()
            .zip(&self.wall_ref)
            .any(|(w, r)| w.displacement_bound(r, &w.pose) > limit)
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
        let view = self.nb.drift_view(self.particles.len());
        let drift = step::kick_drift(&mut self.particles, view, dt, self.model.overlap_bound);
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
        self.move_walls(self.time, dt);
        let limit2 = self.nb.trigger_squared();
        let (full, walls_only) = match self.nb.trigger {
            RebuildTrigger::HalfSkin => (disp2 > limit2, self.walls_moved()),
            RebuildTrigger::CheckedMovers => {
                let step = drift.step2.sqrt();
                let walls_moved = self.walls_travel();
                (
                    !self.nb.pairs_still_hold(&self.particles, disp2, step),
                    self.nb.walls_need_rebuild(step, walls_moved),
                )
            }
        };
        let t2 = Instant::now();
        self.times.rebuild_check += t2 - t1;
        if full {
            self.rebuild_neighbours();
            self.times.rebuild += t2.elapsed();
        } else if walls_only {
            // a tool moving through a resting bed: its list alone, not the particles' sort and pairs
            self.nb
                .rebuild_walls(&self.particles, &self.walls, disp2.sqrt());
            self.note_wall_poses();
            self.times.wall_rebuild += t2.elapsed();
        }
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
        let pair_peak = step::pair_forces(ctx, &self.particles, &mut self.nb, self.pair_kernel);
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
            self.model.law.rolling != crate::contact::rolling::RollingModel::StandardNoLimiter,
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
            let (i, j) = (self.nb.pairs.first_of(k), self.nb.pairs.second[k] as usize);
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

    /// Number of particle pairs in contact (including JKR pairs across a gap) at the last step.
    pub fn contact_count(&self) -> usize {
        self.nb
            .pairs
            .history
            .iter()
            .filter(|h| h.in_contact())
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

    /// Bytes of engine memory per particle: the particle arrays, the lists with their histories,
    /// the rebuild's buffers and the rolling-torque sums, as allocated.
    pub fn bytes_per_particle(&self) -> f64 {
        let n = self.particles.len().max(1);
        let rolling = self.rolling.capacity() * std::mem::size_of::<(DVec3, f64)>();
        (Particles::bytes_per_particle() * n + self.nb.bytes() + rolling) as f64 / n as f64
    }

    /// Array index of the particle with stable id `id`.
    pub fn index_of(&self, id: u32) -> Option<usize> {
        self.particles.index_of(id)
    }
}

/// Whether the law's rolling model keeps a spring per pair (EPSD), which the pair list then holds.
pub(crate) fn keeps_rolling_springs(law: &ContactLaw) -> bool {
    matches!(
        law.rolling,
        crate::contact::rolling::RollingModel::Epsd { .. }
    )
}
