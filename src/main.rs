//! The `soilbin` command line: parse arguments, load a scene, drive a run with a progress bar, map
//! errors to exit codes (0 done, 1 the run failed or was stopped, 2 bad input).

use clap::{Parser, Subcommand};
use glam::DVec3;
use indicatif::{ProgressBar, ProgressStyle};
use soilbin_dem::{DemError, Simulation};
use soilbin_log::{
    DiagnosticsRecord, GeometryMesh, LogWriter, ParticleFrame, Placement, ProbeRecord, RunInfo,
    WrenchRecord,
};
use soilbin_scene::{Built, LoadedScene};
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
    },
    /// Check a scene and print what it derives (time step, particles, memory).
    Check {
        /// The scene file (RON).
        scene: PathBuf,
    },
    /// Summarise a log: scene, simulated span, topics and message counts.
    Replay {
        /// The MCAP log.
        log: PathBuf,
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
        } => run(&scene, out, threads, quiet),
        Command::Check { scene } => check(&scene),
        Command::Replay { log } => replay(&log),
    }
}

fn load(scene: &Path) -> Result<(LoadedScene, Built), ExitCode> {
    let ls = soilbin_scene::load(scene).map_err(|e| {
        eprintln!("{e}");
        ExitCode::from(2)
    })?;
    let built = soilbin_scene::build(&ls).map_err(|e| {
        eprintln!("{e}");
        ExitCode::from(2)
    })?;
    for w in &built.warnings {
        eprintln!("warning: {w}");
    }
    Ok((ls, built))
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

fn replay(log: &Path) -> ExitCode {
    match soilbin_log::read_summary(log) {
        Ok(s) => {
            let name = s
                .metadata
                .get("scene")
                .and_then(|m| m.get("name"))
                .cloned()
                .unwrap_or_default();
            println!("log {} of scene \"{name}\"", log.display());
            println!("simulated span {:.6} s to {:.6} s", s.span_s.0, s.span_s.1);
            println!("| topic | schema | messages |\n|---|---|---|");
            for (t, schema, n) in &s.topics {
                println!("| {t} | {schema} | {n} |");
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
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
}

impl Recorder {
    fn series(&mut self, sim: &Simulation) -> Result<(), soilbin_log::LogError> {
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

    fn frame(&mut self, sim: &Simulation) -> Result<(), soilbin_log::LogError> {
        let t = sim.time();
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
        self.log.particles(t, &f)?;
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

fn run(scene: &Path, out: Option<PathBuf>, threads: Option<usize>, quiet: bool) -> ExitCode {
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
    let s = ls.scene.clone();
    let log_path = out.unwrap_or_else(|| ls.resolve(&s.output.mcap));
    let info = RunInfo {
        version: env!("CARGO_PKG_VERSION").into(),
        git_commit: option_env!("SOILBIN_GIT_COMMIT").map(str::to_string),
        threads: rayon::current_num_threads(),
        seed: s.seed,
        started_utc: utc_now(),
        scene_name: s.name.clone(),
        scene_ron: ls.text.clone(),
        scene_path: ls.path.display().to_string(),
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
        ..
    } = built;
    let mut rec = Recorder {
        log,
        names: geometry_names,
        probes: s.output.probes.clone(),
        started: Instant::now(),
    };
    let meshes: Vec<GeometryMesh> = s
        .geometries
        .iter()
        .zip(sim.walls())
        .map(|(g, w)| GeometryMesh {
            name: g.name.clone(),
            triangles: soilbin_scene::draw::triangles(&g.shape, w)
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
        if sim.step_count() % 64 == 0 {
            bar.set_position(sim.step_count());
            let rate = psteps / started.elapsed().as_secs_f64().max(1e-9);
            bar.set_message(format!("{t:.5} s of {end} s, {rate:.2e} particle-steps/s"));
        }
    }
    bar.finish_and_clear();
    // the last state is always in the log
    if logged.is_ok() && outcome.is_ok() {
        logged = rec.series(&sim).and_then(|_| rec.frame(&sim));
    }
    let messages = rec.log.message_count();
    let finished = rec.log.finish();
    let wall = started.elapsed().as_secs_f64();
    if let Err(e) = logged.and(finished.map(|_| ())) {
        eprintln!("error: {e}");
        return ExitCode::from(1);
    }
    let size = std::fs::metadata(&log_path).map(|m| m.len()).unwrap_or(0);
    let d = sim.diagnostics();
    let msg = format!(
        "t = {:.6} s, {} steps, {} particles, kinetic energy {:.4e} J; {:.1} s wall, {:.3e} particle-steps/s; log {} ({} messages, {:.2} MB)",
        sim.time(),
        sim.step_count(),
        sim.particles().len(),
        d.kinetic(),
        wall,
        psteps / wall.max(1e-9),
        log_path.display(),
        messages,
        size as f64 / 1e6
    );
    match outcome {
        Ok(()) => {
            println!("done: {msg}");
            ExitCode::SUCCESS
        }
        Err(why) => {
            eprintln!("error: {why}");
            eprintln!("state at the stop: {msg}");
            ExitCode::from(1)
        }
    }
}

/// Now, UTC, RFC 3339 (seconds), from the system clock without a date crate.
fn utc_now() -> String {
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
