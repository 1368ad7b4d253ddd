//! The mechanism alone over one carrier revolution: the rapier multibody turned by its drive under a
//! soil load given as a function of the carrier angle ([`SoilSource`]), and at every sample the
//! kineto-static loads at the multibody's carrier angle and speed — the figures a designer sizes the
//! motor, the bearings and the gears from, and the check of the multibody against the kineto-statics.
//!
//! ```
//! use soilbin_mech::*;
//! let train = GearTrain::new(TrainParams::reference())?;
//! let solver = KinetoStatics::new(train, MassModel::default(), 20f64.to_radians())?;
//! let options = MultibodyOptions::new(1e-3, 0.0, 40.0 * std::f64::consts::TAU / 60.0);
//! let r = revolution(&solver, options, &SoilSource::Synthetic)?;
//! assert!(r.samples.len() > 700);
//! // the multibody's drive torque follows the kineto-static one to a fraction of its peak
//! assert!(r.summary.multibody_rms < 0.05 * r.summary.kinetostatic_peak);
//! # Ok::<(), MechError>(())
//! ```

use crate::error::MechResult;
use crate::kinetostatics::KinetoStatics;
use crate::multibody::{ArmLoad, MultibodyMechanism, MultibodyOptions};
use crate::sample::MechanismSample;
use crate::soil::SoilSource;
use glam::DVec3;
use std::f64::consts::TAU;

/// Samples over the revolution (about 720 of them).
pub const SAMPLES_PER_REVOLUTION: usize = 720;

/// The figures of one revolution.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RevolutionSummary {
    /// Largest driving torque and its carrier angle (N·m, deg in [0, 360)).
    pub drive_peak: (f64, f64),
    /// Smallest driving torque and its carrier angle (N·m, deg).
    pub drive_min: (f64, f64),
    /// Largest support reaction magnitude and its carrier angle (N, deg).
    pub support_peak: (f64, f64),
    /// Largest mesh forces sun–intermediate and intermediate–planet (N).
    pub mesh_peaks: (f64, f64),
    /// Largest kineto-static driving torque magnitude (N·m).
    pub kinetostatic_peak: f64,
    /// RMS of the multibody's drive torque − the kineto-static one over every step (N·m).
    pub multibody_rms: f64,
    /// Largest gear-law residual |q − g(q_c)| of the multibody (rad).
    pub gear_residual: f64,
    /// Largest power-balance residual relative to the peak drive power.
    pub power_residual: f64,
}

/// One revolution: the samples and their figures.
#[derive(Debug, Clone)]
pub struct Revolution {
    /// The samples, in time order (kinematics at the start of a step, the step's drive torque).
    pub samples: Vec<MechanismSample>,
    /// The figures.
    pub summary: RevolutionSummary,
}

/// Turns the multibody built from `solver` with `options` (its step, drive and start angle) through
/// one revolution under the soil load `soil`.
pub fn revolution(
    solver: &KinetoStatics,
    options: MultibodyOptions,
    soil: &SoilSource,
) -> MechResult<Revolution> {
    let omega = options.drive.speed;
    let dt = options.dt;
    let mut mb = MultibodyMechanism::new(solver.clone(), options)?;
    let steps = (TAU / omega.abs() / dt).ceil() as usize;
    let every = (steps / SAMPLES_PER_REVOLUTION).max(1);
    let mut s = RevolutionSummary {
        drive_peak: (f64::NEG_INFINITY, 0.0),
        drive_min: (f64::INFINITY, 0.0),
        ..Default::default()
    };
    let mut samples = Vec::with_capacity(steps / every + 1);
    let (mut peak_power, mut residual, mut sum_sq) = (0.0f64, 0.0f64, 0.0);
    let norm = |a: [f64; 2]| a[0].hypot(a[1]);
    let mut prev = mb.state();
    for i in 0..=steps {
        // the step's impulse belongs to the pose at its start (velocities live at half steps)
        let phi = prev.carrier;
        let load = soil.load(phi);
        mb.set_arm_load(ArmLoad {
            force: DVec3::new(load.force[0], load.force[1], 0.0),
            torque_about_b: DVec3::new(0.0, 0.0, load.torque_about_b),
        });
        let now = mb.step();
        let here = prev;
        prev = now;
        let soil_force = DVec3::new(load.force[0], load.force[1], 0.0);
        let mut sample =
            MechanismSample::multibody(solver, here.time, &here, soil_force, load.torque_about_b);
        sample.drive_torque = now.drive_torque;
        sample.gear_residual = here.gear_residual.0.max(here.gear_residual.1);
        let l = &sample.loads;
        sum_sq += (now.drive_torque - l.drive_torque).powi(2);
        s.gear_residual = s
            .gear_residual
            .max(now.gear_residual.0.max(now.gear_residual.1));
        if i % every != 0 {
            continue;
        }
        let deg = phi.to_degrees().rem_euclid(360.0);
        let torque = now.drive_torque;
        if torque > s.drive_peak.0 {
            s.drive_peak = (torque, deg);
        }
        if torque < s.drive_min.0 {
            s.drive_min = (torque, deg);
        }
        s.kinetostatic_peak = s.kinetostatic_peak.max(l.drive_torque.abs());
        let support = norm(l.support_force);
        if support > s.support_peak.0 {
            s.support_peak = (support, deg);
        }
        s.mesh_peaks.0 = s.mesh_peaks.0.max(l.mesh_12.0);
        s.mesh_peaks.1 = s.mesh_peaks.1.max(l.mesh_23.0);
        peak_power = peak_power.max(l.drive_power.abs());
        residual = residual.max(l.power_residual.abs());
        samples.push(sample);
    }
    s.multibody_rms = (sum_sq / (steps + 1) as f64).sqrt();
    s.power_residual = residual / peak_power.max(1e-300);
    Ok(Revolution {
        samples,
        summary: s,
    })
}
