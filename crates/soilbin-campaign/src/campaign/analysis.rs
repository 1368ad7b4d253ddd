//! What `campaign analyse` computes from the finished trials, never running one:
//! - the responses' table (`analysis/responses.csv`, one row a trial);
//! - for `Sensitivity`: per response, the elasticities at the centre of the ranges,
//!   E_j = (∂y/∂x_j)(x_j,c / y_c), from a least-squares plane y = b0 + Σ b_j x_j over the design points
//!   (seeds averaged), with 95 % intervals from the fit's standard errors (Student's t); with a Morris
//!   design also μ*_j = mean |EE_j| and σ_j = SD(EE_j) of the elementary effects
//!   EE_j = (y(x + Δe_j) − y(x)) / Δ in fractions of the range (Morris 1991; Campolongo et al. 2007);
//!   `analysis/sensitivity.md` and a tornado plot a response (`analysis/tornado-<name>.png`);
//!   and an error budget: each range read as a rectangular distribution of the input (GUM, JCGM
//!   100:2008 §4.3.7), its standard uncertainty contribution u_j = |b_j| (hi_j − lo_j) / (2√3), the
//!   combined u_c = √(Σ u_j²) (§5.1.2, the inputs independent) and the interval y_c ± 2u_c;
//! - for `Calibrate`: see [`super::calibrate`].

use super::design::{morris_delta, DesignDef};
use super::file::{AnalysisDef, CampaignFile};
use super::linalg::least_squares;
use super::plan::campaign_of;
use super::plan::Manifest;
use super::trial::read_result;
use crate::calibration::fit::t975;
use crate::error::PlanError;
use soilbin_log::plot::{tornado, Bar};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One response's sensitivity to one parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensitivity {
    /// The parameter's label.
    pub parameter: String,
    /// Elasticity at the centre, and its 95 % half-interval.
    pub elasticity: (f64, f64),
    /// The plane's change of the response over the parameter's range, low to high.
    pub swing: (f64, f64),
    /// Morris μ* and σ (fractions of the range), with a Morris design.
    pub morris: Option<(f64, f64)>,
    /// The standard uncertainty the parameter's range gives the response, the range read as a
    /// rectangular distribution: |b_j| (hi − lo) / (2√3).
    pub uncertainty: f64,
}

/// The combined standard uncertainty of a response from its sensitivities: √(Σ u_j²).
pub fn combined_uncertainty(s: &[Sensitivity]) -> f64 {
    s.iter().map(|x| x.uncertainty.powi(2)).sum::<f64>().sqrt()
}

/// What `analyse` found.
#[derive(Debug, Clone, Default)]
pub struct Analysis {
    /// Trials with a result, of all.
    pub finished: (usize, usize),
    /// Per response, its sensitivities (with `Sensitivity`).
    pub sensitivity: BTreeMap<String, Vec<Sensitivity>>,
    /// The response at the centre of the ranges, by the plane.
    pub centre: BTreeMap<String, f64>,
    /// The calibration (with `Calibrate`).
    pub calibration: Option<super::calibrate::Calibrated>,
    /// The Mohr–Coulomb envelopes (with `MohrCoulomb`).
    pub envelopes: Vec<super::mohr::Envelope>,
    /// Envelopes with too few points to fit.
    pub envelopes_missing: Vec<String>,
    /// Files written.
    pub files: Vec<PathBuf>,
}

impl Analysis {
    /// What it found, for people: the trials finished, each sensitivity, the calibration, the
    /// files written.
    pub fn report(&self) -> String {
        let mut out = format!(
            "{} of {} trials finished\n",
            self.finished.0, self.finished.1
        );
        for (name, s) in &self.sensitivity {
            for x in s {
                out += &format!(
                    "{name}: elasticity to {} {:.3} ± {:.3}\n",
                    x.parameter, x.elasticity.0, x.elasticity.1
                );
            }
        }
        if let Some(cal) = &self.calibration {
            out += &cal.report();
        }
        for f in &self.files {
            out += &format!("wrote {}\n", f.display());
        }
        out
    }
}

/// Each design point's parameter values and mean response over its seeds (points whose trials all
/// have the response).
fn point_means(
    m: &Manifest,
    results: &[Option<BTreeMap<String, f64>>],
    name: &str,
) -> Vec<(usize, Vec<f64>, f64)> {
    let mut by_point: BTreeMap<usize, (Vec<f64>, Vec<f64>)> = BTreeMap::new();
    for (t, r) in m.trials.iter().zip(results) {
        if let Some(v) = r.as_ref().and_then(|r| r.get(name)) {
            let e = by_point
                .entry(t.point)
                .or_insert_with(|| (t.values.clone(), vec![]));
            e.1.push(*v);
        }
    }
    by_point
        .into_iter()
        .map(|(k, (x, ys))| (k, x, ys.iter().sum::<f64>() / ys.len() as f64))
        .collect()
}

/// The sensitivities of response `name` to every parameter.
fn sensitivities(
    c: &CampaignFile,
    m: &Manifest,
    results: &[Option<BTreeMap<String, f64>>],
    name: &str,
) -> Option<(Vec<Sensitivity>, f64)> {
    let pts = point_means(m, results, name);
    let k = c.parameters.len();
    if pts.len() < k + 2 {
        return None;
    }
    let x: Vec<Vec<f64>> = pts
        .iter()
        .map(|(_, v, _)| std::iter::once(1.0).chain(v.iter().copied()).collect())
        .collect();
    let y: Vec<f64> = pts.iter().map(|p| p.2).collect();
    let (b, inv) = least_squares(&x, &y)?;
    let df = pts.len() - (k + 1);
    let ss: f64 = x
        .iter()
        .zip(&y)
        .map(|(row, yi)| (yi - row.iter().zip(&b).map(|(a, c)| a * c).sum::<f64>()).powi(2))
        .sum();
    let s2 = ss / df as f64;
    let centre_x: Vec<f64> = c.parameters.iter().map(|q| q.value(0.5)).collect();
    let y_c = b[0]
        + centre_x
            .iter()
            .zip(&b[1..])
            .map(|(x, b)| x * b)
            .sum::<f64>();
    let morris = morris_effects(c, m, results, name);
    let out = c
        .parameters
        .iter()
        .enumerate()
        .map(|(j, q)| {
            let se = (s2 * inv[j + 1][j + 1]).max(0.0).sqrt();
            let scale = centre_x[j] / y_c;
            let (lo, hi) = q.range;
            Sensitivity {
                parameter: q.label().to_string(),
                elasticity: (b[j + 1] * scale, t975(df) * se * scale.abs()),
                swing: (
                    y_c + b[j + 1] * (lo - centre_x[j]),
                    y_c + b[j + 1] * (hi - centre_x[j]),
                ),
                morris: morris.as_ref().map(|mm| mm[j]),
                uncertainty: (b[j + 1] * (hi - lo)).abs() / (2.0 * 3f64.sqrt()),
            }
        })
        .collect();
    Some((out, y_c))
}

/// Morris μ* and σ of every parameter for response `name`, with a Morris design.
fn morris_effects(
    c: &CampaignFile,
    m: &Manifest,
    results: &[Option<BTreeMap<String, f64>>],
    name: &str,
) -> Option<Vec<(f64, f64)>> {
    let DesignDef::Morris { levels, .. } = c.design else {
        return None;
    };
    let delta = morris_delta(levels);
    let means: BTreeMap<usize, f64> = point_means(m, results, name)
        .into_iter()
        .map(|(k, _, y)| (k, y))
        .collect();
    let mut points: BTreeMap<usize, (usize, Option<usize>)> = BTreeMap::new();
    for t in &m.trials {
        if let Some((traj, step, moved)) = t.morris {
            points.insert(t.point, (traj * 1000 + step, moved));
        }
    }
    let mut effects: Vec<Vec<f64>> = vec![vec![]; c.parameters.len()];
    let ordered: Vec<(usize, (usize, Option<usize>))> = points.into_iter().collect();
    for w in ordered.windows(2) {
        let ((p0, _), (p1, (_, moved))) = (w[0], w[1]);
        if let (Some(i), Some(y0), Some(y1)) = (moved, means.get(&p0), means.get(&p1)) {
            effects[i].push((y1 - y0) / delta);
        }
    }
    Some(
        effects
            .iter()
            .map(|e| {
                let n = e.len().max(1) as f64;
                let mu_star = e.iter().map(|x| x.abs()).sum::<f64>() / n;
                let mean = e.iter().sum::<f64>() / n;
                let sd = if e.len() > 1 {
                    (e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
                } else {
                    0.0
                };
                (mu_star, sd)
            })
            .collect(),
    )
}

/// Analyses the finished trials of the campaign in `dir` into `dir/analysis/`.
pub fn analyse(dir: &Path) -> Result<Analysis, PlanError> {
    let m = Manifest::read(dir)?;
    let c = campaign_of(dir)?;
    let out = dir.join("analysis");
    std::fs::create_dir_all(&out).map_err(|source| PlanError::Io {
        path: out.clone(),
        source,
    })?;
    let results: Vec<Option<BTreeMap<String, f64>>> = m
        .trials
        .iter()
        .map(|t| {
            read_result(&dir.join("trials").join(&t.id)).map(|r| {
                r.responses
                    .into_iter()
                    .filter_map(|(k, v)| v.ok().map(|v| (k, v)))
                    .collect()
            })
        })
        .collect();
    let mut a = Analysis {
        finished: (
            results.iter().filter(|r| r.is_some()).count(),
            m.trials.len(),
        ),
        ..Default::default()
    };
    let write = |name: &str, text: &str, files: &mut Vec<PathBuf>| -> Result<(), PlanError> {
        let p = out.join(name);
        std::fs::write(&p, text).map_err(|source| PlanError::Io {
            path: p.clone(),
            source,
        })?;
        files.push(p);
        Ok(())
    };
    write("responses.csv", &responses_csv(&m, &results), &mut a.files)?;
    if c.analysis == AnalysisDef::Sensitivity {
        let mut md = format!("# {} — sensitivity\n", m.name);
        for name in &m.responses {
            let Some((s, y_c)) = sensitivities(&c, &m, &results, name) else {
                let _ = writeln!(md, "\n{name}: too few finished design points for a fit");
                continue;
            };
            md.push_str(&sensitivity_table(name, &s, y_c));
            let plot = out.join(format!("tornado-{name}.png"));
            let bars: Vec<Bar> = s
                .iter()
                .map(|x| Bar {
                    label: x.parameter.clone(),
                    low: x.swing.0,
                    high: x.swing.1,
                })
                .collect();
            tornado(
                &bars,
                y_c,
                name,
                &plot,
                &format!("{}: {name} over each range", m.name),
            )
            .map_err(|e| PlanError::Log(e.to_string()))?;
            a.files.push(plot);
            a.centre.insert(name.clone(), y_c);
            a.sensitivity.insert(name.clone(), s);
        }
        write("sensitivity.md", &md, &mut a.files)?;
    }
    if let AnalysisDef::MohrCoulomb { envelopes } = &c.analysis {
        for (name, (normal, shear)) in envelopes {
            let points: Vec<(f64, f64)> = results
                .iter()
                .flatten()
                .filter_map(|r| Some((*r.get(normal)?, *r.get(shear)?)))
                .collect();
            match super::mohr::fit(name, &points) {
                Some(e) => {
                    let plot = out.join(format!("mohr-coulomb-{name}.png"));
                    envelope_plot(&e, &plot, &m.name)?;
                    a.files.push(plot);
                    a.envelopes.push(e);
                }
                None => a.envelopes_missing.push(name.clone()),
            }
        }
        let mut md = super::mohr::table(&m.name, &a.envelopes);
        for name in &a.envelopes_missing {
            let _ = writeln!(
                md,
                "\n{name}: fewer than 3 finished trials, or one normal stress"
            );
        }
        write("mohr-coulomb.md", &md, &mut a.files)?;
    }
    if let Some(cal) = c.analysis.calibration() {
        let first = dir.join("trials").join(&m.trials[0].id).join("scene.ron");
        let cal = super::calibrate::calibrate(&out, &c, &cal, &m, &results, &first)?;
        a.files.extend(cal.files.iter().cloned());
        a.calibration = Some(cal);
    }
    Ok(a)
}

/// One row a trial: index, point, seed, parameters, responses (empty where missing).
fn responses_csv(m: &Manifest, results: &[Option<BTreeMap<String, f64>>]) -> String {
    let mut csv = format!(
        "index,point,seed,verification,{},{}\n",
        m.parameters.join(","),
        m.responses.join(",")
    );
    for (t, r) in m.trials.iter().zip(results) {
        let params: Vec<String> = t.values.iter().map(|v| format!("{v}")).collect();
        let resp: Vec<String> = m
            .responses
            .iter()
            .map(|n| {
                r.as_ref()
                    .and_then(|r| r.get(n))
                    .map(|v| format!("{v}"))
                    .unwrap_or_default()
            })
            .collect();
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{}",
            t.index,
            t.point,
            t.seed,
            t.verification,
            params.join(","),
            resp.join(",")
        );
    }
    csv
}

fn sensitivity_table(name: &str, s: &[Sensitivity], y_c: f64) -> String {
    let u_c = combined_uncertainty(s);
    let mut md = format!(
        "\n## {name} (at the centre of the ranges: {y_c:.4})\n\n| parameter | elasticity (95 %) | low → high | Morris μ* | Morris σ | u (range as uniform) | share of u_c² |\n|---|---|---|---|---|---|---|\n"
    );
    for x in s {
        let (mu, sd) = x
            .morris
            .map(|(a, b)| (format!("{a:.4}"), format!("{b:.4}")))
            .unwrap_or(("—".into(), "—".into()));
        let _ = writeln!(
            md,
            "| {} | {:.3} ± {:.3} | {:.4} → {:.4} | {mu} | {sd} | {:.4} | {:.1} % |",
            x.parameter,
            x.elasticity.0,
            x.elasticity.1,
            x.swing.0,
            x.swing.1,
            x.uncertainty,
            100.0 * x.uncertainty.powi(2) / (u_c * u_c).max(f64::MIN_POSITIVE)
        );
    }
    let _ = writeln!(
        md,
        "\nError budget: combined standard uncertainty u_c = {u_c:.4}; {name} = {y_c:.4} ± {:.4} (k = 2, about 95 %), over these ranges only.",
        2.0 * u_c
    );
    md
}

/// The trials' (σ, τ) points and the fitted line, in kPa.
fn envelope_plot(e: &super::mohr::Envelope, out: &Path, campaign: &str) -> Result<(), PlanError> {
    let hi = e.points.iter().map(|p| p.0).fold(0.0, f64::max) * 1.1;
    let (c, t) = (e.cohesion.0, e.slope.0);
    let line = soilbin_log::plot::Series {
        name: format!("c = {:.2} kPa, phi = {:.1} deg", c / 1e3, e.angle_deg.0),
        points: (0..=20)
            .map(|k| {
                let s = hi * k as f64 / 20.0;
                (s / 1e3, (c + s * t) / 1e3)
            })
            .collect(),
    };
    let marks: Vec<(String, f64, f64)> = e
        .points
        .iter()
        .map(|p| (String::new(), p.0 / 1e3, p.1 / 1e3))
        .collect();
    soilbin_log::plot::plot_series(
        &[line],
        &marks,
        ("normal stress (kPa)", "shear stress (kPa)"),
        out,
        &format!("{campaign}: {} envelope", e.name),
        false,
    )
    .map_err(|e| PlanError::Log(e.to_string()))
}
