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
//!     ..Plan::default()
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
mod search;
pub mod trials;

pub use search::calibrate;

pub use local::{run_campaign, CampaignError};

use fit::{Fit, FitError, Level, Stats};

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
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Plan {
    /// The lab's angles of repose (deg).
    pub lab_angles_deg: Vec<f64>,
    /// Surface-energy levels to start from (J/m²).
    pub levels: Vec<f64>,
    /// Trials (seeds 1, 2, …) per level; the verification runs as many fresh seeds (1001, …) or, with
    /// an equivalence test, as many as its power needs.
    pub seeds_per_level: u32,
    /// Most levels the search may add (to bracket, to fill the bracket, after a failed verification).
    pub max_added_levels: u32,
    /// Levels the fit's range must hold once it brackets the lab mean (0: the bracket alone, as
    /// campaign files before this field): added in the gap around the calibrated value, so the fit
    /// can show curvature.
    pub levels_inside: u32,
    /// The verification's equivalence test against the lab samples (None: reported, not tested).
    pub equivalence: Option<Equivalence>,
}

/// The verification's two one-sided tests against the lab samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Equivalence {
    /// Margin ±δ (deg).
    pub margin_deg: f64,
    /// Level α.
    pub alpha: f64,
    /// Power the verification's seeds are sized for.
    pub power: f64,
    /// Most verification seeds a round.
    pub max_seeds: u32,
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
    /// The verification trials' statistics (the last round's).
    pub verification: Stats,
    /// The calibrated value's uncertainty in parts: through the fit (seed scatter and the surface's
    /// own misfit) and from the lab mean's standard error (J/m²).
    pub uncertainty_parts: (f64, f64),
    /// The last verification's equivalence test, with an equivalence plan and two or more seeds.
    pub tost: Option<crate::campaign::stats::Tost>,
    /// Verifications that failed the test and became levels (the bracket refined around them).
    pub failed_verifications: u32,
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

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(levels: Vec<f64>) -> Plan {
        Plan {
            lab_angles_deg: vec![38.81, 39.63, 38.85, 39.15, 38.73],
            levels,
            seeds_per_level: 2,
            max_added_levels: 4,
            ..Plan::default()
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

    /// A curved response bracketed by two levels: the line's answer fails the equivalence test, its
    /// verification becomes a level, and the curve fitted through three levels passes.
    #[test]
    fn a_failed_verification_refines_the_fit() {
        let truth = |g: f64| 30.0 + 40.0 * g - 60.0 * g * g;
        let plan = Plan {
            lab_angles_deg: vec![33.5, 34.0, 34.5, 34.0],
            levels: vec![0.0, 0.5],
            seeds_per_level: 2,
            max_added_levels: 3,
            levels_inside: 0,
            equivalence: Some(Equivalence {
                margin_deg: 1.0,
                alpha: 0.05,
                power: 0.8,
                max_seeds: 6,
            }),
        };
        let c = calibrate(&plan, |batch| {
            Ok::<_, std::convert::Infallible>(
                batch
                    .iter()
                    .map(|r| {
                        let noise = if r.seed % 2 == 0 { 0.3 } else { -0.3 };
                        TrialOutcome::Measured(truth(r.surface_energy) + noise)
                    })
                    .collect(),
            )
        })
        .unwrap();
        assert!(c.failed_verifications >= 1);
        assert!(c.fit.quadratic);
        let root = (40.0 - (1600.0f64 - 960.0).sqrt()) / 120.0;
        assert!(
            (c.surface_energy.0 - root).abs() < 0.5 * c.surface_energy.1,
            "{:?} against {root}",
            c.surface_energy
        );
        // every verification round had fresh seeds
        let mut seeds: Vec<u64> = c
            .trials
            .iter()
            .filter(|t| t.request.seed > 1000)
            .map(|t| t.request.seed)
            .collect();
        let n = seeds.len();
        seeds.sort_unstable();
        seeds.dedup();
        assert_eq!(seeds.len(), n);
        assert!(c.tost.unwrap().equivalent);
        let (fit, lab) = c.uncertainty_parts;
        assert!(fit > 0.0 && lab > 0.0 && (c.surface_energy.1 - fit.hypot(lab)).abs() < 1e-15);
    }
}
