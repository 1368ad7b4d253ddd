//! A scene file run into an MCAP log: the scene read, checked and built, restarted from the last
//! checkpoint of the log it names (`start_from`), run to its end with the records its `output` block
//! asks for, the log finished, and the soil-resistance and drive-torque plots drawn beside it.
//!
//! ```no_run
//! use soilbin_campaign::scene_run::{open_scene, RunOptions, SceneRun};
//! let setup = open_scene(std::path::Path::new("scenes/two-spheres-impact.ron"))?;
//! let run = SceneRun::new(setup, &RunOptions::default())?;
//! let outcome = run.run(&mut |p| eprintln!("t = {:.4} s of {} s", p.time, p.end))?;
//! assert!(outcome.stopped.is_none());
//! println!("{} messages in {}", outcome.messages, outcome.log.display());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::error::SetupError;
use crate::info::run_info;
use crate::plots::soil_resistance_plots;
use crate::sink::McapSink;
use soilbin_cosim::repose::ReposeOptions;
use soilbin_cosim::{
    DriveState, Progress, RestRule, RestState, Run, RunError, RunReport, RunState, StopFlag,
};
use soilbin_dem::Simulation;
use soilbin_log::checkpoint::Names;
use soilbin_log::{GeometryMesh, PlotError};
use soilbin_scene::schema::UntilDef;
use soilbin_scene::{Built, LoadedScene, Scene, SceneError, Seg};
use std::path::{Path, PathBuf};

/// A scene read, checked and built, restored from its `start_from` checkpoint.
pub struct SceneSetup {
    /// The scene as read.
    pub loaded: LoadedScene,
    /// What it builds: the engine, names, the mechanism.
    pub built: Built,
    /// Warnings to show (dropped degenerate triangles, a damaged checkpoint log read up to its damage).
    pub warnings: Vec<String>,
    /// The drive's state from the `start_from` checkpoint, applied to the drive when the run is
    /// made (`None`: the mechanism starts at its start angle when this run starts).
    pub drive_state: Option<DriveState>,
    /// The rest rule's checks from the `start_from` checkpoint, continued by the run.
    pub rest_state: Option<RestState>,
}

/// Reads, checks and builds a scene, and restores the last checkpoint of its `start_from` log.
pub fn open_scene(path: &Path) -> Result<SceneSetup, SceneError> {
    open_scene_with(path, &[])
}

/// [`open_scene`] with fields set by parameter path first (`seed`,
/// `interactions[soil,soil].surface_energy`, `geometries[blade].motion.translation_velocity.x`; the
/// grammar of `docs/scenes.md`). The log's metadata records them after the scene's text.
pub fn open_scene_with(path: &Path, overrides: &[(String, f64)]) -> Result<SceneSetup, SceneError> {
    let mut loaded = soilbin_scene::load(path)?;
    for (p, v) in overrides {
        soilbin_scene::paths::set(&mut loaded.scene, p, *v)
            .map_err(|e| SceneError::at(&loaded.path, &loaded.text, &[], e.to_string()))?;
        loaded.expanded.push_str(&format!("\n// set: {p} = {v}"));
    }
    let mut built = soilbin_scene::build(&loaded)?;
    let mut warnings = std::mem::take(&mut built.warnings);
    warnings.extend(soilbin_scene::include_warnings(&loaded));
    let mut drive_state = None;
    let mut rest_state = None;
    if let Some(from) = loaded.scene.start_from_log() {
        let (warning, drive, rest) = restore(&loaded, &from, &mut built.sim)?;
        // a restart of a trial with a rest rule continues its checks; a new scene's rule starts afresh
        if loaded.scene.time.until.is_some() {
            rest_state = rest;
        }
        warnings.extend(warning);
        match (&mut built.mechanism, drive) {
            // a mechanism without a state (a settled bed) starts at its start angle now
            (Some(m), None) => m.arm.start_time = built.sim.time(),
            (None, Some(d)) => warnings.push(format!(
                "start_from: the checkpoint holds {}; the scene has no mechanism, so it is not used",
                d.kind()
            )),
            (_, d) => drive_state = d,
        }
        soilbin_scene::check_probes(&loaded, &built.sim)?;
    }
    Ok(SceneSetup {
        loaded,
        built,
        warnings,
        drive_state,
        rest_state,
    })
}

/// The run's rest rule from the scene's `time.until`.
pub fn rest_rule(u: UntilDef) -> RestRule {
    let UntilDef::HeapAtRest {
        after,
        speed,
        angle_change_deg,
        window,
        check_every,
        plate_z,
        plate_radius,
        bin_diameters,
        min_bins,
        min_r2,
        sectors,
    } = u;
    RestRule {
        after,
        speed,
        angle_change_deg,
        window,
        check_every,
        measure: ReposeOptions {
            plate_z: Some(plate_z),
            plate: plate_radius.map(|r| (0.0, 0.0, r)),
            slow_speed: speed,
            bin_diameters,
            min_bins,
            min_r2,
            sectors,
            ..ReposeOptions::default()
        },
    }
}

/// The names a checkpoint of `scene` carries and a restart must match.
pub fn checkpoint_names(scene: &Scene) -> Names {
    let mut interactions: Vec<(String, String)> = scene
        .interactions
        .iter()
        .map(|i| {
            let (a, b) = (i.between.0.clone(), i.between.1.clone());
            if a <= b {
                (a, b)
            } else {
                (b, a)
            }
        })
        .collect();
    interactions.sort();
    Names {
        materials: scene.materials.keys().cloned().collect(),
        interactions,
        geometries: scene.geometries.iter().map(|g| g.name.clone()).collect(),
        factories: scene.factories.iter().map(|f| f.name.clone()).collect(),
    }
}

/// What a restore gives besides the engine's state: a warning, the drive's state, the rest rule's.
type Restored = (Option<String>, Option<DriveState>, Option<RestState>);

/// Continues `sim` from the last checkpoint in log `from` (relative to the scene's folder); returns
/// a warning when the log is damaged and an earlier checkpoint is used, the drive's state and the
/// rest rule's.
fn restore(ls: &LoadedScene, from: &str, sim: &mut Simulation) -> Result<Restored, SceneError> {
    let at =
        |msg: String| SceneError::at(&ls.path, &ls.text, &[Seg::Key("start_from".into())], msg);
    let path = ls.resolve(from);
    let read =
        soilbin_log::read_messages(&path, &["/checkpoint"]).map_err(|e| at(e.to_string()))?;
    let warning = read
        .damage
        .as_ref()
        .map(|d| format!("{}: {d}; using the last intact checkpoint", path.display()));
    let last = read.messages.last().ok_or_else(|| {
        at(format!(
            "the log {} holds no checkpoint (set output.checkpoint_every, or let the run finish)",
            path.display()
        ))
    })?;
    let names = checkpoint_names(&ls.scene);
    let RunState {
        sim: state,
        drive,
        rest,
    } = crate::checkpoints::decode_run_state(&last.data, Some(&names))
        .map_err(|e| at(format!("{}: {e}", path.display())))?;
    if state.time >= ls.scene.time.end {
        return Err(SceneError::at(
            &ls.path,
            &ls.text,
            &[Seg::Key("time".into()), Seg::Key("end".into())],
            format!(
                "expected an end time after the checkpoint's t = {} s, found {}",
                state.time, ls.scene.time.end
            ),
        ));
    }
    sim.restore(state).map_err(|e| at(e.to_string()))?;
    Ok((warning, drive, rest))
}

/// The scene's geometry as drawn in the log: the shape the file describes, placed as the wall is.
pub fn scene_meshes(scene: &Scene, sim: &Simulation) -> Vec<GeometryMesh> {
    sim.walls()
        .iter()
        .enumerate()
        .map(|(k, w)| GeometryMesh {
            name: w.name.clone(),
            triangles: match scene.geometries.get(k) {
                Some(g) => soilbin_scene::draw::triangles(&g.shape, w),
                None => w.shape.triangles().unwrap_or_default(),
            }
            .iter()
            .map(|t| t.map(|p| p.to_array()))
            .collect(),
        })
        .collect()
}

/// How to run a scene beyond what its file says.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// The log (default: the scene's `output.mcap`, relative to the scene's folder).
    pub out: Option<PathBuf>,
    /// End time (s), overriding the scene's `time.end`.
    pub end: Option<f64>,
}

/// A scene ready to run into its log.
pub struct SceneRun {
    run: Run<McapSink>,
    log: PathBuf,
}

/// What a scene run did.
#[derive(Debug)]
pub struct Outcome {
    /// The run's report.
    pub report: RunReport,
    /// The log.
    pub log: PathBuf,
    /// Messages in the log.
    pub messages: u64,
    /// Size of the log (bytes).
    pub log_bytes: u64,
    /// Wall-clock seconds spent writing the log.
    pub writing_s: f64,
    /// Plots drawn beside the log (soil resistance and drive torque, when a mechanism ran).
    pub plots: Result<Vec<PathBuf>, PlotError>,
    /// Why the run stopped before its end (a signal, an instability); the log is valid up to there.
    pub stopped: Option<RunError>,
}

/// The pool a run executes on: `threads` workers (default one a core). Install the run on it
/// (`pool.install(|| …)`) so that the loop itself runs on a worker: the engine's parallel sections
/// then split work with the pool's own deque instead of being handed over from a thread outside it,
/// which costs a small scene more in system calls than its physics (docs/performance.md).
pub fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool, SetupError> {
    if threads == Some(0) {
        return Err(SetupError::Threads(
            "expected a positive number of threads, found 0".into(),
        ));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| SetupError::Threads(e.to_string()))
}

impl Outcome {
    /// One line of what the run did: time, steps, particles, kinetic energy, wall clock, rate, log.
    pub fn summary(&self) -> String {
        let r = &self.report;
        format!(
            "t = {:.6} s, {} steps, {} particles, kinetic energy {:.4e} J; {:.1} s wall, {:.3e} particle-steps/s; log {} ({} messages, {:.2} MB, {:.2} s writing)",
            r.time,
            r.steps,
            r.particles,
            r.kinetic_energy,
            r.wall_clock,
            r.rate(),
            self.log.display(),
            self.messages,
            self.log_bytes as f64 / 1e6,
            self.writing_s
        )
    }

    /// The soil resistance's extremes and the carrier angles of each, when an arm was in the soil.
    pub fn peaks_line(&self) -> Option<String> {
        self.report.peaks.as_ref().map(|p| format!(
            "soil resistance: Fx {:.3} N at {:.1}° … {:.3} N at {:.1}°; Fy {:.3} N at {:.1}° … {:.3} N at {:.1}°; torque about the planet axis {:.4} N·m at {:.1}° … {:.4} N·m at {:.1}°",
            p.fx.min, p.fx.min_at_deg, p.fx.max, p.fx.max_at_deg,
            p.fy.min, p.fy.min_at_deg, p.fy.max, p.fy.max_at_deg,
            p.torque.min, p.torque.min_at_deg, p.torque.max, p.torque.max_at_deg
        ))
    }
}

impl SceneRun {
    /// Prepares the run: the end time, the log with its metadata, what drives the arm.
    pub fn new(setup: SceneSetup, options: &RunOptions) -> Result<SceneRun, SetupError> {
        let SceneSetup {
            loaded,
            built,
            drive_state,
            rest_state,
            ..
        } = setup;
        let mut scene = loaded.scene.clone();
        if let Some(e) = options.end {
            if !(e.is_finite() && e > built.sim.time()) {
                return Err(SetupError::End {
                    start: built.sim.time(),
                    end: e,
                });
            }
            scene.time.end = e;
        }
        let log = options
            .out
            .clone()
            .unwrap_or_else(|| loaded.resolve(&scene.output.mcap));
        let mut drive = match &built.mechanism {
            Some(m) => m.drive().map_err(SetupError::Multibody)?,
            None => Box::new(soilbin_cosim::NoArm),
        };
        if let Some(d) = &drive_state {
            drive.restore(d).map_err(SetupError::Restore)?;
        }
        let info = run_info(&scene, &loaded.expanded, &loaded.path);
        let meshes = scene_meshes(&scene, &built.sim);
        let sink = McapSink::create(&log, &info, checkpoint_names(&scene), meshes)?;
        let o = &scene.output;
        let plan = soilbin_cosim::OutputPlan {
            end: scene.time.end,
            series_every: o.probe_every,
            frame_every: o.frame_every,
            checkpoint_every: o.checkpoint_every,
            probes: o.probes.clone(),
            rest: scene.time.until.map(rest_rule),
        };
        let mut run = Run::new(built.sim, drive, sink, plan);
        if let Some(r) = rest_state {
            run.restore_rest(r);
        }
        Ok(SceneRun { run, log })
    }

    /// The flag that stops the run cleanly (for a signal handler).
    pub fn stop_flag(&self) -> StopFlag {
        self.run.stop_flag()
    }

    /// Stops the run by `flag`, shared with others (a campaign's running trials).
    pub fn share_stop_flag(&mut self, flag: &StopFlag) {
        self.run.share_stop_flag(flag);
    }

    /// The log being written.
    pub fn log(&self) -> &Path {
        &self.log
    }

    /// The engine as built.
    pub fn sim(&self) -> &Simulation {
        self.run.sim()
    }

    /// Runs to the end (or the stop flag), finishes the log and draws the plots. An error means the
    /// log could not be written; a run that stopped early comes back with `stopped` set.
    pub fn run(
        mut self,
        progress: &mut dyn FnMut(&Progress),
    ) -> Result<Outcome, soilbin_cosim::SinkError> {
        let result = self.run.run_to_end(progress);
        let (finished, closing) = self.run.finish();
        let messages = finished.sink.message_count();
        let t0 = std::time::Instant::now();
        // a log cut short by an error is still closed: it stays readable up to there
        let closed = finished.sink.finish();
        let stopped = match result {
            Ok(()) => None,
            Err(RunError::Sink(e)) => return Err(e),
            Err(e) => Some(e),
        };
        closing?;
        closed.map_err(soilbin_cosim::SinkError::new)?;
        let writing_s = finished.report.sink_time + t0.elapsed().as_secs_f64();
        let log_bytes = std::fs::metadata(&self.log).map(|m| m.len()).unwrap_or(0);
        let plots = if finished.report.mechanism.len() > 1 {
            soil_resistance_plots(
                &self.log,
                &finished.report.mechanism,
                finished.report.two_way,
            )
        } else {
            Ok(vec![])
        };
        Ok(Outcome {
            report: finished.report,
            log: self.log,
            messages,
            log_bytes,
            writing_s,
            plots,
            stopped,
        })
    }
}
