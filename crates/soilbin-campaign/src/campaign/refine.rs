//! Verification rounds of a `Calibrate` campaign (`campaign verify`), and what a failed one does.
//!
//! A verification not shown equivalent is not the answer (issue 14): when the last round's trials
//! have all finished and a target's equivalence test failed, its trials become design trials — one
//! more design point, at the calibrated values, weighing as many trials as it has seeds — so the
//! surrogate is refined exactly where it was wrong; the analysis is made again and the next round's
//! fresh seeds go to the new calibrated point, as many as the failed round's scatter says a test of
//! the asked power needs. This is the one-parameter preset's rule (a failed verification becomes a
//! level of the fit), for any number of parameters.

use super::analysis::analyse;
use super::calibrate::Found;
use super::plan::{verify, Manifest, TrialEntry};
use super::trial::read_result;
use crate::error::PlanError;
use std::path::Path;

/// Seeds a round gets when nothing is measured yet to size it.
pub const FIRST_ROUND_SEEDS: u32 = 5;
/// The most seeds a power-sized round gets.
pub const MAX_ROUND_SEEDS: u32 = 20;

/// A failed verification folded into the design.
#[derive(Debug, Clone, PartialEq)]
pub struct Refinement {
    /// The values its trials ran at.
    pub values: Vec<f64>,
    /// Its trials, now design trials.
    pub trials: usize,
    /// The responses whose equivalence test failed.
    pub failed: Vec<String>,
    /// Seeds the failed round's scatter says a test of the asked power needs (largest over the
    /// targets), when the margins allow one.
    pub seeds_needed: Option<u32>,
}

/// What `campaign verify` did.
#[derive(Debug, Clone)]
pub struct VerifyRound {
    /// The failed round folded into the design first, if the last round failed.
    pub refined: Option<Refinement>,
    /// The calibrated values the new trials run at.
    pub values: Vec<f64>,
    /// The new verification trials.
    pub added: Vec<TrialEntry>,
}

impl VerifyRound {
    /// What the round did, in words (the CLI prints it).
    pub fn report(&self, dir: &Path) -> String {
        let mut out = String::new();
        if let Some(r) = &self.refined {
            out.push_str(&format!(
                "the last verification ({} trials at {:?}) was not shown equivalent for {}: its trials now refine the design, and the calibrated point was found again\n",
                r.trials,
                r.values,
                r.failed.join(", ")
            ));
        }
        out.push_str(&format!(
            "{} verification trials added at {:?} ({} … {}); run them with `soilbin campaign run {}`\n",
            self.added.len(),
            self.values,
            self.added.first().map(|t| t.id.as_str()).unwrap_or(""),
            self.added.last().map(|t| t.id.as_str()).unwrap_or(""),
            dir.display()
        ));
        out
    }
}

/// Marks the verification trials of `m` as design trials (the design refined with them); returns
/// their values and count, None when there are none.
pub fn fold_verification(m: &mut Manifest) -> Option<(Vec<f64>, usize)> {
    let mut values = None;
    let mut n = 0;
    for t in m.trials.iter_mut().filter(|t| t.verification) {
        t.verification = false;
        t.refined = true;
        values.get_or_insert_with(|| t.values.clone());
        n += 1;
    }
    values.map(|v| (v, n))
}

/// Adds a verification round to the calibration campaign in `dir`: `seeds` fresh seeds (default:
/// [`FIRST_ROUND_SEEDS`], or after a failed round what its scatter asks, at most
/// [`MAX_ROUND_SEEDS`]) at the calibrated point, after folding a failed last round into the design
/// and analysing again. Refused while trials of the last round have not finished.
pub fn verify_round(dir: &Path, seeds: Option<u32>) -> Result<VerifyRound, PlanError> {
    let mut m = Manifest::read(dir)?;
    let pending: Vec<&str> = m
        .trials
        .iter()
        .filter(|t| t.verification && read_result(&dir.join("trials").join(&t.id)).is_none())
        .map(|t| t.id.as_str())
        .collect();
    if !pending.is_empty() {
        return Err(PlanError::Verify(format!(
            "{} verification trial(s) of the last round have not finished ({}): run them first (`soilbin campaign run {}`)",
            pending.len(),
            pending.join(", "),
            dir.display()
        )));
    }
    let mut a = analyse(dir)?;
    let mut refined = None;
    let verdicts = a.calibration.iter().flat_map(|c| &c.verdicts);
    let failed: Vec<String> = verdicts
        .clone()
        .filter(|v| !v.tost.equivalent)
        .map(|v| v.response.clone())
        .collect();
    let seeds_needed = verdicts.filter_map(|v| v.seeds_needed).max();
    if !failed.is_empty() {
        // `analyse` reads the manifest and writes only analysis/: the one read above is current
        if let Some((values, trials)) = fold_verification(&mut m) {
            m.write(dir)?;
            refined = Some(Refinement {
                values,
                trials,
                failed,
                seeds_needed,
            });
            a = analyse(dir)?;
        }
    }
    let Some(cal) = a.calibration else {
        return Err(PlanError::Verify(
            "the campaign's analysis is not `Calibrate`: there is no calibrated point".into(),
        ));
    };
    let values = match cal.found {
        Found::Point { values, .. } => values,
        Found::Family { message, .. } => return Err(PlanError::Verify(message)),
        Found::Undetermined(why) => return Err(PlanError::Verify(why)),
    };
    let n = seeds.unwrap_or_else(|| {
        refined
            .as_ref()
            .and_then(|r| r.seeds_needed)
            .unwrap_or(FIRST_ROUND_SEEDS)
            .clamp(2, MAX_ROUND_SEEDS)
    });
    let added = verify(dir, &values, n)?;
    Ok(VerifyRound {
        refined,
        values,
        added,
    })
}
