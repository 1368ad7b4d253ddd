//! The `soilbin` command line: parse arguments, build the run or campaign from files through the
//! library crates, show progress, print what was done and map errors to exit codes (0 done, 1 the
//! run failed or was stopped, 2 bad input).

mod calibrate_cmd;
mod campaign_cmd;
mod mechanism_cmd;
mod replay_cmd;
mod run_cmd;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::process::ExitCode;

/// Why a command did not succeed: bad input (exit 2) or a run that failed (exit 1). The message is
/// printed as it is (scene errors carry their own `error:` and snippet).
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// A file, value or request that cannot be used.
    #[error("{0}")]
    Input(String),
    /// A run or campaign that failed or was stopped.
    #[error("{0}")]
    Failed(String),
}

impl CliError {
    /// Bad input, with `error: ` before the message.
    pub fn input(e: impl std::fmt::Display) -> Self {
        CliError::Input(format!("error: {e}"))
    }
    /// A failure, with `error: ` before the message.
    pub fn failed(e: impl std::fmt::Display) -> Self {
        CliError::Failed(format!("error: {e}"))
    }
    /// A scene error, which prints its own `error:` line and snippet.
    pub fn scene(e: soilbin_scene::SceneError) -> Self {
        CliError::Input(e.to_string())
    }
}

/// A stop flag SIGINT and SIGTERM raise (Slurm's at a time limit): runs end in a checkpoint.
pub fn stop_on_signal() -> soilbin_campaign::StopFlag {
    let stop = soilbin_campaign::StopFlag::default();
    let raise = stop.clone();
    let _ = ctrlc::set_handler(move || raise.raise());
    stop
}

/// A progress bar with elapsed time, percentage, `what` and the ETA; hidden when `quiet`.
pub fn progress_bar(quiet: bool, what: &str) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(0);
    let template =
        format!("{{spinner}} [{{elapsed_precise}}] {{bar:40}} {{percent:>3}}% {what} ETA {{eta}}");
    b.set_style(
        ProgressStyle::with_template(&template).unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    b
}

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
        /// Set a number of the scene by parameter path before it is built, e.g. `--set seed=2`
        /// or `--set interactions[soil,soil].surface_energy=0.1` (docs/scenes.md); repeatable.
        #[arg(long, value_name = "PATH=VALUE")]
        set: Vec<String>,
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
        /// Compare column COLUMN with the log's TOPIC:FIELD instead (repeatable), e.g.
        /// torque_com_nm=/soil_resistance:torque_com_nm.
        #[arg(long = "pair")]
        pairs: Vec<String>,
        /// Read /soil_resistance in the reference study's axes and signs (docs/validation.md).
        #[arg(long)]
        study_axes: bool,
    },
    /// Calibrate the soil's surface energy against the lab's angle of repose: funnel trials at each
    /// level and seed, fit, bracket, inversion, verification (spec soil-and-repose §3); the trials a
    /// campaign directory in the output folder, run here or as Slurm job arrays.
    Calibrate {
        /// The campaign file (e.g. calibration/sweet-potato-soil.ron).
        campaign: PathBuf,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Run each round of trials as a Slurm job array, waited for (`sbatch --wait`).
        #[arg(long)]
        slurm: bool,
        #[command(flatten)]
        array: campaign_cmd::SlurmArgs,
    },
    /// Campaigns of many trials: plan them from a campaign file, run them here or as a Slurm job
    /// array, see where they stand, analyse their responses.
    Campaign {
        #[command(subcommand)]
        action: campaign_cmd::Action,
    },
    /// Validation against soil mechanics (docs/validation.md).
    Validate {
        #[command(subcommand)]
        what: Validation,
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
        /// Width of the profile's bins in mean diameters (default 1.5; a small heap needs less).
        #[arg(long)]
        bin_diameters: Option<f64>,
        /// Fewest bins in the 20-80 % height band for a view to count (default 5).
        #[arg(long)]
        min_bins: Option<usize>,
        /// Least R² of a view's line for it to count (default 0.95).
        #[arg(long)]
        min_r2: Option<f64>,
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
        /// Write the particle frames as one LAMMPS text dump (a snapshot a frame) into this file.
        #[arg(long)]
        lammps_dump: Option<PathBuf>,
        /// Plot the topic into this .png or .svg (with --x and --y).
        #[arg(long, requires_all = ["topic", "x", "y"])]
        plot: Option<PathBuf>,
        /// The x field of the plot (e.g. time_s).
        #[arg(long)]
        x: Option<String>,
        /// The y fields of the plot, comma-separated (e.g. force_n_x,force_n_z).
        #[arg(long)]
        y: Option<String>,
        /// Draw the same topic's fields from this log on the plot too (repeatable).
        #[arg(long, requires = "plot")]
        beside: Vec<PathBuf>,
    },
}

/// What `validate` compares.
#[derive(Subcommand)]
enum Validation {
    /// A blade campaign (parameters tip_z, speed; responses fx, fz, surface, rho) against the
    /// narrow-tine model: DIR/analysis/blade-vs-model.md and plots.
    Blade {
        /// The finished blade campaign's folder.
        dir: PathBuf,
        /// The blade's width (mm).
        #[arg(long)]
        width_mm: f64,
        /// The finished soil shear-box campaign (its `peak` envelope gives c and φ).
        #[arg(long)]
        shear: PathBuf,
        /// The finished soil–steel interface campaign (δ and the adhesion).
        #[arg(long)]
        interface: PathBuf,
    },
}

/// A write past the file-size limit (`ulimit -f`, a Slurm job's) would kill the process with SIGXFSZ
/// before it could say why or close its log; ignored, the write fails with EFBIG instead and the run
/// stops with an error naming the file, its log valid up to there (as on a full disk, ENOSPC).
fn ignore_file_size_signal() {
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to SIG_IGN at start, before any thread exists, installs
    // no handler and touches no Rust state.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
}

fn main() -> ExitCode {
    ignore_file_size_signal();
    let command = Cli::parse().command;
    // every command runs on a worker of one pool (of --threads, else one a core)
    let threads = match &command {
        Command::Run { threads, .. } => *threads,
        _ => None,
    };
    let pool = match soilbin_campaign::scene_run::pool(threads) {
        Ok(p) => p,
        Err(e) => return report(Err(CliError::input(format!("--{e}")))),
    };
    report(pool.install(|| dispatch(command)))
}

/// Runs a command.
fn dispatch(command: Command) -> Result<(), CliError> {
    match command {
        Command::Run {
            scene,
            out,
            threads,
            quiet,
            end,
            set,
        } => run_cmd::run(&scene, out, threads, quiet, end, &set),
        Command::Check { scene } => run_cmd::check(&scene),
        Command::Compare {
            measured,
            log,
            plot,
            pairs,
            study_axes,
        } => mechanism_cmd::compare(&measured, &log, &plot, (&pairs, study_axes)),
        Command::Calibrate {
            campaign,
            quiet,
            slurm,
            array,
        } => calibrate_cmd::calibrate(&campaign, quiet, slurm.then_some(array)),
        Command::Campaign { action } => campaign_cmd::campaign(action),
        Command::Validate {
            what:
                Validation::Blade {
                    dir,
                    width_mm,
                    shear,
                    interface,
                },
        } => soilbin_campaign::validation::compare_blade(&dir, width_mm / 1e3, &shear, &interface)
            .map_err(CliError::input)
            .map(|(md, files)| {
                print!("{md}");
                files.iter().for_each(|f| println!("wrote {}", f.display()));
            }),
        Command::Repose {
            log,
            time,
            plate_z,
            plate_radius,
            bin_diameters,
            min_bins,
            min_r2,
            json,
        } => {
            let d = soilbin_cosim::repose::ReposeOptions::default();
            let o = soilbin_cosim::repose::ReposeOptions {
                plate_z,
                bin_diameters: bin_diameters.unwrap_or(d.bin_diameters),
                min_bins: min_bins.unwrap_or(d.min_bins),
                min_r2: min_r2.unwrap_or(d.min_r2),
                ..d
            };
            replay_cmd::repose(&log, time, o, plate_radius, json)
        }
        Command::Mechanism {
            file,
            rpm,
            soil_load,
            out,
            plots,
            dt,
        } => mechanism_cmd::mechanism(&file, rpm, &soil_load, out, plots, dt),
        Command::Replay {
            log,
            topic,
            csv,
            vtk,
            lammps_dump,
            plot,
            x,
            y,
            beside,
        } => replay_cmd::replay(
            &log,
            topic,
            csv,
            (vtk, lammps_dump),
            plot.map(|p| (p, x.unwrap_or_default(), y.unwrap_or_default(), beside)),
        ),
    }
}

/// The exit code of a command's result, its error printed.
fn report(result: Result<(), CliError>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(CliError::Input(m)) => {
            eprintln!("{m}");
            ExitCode::from(2)
        }
        Err(CliError::Failed(m)) => {
            eprintln!("{m}");
            ExitCode::from(1)
        }
    }
}
