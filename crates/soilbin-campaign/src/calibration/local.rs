//! A campaign on this machine: the campaign file's plan, its trials run by the local executor, the
//! calibration, and the outputs.

use super::file::LoadedCampaign;
use super::report::{write_outputs, CampaignOutcome};
use super::trials::run_batch;
use super::{calibrate, CalibrationError, Plan, TrialRequest};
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

/// Runs a campaign file on this machine: funnel trials `jobs` at a time (default: one a core), the
/// calibration, and its outputs in the campaign's folder. `progress` receives the simulated time done
/// and the time planned so far, in seconds (the plan grows when the bracket search adds a level).
pub fn run_campaign(
    c: &LoadedCampaign,
    progress: &(dyn Fn(f64, f64) + Sync),
) -> Result<CampaignOutcome, CampaignError> {
    let started = std::time::Instant::now();
    let dir = c.output_dir();
    std::fs::create_dir_all(&dir).map_err(|source| CampaignError::Io {
        path: dir.clone(),
        source,
    })?;
    let d = &c.def;
    let jobs = d.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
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
    let per_trial = d.trial.max_time;
    // (trials planned, trials requested, simulated seconds done)
    let state = Mutex::new(((distinct.len() + 1) * seeds, 0usize, 0.0f64));
    let advance = |dt: f64| {
        if let Ok(mut s) = state.lock() {
            s.2 += dt;
            progress(s.2, s.0 as f64 * per_trial);
        }
    };
    let calibration = calibrate(&plan, |batch: &[TrialRequest]| {
        if let Ok(mut s) = state.lock() {
            s.1 += batch.len();
            let verification_to_come = if batch.iter().any(|r| r.verification) {
                0
            } else {
                seeds
            };
            s.0 = s.0.max(s.1 + verification_to_come);
        }
        run_batch(c, batch, jobs, &advance)
    })?;
    let mut outcome = CampaignOutcome {
        calibration,
        wall: started.elapsed().as_secs_f64(),
        files: vec![],
    };
    outcome.files = write_outputs(c, &outcome)?;
    Ok(outcome)
}
