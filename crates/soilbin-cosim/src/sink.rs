//! Where a run's records go. A [`Sink`] takes plain samples of the state — it reads, never changes
//! it — and does with them what its owner wants: the MCAP writer (in `soilbin-campaign`) logs them,
//! [`MemorySink`] keeps them for tests and scripts, a Python caller may forward them.
//!
//! Every method has a default that ignores the record, so a sink implements only what it needs.

use crate::checkpoint::{DriveState, RunState};
use crate::error::SinkError;
use crate::frame::SoilResistance;
use crate::rest::RestState;
use glam::DVec3;
use soilbin_dem::{Particles, Simulation, Wall, Wrench};
use soilbin_mech::MechanismSample;
use std::collections::BTreeMap;

/// The run's vital signs at one instant (`/diagnostics`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DiagnosticsSample {
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    /// Particles.
    pub particles: u64,
    /// Particle–particle contacts.
    pub contacts: u64,
    /// Kinetic energy (J).
    pub kinetic_energy: f64,
    /// Largest overlap / radius.
    pub max_overlap_ratio: f64,
    /// Wall-clock seconds since the run started.
    pub wall_clock: f64,
}

impl DiagnosticsSample {
    /// The sample of `sim` now, `wall_clock` seconds into the run.
    pub fn of(sim: &Simulation, wall_clock: f64) -> Self {
        DiagnosticsSample {
            time: sim.time(),
            step: sim.step_count(),
            particles: sim.particles().len() as u64,
            contacts: sim.contact_count() as u64,
            kinetic_energy: sim.diagnostics().kinetic(),
            max_overlap_ratio: sim.max_overlap_ratio(),
            wall_clock,
        }
    }
}

/// One probed particle (`/particles/probe`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ProbeSample {
    /// Simulated time (s).
    pub time: f64,
    /// Stable particle id.
    pub id: u32,
    /// Centre (m).
    pub position: DVec3,
    /// Velocity (m/s).
    pub velocity: DVec3,
    /// Angular velocity (rad/s).
    pub angular_velocity: DVec3,
    /// Total force (N).
    pub force: DVec3,
    /// Total torque (N·m).
    pub torque: DVec3,
}

/// Receives a run's records. Methods are called in time order; an error stops the run.
pub trait Sink {
    /// Once, before the first record: the walls as they stand.
    fn start(&mut self, _sim: &Simulation) -> Result<(), SinkError> {
        Ok(())
    }
    /// The run's vital signs.
    fn diagnostics(&mut self, _d: &DiagnosticsSample) -> Result<(), SinkError> {
        Ok(())
    }
    /// The particles' wrench on a wall at `time`.
    fn wall_wrench(&mut self, _time: f64, _wall: &Wall, _w: &Wrench) -> Result<(), SinkError> {
        Ok(())
    }
    /// The soil's resistance on the arm in the mechanism's axes at `time`.
    fn soil_resistance(&mut self, _time: f64, _r: &SoilResistance) -> Result<(), SinkError> {
        Ok(())
    }
    /// The mechanism's state and loads.
    fn mechanism(&mut self, _s: &MechanismSample) -> Result<(), SinkError> {
        Ok(())
    }
    /// One probed particle.
    fn probe(&mut self, _p: &ProbeSample) -> Result<(), SinkError> {
        Ok(())
    }
    /// A frame of every particle at `time` (arrays in the engine's order; `id` gives identity).
    fn particles(&mut self, _time: f64, _p: &Particles) -> Result<(), SinkError> {
        Ok(())
    }
    /// A wall's pose at `time`.
    fn wall_pose(&mut self, _time: f64, _wall: &Wall) -> Result<(), SinkError> {
        Ok(())
    }
    /// A checkpoint of the whole state: the sink encodes it, as a [`crate::RunStateRef`] of `sim.state()`
    /// and the drive's and rest rule's states.
    fn checkpoint(
        &mut self,
        _sim: &Simulation,
        _drive: Option<&DriveState>,
        _rest: Option<&RestState>,
    ) -> Result<(), SinkError> {
        Ok(())
    }
    /// A named summary at the end (peaks, a trial's result), as text entries.
    fn summary(
        &mut self,
        _name: &str,
        _entries: &BTreeMap<String, String>,
    ) -> Result<(), SinkError> {
        Ok(())
    }
}

/// A sink that keeps what it is given in memory: diagnostics, mechanism samples, soil resistance,
/// probes, the times of frames and checkpoints, and summaries.
#[derive(Debug, Clone, Default)]
pub struct MemorySink {
    /// Every diagnostics sample.
    pub diagnostics: Vec<DiagnosticsSample>,
    /// Every soil-resistance sample, with its time.
    pub soil_resistance: Vec<(f64, SoilResistance)>,
    /// Every mechanism sample.
    pub mechanism: Vec<MechanismSample>,
    /// Every probe sample.
    pub probes: Vec<ProbeSample>,
    /// Times of the particle frames.
    pub frames: Vec<f64>,
    /// Times of the checkpoints.
    pub checkpoints: Vec<f64>,
    /// The last checkpoint's state.
    pub last_state: Option<RunState>,
    /// Summaries by name.
    pub summaries: BTreeMap<String, BTreeMap<String, String>>,
}

impl Sink for MemorySink {
    fn diagnostics(&mut self, d: &DiagnosticsSample) -> Result<(), SinkError> {
        self.diagnostics.push(*d);
        Ok(())
    }
    fn soil_resistance(&mut self, time: f64, r: &SoilResistance) -> Result<(), SinkError> {
        self.soil_resistance.push((time, *r));
        Ok(())
    }
    fn mechanism(&mut self, s: &MechanismSample) -> Result<(), SinkError> {
        self.mechanism.push(*s);
        Ok(())
    }
    fn probe(&mut self, p: &ProbeSample) -> Result<(), SinkError> {
        self.probes.push(*p);
        Ok(())
    }
    fn particles(&mut self, time: f64, _p: &Particles) -> Result<(), SinkError> {
        self.frames.push(time);
        Ok(())
    }
    fn checkpoint(
        &mut self,
        sim: &Simulation,
        drive: Option<&DriveState>,
        rest: Option<&RestState>,
    ) -> Result<(), SinkError> {
        self.checkpoints.push(sim.time());
        self.last_state = Some(RunState {
            sim: sim.state(),
            drive: drive.cloned(),
            rest: rest.cloned(),
        });
        Ok(())
    }
    fn summary(&mut self, name: &str, entries: &BTreeMap<String, String>) -> Result<(), SinkError> {
        self.summaries.insert(name.to_string(), entries.clone());
        Ok(())
    }
}
