//! `soilbin run` and `soilbin check`: a scene run into its log with a progress bar, or checked with
//! what it derives printed.

use crate::CliError;
use soilbin_campaign::scene_run::{open_scene, RunOptions, SceneRun, SceneSetup};
use std::path::{Path, PathBuf};

/// Reads, builds and restores a scene, printing its warnings.
fn setup(scene: &Path) -> Result<SceneSetup, CliError> {
    let setup = open_scene(scene).map_err(CliError::scene)?;
    for w in &setup.warnings {
        eprintln!("warning: {w}");
    }
    Ok(setup)
}

/// `soilbin run SCENE`.
pub fn run(
    scene: &Path,
    out: Option<PathBuf>,
    threads: Option<usize>,
    quiet: bool,
    end: Option<f64>,
) -> Result<(), CliError> {
    if let Some(n) = threads {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global();
        if n == 0 || pool.is_err() {
            return Err(CliError::input("--threads must be a positive number"));
        }
    }
    let run = SceneRun::new(setup(scene)?, &RunOptions { out, end }).map_err(|e| match e {
        soilbin_campaign::SetupError::Scene(e) => CliError::scene(e),
        other => CliError::input(other),
    })?;
    let stop = run.stop_flag();
    let _ = ctrlc::set_handler(move || stop.raise());
    let bar = crate::progress_bar(quiet, "t = {msg}");
    let first_step = run.sim().step_count();
    let o = run
        .run(&mut |p| {
            bar.set_length(p.total_steps);
            bar.set_position(p.steps - first_step);
            bar.set_message(format!(
                "{:.5} s of {} s, {:.2e} particle-steps/s",
                p.time, p.end, p.rate
            ));
        })
        .map_err(CliError::failed)?;
    bar.finish_and_clear();
    let r = &o.report;
    let msg = format!(
        "t = {:.6} s, {} steps, {} particles, kinetic energy {:.4e} J; {:.1} s wall, {:.3e} particle-steps/s; log {} ({} messages, {:.2} MB, {:.2} s writing)",
        r.time,
        r.steps,
        r.particles,
        r.kinetic_energy,
        r.wall_clock,
        r.rate(),
        o.log.display(),
        o.messages,
        o.log_bytes as f64 / 1e6,
        o.writing_s
    );
    if let Some(why) = &o.stopped {
        return Err(CliError::Failed(format!(
            "error: {why}\nstate at the stop: {msg}"
        )));
    }
    println!("done: {msg}");
    if let Some(p) = &r.peaks {
        println!(
            "soil resistance: Fx {:.3} N at {:.1}° … {:.3} N at {:.1}°; Fy {:.3} N at {:.1}° … {:.3} N at {:.1}°; torque about the planet axis {:.4} N·m at {:.1}° … {:.4} N·m at {:.1}°",
            p.fx.min, p.fx.min_at_deg, p.fx.max, p.fx.max_at_deg,
            p.fy.min, p.fy.min_at_deg, p.fy.max, p.fy.max_at_deg,
            p.torque.min, p.torque.min_at_deg, p.torque.max, p.torque.max_at_deg
        );
    }
    match &o.plots {
        Ok(files) => files.iter().for_each(|f| println!("wrote {}", f.display())),
        Err(e) => eprintln!("warning: the soil-resistance plots were not drawn: {e}"),
    }
    Ok(())
}

/// `soilbin check SCENE`.
pub fn check(scene: &Path) -> Result<(), CliError> {
    let setup = setup(scene)?;
    let (ls, built) = (&setup.loaded, &setup.built);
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
    Ok(())
}
