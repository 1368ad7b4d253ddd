//! A run as a library object: the engine, what drives the arm, what is recorded when, where the
//! records go, and a stop flag. The CLI and the Python package build one, step it and show
//! progress; neither holds a loop of its own.
//!
//! One step of [`Run::step`], as data flows:
//! 1. the drive puts the arm where it is at t + Δt (kinematics, or rapier under the particles' wrench);
//! 2. the engine steps (neighbours, pair and wall forces, gather, integrate);
//! 3. when due, the series (diagnostics, wall wrenches, soil resistance and mechanism, probes), the
//!    particle frame with the wall poses, and a checkpoint go to the sink.
//!
//! Recording reads the state and never changes it: a run records the same bits whatever its sink.

use crate::drive::ArmDrive;
use crate::error::{RunError, SinkError};
use crate::rest::{RestRule, RestState};
use crate::sink::{DiagnosticsSample, ProbeSample, Sink};
use soilbin_dem::{DemError, Simulation, StageTimes};
use soilbin_mech::MechanismSample;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What a run records, and until when it runs.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct OutputPlan {
    /// End time (s).
    pub end: f64,
    /// Series (diagnostics, wrenches, mechanism, probes) every this many seconds; `None` every step.
    pub series_every: Option<f64>,
    /// Particle frames (and wall poses) every this many seconds.
    pub frame_every: f64,
    /// Checkpoints every this many seconds (the final state always gets one); `None` only the final.
    pub checkpoint_every: Option<f64>,
    /// Stable ids of the particles to probe.
    pub probes: Vec<u32>,
    /// End earlier, when the heap has come to rest by this rule (an angle-of-repose trial).
    pub rest: Option<RestRule>,
}

/// A flag that stops a run cleanly between two steps (set it from a signal handler).
#[derive(Debug, Clone, Default)]
pub struct StopFlag(Arc<AtomicBool>);

impl StopFlag {
    /// Asks the run to stop after the step under way.
    pub fn raise(&self) {
        self.0.store(true, Ordering::SeqCst);
    }
    /// True once raised.
    pub fn is_raised(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
}

/// Where a run stands, for a progress bar.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Steps taken since the run started.
    pub steps: u64,
    /// Steps the run will take in all.
    pub total_steps: u64,
    /// Simulated time (s).
    pub time: f64,
    /// End time (s).
    pub end: f64,
    /// Particle-steps per wall-clock second so far.
    pub rate: f64,
}

/// Smallest and largest value of one soil-resistance component and the carrier angles where they
/// occurred.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extremes {
    /// Smallest value.
    pub min: f64,
    /// Carrier angle of the smallest (deg).
    pub min_at_deg: f64,
    /// Largest value.
    pub max: f64,
    /// Carrier angle of the largest (deg).
    pub max_at_deg: f64,
}

impl Default for Extremes {
    fn default() -> Self {
        Extremes {
            min: f64::INFINITY,
            min_at_deg: 0.0,
            max: f64::NEG_INFINITY,
            max_at_deg: 0.0,
        }
    }
}

impl Extremes {
    fn take(&mut self, v: f64, at_deg: f64) {
        if v < self.min {
            (self.min, self.min_at_deg) = (v, at_deg);
        }
        if v > self.max {
            (self.max, self.max_at_deg) = (v, at_deg);
        }
    }
}

/// The soil resistance's extremes over a run: Fx, Fy (mechanism axes) and the moment about the
/// planet axis.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ResistancePeaks {
    /// Force along the mechanism's x (N).
    pub fx: Extremes,
    /// Force along the mechanism's y, up (N).
    pub fy: Extremes,
    /// Moment about the planet axis (N·m).
    pub torque: Extremes,
}

impl ResistancePeaks {
    /// As text entries for a log's metadata (`fx_n_min`, `fx_n_min_at_deg`, …).
    pub fn entries(&self) -> BTreeMap<String, String> {
        let mut map = BTreeMap::new();
        for (name, e) in [
            ("fx_n", self.fx),
            ("fy_n", self.fy),
            ("torque_nm", self.torque),
        ] {
            map.insert(format!("{name}_min"), format!("{}", e.min));
            map.insert(format!("{name}_min_at_deg"), format!("{}", e.min_at_deg));
            map.insert(format!("{name}_max"), format!("{}", e.max));
            map.insert(format!("{name}_max_at_deg"), format!("{}", e.max_at_deg));
        }
        map
    }
}

/// What a finished run reports.
#[derive(Debug, Clone, Default)]
pub struct RunReport {
    /// Simulated time reached (s).
    pub time: f64,
    /// Steps taken in all (a restart counts its predecessor's).
    pub steps: u64,
    /// Particles at the end.
    pub particles: usize,
    /// Kinetic energy at the end (J).
    pub kinetic_energy: f64,
    /// Wall-clock seconds of the run.
    pub wall_clock: f64,
    /// Particle-steps computed.
    pub particle_steps: f64,
    /// Wall-clock seconds spent handing records to the sink.
    pub sink_time: f64,
    /// The soil resistance's extremes, when a mechanism ran and touched soil.
    pub peaks: Option<ResistancePeaks>,
    /// Every mechanism sample recorded (for the soil-resistance and drive-torque plots).
    pub mechanism: Vec<MechanismSample>,
    /// True when the arm rode the multibody.
    pub two_way: bool,
    /// True when the run ended by its rest rule before its end time.
    pub at_rest: bool,
    /// Where the engine's time went during the run.
    pub engine: EngineTime,
}

/// The engine's stage timers and neighbour rebuilds over one run (from its first record to its
/// last): what `soilbin run` prints beside the rate, so a slow run shows where its time went.
#[derive(Debug, Clone, Copy, Default)]
pub struct EngineTime {
    /// Wall-clock time in each stage of the step.
    pub stages: StageTimes,
    /// Full neighbour rebuilds (re-sort, pair and wall lists).
    pub rebuilds: u64,
    /// Rebuilds of the particle–wall list alone (a tool moved, the particles did not).
    pub wall_rebuilds: u64,
}

impl RunReport {
    /// One line of where the wall clock went: each engine stage's share, the rest (the drive, the
    /// multibody, the records) and the rebuild counts.
    pub fn engine_line(&self) -> String {
        let e = &self.engine;
        let total = self.wall_clock.max(1e-9);
        let share = |d: Duration| 100.0 * d.as_secs_f64() / total;
        let st = &e.stages;
        let other = 100.0 - share(st.total());
        format!(
            "wall clock: pair forces {:.0} %, walls {:.0} %, gather and kick {:.0} %, kick and drift {:.0} %, neighbour rebuilds {:.0} % ({} full {:.2} s, {} of the tool lists alone {:.2} s, the checks {:.2} s), the rest {:.0} % (drive, multibody, records {:.1} s)",
            share(st.pair_forces),
            share(st.wall_forces),
            share(st.gather_kick),
            share(st.kick_drift),
            share(st.rebuild + st.wall_rebuild + st.rebuild_check),
            e.rebuilds,
            st.rebuild.as_secs_f64(),
            e.wall_rebuilds,
            st.wall_rebuild.as_secs_f64(),
            st.rebuild_check.as_secs_f64(),
            other,
            self.sink_time
        )
    }

    /// Particle-steps per wall-clock second.
    pub fn rate(&self) -> f64 {
        self.particle_steps / self.wall_clock.max(1e-9)
    }
}

/// A run that has ended, successfully or not: its report, its sink (for the caller to close) and its
/// engine.
pub struct Finished<S> {
    /// What the run did.
    pub report: RunReport,
    /// The sink, to be closed by its owner.
    pub sink: S,
    /// The engine in its final state.
    pub sim: Simulation,
}

/// When records of one kind fall due: at the multiples k × `every` of simulated time (the first step
/// at or past each), so a run restarted from a checkpoint records at the same steps as the run it
/// continues; every step without an interval.
#[derive(Debug, Clone, Copy)]
struct Schedule {
    every: Option<f64>,
    next: f64,
}

impl Schedule {
    /// The schedule of a run starting at `t0`; `eps` absorbs rounding of the step times.
    fn new(every: Option<f64>, t0: f64, eps: f64) -> Self {
        let mut s = Schedule { every, next: t0 };
        s.passed(t0, eps);
        s
    }
    /// True when a record is due at time `t`.
    fn due(&self, t: f64, eps: f64) -> bool {
        t + eps >= self.next
    }
    /// After a record at `t`: the next multiple past it.
    fn passed(&mut self, t: f64, eps: f64) {
        self.next = match self.every {
            Some(e) if e.is_finite() => (((t + eps) / e).floor() + 1.0) * e,
            Some(_) => f64::INFINITY,
            None => f64::NEG_INFINITY,
        };
    }
}

/// When the next record of each kind is due.
#[derive(Debug, Clone, Copy)]
struct Due {
    series: Schedule,
    frame: Schedule,
    checkpoint: Schedule,
    rest: Schedule,
    /// The steps the last series and frame were recorded at, so `finish` does not repeat them.
    series_step: Option<u64>,
    frame_step: Option<u64>,
}

/// A run: build it with [`Run::new`], step it with [`Run::step`] or [`Run::run_to_end`], close it with
/// [`Run::finish`].
pub struct Run<S: Sink> {
    sim: Simulation,
    drive: Box<dyn ArmDrive>,
    sink: S,
    plan: OutputPlan,
    stop: StopFlag,
    due: Due,
    started: Instant,
    begun: bool,
    /// Set when the state can no longer be trusted (an instability, a failed drive or sink).
    broken: bool,
    /// Set when the sink refused a record: nothing more is sent to it.
    sink_failed: bool,
    total_steps: u64,
    particle_steps: f64,
    /// The rebuild counters when the run began (full, tool lists alone).
    rebuilds_at_start: (u64, u64),
    sink_time: Duration,
    peaks: ResistancePeaks,
    touched: bool,
    mechanism: Vec<MechanismSample>,
    rest: RestState,
}

impl<S: Sink> Run<S> {
    /// A run of `sim` to `plan.end`, its arm moved by `drive`, its records sent to `sink`.
    pub fn new(sim: Simulation, drive: Box<dyn ArmDrive>, sink: S, plan: OutputPlan) -> Self {
        let t0 = sim.time();
        let total_steps = ((plan.end - t0) / sim.dt()).ceil().max(0.0) as u64;
        let eps = 1e-9 * sim.dt();
        let due = Due {
            series: Schedule::new(plan.series_every, t0, eps),
            frame: Schedule::new(Some(plan.frame_every), t0, eps),
            checkpoint: Schedule::new(
                Some(plan.checkpoint_every.unwrap_or(f64::INFINITY)),
                t0,
                eps,
            ),
            rest: Schedule::new(
                Some(plan.rest.map_or(f64::INFINITY, |r| r.check_every)),
                t0,
                eps,
            ),
            series_step: None,
            frame_step: None,
        };
        Run {
            sim,
            drive,
            sink,
            plan,
            stop: StopFlag::default(),
            due,
            started: Instant::now(),
            begun: false,
            broken: false,
            sink_failed: false,
            total_steps,
            particle_steps: 0.0,
            rebuilds_at_start: (0, 0),
            sink_time: Duration::ZERO,
            peaks: ResistancePeaks::default(),
            touched: false,
            mechanism: Vec::new(),
            rest: RestState::default(),
        }
    }

    /// Continues the rest rule from a checkpoint's state (its checks before the restart).
    pub fn restore_rest(&mut self, state: RestState) {
        self.rest = state;
    }

    /// The rest rule's state.
    pub fn rest_state(&self) -> &RestState {
        &self.rest
    }

    /// The flag that stops this run between two steps.
    pub fn stop_flag(&self) -> StopFlag {
        self.stop.clone()
    }

    /// Stops this run by `flag` instead of its own: one signal then stops every run that shares it
    /// (a campaign's trials).
    pub fn share_stop_flag(&mut self, flag: &StopFlag) {
        self.stop = flag.clone();
    }

    /// The engine.
    pub fn sim(&self) -> &Simulation {
        &self.sim
    }

    /// The sink.
    pub fn sink(&self) -> &S {
        &self.sink
    }

    /// True once the end time is reached, or the rest rule is met.
    pub fn is_done(&self) -> bool {
        self.rest.at_rest || self.sim.time() + 0.5 * self.sim.dt() >= self.plan.end
    }

    /// Where the run stands.
    pub fn progress(&self) -> Progress {
        Progress {
            steps: self.sim.step_count(),
            total_steps: self.total_steps,
            time: self.sim.time(),
            end: self.plan.end,
            rate: self.particle_steps / self.started.elapsed().as_secs_f64().max(1e-9),
        }
    }

    /// Times a call into the sink.
    fn timed<T>(&mut self, f: impl FnOnce(&mut Self) -> T) -> T {
        let t0 = Instant::now();
        let r = f(self);
        self.sink_time += t0.elapsed();
        r
    }

    /// The first records (walls, series, frame), once; [`Run::step`] calls it when needed.
    pub fn begin(&mut self) -> Result<(), RunError> {
        if self.begun {
            return Ok(());
        }
        self.begun = true;
        self.started = Instant::now();
        self.sim.reset_stage_times();
        let nb = self.sim.neighbours();
        self.rebuilds_at_start = (nb.rebuilds, nb.wall_rebuilds);
        let r = self.timed(|r| {
            r.sink.start(&r.sim)?;
            r.record_series()?;
            r.record_frame()
        });
        self.fail_on(r)?;
        self.due.series_step = Some(self.sim.step_count());
        self.due.frame_step = self.due.series_step;
        Ok(())
    }

    /// Marks the state broken when `r` is an error.
    fn fail_on<T>(&mut self, r: Result<T, SinkError>) -> Result<T, RunError> {
        r.map_err(|e| {
            self.broken = true;
            self.sink_failed = true;
            RunError::Sink(e)
        })
    }

    /// One DEM step with its drive and the records that fall due.
    pub fn step(&mut self) -> Result<(), RunError> {
        self.begin()?;
        if self.stop.is_raised() {
            return Err(RunError::Stopped {
                time: self.sim.time(),
                step: self.sim.step_count(),
            });
        }
        let dt = self.sim.dt();
        self.particle_steps += self.sim.particles().len() as f64;
        if let Err(e) = self.drive.before_step(&mut self.sim) {
            self.broken = true;
            return Err(e.into());
        }
        if let Err(e) = self.sim.step() {
            self.broken = true;
            // the state at the failure, for the diagnosis
            let r = self.timed(|r| r.record_series());
            self.fail_on(r)?;
            return Err(match e {
                DemError::Unstable(_) => RunError::Unstable(e),
                _ => RunError::Engine(e),
            });
        }
        let t = self.sim.time();
        let eps = 1e-9 * dt;
        if self.due.series.due(t, eps) {
            let r = self.timed(|r| r.record_series());
            self.fail_on(r)?;
            self.due.series.passed(t, eps);
            self.due.series_step = Some(self.sim.step_count());
        }
        if self.due.frame.due(t, eps) {
            let r = self.timed(|r| r.record_frame());
            self.fail_on(r)?;
            self.due.frame.passed(t, eps);
            self.due.frame_step = Some(self.sim.step_count());
        }
        if let Some(rule) = &self.plan.rest {
            if self.due.rest.due(t, eps) {
                if t > rule.after {
                    self.rest.check(rule, &self.sim);
                }
                self.due.rest.passed(t, eps);
            }
        }
        // the last step's checkpoint is the final one, written by `finish`
        if self.due.checkpoint.due(t, eps) && !self.is_done() {
            let r = self.timed(|r| r.write_checkpoint());
            self.fail_on(r)?;
            self.due.checkpoint.passed(t, eps);
        }
        Ok(())
    }

    /// Steps to the end (or the stop flag), calling `progress` every 64 steps.
    pub fn run_to_end(&mut self, progress: &mut dyn FnMut(&Progress)) -> Result<(), RunError> {
        self.begin()?;
        while !self.is_done() {
            self.step()?;
            if self.sim.step_count().is_multiple_of(64) {
                progress(&self.progress());
            }
        }
        Ok(())
    }

    /// Closes the run: the final series, frame (each unless the last step recorded it) and checkpoint
    /// unless the state is broken, and the
    /// soil-resistance peaks as a summary. The sink comes back for its owner to close, with the
    /// result of these last records.
    pub fn finish(mut self) -> (Finished<S>, Result<(), SinkError>) {
        let mut result = Ok(());
        if !self.broken && self.begun {
            let now = Some(self.sim.step_count());
            let (series, frame) = (self.due.series_step != now, self.due.frame_step != now);
            result = self.timed(|r| {
                if series {
                    r.record_series()?;
                }
                if frame {
                    r.record_frame()?;
                }
                r.write_checkpoint()
            });
        }
        if result.is_ok() && !self.sink_failed && self.touched {
            let entries = self.peaks.entries();
            result = self.timed(|r| r.sink.summary("soil_resistance", &entries));
        }
        if result.is_ok() && !self.sink_failed && self.begun && self.plan.rest.is_some() {
            let mut entries = BTreeMap::new();
            entries.insert("at_rest".to_string(), self.rest.at_rest.to_string());
            entries.insert("time_s".to_string(), self.sim.time().to_string());
            result = self.timed(|r| r.sink.summary("rest", &entries));
        }
        let d = self.sim.diagnostics();
        let report = RunReport {
            time: self.sim.time(),
            steps: self.sim.step_count(),
            particles: self.sim.particles().len(),
            kinetic_energy: d.kinetic(),
            wall_clock: self.started.elapsed().as_secs_f64(),
            particle_steps: self.particle_steps,
            sink_time: self.sink_time.as_secs_f64(),
            peaks: self.touched.then_some(self.peaks),
            mechanism: std::mem::take(&mut self.mechanism),
            two_way: self.drive.is_two_way(),
            at_rest: self.rest.at_rest,
            engine: EngineTime {
                stages: self.sim.stage_times(),
                rebuilds: self.sim.neighbours().rebuilds - self.rebuilds_at_start.0,
                wall_rebuilds: self.sim.neighbours().wall_rebuilds - self.rebuilds_at_start.1,
            },
        };
        let finished = Finished {
            report,
            sink: self.sink,
            sim: self.sim,
        };
        (finished, result)
    }

    /// The series: diagnostics, every wall's wrench, the mechanism, the probes.
    fn record_series(&mut self) -> Result<(), SinkError> {
        let sim = &self.sim;
        let t = sim.time();
        let wall_clock = self.started.elapsed().as_secs_f64();
        self.sink
            .diagnostics(&DiagnosticsSample::of(sim, wall_clock))?;
        for (k, wall) in sim.walls().iter().enumerate() {
            let w = sim.wall_wrench(soilbin_dem::WallId(k as u16));
            self.sink.wall_wrench(t, wall, &w)?;
        }
        if let Some((r, s)) = self.drive.sample(sim) {
            self.sink.soil_resistance(t, &r)?;
            self.peaks.fx.take(r.force[0], r.carrier_angle_deg);
            self.peaks.fy.take(r.force[1], r.carrier_angle_deg);
            self.peaks
                .torque
                .take(r.torque_about_b, r.carrier_angle_deg);
            self.touched = true;
            self.sink.mechanism(&s)?;
            self.mechanism.push(s);
        }
        let p = sim.particles();
        for &id in &self.plan.probes {
            if let Some(i) = sim.index_of(id) {
                self.sink.probe(&ProbeSample {
                    time: t,
                    id,
                    position: p.position[i],
                    velocity: p.velocity[i],
                    angular_velocity: p.angular_velocity[i],
                    force: p.force[i],
                    torque: p.torque[i],
                })?;
            }
        }
        Ok(())
    }

    /// A checkpoint: the engine's state and the drive's (a drive that cannot save its state fails
    /// the checkpoint as a sink would).
    fn write_checkpoint(&mut self) -> Result<(), SinkError> {
        let drive = self.drive.save().map_err(SinkError::new)?;
        let rest = self.plan.rest.is_some().then_some(&self.rest);
        self.sink.checkpoint(&self.sim, drive.as_ref(), rest)
    }

    /// The particle frame and every wall's pose.
    fn record_frame(&mut self) -> Result<(), SinkError> {
        let t = self.sim.time();
        self.sink.particles(t, self.sim.particles())?;
        for wall in self.sim.walls() {
            self.sink.wall_pose(t, wall)?;
        }
        Ok(())
    }
}
