//! The co-simulation's errors: each says what went wrong in words a user can act on.

use glam::DVec3;
use soilbin_dem::DemError;
use soilbin_mech::MechError;

/// An error setting up or stepping the coupling of the particles and a rigid body.
#[derive(Debug, thiserror::Error)]
pub enum CosimError {
    /// A zero carrier axis or up direction.
    #[error("the carrier axis and the up direction must be non-zero")]
    ZeroAxis,
    /// A carrier axis that is not horizontal.
    #[error("the carrier axis must be horizontal (perpendicular to up); it makes {angle_deg:.3}° with it")]
    AxisNotHorizontal {
        /// Its angle with the up direction (deg).
        angle_deg: f64,
    },
    /// An exchange interval of zero steps.
    #[error("the exchange interval must be at least one DEM step")]
    ZeroInterval,
    /// A checkpoint's exchange interval is not the scene's.
    #[error("the checkpoint exchanges every {checkpoint} DEM steps, the scene every {scene}")]
    IntervalMismatch {
        /// The checkpoint's interval (DEM steps).
        checkpoint: u32,
        /// The scene's (DEM steps).
        scene: u32,
    },
    /// The multibody's step is not the exchange interval.
    #[error("the multibody steps {own} s but the exchange interval is {interval} s")]
    StepMismatch {
        /// The multibody's step (s).
        own: f64,
        /// The exchange interval (s).
        interval: f64,
    },
    /// The mechanism's arm pose became non-finite.
    #[error("the mechanism went unstable at t = {time:.6} s (arm pose not finite)")]
    MechanismUnstable {
        /// The multibody's time (s).
        time: f64,
    },
    /// A free body's pose became non-finite.
    #[error("the free body went unstable (pose not finite)")]
    FreeBodyUnstable,
    /// A free body without positive mass properties.
    #[error("a free body needs a positive mass and inertias, found {mass} kg, {inertia} kg·m²")]
    FreeBodyMass {
        /// The mass given (kg).
        mass: f64,
        /// The principal inertias given (kg·m²).
        inertia: DVec3,
    },
    /// The particle engine refused (a wall state, a step).
    #[error(transparent)]
    Engine(#[from] DemError),
    /// The mechanism model refused.
    #[error(transparent)]
    Mechanism(#[from] MechError),
}

/// What moves the arm could not move it.
#[derive(Debug, thiserror::Error)]
pub enum DriveError {
    /// The kinematic arm's pose was refused by the engine.
    #[error("the mechanism could not move the arm: {0}")]
    ArmMotion(DemError),
    /// The two-way coupling failed.
    #[error("the mechanism coupling failed: {0}")]
    Coupling(CosimError),
    /// The multibody's state could not be saved or restored.
    #[error("the mechanism's state: {0}")]
    Snapshot(#[from] soilbin_mech::SnapshotError),
    /// A checkpoint's drive state does not fit the scene's drive.
    #[error("the checkpoint's mechanism does not fit the scene: {0}")]
    Mismatch(String),
}

/// A sink that could not take a record (a full disc, a closed pipe); its own error inside.
#[derive(Debug, thiserror::Error)]
#[error(transparent)]
pub struct SinkError(pub Box<dyn std::error::Error + Send + Sync + 'static>);

impl SinkError {
    /// Wraps a sink's own error.
    pub fn new(e: impl std::error::Error + Send + Sync + 'static) -> Self {
        SinkError(Box::new(e))
    }
}

/// Why a run stopped before its end.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The particles went unstable (the engine's diagnosis: which particle, where, why).
    #[error("{0}")]
    Unstable(DemError),
    /// The engine failed otherwise.
    #[error("the run failed: {0}")]
    Engine(DemError),
    /// What moves the arm failed.
    #[error(transparent)]
    Drive(#[from] DriveError),
    /// The stop flag was raised (a signal).
    #[error(
        "stopped by a signal at t = {time:.6e} s (step {step}); the log is complete up to there"
    )]
    Stopped {
        /// Simulated time reached (s).
        time: f64,
        /// Steps taken.
        step: u64,
    },
    /// A record could not be written.
    #[error(transparent)]
    Sink(#[from] SinkError),
}

impl RunError {
    /// True when the state is still sound (a stop, a sink failure), so a final checkpoint of it is
    /// worth writing; false after an instability or a failed step.
    pub fn state_is_sound(&self) -> bool {
        matches!(self, RunError::Stopped { .. })
    }
}
