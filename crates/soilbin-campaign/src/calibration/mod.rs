//! Surface-energy calibration against angle-of-repose trials (spec `soil-and-repose.md` §3).
//!
//! [`calibrate`] is the campaign's logic and nothing else: trials at each level and seed, the fit of
//! angle against surface energy ([`fit`]), the bracket widened (or bounded by levels whose funnel
//! arched) until it holds the lab mean, the inversion, and a verification at the calibrated value
//! with fresh seeds. Who runs the trials is the caller's: a closure takes a batch of requests and
//! returns what each gave — the funnel trials of [`trials`] on this machine, or numbers in a test.
//!
//! ```
//! use soilbin_campaign::calibration::{calibrate, Plan, TrialOutcome};
//! // a "trial" whose angle rises as 25° + 40° per J/m², with a little seed scatter
//! let plan = Plan {
//!     lab_angles_deg: vec![38.5, 39.0, 39.2],
//!     levels: vec![0.0, 0.1],
//!     seeds_per_level: 2,
//!     max_added_levels: 4,
//! };
//! let c = calibrate(&plan, |batch| {
//!     Ok::<_, std::convert::Infallible>(batch.iter().map(|r| {
//!         let scatter = if r.seed % 2 == 0 { 0.2 } else { -0.2 };
//!         TrialOutcome::Measured(25.0 + 40.0 * r.surface_energy + scatter)
//!     }).collect())
//! }).unwrap();
//! // 38.9° needs γ = (38.9 − 25)/40 = 0.3475 J/m², found after widening the bracket
//! assert!((c.surface_energy.0 - 0.3475).abs() < 1e-3);
//! assert!((c.verification.mean - c.lab.mean).abs() < 0.5);
//! ```

pub mod file;
pub mod fit;
pub mod funnel;
pub mod local;
pub mod radii;
pub mod report;
pub mod trials;

pub use local::{run_campaign, CampaignError};

use fit::{fit, invert, stats, Fit, FitError, Level, Next, Stats};

/// What one trial is asked to do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrialRequest {
    /// Surface energy of the soil's self-interaction (J/m²).
    pub surface_energy: f64,
    /// The scene's seed.
    pub seed: u64,
    /// True for the verification trials at the calibrated value.
    pub verification: bool,
}

/// A measured trial: anything that carries an angle of repose.
pub trait Observation: Clone {
    /// The trial's angle of repose (deg).
    fn angle_deg(&self) -> f64;
}

impl Observation for f64 {
    fn angle_deg(&self) -> f64 {
        *self
    }
}

/// Soil that stayed in the funnel: particles held above the outlet of all.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Arching {
    /// Particles left above the outlet.
    pub held: usize,
    /// Particles in the trial.
    pub total: usize,
}

/// What one trial gave.
#[derive(Debug, Clone, PartialEq)]
pub enum TrialOutcome<T> {
    /// A heap, measured.
    Measured(T),
    /// The funnel arched: the level is above the funnel's reach and bounds the bracket from above.
    Arched(Arching),
}

/// One trial and what it gave.
#[derive(Debug, Clone, PartialEq)]
pub struct Trial<T> {
    /// What it was asked.
    pub request: TrialRequest,
    /// What it measured.
    pub result: T,
}

/// One trial whose funnel arched.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArchedTrial {
    /// What it was asked.
    pub request: TrialRequest,
    /// How much stayed in the funnel.
    pub arching: Arching,
}

/// The campaign's plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The lab's angles of repose (deg).
    pub lab_angles_deg: Vec<f64>,
    /// Surface-energy levels to start from (J/m²).
    pub levels: Vec<f64>,
    /// Trials (seeds 1, 2, …) per level; the verification runs as many fresh seeds (1001, …).
    pub seeds_per_level: u32,
    /// Most levels the bracket search may add.
    pub max_added_levels: u32,
}

/// A finished calibration.
#[derive(Debug, Clone)]
pub struct Calibration<T> {
    /// Every measured trial of the levels used, then the verification trials.
    pub trials: Vec<Trial<T>>,
    /// Trials whose funnel arched.
    pub arched: Vec<ArchedTrial>,
    /// The final fit.
    pub fit: Fit,
    /// Calibrated surface energy and its standard uncertainty (J/m²).
    pub surface_energy: (f64, f64),
    /// The lab's statistics.
    pub lab: Stats,
    /// The verification trials' statistics.
    pub verification: Stats,
}

impl<T: Observation> Calibration<T> {
    /// The levels of the measured, non-verification trials.
    pub fn levels(&self) -> Vec<Level> {
        levels_of(&self.trials)
    }
}

/// Why a calibration could not finish.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError<E: std::error::Error + 'static> {
    /// The trial runner failed.
    #[error(transparent)]
    Trials(E),
    /// The angles cannot be fitted or inverted.
    #[error(transparent)]
    Fit(#[from] FitError),
    /// Fewer than two levels measured and no arched level to search below.
    #[error("fewer than two surface-energy levels could be measured")]
    TooFewLevels,
    /// The bracket search ran out of levels.
    #[error("the lab mean {lab_mean:.2}° is still not bracketed after {added} added levels (measured: {measured}){arched}")]
    NotBracketed {
        /// The lab mean (deg).
        lab_mean: f64,
        /// Levels added.
        added: u32,
        /// The measured levels, in words.
        measured: String,
        /// The arched trials, in words ("" when none).
        arched: String,
    },
    /// A verification trial arched.
    #[error("the verification trial at {surface_energy:.3} J/m² (seed {seed}) arched: {held} of {total} particles stayed in the funnel")]
    VerificationArched {
        /// Its surface energy (J/m²).
        surface_energy: f64,
        /// Its seed.
        seed: u64,
        /// Particles held.
        held: usize,
        /// Particles in the trial.
        total: usize,
    },
    /// The runner answered a batch with another number of outcomes.
    #[error("the trial runner returned {got} outcomes for {asked} trials")]
    Count {
        /// Trials asked.
        asked: usize,
        /// Outcomes returned.
        got: usize,
    },
}

/// The levels (sorted by surface energy) of the non-verification trials.
pub fn levels_of<T: Observation>(trials: &[Trial<T>]) -> Vec<Level> {
    let mut g: Vec<f64> = trials
        .iter()
        .filter(|t| !t.request.verification)
        .map(|t| t.request.surface_energy)
        .collect();
    g.sort_by(f64::total_cmp);
    g.dedup();
    g.iter()
        .map(|&gamma| Level {
            surface_energy: gamma,
            angles: trials
                .iter()
                .filter(|t| !t.request.verification && t.request.surface_energy == gamma)
                .map(|t| t.result.angle_deg())
                .collect(),
        })
        .collect()
}

/// The requests of one level: seeds 1 … n (or 1001 … for the verification).
fn batch(surface_energy: f64, seeds: u32, verification: bool) -> Vec<TrialRequest> {
    let first = if verification { 1001 } else { 1 };
    (0..seeds as u64)
        .map(|k| TrialRequest {
            surface_energy,
            seed: first + k,
            verification,
        })
        .collect()
}

/// Runs the calibration of `plan`, handing batches of trials to `run_trials`.
pub fn calibrate<T, E, F>(
    plan: &Plan,
    mut run_trials: F,
) -> Result<Calibration<T>, CalibrationError<E>>
where
    T: Observation,
    E: std::error::Error + 'static,
    F: FnMut(&[TrialRequest]) -> Result<Vec<TrialOutcome<T>>, E>,
{
    let lab = stats(&plan.lab_angles_deg);
    let mut levels = plan.levels.clone();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    let mut trials: Vec<Trial<T>> = Vec::new();
    let mut arched: Vec<ArchedTrial> = Vec::new();
    let mut run = |requests: Vec<TrialRequest>,
                   trials: &mut Vec<Trial<T>>,
                   arched: &mut Vec<ArchedTrial>|
     -> Result<(), CalibrationError<E>> {
        let outcomes = run_trials(&requests).map_err(CalibrationError::Trials)?;
        if outcomes.len() != requests.len() {
            return Err(CalibrationError::Count {
                asked: requests.len(),
                got: outcomes.len(),
            });
        }
        for (request, o) in requests.into_iter().zip(outcomes) {
            match o {
                TrialOutcome::Measured(result) => trials.push(Trial { request, result }),
                TrialOutcome::Arched(arching) => arched.push(ArchedTrial { request, arching }),
            }
        }
        Ok(())
    };
    let first: Vec<TrialRequest> = levels
        .iter()
        .flat_map(|&g| batch(g, plan.seeds_per_level, false))
        .collect();
    run(first, &mut trials, &mut arched)?;
    let mut added = 0;
    let (fitted, gamma, sigma) = loop {
        match next_step(&trials, &arched, lab.mean)? {
            Step::Done(f, g, s) => {
                let stuck = lowest_arched(&arched);
                trials.retain(|t| t.request.surface_energy < stuck);
                break (f, g, s);
            }
            Step::Level(next) => {
                if added >= plan.max_added_levels {
                    return Err(not_bracketed(&trials, &arched, lab.mean, added));
                }
                added += 1;
                run(
                    batch(next, plan.seeds_per_level, false),
                    &mut trials,
                    &mut arched,
                )?;
            }
        }
    };
    // verification at the calibrated value, fresh seeds
    let before = arched.len();
    run(
        batch(gamma, plan.seeds_per_level, true),
        &mut trials,
        &mut arched,
    )?;
    if let Some(a) = arched.get(before) {
        return Err(CalibrationError::VerificationArched {
            surface_energy: a.request.surface_energy,
            seed: a.request.seed,
            held: a.arching.held,
            total: a.arching.total,
        });
    }
    let verification = stats(
        &trials
            .iter()
            .filter(|t| t.request.verification)
            .map(|t| t.result.angle_deg())
            .collect::<Vec<_>>(),
    );
    Ok(Calibration {
        trials,
        arched,
        fit: fitted,
        surface_energy: (gamma, sigma),
        lab,
        verification,
    })
}

/// The lowest surface energy at which a funnel arched (∞ when none did).
fn lowest_arched(arched: &[ArchedTrial]) -> f64 {
    arched
        .iter()
        .map(|a| a.request.surface_energy)
        .fold(f64::INFINITY, f64::min)
}

/// The trials below surface energy `stuck` (the levels the funnel can measure).
fn below<T: Observation>(trials: &[Trial<T>], stuck: f64) -> Vec<Trial<T>> {
    trials
        .iter()
        .filter(|t| t.request.surface_energy < stuck)
        .cloned()
        .collect()
}

/// What the bracket search does next.
enum Step {
    /// Calibrated: the fit, γ and its uncertainty.
    Done(Fit, f64, f64),
    /// Run this level and look again.
    Level(f64),
}

/// The bracket rule over the trials so far: a level where any seed arched is above the funnel's
/// reach and bounds the bracket instead; between the highest measurable level and the lowest arched
/// one the next level goes halfway, or a quarter of the way up from zero (cohesion acts strongly: the
/// useful range is often far below).
fn next_step<T: Observation, E: std::error::Error + 'static>(
    trials: &[Trial<T>],
    arched: &[ArchedTrial],
    target: f64,
) -> Result<Step, CalibrationError<E>> {
    let stuck = lowest_arched(arched);
    let levels = levels_of(&below(trials, stuck));
    let below_stuck = |top: f64| {
        if top <= 0.0 {
            0.25 * stuck
        } else {
            0.5 * (top + stuck)
        }
    };
    if levels.len() < 2 {
        if !stuck.is_finite() {
            return Err(CalibrationError::TooFewLevels);
        }
        let top = levels.last().map(|l| l.surface_energy).unwrap_or(0.0);
        return Ok(Step::Level(below_stuck(top)));
    }
    let f = fit(&levels)?;
    Ok(match invert(&f, target)? {
        Next::Calibrated {
            surface_energy,
            uncertainty,
        } => Step::Done(f, surface_energy, uncertainty),
        Next::AddLevel(g) if g >= stuck => Step::Level(below_stuck(f.range.1)),
        Next::AddLevel(g) => Step::Level(g),
    })
}

/// The error of a bracket search that ran out of levels, with what was measured and what arched.
fn not_bracketed<T: Observation, E: std::error::Error + 'static>(
    trials: &[Trial<T>],
    arched: &[ArchedTrial],
    lab_mean: f64,
    added: u32,
) -> CalibrationError<E> {
    let measured = levels_of(&below(trials, lowest_arched(arched)))
        .iter()
        .map(|l| {
            format!(
                "{:.2}° at {:.3} J/m²",
                stats(&l.angles).mean,
                l.surface_energy
            )
        })
        .collect::<Vec<_>>()
        .join(", ");
    let a = arched
        .iter()
        .map(|a| {
            format!(
                "{:.3} J/m² seed {}: {} of {} particles stayed in the funnel",
                a.request.surface_energy, a.request.seed, a.arching.held, a.arching.total
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    CalibrationError::NotBracketed {
        lab_mean,
        added,
        measured,
        arched: if a.is_empty() {
            String::new()
        } else {
            format!("; arched: {a}")
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(levels: Vec<f64>) -> Plan {
        Plan {
            lab_angles_deg: vec![38.81, 39.63, 38.85, 39.15, 38.73],
            levels,
            seeds_per_level: 2,
            max_added_levels: 4,
        }
    }

    /// Levels whose funnel arches (γ ≥ 0.4) bound the bracket: the search halves towards them and
    /// calibrates inside, never at an arched level.
    #[test]
    fn arched_levels_bound_the_bracket() {
        let mut asked = Vec::new();
        let c = calibrate(&plan(vec![0.0, 0.8]), |batch| {
            asked.extend(batch.iter().map(|r| r.surface_energy));
            Ok::<_, std::convert::Infallible>(
                batch
                    .iter()
                    .map(|r| {
                        if r.surface_energy >= 0.4 {
                            TrialOutcome::Arched(Arching {
                                held: 900,
                                total: 1000,
                            })
                        } else {
                            TrialOutcome::Measured(30.0 + 30.0 * r.surface_energy)
                        }
                    })
                    .collect(),
            )
        })
        .unwrap();
        let g = c.surface_energy.0;
        assert!((g - (39.034 - 30.0) / 30.0).abs() < 1e-2, "{g}");
        assert!(c.trials.iter().all(|t| t.request.surface_energy < 0.4));
        assert!(
            asked.contains(&0.2),
            "a quarter of the way to the arched 0.8: {asked:?}"
        );
        assert_eq!(c.arched.len(), 6, "0.8, 0.7 and 0.45, two seeds each");
    }

    /// A lab angle below the cohesionless trials cannot be reached: the error says so.
    #[test]
    fn unreachable_lab_angle_is_an_error() {
        let e = calibrate(&plan(vec![0.0, 0.5]), |batch| {
            Ok::<_, std::convert::Infallible>(
                batch
                    .iter()
                    .map(|r| TrialOutcome::Measured(45.0 + 10.0 * r.surface_energy))
                    .collect(),
            )
        })
        .unwrap_err();
        assert!(e.to_string().contains("below the cohesionless"), "{e}");
    }

    /// A runner answering with too few outcomes is caught.
    #[test]
    fn runner_must_answer_every_request() {
        let e = calibrate(&plan(vec![0.0, 0.5]), |_| {
            Ok::<Vec<TrialOutcome<f64>>, std::convert::Infallible>(vec![])
        })
        .unwrap_err();
        assert!(matches!(e, CalibrationError::Count { got: 0, .. }), "{e}");
    }
}
