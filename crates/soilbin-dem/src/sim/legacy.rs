//! The engine's state as earlier checkpoint layouts saved it, read, then converted, so a checkpoint
//! written before a change still restarts: layouts 3 and 4 (the pair history then held the EPSD
//! rolling spring of every pair, and the pair list a column of first particles) and layouts 5 and 6
//! (without the grid's axis order).

use super::state::{SimState, WallState};
use crate::factory::FactoryState;
use crate::neighbor::legacy::{LegacyNeighbours, NeighboursV6, NeighboursV7};
use crate::neighbor::Neighbours;
use crate::particles::Particles;
use crate::wall::{Pose, Wrench};
use glam::DVec3;
use serde::Deserialize;

/// [`SimState`] of an earlier layout: the same fields in the same order, the lists `N` of that
/// layout (by default those of layouts 3 and 4).
#[derive(Debug, Clone, Deserialize)]
pub struct LegacySimState<N = LegacyNeighbours> {
    time: f64,
    steps: u64,
    particles: Particles,
    neighbours: N,
    walls: Vec<WallState>,
    wall_ref: Vec<Pose>,
    factories: Vec<FactoryState>,
    wall_wrench: Vec<Wrench>,
    feature_forces: Vec<Vec<DVec3>>,
    rolling: Vec<(DVec3, f64)>,
    max_overlap: f64,
}

/// [`SimState`] of layouts 5 and 6.
pub type SimStateV6 = LegacySimState<NeighboursV6>;

/// [`SimState`] of layout 7.
pub type SimStateV7 = LegacySimState<NeighboursV7>;

impl<N: Into<Neighbours>> From<LegacySimState<N>> for SimState {
    fn from(o: LegacySimState<N>) -> Self {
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
