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
    let mut run =
        SceneRun::new(setup(scene, set)?, &RunOptions { out, end }).map_err(|e| match e {
            soilbin_campaign::SetupError::Scene(e) => CliError::scene(e),
            other => CliError::input(other),
        })?;
    run.share_stop_flag(&crate::stop_on_signal());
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
    let msg = o.summary();
    if let Some(why) = &o.stopped {
        return Err(CliError::Failed(format!(
            "error: {why}\nstate at the stop: {msg}"
        )));
    }
    println!("done: {msg}");
    println!("{}", o.report.engine_line());
    o.peaks_line().iter().for_each(|l| println!("{l}"));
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
