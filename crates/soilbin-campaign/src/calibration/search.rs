//! The calibration's search: trials at the starting levels, the bracket widened (or bounded by
//! arched levels) until it holds the lab mean, filled to the levels asked, the inversion, and the
//! verification's rounds — a failed equivalence test turns its trials into a level and the search
//! goes on around it.

use super::fit::{fit, invert, stats, Fit, Next, Stats};
use super::{
    levels_of, ArchedTrial, Calibration, CalibrationError, Observation, Plan, Trial, TrialOutcome,
    TrialRequest,
};

/// The requests of one level: seeds `first`, `first` + 1, …
fn batch(surface_energy: f64, seeds: u32, verification: bool, first: u64) -> Vec<TrialRequest> {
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
    let mut run =
        |requests: Vec<TrialRequest>, trials: &mut Vec<Trial<T>>, arched: &mut Vec<ArchedTrial>| {
            run_into(&mut run_trials, requests, trials, arched)
        };
    let first: Vec<TrialRequest> = levels
        .iter()
        .flat_map(|&g| batch(g, plan.seeds_per_level, false, 1))
        .collect();
    run(first, &mut trials, &mut arched)?;
    let lab_se = lab.sd / (lab.n as f64).sqrt();
    let (mut added, mut failed, mut verification_seeds_used) = (0, 0, 0u64);
    loop {
        let (f, gamma, sigma) = match next_step(&trials, &arched, lab.mean)? {
            Step::Done(f, g, s) => (f, g, s),
            Step::Level(next) => {
                if added >= plan.max_added_levels {
                    return Err(not_bracketed(&trials, &arched, lab.mean, added));
                }
                added += 1;
                run(
                    batch(next, plan.seeds_per_level, false, 1),
                    &mut trials,
                    &mut arched,
                )?;
                continue;
            }
        };
        let stuck = lowest_arched(&arched);
        if let Some(g) =
            fill_level(plan, &trials, stuck, gamma).filter(|_| added < plan.max_added_levels)
        {
            added += 1;
            run(
                batch(g, plan.seeds_per_level, false, 1),
                &mut trials,
                &mut arched,
            )?;
            continue;
        }
        // verification at the calibrated value, fresh seeds
        let n = verification_seeds(plan, &f, &lab);
        let before = (arched.len(), trials.len());
        run(
            batch(gamma, n, true, 1001 + verification_seeds_used),
            &mut trials,
            &mut arched,
        )?;
        verification_seeds_used += n as u64;
        if let Some(a) = arched.get(before.0) {
            return Err(CalibrationError::VerificationArched {
                surface_energy: a.request.surface_energy,
                seed: a.request.seed,
                held: a.arching.held,
                total: a.arching.total,
            });
        }
        let angles: Vec<f64> = trials[before.1..]
            .iter()
            .map(|t| t.result.angle_deg())
            .collect();
        let test = equivalence(plan, &angles);
        if test.is_some_and(|t| !t.equivalent) && added < plan.max_added_levels {
            // not shown equivalent: the verification's trials become a level at the calibrated value,
            // and the fit is refined around it
            for t in &mut trials[before.1..] {
                t.request.verification = false;
            }
            added += 1;
            failed += 1;
            continue;
        }
        trials.retain(|t| t.request.surface_energy < stuck);
        let verification = stats(&angles);
        let from_lab = lab_se / f.slope(gamma).abs().max(1e-300);
        return Ok(Calibration {
            trials,
            arched,
            surface_energy: (gamma, sigma.hypot(from_lab)),
            uncertainty_parts: (sigma, from_lab),
            fit: f,
            lab,
            verification,
            tost: test,
            failed_verifications: failed,
        });
    }
}

/// Runs `requests` with the caller's runner and files the outcomes.
fn run_into<T, E, F>(
    run_trials: &mut F,
    requests: Vec<TrialRequest>,
    trials: &mut Vec<Trial<T>>,
    arched: &mut Vec<ArchedTrial>,
) -> Result<(), CalibrationError<E>>
where
    E: std::error::Error + 'static,
    F: FnMut(&[TrialRequest]) -> Result<Vec<TrialOutcome<T>>, E>,
{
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
}

/// The level that fills the bracket when it holds fewer levels than the plan asks (None: enough,
/// or the gap would repeat a level).
fn fill_level<T: Observation>(
    plan: &Plan,
    trials: &[Trial<T>],
    stuck: f64,
    gamma: f64,
) -> Option<f64> {
    let inside: Vec<f64> = levels_of(&below(trials, stuck))
        .iter()
        .map(|l| l.surface_energy)
        .collect();
    let g = gap_around(&inside, gamma);
    let new = inside
        .iter()
        .all(|x| (x - g).abs() > 1e-9 * (1.0 + g.abs()));
    ((inside.len() as u32) < plan.levels_inside && new).then_some(g)
}

/// The verification's equivalence test against the lab samples, with a plan for it and two or more
/// verification angles.
fn equivalence(plan: &Plan, angles: &[f64]) -> Option<crate::campaign::stats::Tost> {
    let eq = plan.equivalence.filter(|_| angles.len() >= 2)?;
    let sample = crate::campaign::stats::Sample::of;
    Some(crate::campaign::stats::tost(
        sample(angles),
        sample(&plan.lab_angles_deg),
        eq.margin_deg,
        eq.alpha,
    ))
}

/// The level to add between the measured levels `g` (sorted) around the calibrated value: the
/// midpoint of the gap holding it (the wider neighbour gap when it sits on a level).
fn gap_around(g: &[f64], gamma: f64) -> f64 {
    let k = g
        .partition_point(|x| *x <= gamma)
        .clamp(1, g.len().max(2) - 1);
    let (lo, hi) = (g[k - 1], g.get(k).copied().unwrap_or(g[k - 1]));
    if gamma > lo && gamma < hi || k < 2 {
        return 0.5 * (lo + hi);
    }
    let left = (g[k - 2], lo);
    if left.1 - left.0 > hi - lo {
        0.5 * (left.0 + left.1)
    } else {
        0.5 * (lo + hi)
    }
}

/// Seeds of a verification round: those a TOST of the asked power needs at the measured seed
/// scatter (clamped to [seeds per level, the most a round]), or the seeds per level.
fn verification_seeds(plan: &Plan, f: &Fit, lab: &Stats) -> u32 {
    let Some(eq) = plan.equivalence else {
        return plan.seeds_per_level;
    };
    if f.seed_sd <= 0.0 {
        return plan.seeds_per_level;
    }
    let measured = crate::campaign::stats::Sample {
        n: lab.n as f64,
        mean: lab.mean,
        sd: lab.sd,
    };
    crate::campaign::stats::seeds_for_power(f.seed_sd, measured, eq.margin_deg, eq.alpha, eq.power)
        .unwrap_or(eq.max_seeds)
        .clamp(plan.seeds_per_level, eq.max_seeds.max(plan.seeds_per_level))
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
