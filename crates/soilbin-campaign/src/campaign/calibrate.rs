//! The `Calibrate` analysis: response surfaces of the targeted responses over the design, their
//! inversion for the parameters that meet the targets (or, with fewer targets than parameters, the
//! family of solutions), the calibrated material file, and — once verification trials at the
//! calibrated point have run (`campaign verify`) — the equivalence test of each response against
//! its target and the seeds a test of the asked power needs.

use super::file::{CalibrateDef, CampaignFile, Scale, SurrogateDef};
use super::gp::GaussianProcess;
use super::inversion::{invert, iso_curve, Goal, ResponseModel, Surface};
use super::material::material_file;
use super::plan::Manifest;
use super::profile::{intervals, unbounded, Interval};
use super::stats::{seeds_for_power, tost, Sample, Tost};
use crate::error::PlanError;
use soilbin_log::plot::{plot_series, Series};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Per trial, its responses (None: not finished).
pub type Results = [Option<BTreeMap<String, f64>>];

/// What the targets say about the parameters.
#[derive(Debug, Clone, PartialEq)]
pub enum Found {
    /// One point: the values, their standard errors, and the parameters whose value lies on the
    /// tested range's edge (the range should be widened there).
    Point {
        /// Calibrated values.
        values: Vec<f64>,
        /// Their standard errors.
        se: Vec<f64>,
        /// χ² of the targets there.
        chi2: f64,
        /// Parameters on the edge of their range.
        on_edge: Vec<String>,
        /// With one or two parameters, each one's profile interval (Δχ² = 1, about 68 %) in its
        /// own unit: where the linearised standard errors fail (targets whose curves touch or cross
        /// at a shallow angle), this still says how far the targets bound it ([`super::profile`]).
        profile: Vec<Interval>,
        /// With two parameters, the correlation of their estimates (near ±1: the targets barely
        /// tell them apart, the calibrated values move together along a ridge).
        correlation: Option<f64>,
    },
    /// A family of solutions: fewer targets than parameters. For two parameters and one target,
    /// the iso-response curve in the parameters' values.
    Family {
        /// The curve, where traced.
        curve: Vec<(f64, f64)>,
        /// What is needed.
        message: String,
    },
    /// The design does not determine the surfaces.
    Undetermined(String),
}

/// A verification's test of one response.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// The response.
    pub response: String,
    /// The simulated sample at the calibrated point.
    pub simulated: Sample,
    /// The test.
    pub tost: Tost,
    /// Seeds a test of the asked power needs, when the margin allows it.
    pub seeds_needed: Option<u32>,
}

/// A targeted response's fitted model.
#[derive(Debug, Clone, PartialEq)]
pub enum Fitted {
    /// The quadratic response surface.
    Quadratic(Surface),
    /// The Gaussian process.
    GaussianProcess(GaussianProcess),
}

impl Fitted {
    /// The model the inversion uses.
    pub fn model(&self) -> &dyn ResponseModel {
        match self {
            Fitted::Quadratic(s) => s,
            Fitted::GaussianProcess(g) => g,
        }
    }

    /// Fits `kind` to the design points, the quadratic weighing each by its seeds (`weights`, the
    /// process takes the means as they are); None when they do not determine it ([`why_not`]).
    fn fit(kind: SurrogateDef, pts: &[(Vec<f64>, f64)], weights: &[f64]) -> Option<Fitted> {
        match kind {
            SurrogateDef::Quadratic => Surface::fit_weighted(pts, weights).map(Fitted::Quadratic),
            SurrogateDef::GaussianProcess => GaussianProcess::fit(pts).map(Fitted::GaussianProcess),
        }
    }
}

/// Why `n` design points in `k` parameters do not determine a model of `kind`.
fn why_not(kind: SurrogateDef, n: usize, k: usize) -> String {
    match kind {
        SurrogateDef::Quadratic => format!(
            "{n} finished design points do not determine a quadratic surface in {k} parameters (it needs {} points over at least three levels of each: Grid(3), BoxBehnken or a LatinHypercube; or say surrogate: GaussianProcess)",
            (k + 1) * (k + 2) / 2 + 1
        ),
        SurrogateDef::GaussianProcess => format!(
            "{n} finished design points with distinct responses do not determine a Gaussian process (it needs at least 3)"
        ),
    }
}

/// What the calibration found.
#[derive(Debug, Clone)]
pub struct Calibrated {
    /// The responses' models, by response.
    pub surfaces: BTreeMap<String, Fitted>,
    /// The parameters.
    pub found: Found,
    /// The verification's verdicts (none before `campaign verify` trials have run).
    pub verdicts: Vec<Verdict>,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// Each design point's (unit coordinates, mean response) over its seeds, verification trials left
/// out (a failed verification's trials are design trials: `campaign verify` refined the design
/// with them); each point's weight, its seeds over the fewest any point has.
fn design_points(m: &Manifest, results: &Results, name: &str) -> (Vec<(Vec<f64>, f64)>, Vec<f64>) {
    let mut by: BTreeMap<usize, (Vec<f64>, Vec<f64>)> = BTreeMap::new();
    for (t, r) in m.trials.iter().zip(results) {
        if t.verification {
            continue;
        }
        if let Some(v) = r.as_ref().and_then(|r| r.get(name)) {
            by.entry(t.point)
                .or_insert_with(|| (t.u.clone(), vec![]))
                .1
                .push(*v);
        }
    }
    let fewest = by.values().map(|(_, ys)| ys.len()).min().unwrap_or(1) as f64;
    let weights = by
        .values()
        .map(|(_, ys)| ys.len() as f64 / fewest)
        .collect();
    let points = by
        .into_values()
        .map(|(u, ys)| (u, ys.iter().sum::<f64>() / ys.len() as f64))
        .collect();
    (points, weights)
}

/// d value / d u of a parameter at fraction u.
fn value_slope(q: &super::file::ParameterDef, u: f64) -> f64 {
    let (lo, hi) = q.range;
    match q.scale {
        Scale::Linear => hi - lo,
        Scale::Log => q.value(u) * (hi / lo).ln(),
    }
}

/// Runs the calibration analysis into `out`.
pub fn calibrate(
    out: &Path,
    c: &CampaignFile,
    cal: &CalibrateDef,
    m: &Manifest,
    results: &Results,
    first_scene: &Path,
) -> Result<Calibrated, PlanError> {
    let k = c.parameters.len();
    let mut surfaces = BTreeMap::new();
    let mut undetermined = Vec::new();
    for name in cal.targets.keys() {
        let (pts, weights) = design_points(m, results, name);
        match Fitted::fit(cal.surrogate, &pts, &weights) {
            Some(s) => {
                surfaces.insert(name.clone(), s);
            }
            None => undetermined.push(format!("{name}: {}", why_not(cal.surrogate, pts.len(), k))),
        }
    }
    let found = if !undetermined.is_empty() {
        Found::Undetermined(undetermined.join("; "))
    } else if cal.targets.len() >= k {
        let goals: Vec<Goal> = cal
            .targets
            .iter()
            .map(|(name, t)| Goal {
                surface: surfaces[name].model(),
                target: t.sample().mean,
                target_se: t.standard_error(),
            })
            .collect();
        match invert(&goals, k) {
            Some(inv) => Found::Point {
                profile: intervals(&goals, &inv.u, 1.0)
                    .unwrap_or_default()
                    .into_iter()
                    .zip(&c.parameters)
                    .map(|(v, q)| Interval {
                        lo: q.value(v.lo),
                        hi: q.value(v.hi),
                        ..v
                    })
                    .collect(),
                values: c
                    .parameters
                    .iter()
                    .zip(&inv.u)
                    .map(|(q, u)| q.value(*u))
                    .collect(),
                se: (0..k)
                    .map(|i| {
                        inv.covariance[i][i].max(0.0).sqrt()
                            * value_slope(&c.parameters[i], inv.u[i])
                    })
                    .collect(),
                chi2: inv.chi2,
                on_edge: inv
                    .on_boundary
                    .iter()
                    .map(|&i| c.parameters[i].label().to_string())
                    .collect(),
                correlation: (k == 2).then(|| inv.correlation(0, 1)),
            },
            None => Found::Undetermined("the inversion failed".into()),
        }
    } else if let Some((name, t)) = cal.targets.iter().next() {
        let curve = if k == 2 {
            iso_in_values(c, surfaces[name].model(), t.sample().mean)
        } else {
            vec![]
        };
        Found::Family {
            curve,
            message: format!(
                "{} target(s) for {k} parameters fix a {}-dimensional family of solutions, not a point: a second response with a target is needed (e.g. the bulk density beside the angle of repose)",
                cal.targets.len(),
                k - cal.targets.len()
            ),
        }
    } else {
        // a campaign file's targets are checked non-empty when read; one edited in the campaign
        // folder afterwards is answered, not a panic
        Found::Undetermined("the campaign names no target to calibrate against".into())
    };
    let verdicts = verdicts(cal, m, results);
    let mut files = Vec::new();
    write_outputs(
        out,
        c,
        cal,
        &surfaces,
        &found,
        &verdicts,
        first_scene,
        &mut files,
    )?;
    Ok(Calibrated {
        surfaces,
        found,
        verdicts,
        files,
    })
}

/// The equivalence tests of the verification trials, one a target.
fn verdicts(cal: &CalibrateDef, m: &Manifest, results: &Results) -> Vec<Verdict> {
    cal.targets
        .iter()
        .filter_map(|(name, t)| {
            let sim: Vec<f64> = m
                .trials
                .iter()
                .zip(results)
                .filter(|(tr, _)| tr.verification)
                .filter_map(|(_, r)| r.as_ref().and_then(|r| r.get(name)).copied())
                .collect();
            if sim.len() < 2 {
                return None;
            }
            let s = Sample::of(&sim);
            let lab = t.sample();
            Some(Verdict {
                response: name.clone(),
                simulated: s,
                tost: tost(s, lab, t.margin(), cal.alpha),
                seeds_needed: seeds_for_power(s.sd, lab, t.margin(), cal.alpha, cal.power),
            })
        })
        .collect()
}

#[allow(clippy::too_many_arguments)]
fn write_outputs(
    out: &Path,
    c: &CampaignFile,
    cal: &CalibrateDef,
    surfaces: &BTreeMap<String, Fitted>,
    found: &Found,
    verdicts: &[Verdict],
    first_scene: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<(), PlanError> {
    let io = |path: PathBuf| move |source| PlanError::Io { path, source };
    let mut md = format!(
        "# {} — calibration\n\nSurrogate: {:?} (R² of the quadratic's fit; leave-one-out R² of a Gaussian process; s the points' scatter about it).\n\n| response | target | R² | s |\n|---|---|---|---|\n",
        c.name, cal.surrogate
    );
    for (name, t) in &cal.targets {
        let (r2, sd) = surfaces
            .get(name)
            .map(|x| (x.model().skill(), x.model().noise_sd()))
            .unwrap_or((f64::NAN, f64::NAN));
        let _ = writeln!(md, "| {name} | {} | {r2:.4} | {sd:.4} |", t.describe());
    }
    match found {
        Found::Point {
            values,
            se,
            chi2,
            on_edge,
            profile,
            correlation,
        } => {
            md.push_str("\n| parameter | calibrated | standard error | profile interval (Δχ² = 1) |\n|---|---|---|---|\n");
            for (i, ((q, v), e)) in c.parameters.iter().zip(values).zip(se).enumerate() {
                let p = profile
                    .get(i)
                    .map(Interval::describe)
                    .unwrap_or_else(|| "—".into());
                let e = if e.is_finite() {
                    format!("{e:.6}")
                } else {
                    "none (singular)".into()
                };
                let _ = writeln!(md, "| {} | {v:.6} | {e} | {p} |", q.label());
            }
            let labels: Vec<&str> = c.parameters.iter().map(|q| q.label()).collect();
            if let Some(why) = unbounded(&labels, profile) {
                let _ = writeln!(md, "\n{why}.");
            }
            let _ = writeln!(
                md,
                "\nχ² of the targets at the calibrated point: {chi2:.3}."
            );
            if let Some(r) = correlation {
                let _ = writeln!(md, "{}", correlation_line(*r));
                crossing_curves(out, c, cal, surfaces, values, files)?;
            }
            if !on_edge.is_empty() {
                let _ = writeln!(
                    md,
                    "On the edge of the tested range: {} — widen the range and plan again.",
                    on_edge.join(", ")
                );
            }
            let json = serde_json::json!({ "values": values, "se": se }).to_string();
            let p = out.join("calibrated.json");
            std::fs::write(&p, json).map_err(io(p.clone()))?;
            files.push(p);
            let mat = material_file(c, values, first_scene)?;
            let p = out.join(format!("{}-calibrated.ron", c.name));
            std::fs::write(&p, mat).map_err(io(p.clone()))?;
            files.push(p);
        }
        Found::Family { curve, message } => {
            let _ = writeln!(md, "\n{message}.");
            if !curve.is_empty() {
                let p = out.join("iso-response.csv");
                let mut csv = format!("{},{}\n", c.parameters[0].label(), c.parameters[1].label());
                for (a, b) in curve {
                    let _ = writeln!(csv, "{a},{b}");
                }
                std::fs::write(&p, csv).map_err(io(p.clone()))?;
                files.push(p);
                let plot = out.join("iso-response.png");
                let series = [Series {
                    name: "meets the target".into(),
                    points: curve.clone(),
                }];
                plot_series(
                    &series,
                    &[],
                    (c.parameters[0].label(), c.parameters[1].label()),
                    &plot,
                    "The family of solutions",
                    false,
                )
                .map_err(|e| PlanError::Log(e.to_string()))?;
                files.push(plot);
            }
        }
        Found::Undetermined(why) => {
            let _ = writeln!(md, "\nNo calibration: {why}.");
        }
    }
    md.push_str(&verdict_table(verdicts));
    let p = out.join("calibration.md");
    std::fs::write(&p, md).map_err(io(p.clone()))?;
    files.push(p);
    Ok(())
}

/// The correlation of two calibrated values, or why there is none: at a point where the targets'
/// gradients are parallel (their curves touch) Jᵀ W J is singular.
fn correlation_line(r: f64) -> String {
    if r.is_finite() {
        format!("Correlation of the two calibrated values: {r:+.3}.")
    } else {
        "No standard errors or correlation: the targets' gradients are parallel at the calibrated point (their curves touch there), so the linearisation is singular; the profile intervals still hold.".into()
    }
}

/// The curve ŷ = `target` of a two-parameter model, in the parameters' own values.
fn iso_in_values(c: &CampaignFile, model: &dyn ResponseModel, target: f64) -> Vec<(f64, f64)> {
    iso_curve(model, target, 100)
        .into_iter()
        .map(|(a, b)| (c.parameters[0].value(a), c.parameters[1].value(b)))
        .collect()
}

/// With two parameters: each target's iso-response curve in the parameters' values
/// (`iso-targets.csv`, `iso-targets.png`), crossing at the calibrated point — where they cross at a
/// shallow angle the targets barely tell the parameters apart.
fn crossing_curves(
    out: &Path,
    c: &CampaignFile,
    cal: &CalibrateDef,
    surfaces: &BTreeMap<String, Fitted>,
    values: &[f64],
    files: &mut Vec<PathBuf>,
) -> Result<(), PlanError> {
    let io = |path: PathBuf| move |source| PlanError::Io { path, source };
    let (a, b) = (c.parameters[0].label(), c.parameters[1].label());
    let mut csv = format!("response,{a},{b}\n");
    let mut series = Vec::new();
    for (name, t) in &cal.targets {
        let Some(s) = surfaces.get(name) else {
            continue;
        };
        let points = iso_in_values(c, s.model(), t.sample().mean);
        for (x, y) in &points {
            let _ = writeln!(csv, "{name},{x},{y}");
        }
        series.push(Series {
            name: format!("{name} = {}", t.describe()),
            points,
        });
    }
    let p = out.join("iso-targets.csv");
    std::fs::write(&p, csv).map_err(io(p.clone()))?;
    files.push(p);
    let plot = out.join("iso-targets.png");
    let mark = [("calibrated".to_string(), values[0], values[1])];
    plot_series(&series, &mark, (a, b), &plot, "Each target's curve", false)
        .map_err(|e| PlanError::Log(e.to_string()))?;
    files.push(plot);
    Ok(())
}

/// The verification's table (or how to get one).
fn verdict_table(verdicts: &[Verdict]) -> String {
    let mut md = String::new();
    if verdicts.is_empty() {
        md.push_str("\nNo verification yet: `soilbin campaign verify DIR` adds trials with fresh seeds at the calibrated point.\n");
    } else {
        md.push_str("\n| response | verification (mean ± SD, n) | difference, 90 % interval | margin | TOST | seeds for the power |\n|---|---|---|---|---|---|\n");
        for v in verdicts {
            let t = &v.tost;
            let _ = writeln!(
                md,
                "| {} | {:.4} ± {:.4} ({}) | {:+.4} [{:+.4}, {:+.4}] | ±{} | {} (p = {:.3}) | {} |",
                v.response,
                v.simulated.mean,
                v.simulated.sd,
                v.simulated.n,
                t.difference,
                t.interval.0,
                t.interval.1,
                t.margin,
                if t.equivalent {
                    "equivalent"
                } else {
                    "not shown equivalent"
                },
                t.p,
                v.seeds_needed
                    .map(|n| n.to_string())
                    .unwrap_or_else(|| "the lab's scatter uses up the margin".into())
            );
        }
    }
    md
}

impl Calibrated {
    /// The findings as `soilbin campaign analyse` prints them: the point with its standard errors
    /// (and the parameters on the tested range's edge), the family, or why there is none; then each
    /// verification's equivalence test.
    pub fn report(&self) -> String {
        use std::fmt::Write as _;
        let mut out = String::new();
        match &self.found {
            Found::Point {
                values,
                se,
                on_edge,
                profile,
                correlation,
                ..
            } => {
                let v: Vec<String> = values
                    .iter()
                    .zip(se)
                    .map(|(v, e)| {
                        if e.is_finite() {
                            format!("{v:.6} ± {e:.6}")
                        } else {
                            format!("{v:.6} (no standard error)")
                        }
                    })
                    .collect();
                let _ = writeln!(out, "calibrated: {}", v.join(", "));
                if !profile.is_empty() {
                    let p: Vec<String> = profile.iter().map(Interval::describe).collect();
                    let _ = writeln!(out, "profile intervals (Δχ² = 1): {}", p.join(", "));
                    if profile.iter().any(|v| v.open_lo || v.open_hi) {
                        let _ = writeln!(out, "not bounded inside the tested range: the calibrated values are one of a family (analysis/calibration.md)");
                    }
                }
                if let Some(r) = correlation {
                    let _ = writeln!(out, "{}", correlation_line(*r));
                }
                if !on_edge.is_empty() {
                    let _ = writeln!(
                        out,
                        "on the edge of the tested range: {}",
                        on_edge.join(", ")
                    );
                }
            }
            Found::Family { message, .. } => {
                let _ = writeln!(out, "{message}");
            }
            Found::Undetermined(why) => {
                let _ = writeln!(out, "no calibration: {why}");
            }
        }
        for v in &self.verdicts {
            let t = &v.tost;
            let _ = writeln!(
                out,
                "verification of {}: {:.4} against the target, difference {:+.4} in [{:+.4}, {:+.4}], margin ±{}: {}",
                v.response,
                v.simulated.mean,
                t.difference,
                t.interval.0,
                t.interval.1,
                t.margin,
                if t.equivalent {
                    "equivalent (TOST)"
                } else {
                    "not shown equivalent (TOST)"
                }
            );
        }
        out
    }
}
