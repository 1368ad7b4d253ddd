//! A campaign on this machine: the campaign file's plan, its trials run by the local executor, the
//! calibration, and the outputs.

use super::file::LoadedCampaign;
use super::report::{write_outputs, CampaignOutcome};
use super::trials::{open_trials, run_batch, Runner};
use super::{calibrate, CalibrationError, Plan, TrialRequest};
use crate::campaign::slurm::SlurmOptions;
use crate::error::{ReportError, TrialRunError};
use std::path::PathBuf;
use std::sync::Mutex;

/// A campaign on this machine could not finish.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// The output folder cannot be made.
    #[error("{}: {source}", path.display())]
    Io {
        /// The folder.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// The calibration failed.
    #[error(transparent)]
    Calibration(#[from] CalibrationError<TrialRunError>),
    /// The outputs could not be written.
    #[error(transparent)]
    Report(#[from] ReportError),
}

/// Runs a campaign file: its output folder a campaign directory (opened, or planned with the starting
/// levels), the funnel trials run by `slurm`'s job arrays or else here `jobs` at a time (default: one
/// a core) by the campaign's runner, the calibration, and its outputs in the folder. A run stopped part-way and
/// started again finds every finished trial done and resumes a killed one from its checkpoint.
/// `progress` receives the trials finished and the trials planned so far (the plan grows when the
/// search adds a level or the verification's seeds).
pub fn run_campaign(
    c: &LoadedCampaign,
    slurm: Option<SlurmOptions>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<CampaignOutcome, CampaignError> {
    let started = std::time::Instant::now();
    let d = &c.def;
    let dir = open_trials(c).map_err(CalibrationError::Trials)?;
    let runner = match slurm {
        Some(o) => Runner::Slurm(o),
        None => Runner::Here {
            jobs: d.jobs.unwrap_or_else(crate::campaign::runner::cores),
        },
    };
    let plan = Plan {
        lab_angles_deg: d.lab_angles_deg.clone(),
        levels: d.surface_energy_levels.clone(),
        seeds_per_level: d.seeds_per_level,
        max_added_levels: d.max_added_levels,
        levels_inside: d.levels_inside.unwrap_or(0),
        equivalence: Some(super::Equivalence {
            margin_deg: d.margin_deg.unwrap_or(1.0),
            alpha: d.alpha.unwrap_or(0.05),
            power: d.power.unwrap_or(0.8),
            max_seeds: d.max_verification_seeds.unwrap_or(12),
        }),
    };
    let mut distinct = plan.levels.clone();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    let seeds = d.seeds_per_level as usize;
    // (trials planned, trials asked for in earlier batches)
    let state = Mutex::new(((distinct.len() + 1) * seeds, 0usize));
    let calibration = calibrate(&plan, |batch: &[TrialRequest]| {
        let before = match state.lock() {
            Ok(mut s) => {
                let verification_to_come = if batch.iter().any(|r| r.verification) {
                    0
                } else {
                    seeds
                };
                s.0 = s.0.max(s.1 + batch.len() + verification_to_come);
                let before = *s;
                s.1 += batch.len();
                before
            }
            Err(_) => (0, 0),
        };
        progress(before.1, before.0);
        run_batch(c, &dir, batch, &runner, &|done, _| {
            progress(before.1 + done, before.0)
        })
    })?;
    let mut outcome = CampaignOutcome {
        calibration,
        wall: started.elapsed().as_secs_f64(),
        files: vec![],
    };
    outcome.files = write_outputs(c, &outcome)?;
    Ok(outcome)
}
