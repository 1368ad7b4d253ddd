//! `soilbin run` and `soilbin check`: a scene run into its log with a progress bar, or checked with
//! what it derives printed.

use crate::CliError;
use soilbin_campaign::scene_run::{open_scene_with, RunOptions, SceneRun, SceneSetup};
use std::path::{Path, PathBuf};

/// Reads, builds and restores a scene with `--set` applied, printing its warnings.
fn setup(scene: &Path, set: &[String]) -> Result<SceneSetup, CliError> {
    let set: Vec<(String, f64)> = set
        .iter()
        .map(|s| soilbin_scene::paths::parse_assignment(s).map_err(CliError::input))
        .collect::<Result<_, _>>()?;
    let setup = open_scene_with(scene, &set).map_err(CliError::scene)?;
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
    set: &[String],
) -> Result<(), CliError> {
    // main runs every command on a pool of `threads` workers
    debug_assert!(threads.is_none_or(|n| n == rayon::current_num_threads()));
    let run = SceneRun::new(setup(scene, set)?, &RunOptions { out, end }).map_err(|e| match e {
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

/// `soilbin check SCENE`: everything checked and the time step, particles and memory derived, no
/// factory run (a restart's checkpoint is read and matched against the scene).
pub fn check(scene: &Path) -> Result<(), CliError> {
    let c = soilbin_campaign::check::check_scene(scene).map_err(CliError::scene)?;
    c.warnings.iter().for_each(|w| eprintln!("warning: {w}"));
    print!("{}", c.report);
    Ok(())
}
