//! The `soilbin` command line: parse arguments, load a scene, drive a run with a progress bar, map
//! errors to exit codes (0 done, 1 the run failed or was stopped, 2 bad input).

mod calibrate_cmd;
mod checkpoint;
mod compare_cmd;
mod mechanism_cmd;

use clap::{Parser, Subcommand};
use glam::DVec3;
use indicatif::{ProgressBar, ProgressStyle};
use soilbin_cosim::coupling::{Coupling, TwoWayArm};
use soilbin_dem::{DemError, Simulation};
use soilbin_log::{
    DiagnosticsRecord, GeometryMesh, LogWriter, ParticleFrame, Placement, ProbeRecord, RunInfo,
    WrenchRecord,
};
use soilbin_mech::MultibodyMechanism;
use soilbin_scene::{Built, LoadedScene, SceneError, Seg};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "soilbin",
    version,
    about = "DEM soil simulator for soil-engaging mechanisms"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene and write its MCAP log.
    Run {
        /// The scene file (RON).
        scene: PathBuf,
        /// The log to write (default: the scene's output.mcap, relative to the scene's folder).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: all cores). Results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
        /// No progress bar, only the final lines (for scripts).
        #[arg(long)]
        quiet: bool,
        /// End time (s), overriding the scene's time.end (e.g. a whole carrier revolution).
        #[arg(long)]
        end: Option<f64>,
    },
    /// Check a scene and print what it derives (time step, particles, memory).
    Check {
        /// The scene file (RON).
        scene: PathBuf,
    },
    /// Run the transplanting mechanism alone over one carrier revolution: kinematics and kineto-static
    /// loads (bearings, meshes, driving torque, support reaction), logged and plotted.
    Mechanism {
        /// A scene with a mechanism block, or a file holding only Mechanism(...).
        file: PathBuf,
        /// Carrier speed (r/min); default the file's speed_rpm.
        #[arg(long)]
        rpm: Option<f64>,
        /// Soil load: `none` (default), `synthetic` (the paper's size over 216–339°), or a CSV with
        /// columns carrier_angle_deg, fx_n, fy_n, torque_nm.
        #[arg(long, default_value = "none")]
        soil_load: String,
        /// The log (default out/<file stem>-mechanism.mcap).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Folder for the plots (default out/<file stem>-mechanism/).
        #[arg(long)]
        plots: Option<PathBuf>,
        /// Time step of the rapier multibody (s).
        #[arg(long, default_value_t = 1e-4)]
        dt: f64,
    },
    /// Compare bench measurements (CSV: carrier_angle_deg or time_s, torque_nm, reaction_n) with the
    /// theory in a log's /mechanism/state: mean, variance and peak of each, and both curves on a plot.
    Compare {
        /// The measured CSV.
        measured: PathBuf,
        /// The log with /mechanism/state.
        log: PathBuf,
        /// The plot (png or svg); default out/compare.png.
        #[arg(long, default_value = "out/compare.png")]
        plot: PathBuf,
    },
    /// Calibrate the soil's surface energy against the lab's angle of repose: funnel trials at each
    /// level and seed in parallel, fit, bracket, inversion, verification (spec soil-and-repose §3).
    Calibrate {
        /// The campaign file (e.g. calibration/sweet-potato-soil.ron).
        campaign: PathBuf,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Measure the angle of repose of the heap in a log's particle frame (spec soil-and-repose §2).
    Repose {
        /// The MCAP log.
        log: PathBuf,
        /// Simulated time of the frame (s); default the last frame.
        #[arg(long)]
        time: Option<f64>,
        /// Plate height (m); default the lowest sphere bottom.
        #[arg(long)]
        plate_z: Option<f64>,
        /// Plate radius about the heap axis (m); default unbounded.
        #[arg(long)]
        plate_radius: Option<f64>,
        /// Print one JSON object (mean_deg, sd_deg, views) for scripts.
        #[arg(long)]
        json: bool,
    },
    /// Summarise a log (scene, simulated span, topics and counts, final diagnostics), export a JSON
    /// topic to CSV, or the particle frames to VTK for ParaView.
    Replay {
        /// The MCAP log.
        log: PathBuf,
        /// A JSON topic to export (with --csv).
        #[arg(long)]
        topic: Option<String>,
        /// Write the topic as CSV here.
        #[arg(long, requires = "topic")]
        csv: Option<PathBuf>,
        /// Write the particle frames as .vtp files plus a .pvd series into this folder.
        #[arg(long)]
        vtk: Option<PathBuf>,
        /// Plot the topic into this .png or .svg (with --x and --y).
        #[arg(long, requires_all = ["topic", "x", "y"])]
        plot: Option<PathBuf>,
        /// The x field of the plot (e.g. time_s).
        #[arg(long)]
        x: Option<String>,
        /// The y fields of the plot, comma-separated (e.g. force_n_x,force_n_z).
        #[arg(long)]
        y: Option<String>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Run {
            scene,
            out,
            threads,
            quiet,
            end,
        } => run(&scene, out, threads, quiet, end),
        Command::Check { scene } => check(&scene),
        Command::Compare {
            measured,
            log,
            plot,
        } => {
            if let Some(dir) = plot.parent().filter(|d| !d.as_os_str().is_empty()) {
                let _ = std::fs::create_dir_all(dir);
            }
            match compare_cmd::run(&measured, &log, &plot) {
                Ok(text) => {
                    print!("{text}");
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(2)
                }
            }
        }
        Command::Calibrate { campaign, quiet } => calibrate(&campaign, quiet),
        Command::Repose {
            log,
            time,
            plate_z,
            plate_radius,
            json,
        } => repose(&log, time, plate_z, plate_radius, json),
        Command::Mechanism {
            file,
            rpm,
            soil_load,
            out,
            plots,
            dt,
        } => mechanism(&file, rpm, &soil_load, out, plots, dt),
        Command::Replay {
            log,
            topic,
            csv,
            vtk,
            plot,
            x,
            y,
        } => replay(
            &log,
            topic,
            csv,
            vtk,
            plot.map(|p| (p, x.unwrap_or_default(), y.unwrap_or_default())),
        ),
    }
}

fn load(scene: &Path) -> Result<(LoadedScene, Built), ExitCode> {
    let ls = soilbin_scene::load(scene).map_err(|e| {
        eprintln!("{e}");
        ExitCode::from(2)
    })?;
    let mut built = soilbin_scene::build(&ls).map_err(|e| {
        eprintln!("{e}");
        ExitCode::from(2)
    })?;
    for w in &built.warnings {
        eprintln!("warning: {w}");
    }
    if let Some(from) = &ls.scene.start_from {
        restore(&ls, from, &mut built.sim).map_err(|e| {
            eprintln!("{e}");
            ExitCode::from(2)
        })?;
        // a mechanism starts at its start angle when this run starts
        if let Some(m) = &mut built.mechanism {
            m.arm.start_time = built.sim.time();
        }
    }
    Ok((ls, built))
}

/// Continues from the last checkpoint in log `from` (relative to the scene's folder).
fn restore(ls: &LoadedScene, from: &str, sim: &mut Simulation) -> Result<(), SceneError> {
    let at =
        |msg: String| SceneError::at(&ls.path, &ls.text, &[Seg::Key("start_from".into())], msg);
    let path = ls.resolve(from);
    let read =
        soilbin_log::read_messages(&path, &["/checkpoint"]).map_err(|e| at(e.to_string()))?;
    if let Some(d) = &read.damage {
        eprintln!(
            "warning: {}: {d}; using the last intact checkpoint",
            path.display()
        );
    }
    let last = read.messages.last().ok_or_else(|| {
        at(format!(
            "the log {} holds no checkpoint (set output.checkpoint_every, or let the run finish)",
            path.display()
        ))
    })?;
    let state = checkpoint::decode(&last.data, &ls.scene)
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
    sim.restore(state).map_err(|e| at(e.to_string()))
}

fn mechanism(
    file: &Path,
    rpm: Option<f64>,
    soil: &str,
    out: Option<PathBuf>,
    plots: Option<PathBuf>,
    dt: f64,
) -> ExitCode {
    if !(dt > 0.0 && dt <= 1e-2) {
        eprintln!("error: --dt must be a time step in (0, 0.01] s, found {dt}");
        return ExitCode::from(2);
    }
    let lm = match soilbin_scene::load_mechanism(file) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let model = match soilbin_scene::mechanism_model(&lm) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let rpm = rpm.unwrap_or(model.speed_rpm);
    if !(rpm.is_finite() && rpm != 0.0) {
        eprintln!("error: --rpm must be a non-zero number, found {rpm}");
        return ExitCode::from(2);
    }
    let source = match soil {
        "none" => mechanism_cmd::SoilSource::None,
        "synthetic" => mechanism_cmd::SoilSource::Synthetic,
        csv => match mechanism_cmd::read_soil_csv(Path::new(csv)) {
            Ok(rows) => mechanism_cmd::SoilSource::Table(rows),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        },
    };
    let stem = file
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "mechanism".into());
    let log = out.unwrap_or_else(|| PathBuf::from(format!("out/{stem}-mechanism.mcap")));
    let plots = plots.unwrap_or_else(|| PathBuf::from(format!("out/{stem}-mechanism")));
    let info = RunInfo {
        version: env!("CARGO_PKG_VERSION").into(),
        git_commit: option_env!("SOILBIN_GIT_COMMIT").map(str::to_string),
        threads: 1,
        seed: 0,
        started_utc: utc_now(),
        scene_name: stem.clone(),
        scene_ron: lm.text.clone(),
        scene_path: file.display().to_string(),
    };
    match mechanism_cmd::run(&model, rpm, dt, &source, &log, &plots, &info) {
        Ok(s) => {
            println!(
                "mechanism {stem} at {rpm} r/min, soil load {soil}: driving torque {:.3} … {:.3} N·m \
                 (peak at {:.1}°), support reaction up to {:.1} N at {:.1}°, mesh forces up to {:.1} N \
                 (sun–intermediate) and {:.1} N (intermediate–planet); power balance {:.1e} of the peak\n\
                 rapier multibody (dt {dt} s): drive torque against the kineto-static one, rms {:.2e} N·m \
                 ({:.3} % of its peak {:.3} N·m); gear-law residual up to {:.1e} rad",
                s.drive_min.0,
                s.drive_peak.0,
                s.drive_peak.1,
                s.support_peak.0,
                s.support_peak.1,
                s.mesh_peaks.0,
                s.mesh_peaks.1,
                s.power_residual,
                s.multibody_rms,
                100.0 * s.multibody_rms / s.kinetostatic_peak.max(1e-300),
                s.kinetostatic_peak,
                s.gear_residual
            );
            for f in &s.files {
                println!("wrote {}", f.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

fn calibrate(campaign: &Path, quiet: bool) -> ExitCode {
    let c = match soilbin_scene::campaign::load_campaign(campaign) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    match calibrate_cmd::run(&c, quiet) {
        Ok(o) => {
            println!("{}", calibrate_cmd::summary(&o));
            for f in &o.files {
                println!("wrote {}", f.display());
            }
            println!(
                "{} trial scenes and logs in {}",
                o.trials.len(),
                c.output_dir().display()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

fn repose(
    log: &Path,
    time: Option<f64>,
    plate_z: Option<f64>,
    plate_radius: Option<f64>,
    json: bool,
) -> ExitCode {
    use soilbin_cosim::repose::{measure, ReposeOptions, Sphere};
    let read = match soilbin_log::read_messages(log, &["/particles"]) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if let Some(d) = &read.damage {
        eprintln!("warning: {}: {d}", log.display());
    }
    let frame = match time {
        None => read.messages.last(),
        Some(t) => read
            .messages
            .iter()
            .min_by(|a, b| (a.time_s - t).abs().total_cmp(&(b.time_s - t).abs())),
    };
    let Some(frame) = frame else {
        eprintln!("error: {} has no /particles frame", log.display());
        return ExitCode::from(2);
    };
    let pts = match soilbin_log::decode_particles(&frame.data) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let spheres: Vec<Sphere> = pts
        .iter()
        .map(|p| Sphere {
            position: DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64),
            radius: p[3] as f64,
            speed: p[4] as f64,
        })
        .collect();
    let mut o = ReposeOptions {
        plate_z,
        ..Default::default()
    };
    if let Some(r) = plate_radius {
        // centred on the heap's top, found without a plate bound first
        if let Ok(first) = measure(&spheres, &o) {
            o.plate = Some((first.axis.0, first.axis.1, r));
        }
    }
    match measure(&spheres, &o) {
        Ok(m) => {
            let view = |k: usize| {
                m.views[k]
                    .angle_deg
                    .map(|a| format!("{a:.3}"))
                    .unwrap_or_else(|| "null".into())
            };
            if json {
                println!(
                    "{{\"time_s\":{},\"mean_deg\":{:.4},\"sd_deg\":{:.4},\"views\":{{\"+x\":{},\"-x\":{},\"+y\":{},\"-y\":{}}},\"particles\":{},\"height_m\":{:.5}}}",
                    frame.time_s, m.mean_deg, m.sd_deg, view(0), view(1), view(2), view(3), m.particles, m.height
                );
            } else {
                println!(
                    "heap at t = {:.4} s: {} particles, height {:.1} mm, axis ({:.1}, {:.1}) mm",
                    frame.time_s,
                    m.particles,
                    m.height * 1e3,
                    m.axis.0 * 1e3,
                    m.axis.1 * 1e3
                );
                for v in m.views.iter().chain(&m.sectors) {
                    match (&v.angle_deg, &v.rejected) {
                        (Some(a), _) => {
                            println!("  {:>9}: {a:.2}° ({} bins, R² {:.3})", v.name, v.bins, v.r2)
                        }
                        (None, Some(why)) => println!("  {:>9}: rejected, {why}", v.name),
                        _ => {}
                    }
                }
                println!(
                    "angle of repose {:.2}° ± {:.2}° (mean ± SD of the four views)",
                    m.mean_deg, m.sd_deg
                );
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

fn check(scene: &Path) -> ExitCode {
    let (ls, built) = match load(scene) {
        Ok(x) => x,
        Err(c) => return c,
    };
    let sim = &built.sim;
    let ts = &sim.model().time_step;
    let s = &ls.scene;
    println!("scene \"{}\" ({}): ok", s.name, ls.path.display());
    if ts.rayleigh_time.is_finite() {
        println!(
            "time step {:.4e} s = {:.3} of the Rayleigh time {:.4e} s; Hertz contact time at {} m/s {:.4e} s ({:.0} steps)",
            ts.dt,
            ts.dt / ts.rayleigh_time,
            ts.rayleigh_time,
            ts.reference_speed,
            ts.contact_time,
            ts.contact_time / ts.dt
        );
    } else {
        println!("time step {:.4e} s (no particles to derive it from)", ts.dt);
    }
    let steps = ((s.time.end - sim.time()) / ts.dt).ceil().max(0.0) as u64;
    let to_come: u64 = sim
        .factories()
        .map(|(f, st)| match f.amount {
            soilbin_dem::Amount::Count(n) => n - st.count,
            soilbin_dem::Amount::Mass(_) => 0,
        })
        .sum();
    println!(
        "particles: {} at t = 0, {} more from factories by count; {} steps to t = {} s",
        sim.particles().len(),
        to_come,
        steps,
        s.time.end
    );
    println!(
        "contacts at t = 0: {} particle pairs, {} particle–wall; about {:.0} bytes per particle",
        sim.contact_count(),
        sim.wall_contact_count(),
        sim.bytes_per_particle()
    );
    println!(
        "materials {:?}; geometries {:?}",
        built.material_names, built.geometry_names
    );
    println!("log: {}", ls.resolve(&s.output.mcap).display());
    ExitCode::SUCCESS
}

fn replay(
    log: &Path,
    topic: Option<String>,
    csv: Option<PathBuf>,
    vtk: Option<PathBuf>,
    plot: Option<(PathBuf, String, String)>,
) -> ExitCode {
    let read = match soilbin_log::read_messages(log, &[]) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if let Some(d) = &read.damage {
        eprintln!("warning: {}: {d}", log.display());
    }
    let name = soilbin_log::read_summary(log)
        .ok()
        .and_then(|s| s.metadata.get("scene").and_then(|m| m.get("name")).cloned())
        .unwrap_or_else(|| "(no summary)".into());
    let msgs = &read.messages;
    if let Some(t) = &topic {
        let of: Vec<soilbin_log::Message> =
            msgs.iter().filter(|m| &m.topic == t).cloned().collect();
        if of.is_empty() {
            eprintln!("error: the log has no message on topic {t}");
            return ExitCode::from(2);
        }
        if let Some(path) = &csv {
            match soilbin_log::json_to_csv(&of) {
                Ok(text) => {
                    if let Err(e) = std::fs::write(path, text) {
                        eprintln!("error: {}: {e}", path.display());
                        return ExitCode::from(1);
                    }
                    println!("{} rows of {t} written to {}", of.len(), path.display());
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(2);
                }
            }
        }
    }
    if let (Some(t), Some((path, x, y))) = (&topic, &plot) {
        let of: Vec<soilbin_log::Message> =
            msgs.iter().filter(|m| &m.topic == t).cloned().collect();
        let ys: Vec<&str> = y
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .collect();
        let title = format!("{t} ({})", log.display());
        match soilbin_log::plot::plot(&of, x, &ys, path, &title).map_err(|e| e.to_string()) {
            Ok(()) => println!(
                "plot of {t}: {} against {x} written to {}",
                ys.join(", "),
                path.display()
            ),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        }
    }
    if let Some(dir) = &vtk {
        let frames: Vec<soilbin_log::Message> = msgs
            .iter()
            .filter(|m| m.topic == "/particles")
            .cloned()
            .collect();
        match soilbin_log::write_vtk(dir, &frames) {
            Ok(n) => println!(
                "{n} particle frames written to {} (open particles.pvd)",
                dir.display()
            ),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(1);
            }
        }
    }
    if topic.is_some() || vtk.is_some() || plot.is_some() {
        return ExitCode::SUCCESS;
    }
    println!("log {} of scene \"{name}\"", log.display());
    let (t0, t1) = msgs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), m| {
            (a.min(m.time_s), b.max(m.time_s))
        });
    if msgs.is_empty() {
        println!("no messages");
    } else {
        println!("simulated span {t0:.6} s to {t1:.6} s");
    }
    let mut counts: std::collections::BTreeMap<(&str, &str), u64> = Default::default();
    for m in msgs {
        *counts
            .entry((m.topic.as_str(), m.schema.as_str()))
            .or_default() += 1;
    }
    println!("| topic | schema | messages |\n|---|---|---|");
    for ((t, schema), n) in &counts {
        println!("| {t} | {schema} | {n} |");
    }
    if let Some(last) = msgs.iter().rev().find(|m| m.topic == "/diagnostics") {
        println!("final diagnostics: {}", String::from_utf8_lossy(&last.data));
    }
    ExitCode::SUCCESS
}

fn vec3(v: DVec3) -> [f64; 3] {
    v.to_array()
}

/// Everything a run logs at one instant.
struct Recorder {
    log: LogWriter,
    names: Vec<String>,
    probes: Vec<u32>,
    started: Instant,
    /// Wall time spent assembling and writing log messages.
    spent: std::time::Duration,
    mechanism: Option<soilbin_scene::build::SceneMechanism>,
    /// The arm on the rapier multibody, under `coupling: TwoWay`.
    two_way: Option<Coupling<TwoWayArm>>,
    /// (min, angle, max, angle) of fx, fy, torque about B while a mechanism runs.
    peaks: [(f64, f64, f64, f64); 3],
    /// (carrier angle, fx, fy, torque about B, drive torque, kineto-static drive torque) per record.
    curve: Vec<[f64; 6]>,
}

impl Recorder {
    fn series(&mut self, sim: &Simulation) -> Result<(), soilbin_log::LogError> {
        let t0 = Instant::now();
        let r = self.series_inner(sim);
        self.spent += t0.elapsed();
        r
    }

    fn frame(&mut self, sim: &Simulation) -> Result<(), soilbin_log::LogError> {
        let t0 = Instant::now();
        let r = self.frame_inner(sim);
        self.spent += t0.elapsed();
        r
    }

    fn series_inner(&mut self, sim: &Simulation) -> Result<(), soilbin_log::LogError> {
        let t = sim.time();
        let d = sim.diagnostics();
        self.log.record(
            "/diagnostics",
            t,
            &DiagnosticsRecord {
                time_s: t,
                step: sim.step_count(),
                particles: sim.particles().len() as u64,
                contacts: sim.contact_count() as u64,
                kinetic_energy_j: d.kinetic(),
                max_overlap_ratio: sim.max_overlap_ratio(),
                wall_s: self.started.elapsed().as_secs_f64(),
            },
        )?;
        for (k, name) in self.names.iter().enumerate() {
            let w = sim.wall_wrench(k);
            self.log.record(
                &format!("/geometry/{name}/wrench"),
                t,
                &WrenchRecord {
                    time_s: t,
                    force_n: vec3(w.force),
                    torque_nm: vec3(w.torque),
                    about_m: vec3(w.point),
                },
            )?;
        }
        if let Some(m) = &self.mechanism {
            let w = sim.wall_wrench(m.wall);
            let r = match &self.two_way {
                Some(c) => c.body.soil_resistance(&w),
                None => m.arm.soil_resistance(&w, t),
            };
            self.log.record(
                "/soil_resistance",
                t,
                &soilbin_log::SoilResistanceRecord {
                    time_s: t,
                    carrier_angle_deg: r.carrier_angle_deg,
                    fx_n: r.force[0],
                    fy_n: r.force[1],
                    fz_n: r.force[2],
                    torque_nm: r.torque_about_b,
                },
            )?;
            for (k, v) in [r.force[0], r.force[1], r.torque_about_b]
                .into_iter()
                .enumerate()
            {
                let p = &mut self.peaks[k];
                if v < p.0 {
                    (p.0, p.1) = (v, r.carrier_angle_deg);
                }
                if v > p.2 {
                    (p.2, p.3) = (v, r.carrier_angle_deg);
                }
            }
            let st = m.arm.state(t);
            let mb = self.two_way.as_ref().map(|c| c.body.state());
            let (phi, omega) = match &mb {
                Some(s) => (s.carrier, s.carrier_speed),
                None => (st.carrier, m.arm.omega),
            };
            let kin = m.solver.train().state(phi);
            let loads = m.solver.solve(
                phi,
                omega,
                soilbin_mech::SoilLoad {
                    force: [r.force[0], r.force[1]],
                    torque_about_b: r.torque_about_b,
                },
            );
            self.curve.push([
                r.carrier_angle_deg,
                r.force[0],
                r.force[1],
                r.torque_about_b,
                mb.map(|s| s.drive_torque).unwrap_or(loads.drive_torque),
                loads.drive_torque,
            ]);
            let v3 = |a: [f64; 2]| [a[0], a[1], 0.0];
            self.log.record(
                "/mechanism/state",
                t,
                &soilbin_log::MechanismStateRecord {
                    time_s: t,
                    carrier_angle_deg: r.carrier_angle_deg,
                    carrier_speed_rpm: omega / soilbin_scene::build::RPM,
                    arm_angle_deg: mb.map(|s| s.arm_angle).unwrap_or(kin.arm).to_degrees(),
                    planet_rel_angle_deg: mb
                        .map(|s| s.planet_rel)
                        .unwrap_or(kin.planet_rel)
                        .to_degrees(),
                    intermediate_rel_angle_deg: mb
                        .map(|s| s.intermediate_rel)
                        .unwrap_or(kin.intermediate_rel)
                        .to_degrees(),
                    i13: kin.i13,
                    tip_position_m: mb.map(|s| s.tip.to_array()).unwrap_or(v3(kin.tip)),
                    drive_torque_nm: mb.map(|s| s.drive_torque).unwrap_or(loads.drive_torque),
                    kinetostatic_drive_torque_nm: loads.drive_torque,
                    gear_residual_rad: mb
                        .map(|s| s.gear_residual.0.max(s.gear_residual.1))
                        .unwrap_or(0.0),
                    bearing_o_n: v3(loads.bearing_o),
                    bearing_c_n: v3(loads.bearing_c),
                    bearing_b_n: v3(loads.bearing_b),
                    mesh_12_n: loads.mesh_12.0,
                    mesh_23_n: loads.mesh_23.0,
                    support_n: v3(loads.support_force),
                    soil_force_n: r.force,
                    soil_torque_nm: r.torque_about_b,
                },
            )?;
        }
        let p = sim.particles();
        for &id in &self.probes {
            if let Some(i) = sim.index_of(id) {
                self.log.record(
                    "/particles/probe",
                    t,
                    &ProbeRecord {
                        time_s: t,
                        id,
                        position_m: vec3(p.position[i]),
                        velocity_mps: vec3(p.velocity[i]),
                        angular_velocity_radps: vec3(p.angular_velocity[i]),
                        force_n: vec3(p.force[i]),
                        torque_nm: vec3(p.torque[i]),
                    },
                )?;
            }
        }
        Ok(())
    }

    fn frame_inner(&mut self, sim: &Simulation) -> Result<(), soilbin_log::LogError> {
        let t = sim.time();
        self.log.particles(t, &particle_frame(sim))?;
        for (k, name) in self.names.iter().enumerate() {
            let pose = sim.walls()[k].pose;
            self.log.pose(
                t,
                name,
                Placement {
                    translation: vec3(pose.translation),
                    rotation: pose.rotation.to_array(),
                },
            )?;
        }
        Ok(())
    }
}

fn run(
    scene: &Path,
    out: Option<PathBuf>,
    threads: Option<usize>,
    quiet: bool,
    end: Option<f64>,
) -> ExitCode {
    if let Some(n) = threads {
        if n == 0
            || rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build_global()
                .is_err()
        {
            eprintln!("error: --threads must be a positive number");
            return ExitCode::from(2);
        }
    }
    let (ls, built) = match load(scene) {
        Ok(x) => x,
        Err(c) => return c,
    };
    let mut s = ls.scene.clone();
    if let Some(e) = end {
        if !(e.is_finite() && e > built.sim.time()) {
            eprintln!(
                "error: --end must be after the start (t = {} s), found {e}",
                built.sim.time()
            );
            return ExitCode::from(2);
        }
        s.time.end = e;
    }
    let log_path = out.unwrap_or_else(|| ls.resolve(&s.output.mcap));
    let info = RunInfo {
        version: env!("CARGO_PKG_VERSION").into(),
        git_commit: option_env!("SOILBIN_GIT_COMMIT").map(str::to_string),
        threads: rayon::current_num_threads(),
        seed: s.seed,
        started_utc: utc_now(),
        scene_name: s.name.clone(),
        scene_ron: ls.expanded.clone(),
        scene_path: ls.path.display().to_string(),
    };
    let two_way = match built
        .mechanism
        .as_ref()
        .and_then(|m| m.two_way.map(|tw| (m, tw)))
    {
        Some((m, tw)) => {
            let coupled = MultibodyMechanism::new(m.solver.clone(), tw.options)
                .map_err(|e| e.to_string())
                .and_then(|multibody| {
                    let arm = TwoWayArm {
                        multibody,
                        frame: m.arm.frame,
                    };
                    Coupling::new(arm, m.wall, tw.every)
                });
            match coupled {
                Ok(c) => Some(c),
                Err(e) => {
                    eprintln!("error: the mechanism's multibody model: {e}");
                    return ExitCode::from(2);
                }
            }
        }
        None => None,
    };
    let log = match LogWriter::create(&log_path, &info) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let Built {
        mut sim,
        geometry_names,
        mechanism,
        ..
    } = built;
    let mut rec = Recorder {
        log,
        names: geometry_names,
        probes: s.output.probes.clone(),
        started: Instant::now(),
        spent: std::time::Duration::ZERO,
        mechanism,
        two_way,
        peaks: [(f64::INFINITY, 0.0, f64::NEG_INFINITY, 0.0); 3],
        curve: Vec::new(),
    };
    let meshes: Vec<GeometryMesh> = sim
        .walls()
        .iter()
        .enumerate()
        .map(|(k, w)| GeometryMesh {
            name: w.name.clone(),
            triangles: match s.geometries.get(k) {
                Some(g) => soilbin_scene::draw::triangles(&g.shape, w),
                None => w.shape.triangles().unwrap_or_default(),
            }
            .iter()
            .map(|t| t.map(|p| p.to_array()))
            .collect(),
        })
        .collect();

    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst));
    }
    let dt = sim.dt();
    let end = s.time.end;
    let total_steps = ((end - sim.time()) / dt).ceil().max(0.0) as u64;
    let probe_every = s.output.probe_every.unwrap_or(0.0);
    let frame_every = s.output.frame_every;
    let checkpoint_every = s.output.checkpoint_every;
    let mut next_checkpoint = sim.time() + checkpoint_every.unwrap_or(f64::INFINITY);
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new(total_steps);
        b.set_style(
            ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:40} {percent:>3}% t = {msg} ETA {eta}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    };
    let started = Instant::now();
    let mut psteps = 0.0;
    let mut next_probe = sim.time();
    let mut next_frame = sim.time();
    let mut outcome: Result<(), String> = Ok(());
    let mut logged = rec
        .log
        .scene_geometry(sim.time(), &meshes)
        .and_then(|_| rec.series(&sim))
        .and_then(|_| rec.frame(&sim));
    next_probe += probe_every;
    next_frame += frame_every;
    let eps = 1e-9 * dt;
    while logged.is_ok() && sim.time() + 0.5 * dt < end {
        if stop.load(Ordering::SeqCst) {
            outcome = Err(format!(
                "stopped by a signal at t = {:.6e} s (step {}); the log is complete up to there",
                sim.time(),
                sim.step_count()
            ));
            break;
        }
        psteps += sim.particles().len() as f64;
        if let Some(c) = rec.two_way.as_mut() {
            // the particles' wrench loads the multibody, which moves the arm for the coming step
            if let Err(e) = c.before_step(&mut sim) {
                outcome = Err(format!("the mechanism coupling failed: {e}"));
                break;
            }
        } else if let Some(m) = &rec.mechanism {
            // the arm's pose for the coming force evaluation, at t + Δt
            let st = m.arm.state(sim.time() + dt);
            if let Err(e) = sim.set_wall_state(m.wall, st.pose, st.velocity, st.angular_velocity) {
                outcome = Err(format!("the mechanism could not move the arm: {e}"));
                break;
            }
        }
        if let Err(e) = sim.step() {
            outcome = Err(match &e {
                DemError::Unstable(_) => format!("{e}"),
                _ => format!("the run failed: {e}"),
            });
            logged = rec.series(&sim);
            break;
        }
        let t = sim.time();
        if t + eps >= next_probe {
            logged = rec.series(&sim);
            while next_probe <= t + eps {
                next_probe += probe_every.max(dt);
            }
        }
        if logged.is_ok() && t + eps >= next_frame {
            logged = rec.frame(&sim);
            while next_frame <= t + eps {
                next_frame += frame_every;
            }
        }
        let last_step = t + 0.5 * dt >= end; // its checkpoint is the final one
        if logged.is_ok() && t + eps >= next_checkpoint && !last_step {
            logged = write_checkpoint(&mut rec.log, &s, &sim);
            while next_checkpoint <= t + eps {
                next_checkpoint += checkpoint_every.unwrap_or(f64::INFINITY).max(dt);
            }
        }
        if sim.step_count() % 64 == 0 {
            bar.set_position(sim.step_count());
            let rate = psteps / started.elapsed().as_secs_f64().max(1e-9);
            bar.set_message(format!("{t:.5} s of {end} s, {rate:.2e} particle-steps/s"));
        }
    }
    bar.finish_and_clear();
    // the last state is always in the log, with a checkpoint unless the state is broken
    let broken = outcome.is_err() && !stop.load(Ordering::SeqCst);
    if logged.is_ok() && !broken {
        logged = rec
            .series(&sim)
            .and_then(|_| rec.frame(&sim))
            .and_then(|_| write_checkpoint(&mut rec.log, &s, &sim));
    }
    let mut peaks_line = None;
    if rec.mechanism.is_some() && rec.peaks[0].0.is_finite() {
        let p = rec.peaks;
        let line = format!(
            "soil resistance: Fx {:.3} N at {:.1}° … {:.3} N at {:.1}°; Fy {:.3} N at {:.1}° … {:.3} N at {:.1}°; torque about the planet axis {:.4} N·m at {:.1}° … {:.4} N·m at {:.1}°",
            p[0].0, p[0].1, p[0].2, p[0].3, p[1].0, p[1].1, p[1].2, p[1].3, p[2].0, p[2].1, p[2].2, p[2].3
        );
        let mut map = std::collections::BTreeMap::new();
        for (k, name) in ["fx_n", "fy_n", "torque_nm"].iter().enumerate() {
            map.insert(format!("{name}_min"), format!("{}", p[k].0));
            map.insert(format!("{name}_min_at_deg"), format!("{}", p[k].1));
            map.insert(format!("{name}_max"), format!("{}", p[k].2));
            map.insert(format!("{name}_max_at_deg"), format!("{}", p[k].3));
        }
        if logged.is_ok() {
            logged = rec.log.metadata("soil_resistance", map);
        }
        peaks_line = Some(line);
    }
    let messages = rec.log.message_count();
    let spent = rec.spent.as_secs_f64();
    let t_fin = Instant::now();
    let finished = rec.log.finish();
    let spent = spent + t_fin.elapsed().as_secs_f64();
    let wall = started.elapsed().as_secs_f64();
    if let Err(e) = logged.and(finished.map(|_| ())) {
        eprintln!("error: {e}");
        return ExitCode::from(1);
    }
    let size = std::fs::metadata(&log_path).map(|m| m.len()).unwrap_or(0);
    let d = sim.diagnostics();
    let msg = format!(
        "t = {:.6} s, {} steps, {} particles, kinetic energy {:.4e} J; {:.1} s wall, {:.3e} particle-steps/s; log {} ({} messages, {:.2} MB, {:.2} s writing)",
        sim.time(),
        sim.step_count(),
        sim.particles().len(),
        d.kinetic(),
        wall,
        psteps / wall.max(1e-9),
        log_path.display(),
        messages,
        size as f64 / 1e6,
        spent
    );
    let plots = if rec.curve.len() > 1 {
        mechanism_plots(&log_path, &rec.curve, rec.two_way.is_some())
    } else {
        Ok(vec![])
    };
    match outcome {
        Ok(()) => {
            println!("done: {msg}");
            if let Some(l) = peaks_line {
                println!("{l}");
            }
            match plots {
                Ok(files) => files.iter().for_each(|f| println!("wrote {}", f.display())),
                Err(e) => eprintln!("warning: the soil-resistance plots were not drawn: {e}"),
            }
            ExitCode::SUCCESS
        }
        Err(why) => {
            eprintln!("error: {why}");
            eprintln!("state at the stop: {msg}");
            ExitCode::from(1)
        }
    }
}

/// The soil-resistance curves against carrier angle next to the log (the analogue of the paper's
/// Figure 9 a, b) and the driving torque (rapier's beside the kineto-static one under two-way
/// coupling). Carrier angles are unwrapped onto the run's own range.
fn mechanism_plots(log: &Path, curve: &[[f64; 6]], two_way: bool) -> Result<Vec<PathBuf>, String> {
    use soilbin_log::plot::{plot_series, Series};
    let stem = log
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "run".into());
    let dir = log.parent().unwrap_or(Path::new(""));
    // unwrap the angle so a run through 360° draws one curve
    let mut angle = Vec::with_capacity(curve.len());
    let mut turns = 0.0;
    for (k, c) in curve.iter().enumerate() {
        if k > 0 && c[0] + turns < angle[k - 1] - 180.0 {
            turns += 360.0;
        }
        angle.push(c[0] + turns);
    }
    let series = |name: &str, k: usize| Series {
        name: name.into(),
        points: angle.iter().zip(curve).map(|(a, c)| (*a, c[k])).collect(),
    };
    let x = "carrier angle (deg)";
    let mut files = vec![];
    let mut draw = |file: String, s: Vec<Series>, y: &str, title: &str| -> Result<(), String> {
        let p = dir.join(file);
        plot_series(&s, &[], (x, y), &p, title, false).map_err(|e| e.to_string())?;
        files.push(p);
        Ok(())
    };
    draw(
        format!("{stem}-soil-force.png"),
        vec![series("Fx (mechanism x)", 1), series("Fy (up)", 2)],
        "force on the arm (N)",
        "Soil resistance on the arm",
    )?;
    draw(
        format!("{stem}-soil-torque.png"),
        vec![series("torque about the planet axis", 3)],
        "torque (N·m)",
        "Soil torque on the arm about the planet axis",
    )?;
    let mut d = vec![series("kineto-static", 5)];
    if two_way {
        d.insert(0, series("rapier multibody drive", 4));
    }
    draw(
        format!("{stem}-drive-torque.png"),
        d,
        "torque (N·m)",
        "Driving torque on the carrier under the soil load",
    )?;
    Ok(files)
}

fn write_checkpoint(
    log: &mut LogWriter,
    scene: &soilbin_scene::Scene,
    sim: &Simulation,
) -> Result<(), soilbin_log::LogError> {
    let bytes = checkpoint::encode(scene, sim).map_err(|reason| soilbin_log::LogError {
        path: PathBuf::from("/checkpoint"),
        reason,
    })?;
    log.checkpoint(sim.time(), &bytes)
}

/// The particles of `sim` as a log frame, in stable-id order.
pub(crate) fn particle_frame(sim: &Simulation) -> ParticleFrame {
    let p = sim.particles();
    let n = p.len();
    let mut f = ParticleFrame {
        positions: vec![[0.0; 3]; n],
        radius: vec![0.0; n],
        speed: vec![0.0; n],
        material: vec![0.0; n],
    };
    for i in 0..n {
        let id = p.id[i] as usize;
        if id < n {
            let x = p.position[i];
            f.positions[id] = [x.x as f32, x.y as f32, x.z as f32];
            f.radius[id] = p.radius[i] as f32;
            f.speed[id] = p.velocity[i].length() as f32;
            f.material[id] = p.material[i] as f32;
        }
    }
    f
}

/// Now, UTC, RFC 3339 (seconds), from the system clock without a date crate.
pub(crate) fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let (days, rem) = (secs / 86_400, secs % 86_400);
    // civil from days (Howard Hinnant's algorithm)
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + if m <= 2 { 1 } else { 0 };
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}
