//! `soilbin campaign …`: plan, run, trial, submit, status, analyse, archive, rescore, verify.

use crate::CliError;
use clap::Subcommand;
use soilbin_campaign::campaign::slurm::{submit, write_script, SlurmOptions};
use soilbin_campaign::campaign::{
    analysis::analyse, archive, load_campaign_file, plan, plan::preflight, refine::verify_round,
    rescore::rescore, run_all, run_trial_until, status,
};
use std::path::PathBuf;

/// How a Slurm job array is asked for (`campaign submit`, `calibrate --slurm`).
#[derive(clap::Args)]
pub struct SlurmArgs {
    /// The partition.
    #[arg(long)]
    partition: Option<String>,
    /// The time limit of a task (e.g. 02:00:00).
    #[arg(long)]
    time: Option<String>,
    /// Cores a task (the trial's threads).
    #[arg(long, default_value_t = 1)]
    cpus_per_task: u32,
    /// At most this many tasks at once.
    #[arg(long)]
    max_running: Option<u32>,
}

impl SlurmArgs {
    /// The options, the tasks running this very binary.
    pub fn options(self) -> Result<SlurmOptions, CliError> {
        Ok(SlurmOptions {
            partition: self.partition,
            time: self.time,
            cpus_per_task: self.cpus_per_task,
            max_running: self.max_running,
            binary: std::env::current_exe().map_err(CliError::failed)?,
        })
    }
}

/// What to do with a campaign.
#[derive(Subcommand)]
pub enum Action {
    /// Write every trial as a self-contained scene plus a manifest into DIR.
    Plan {
        /// The campaign file (RON).
        file: PathBuf,
        /// The campaign directory to create.
        #[arg(long)]
        dir: PathBuf,
        /// Steps of the first trial timed to estimate the campaign's cost (0: no probe).
        #[arg(long, default_value_t = 100)]
        probe_steps: u64,
    },
    /// Run the trials that are not done on this machine.
    Run {
        /// The campaign directory.
        dir: PathBuf,
        /// Trials at once (default: one a core).
        #[arg(long)]
        jobs: Option<usize>,
        /// Run failed trials again too.
        #[arg(long)]
        retry_failed: bool,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Run one trial (what each Slurm array task does).
    Trial {
        /// The campaign directory.
        dir: PathBuf,
        /// The trial's index.
        #[arg(long)]
        index: usize,
    },
    /// Submit the trials that are not done as a Slurm job array.
    Submit {
        /// The campaign directory.
        dir: PathBuf,
        /// Submit to Slurm (`sbatch`); the only scheduler there is.
        #[arg(long)]
        slurm: bool,
        #[command(flatten)]
        array: SlurmArgs,
        /// Write the sbatch script only.
        #[arg(long)]
        dry_run: bool,
    },
    /// Where every trial stands.
    Status {
        /// The campaign directory.
        dir: PathBuf,
    },
    /// The responses' table and the campaign file's analysis, from the finished trials.
    Analyse {
        /// The campaign directory.
        dir: PathBuf,
    },
    /// Copy the campaign's record without its logs (manifest, scenes, results, analysis) into TO,
    /// adding to the record there; the copy is a campaign directory itself.
    Archive {
        /// The campaign directory.
        dir: PathBuf,
        /// The record's folder.
        #[arg(long)]
        to: PathBuf,
    },
    /// Read the finished trials' responses again from their logs with this build (where a
    /// response's reading was corrected): a result that changes is rewritten and says so.
    Rescore {
        /// The campaign directory.
        dir: PathBuf,
    },
    /// Add a verification round with fresh seeds at the calibrated point; a finished round that
    /// failed its test first joins the design (the fit refined with it) and the point is found again.
    Verify {
        /// The campaign directory.
        dir: PathBuf,
        /// Seeds (trials) to add [default: 5; after a failed round, what its scatter asks for the
        /// campaign's power, at most 20].
        #[arg(long)]
        seeds: Option<u32>,
    },
}

/// `soilbin campaign ACTION`.
pub fn campaign(action: Action) -> Result<(), CliError> {
    match action {
        Action::Plan {
            file,
            dir,
            probe_steps,
        } => {
            let c = load_campaign_file(&file).map_err(CliError::scene)?;
            let p = plan(&c, &dir).map_err(CliError::input)?;
            let m = &p.manifest;
            println!(
                "{} trials of campaign {} ({} parameters, {} responses) planned in {}",
                m.trials.len(),
                m.name,
                m.parameters.len(),
                m.responses.len(),
                dir.display()
            );
            if probe_steps > 0 {
                let f = preflight(&dir, probe_steps).map_err(CliError::failed)?;
                println!("{}", f.report());
            }
        }
        Action::Run {
            dir,
            jobs,
            retry_failed,
            quiet,
        } => run(&dir, jobs, retry_failed, quiet)?,
        Action::Trial { dir, index } => trial(&dir, index)?,
        Action::Submit {
            dir,
            slurm,
            array,
            dry_run,
        } => {
            if !slurm {
                return Err(CliError::input(
                    "say --slurm: campaigns are submitted to Slurm as job arrays",
                ));
            }
            submit_array(&dir, &array.options()?, dry_run)?;
        }
        Action::Status { dir } => {
            print!("{}", status(&dir).map_err(CliError::input)?.report());
        }
        Action::Analyse { dir } => print!("{}", analyse(&dir).map_err(CliError::failed)?.report()),
        Action::Archive { dir, to } => {
            println!("{}", archive(&dir, &to).map_err(CliError::failed)?.report());
        }
        Action::Rescore { dir } => print!("{}", rescore(&dir).map_err(CliError::failed)?.report()),
        Action::Verify { dir, seeds } => {
            let round = verify_round(&dir, seeds).map_err(CliError::input)?;
            print!("{}", round.report(&dir));
        }
    }
    Ok(())
}

/// `soilbin campaign run DIR`.
fn run(
    dir: &std::path::Path,
    jobs: Option<usize>,
    retry_failed: bool,
    quiet: bool,
) -> Result<(), CliError> {
    let jobs = jobs.unwrap_or_else(soilbin_campaign::campaign::runner::cores);
    let bar = crate::progress_bar(quiet, "trials");
    let s = run_all(
        dir,
        jobs,
        retry_failed,
        &crate::stop_on_signal(),
        &|done, total| {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        },
    )
    .map_err(CliError::failed)?;
    bar.finish_and_clear();
    println!("{}", s.report());
    if let Some(why) = s.shortfall() {
        return Err(CliError::Failed(format!("error: {why}")));
    }
    Ok(())
}

/// `soilbin campaign trial DIR --index K` (a Slurm array task runs this).
fn trial(dir: &std::path::Path, index: usize) -> Result<(), CliError> {
    let state = run_trial_until(dir, index, &crate::stop_on_signal()).map_err(CliError::failed)?;
    if state.stopped_short() {
        return Err(CliError::Failed(format!("error: trial {index}: {state}")));
    }
    println!("trial {index}: {state}");
    Ok(())
}

/// `soilbin campaign submit DIR --slurm`.
fn submit_array(dir: &std::path::Path, o: &SlurmOptions, dry_run: bool) -> Result<(), CliError> {
    let sub = if dry_run {
        write_script(dir, o)
    } else {
        submit(dir, o)
    }
    .map_err(CliError::failed)?;
    match sub {
        None => println!("every trial is done: nothing to submit"),
        Some(s) => {
            println!("{} array tasks in {}", s.tasks.len(), s.script.display());
            if let Some(id) = s.job_id {
                println!("submitted job {id}");
            }
        }
    }
    Ok(())
}
