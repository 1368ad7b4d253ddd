//! The multibody's whole state as bytes, for the co-simulation's checkpoint: rapier's world (bodies,
//! joints with their warm-start impulses, the drive motor, the integration parameters), the time,
//! the arm's load and the last drive torque, with the options it was built with. Restored into a
//! mechanism built from the same scene, the next steps are bit for bit those of the uninterrupted
//! run (rapier's pipeline holds only per-step workspaces, rebuilt every step).

use super::{ArmLoad, MultibodyMechanism, MultibodyOptions};
use rapier3d_f64::prelude::PhysicsWorld;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Layout version of the snapshot bytes.
const SNAPSHOT_VERSION: u32 = 1;

/// Why a multibody snapshot cannot be written or restored.
#[derive(Debug, Clone, PartialEq)]
pub enum SnapshotError {
    /// The state could not be encoded.
    Encode(String),
    /// The bytes are not a snapshot of this layout.
    Decode(String),
    /// The snapshot was made by a mechanism built otherwise: what differs.
    Mismatch(Vec<String>),
}

impl fmt::Display for SnapshotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SnapshotError::Encode(e) => write!(f, "cannot encode the multibody's state: {e}"),
            SnapshotError::Decode(e) => write!(f, "cannot decode the multibody's state: {e}"),
            SnapshotError::Mismatch(d) => write!(
                f,
                "the checkpoint's mechanism was built otherwise: {}",
                d.join("; ")
            ),
        }
    }
}

impl std::error::Error for SnapshotError {}

/// The options as named numbers, compared on restore.
fn option_values(o: &MultibodyOptions) -> [(&'static str, f64); 7] {
    [
        ("time step (s)", o.dt),
        ("start angle (rad)", o.start_angle),
        ("drive speed (rad/s)", o.drive.speed),
        ("drive damping (N·m·s/rad)", o.drive.damping),
        ("drive torque limit (N·m)", o.drive.max_torque),
        ("planet mass (kg)", o.planet_mass),
        ("PGS iterations", o.pgs_iterations as f64),
    ]
}

#[derive(Serialize)]
struct SnapshotRef<'a> {
    version: u32,
    options: [f64; 7],
    world: &'a PhysicsWorld,
    time: f64,
    load: &'a ArmLoad,
    drive_torque: f64,
}

#[derive(Deserialize)]
struct Snapshot {
    version: u32,
    options: [f64; 7],
    world: PhysicsWorld,
    time: f64,
    load: ArmLoad,
    drive_torque: f64,
}

impl MultibodyMechanism {
    /// The whole state as bytes (see the module's documentation).
    pub fn snapshot(&self) -> Result<Vec<u8>, SnapshotError> {
        let s = SnapshotRef {
            version: SNAPSHOT_VERSION,
            options: option_values(&self.opts).map(|(_, v)| v),
            world: &self.world,
            time: self.time,
            load: &self.load,
            drive_torque: self.drive_torque,
        };
        bincode::serialize(&s).map_err(|e| SnapshotError::Encode(e.to_string()))
    }

    /// Continues from `bytes` of [`MultibodyMechanism::snapshot`], taken from a mechanism built with
    /// the same model and options; refused, with what differs, otherwise.
    pub fn restore(&mut self, bytes: &[u8]) -> Result<(), SnapshotError> {
        let s: Snapshot =
            bincode::deserialize(bytes).map_err(|e| SnapshotError::Decode(e.to_string()))?;
        if s.version != SNAPSHOT_VERSION {
            return Err(SnapshotError::Decode(format!(
                "layout version {}, this build reads {SNAPSHOT_VERSION}",
                s.version
            )));
        }
        let diffs: Vec<String> = option_values(&self.opts)
            .iter()
            .zip(s.options)
            .filter(|((_, now), was)| now.to_bits() != was.to_bits())
            .map(|((name, now), was)| format!("{name}: checkpoint {was}, scene {now}"))
            .collect();
        if !diffs.is_empty() {
            return Err(SnapshotError::Mismatch(diffs));
        }
        let w = &s.world;
        let same_bodies = w.bodies.len() == self.world.bodies.len()
            && w.bodies.get(self.carrier).is_some()
            && w.bodies.get(self.arm).is_some();
        let same_joints = self
            .joints
            .iter()
            .all(|j| w.multibody_joints.get(*j).is_some())
            && w.impulse_joints.get(self.drive).is_some();
        if !(same_bodies && same_joints) {
            return Err(SnapshotError::Mismatch(vec![format!(
                "{} bodies and other joints, the scene's mechanism has {}",
                w.bodies.len(),
                self.world.bodies.len()
            )]));
        }
        self.world = s.world;
        self.time = s.time;
        self.load = s.load;
        self.drive_torque = s.drive_torque;
        Ok(())
    }
}
