//! The engine's state as checkpoint layouts 3 and 4 saved it (the pair history then held the EPSD
//! rolling spring of every pair, and the pair list a column of first particles): read, then
//! converted, so a checkpoint written before the change still restarts.

use super::state::{SimState, WallState};
use crate::factory::FactoryState;
use crate::neighbor::legacy::LegacyNeighbours;
use crate::particles::Particles;
use crate::wall::{Pose, Wrench};
use glam::DVec3;
use serde::Deserialize;

/// [`SimState`] of layouts 3 and 4: the same fields in the same order, the older lists.
#[derive(Debug, Clone, Deserialize)]
pub struct LegacySimState {
    time: f64,
    steps: u64,
    particles: Particles,
    neighbours: LegacyNeighbours,
    walls: Vec<WallState>,
    wall_ref: Vec<Pose>,
    factories: Vec<FactoryState>,
    wall_wrench: Vec<Wrench>,
    feature_forces: Vec<Vec<DVec3>>,
    rolling: Vec<(DVec3, f64)>,
    max_overlap: f64,
}

impl From<LegacySimState> for SimState {
    fn from(o: LegacySimState) -> Self {
        SimState {
            time: o.time,
            steps: o.steps,
            particles: o.particles,
            neighbours: o.neighbours.into(),
            walls: o.walls,
            wall_ref: o.wall_ref,
            factories: o.factories,
            wall_wrench: o.wall_wrench,
            feature_forces: o.feature_forces,
            rolling: o.rolling,
            max_overlap: o.max_overlap,
        }
    }
}
