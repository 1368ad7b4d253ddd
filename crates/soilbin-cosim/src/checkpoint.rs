//! What a run's checkpoint holds: the engine's state and the drive's — the kinematic arm's time
//! origin, or the whole multibody with the coupling's accumulators — so a co-simulation stopped
//! half-way and restarted is the run it continues, to the bit.
//!
//! A checkpoint without a drive state (a bed settled without a mechanism, or one written before
//! drive states were kept) starts the scene's mechanism at its start angle when the restart begins.

use crate::coupling::CouplingState;
use crate::rest::RestState;
use serde::{Deserialize, Serialize};
use soilbin_dem::SimState;

/// The drive's part of a checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum DriveState {
    /// The analytic kinematics: the carrier is at `start_angle` (rad) at `start_time` (s) and turns
    /// at `omega` (rad/s).
    Kinematic {
        /// Time the carrier stood at the start angle (s).
        start_time: f64,
        /// The start angle (rad).
        start_angle: f64,
        /// Carrier speed (rad/s).
        omega: f64,
    },
    /// The rapier multibody loaded by the particles.
    TwoWay {
        /// The multibody's snapshot ([`soilbin_mech::MultibodyMechanism::snapshot`]).
        multibody: Vec<u8>,
        /// The exchange's state.
        coupling: Box<CouplingState>,
    },
}

impl DriveState {
    /// What drives the arm, in words (for messages).
    pub fn kind(&self) -> &'static str {
        match self {
            DriveState::Kinematic { .. } => "the kinematic arm",
            DriveState::TwoWay { .. } => "the two-way coupled multibody",
        }
    }
}

/// A run's checkpoint: the engine and, when a mechanism drives the arm, the drive.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunState {
    /// The engine's state.
    pub sim: SimState,
    /// The drive's state (`None` without a mechanism).
    pub drive: Option<DriveState>,
    /// The rest rule's checks so far (`None` without a rest rule; layout 6).
    pub rest: Option<RestState>,
}

/// A [`RunState`] borrowed for encoding (the same bytes).
#[derive(Debug, Serialize)]
pub struct RunStateRef<'a> {
    /// The engine's state.
    pub sim: &'a SimState,
    /// The drive's state.
    pub drive: Option<&'a DriveState>,
    /// The rest rule's state.
    pub rest: Option<&'a RestState>,
}
