//! What a checkpoint holds: everything that changes during a run, and restoring it into a
//! simulation built from the same scene.

use super::{jkr_reach, Simulation};
use crate::error::{DemError, DemResult};
use crate::factory::FactoryState;
use crate::neighbor::{Neighbours, RebuildTrigger};
use crate::particles::Particles;
use crate::wall::{Pose, Wrench};
use glam::DVec3;
use serde::{Deserialize, Serialize};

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

impl Simulation {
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
            && (state.neighbours.trigger == RebuildTrigger::CheckedMovers
                || state.neighbours.wall_travel == 0.0)
            && state.neighbours.wall_travel.is_finite()
            && state.neighbours.pairs.row_start.len() == n + 1
            && state.neighbours.walls.start.len() == n + 1
            && state.neighbours.fit(&state.particles)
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
        // a decoded state's arrays may hold up to twice their length (serde grows them as it reads)
        self.nb.shrink_to_fit();
        self.particles.shrink_to_fit();
        self.nb
            .keep_rolling_springs(super::keeps_rolling_springs(&self.model.law));
        self.wall_ref = state.wall_ref;
        self.factory_state = state.factories;
        self.wall_wrench = state.wall_wrench;
        self.feature_forces = state.feature_forces;
        self.rolling = state.rolling;
        self.rolling.shrink_to_fit();
        self.max_overlap = state.max_overlap;
        for w in &self.walls[self.walls.len() - added..] {
            self.wall_ref.push(w.pose);
            // no force yet, about the wall's own point (it is where the wall is)
            self.wall_wrench.push(Wrench {
                point: w.torque_point_world(),
                ..Wrench::default()
            });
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
}
