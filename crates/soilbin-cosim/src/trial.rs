//! The angle-of-repose trial (spec `soil-and-repose.md` §2–3): the funnel fill settles, the gate
//! drops, the heap forms on the plate, and the trial stops by the spec's rule — every particle slower
//! than a speed and the measured angle steady over a window — or at its longest time. A heap that
//! cannot be measured because the soil stayed in the funnel is reported as arched, not as an error:
//! the calibration uses it to bound its bracket.

use crate::error::SinkError;
use crate::repose::{measure, Repose, ReposeError, ReposeOptions, Sphere};
use crate::sink::{DiagnosticsSample, Sink};
use soilbin_dem::{DemError, Simulation};
use std::time::Instant;

/// The spec's stopping rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopRule {
    /// Every particle slower than this (m/s).
    pub speed: f64,
    /// The angle may change by less than this over the window (deg).
    pub angle_change_deg: f64,
    /// The window (s).
    pub window: f64,
    /// The rule is checked every this many seconds.
    pub check_every: f64,
}

/// One funnel trial's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FunnelTrial {
    /// The stopping rule.
    pub stop: StopRule,
    /// The rule is not checked before this time (s): the gate has opened and the heap is forming.
    pub gate_open: f64,
    /// Longest the trial may run (s).
    pub max_time: f64,
    /// Particle frames every this many seconds (the final one is always recorded).
    pub frame_every: f64,
    /// Diagnostics every this many seconds.
    pub series_every: f64,
    /// The angle measurement.
    pub measure: ReposeOptions,
    /// Height of the funnel outlet (m): soil still above it at the end has arched.
    pub outlet_z: f64,
}

/// Why a trial ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    /// Every particle slow and the angle steady (the spec's rule).
    AtRest,
    /// The longest time reached first.
    MaxTime,
}

/// A measured heap.
#[derive(Debug, Clone, PartialEq)]
pub struct Heap {
    /// The measurement.
    pub repose: Repose,
    /// How the trial ended.
    pub ending: Ending,
    /// Simulated time at the end (s).
    pub time: f64,
    /// Particle-steps computed.
    pub particle_steps: f64,
    /// Wall-clock seconds.
    pub wall_clock: f64,
}

/// Soil that stayed in the funnel: too cohesive for the outlet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Arching {
    /// Particles left above the outlet.
    pub held: usize,
    /// Particles in the trial.
    pub total: usize,
}

/// What a trial gave.
#[derive(Debug, Clone, PartialEq)]
pub enum FunnelOutcome {
    /// A heap, measured.
    Heap(Heap),
    /// The funnel arched.
    Arched(Arching),
}

/// A trial that could not be completed.
#[derive(Debug, thiserror::Error)]
pub enum TrialError {
    /// The engine failed (an instability: which particle, where).
    #[error(transparent)]
    Engine(#[from] DemError),
    /// A record could not be written.
    #[error(transparent)]
    Sink(#[from] SinkError),
    /// The soil left the funnel but the heap cannot be measured.
    #[error("the heap cannot be measured: {0}")]
    Unmeasurable(ReposeError),
}

/// The particles as the measurement takes them.
pub fn spheres(sim: &Simulation) -> Vec<Sphere> {
    let p = sim.particles();
    (0..p.len())
        .map(|i| Sphere {
            position: p.position[i],
            radius: p.radius[i],
            speed: p.velocity[i].length(),
        })
        .collect()
}

/// Runs the trial built in `sim` to rest or its longest time, recording diagnostics and frames to
/// `sink` and reporting the simulated time to `progress` with every diagnostics record.
pub fn run_funnel_trial<S: Sink>(
    sim: &mut Simulation,
    trial: &FunnelTrial,
    sink: &mut S,
    progress: &mut dyn FnMut(f64),
) -> Result<FunnelOutcome, TrialError> {
    let started = Instant::now();
    let dt = sim.dt();
    let every = |s: f64| ((s / dt).round() as u64).max(1);
    let stop = trial.stop;
    let (check, frame, series) = (
        every(stop.check_every),
        every(trial.frame_every),
        every(trial.series_every),
    );
    // (time, angle) at each check while at rest; None where the heap cannot be measured
    let mut history: Vec<(f64, Option<f64>)> = Vec::new();
    let mut ending = Ending::MaxTime;
    let mut particle_steps = 0.0;
    while sim.time() + 0.5 * dt < trial.max_time {
        sim.step()?;
        particle_steps += sim.particles().len() as f64;
        let k = sim.step_count();
        if k.is_multiple_of(series) {
            sink.diagnostics(&DiagnosticsSample::of(sim, started.elapsed().as_secs_f64()))?;
            progress(sim.time());
        }
        if k.is_multiple_of(frame) {
            sink.particles(sim.time(), sim.particles())?;
        }
        if k.is_multiple_of(check)
            && sim.time() > trial.gate_open
            && at_rest(sim, trial, &mut history)
        {
            ending = Ending::AtRest;
            break;
        }
    }
    sink.particles(sim.time(), sim.particles())?;
    match measure(&spheres(sim), &trial.measure) {
        Ok(repose) => Ok(FunnelOutcome::Heap(Heap {
            repose,
            ending,
            time: sim.time(),
            particle_steps,
            wall_clock: started.elapsed().as_secs_f64(),
        })),
        Err(e) => {
            let p = sim.particles();
            let held = p.position.iter().filter(|x| x.z > trial.outlet_z).count();
            if held * 20 > p.len() {
                Ok(FunnelOutcome::Arched(Arching {
                    held,
                    total: p.len(),
                }))
            } else {
                Err(TrialError::Unmeasurable(e))
            }
        }
    }
}

/// The stopping rule at one check: every particle slow, and the angle (or its absence: at rest and
/// unmeasurable, which the measurement at the end explains) the same as one window ago.
fn at_rest(sim: &Simulation, trial: &FunnelTrial, history: &mut Vec<(f64, Option<f64>)>) -> bool {
    let stop = trial.stop;
    let fastest = sim
        .particles()
        .velocity
        .iter()
        .map(|v| v.length_squared())
        .fold(0.0, f64::max)
        .sqrt();
    if fastest >= stop.speed {
        history.clear();
        return false;
    }
    let now = sim.time();
    let angle = measure(&spheres(sim), &trial.measure)
        .ok()
        .map(|r| r.mean_deg);
    history.push((now, angle));
    let back = history
        .iter()
        .find(|h| h.0 <= now - stop.window + 0.5 * stop.check_every);
    match back {
        Some(b) => match (angle, b.1) {
            (Some(a), Some(a0)) => (a - a0).abs() < stop.angle_change_deg,
            (None, _) => true,
            _ => false,
        },
        None => false,
    }
}
