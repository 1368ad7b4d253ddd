//! One mechanism sample: the kinematics at an instant, the drive torque (the multibody's where it
//! runs, the kineto-static one otherwise), the soil's load on the arm and the kineto-static loads under
//! it. A co-simulation and the mechanism alone ([`crate::revolution`]) both produce it; a log writer
//! turns it into one `/mechanism/state` record.

use crate::kinetostatics::{KinetoStatics, Loads, SoilLoad};
use crate::multibody::MultibodyState;
use glam::DVec3;

/// The mechanism at one instant, in the mechanism plane's axes (x horizontal, y up, z along the
/// carrier axis, origin O), SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MechanismSample {
    /// Simulated time (s).
    pub time: f64,
    /// Carrier angle φ (rad, unwrapped).
    pub carrier_angle: f64,
    /// Carrier speed ω (rad/s).
    pub carrier_speed: f64,
    /// Absolute arm angle Φ (rad).
    pub arm_angle: f64,
    /// Planet angle relative to the carrier (rad).
    pub planet_rel: f64,
    /// Intermediate angle relative to the carrier (rad).
    pub intermediate_rel: f64,
    /// Planet speed relative to the carrier over the carrier speed, i13.
    pub i13: f64,
    /// Claw tip P (m).
    pub tip: DVec3,
    /// Driving torque on the carrier (N·m): the multibody's where it runs, else the kineto-static one.
    pub drive_torque: f64,
    /// The multibody's gear-law residual, the larger of the two (rad); 0 without a multibody.
    pub gear_residual: f64,
    /// The soil's force on the arm (N), z along the carrier axis.
    pub soil_force: DVec3,
    /// The soil's moment on the arm about the planet axis B, counter-clockwise positive (N·m).
    pub soil_torque_about_b: f64,
    /// The kineto-static loads at this carrier angle and speed under the soil load.
    pub loads: Loads,
}

impl MechanismSample {
    /// The sample of a mechanism turning at constant speed `omega` (rad/s), at carrier angle `phi`
    /// (rad) and time `time`: the analytic kinematics and the kineto-static loads under the soil's
    /// force (mechanism axes, N) and moment about B (N·m).
    pub fn kinematic(
        solver: &KinetoStatics,
        time: f64,
        phi: f64,
        omega: f64,
        soil_force: DVec3,
        soil_torque_about_b: f64,
    ) -> Self {
        let kin = solver.train().state(phi);
        let loads = solver.solve(phi, omega, soil_load(soil_force, soil_torque_about_b));
        MechanismSample {
            time,
            carrier_angle: phi,
            carrier_speed: omega,
            arm_angle: kin.arm,
            planet_rel: kin.planet_rel,
            intermediate_rel: kin.intermediate_rel,
            i13: kin.i13,
            tip: DVec3::new(kin.tip[0], kin.tip[1], 0.0),
            drive_torque: loads.drive_torque,
            gear_residual: 0.0,
            soil_force,
            soil_torque_about_b,
            loads,
        }
    }

    /// The sample at time `time` of the rapier multibody in state `mb`: its kinematics and drive
    /// torque, and the kineto-static loads at its carrier angle and speed under the soil load.
    pub fn multibody(
        solver: &KinetoStatics,
        time: f64,
        mb: &MultibodyState,
        soil_force: DVec3,
        soil_torque_about_b: f64,
    ) -> Self {
        let kin = solver.train().state(mb.carrier);
        let loads = solver.solve(
            mb.carrier,
            mb.carrier_speed,
            soil_load(soil_force, soil_torque_about_b),
        );
        MechanismSample {
            time,
            carrier_angle: mb.carrier,
            carrier_speed: mb.carrier_speed,
            arm_angle: mb.arm_angle,
            planet_rel: mb.planet_rel,
            intermediate_rel: mb.intermediate_rel,
            i13: kin.i13,
            tip: mb.tip,
            drive_torque: mb.drive_torque,
            gear_residual: mb.gear_residual.0.max(mb.gear_residual.1),
            soil_force,
            soil_torque_about_b,
            loads,
        }
    }

    /// The kineto-static driving torque (N·m), beside the sample's own `drive_torque`.
    pub fn kinetostatic_drive_torque(&self) -> f64 {
        self.loads.drive_torque
    }
}

/// The soil load as the kineto-static solver takes it: the in-plane force and the moment about B.
fn soil_load(force: DVec3, torque_about_b: f64) -> SoilLoad {
    SoilLoad {
        force: [force.x, force.y],
        torque_about_b,
    }
}
