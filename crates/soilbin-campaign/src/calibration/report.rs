//! A calibration's outputs in the campaign's folder: `trials.csv` (one row a trial), `table.md` (the
//! analogue of the paper's Table S2), `<name>-calibrated.ron` (a material file scenes include),
//! `calibration.png` (angle against surface energy with the fit and the lab band) — and the one-line
//! summary the CLI prints.

use super::file::LoadedCampaign;
use super::fit::stats;
use super::trials::FunnelResult;
use super::{Calibration, Trial};
use crate::error::ReportError;
use soilbin_log::plot::{plot_series, Series};
use std::fmt::Write as _;
use std::path::PathBuf;

/// A finished campaign run on this machine.
#[derive(Debug, Clone)]
pub struct CampaignOutcome {
    /// The calibration.
    pub calibration: Calibration<FunnelResult>,
    /// Wall-clock seconds of the whole campaign.
    pub wall: f64,
    /// The files written.
    pub files: Vec<PathBuf>,
}

fn opt(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.2}")).unwrap_or_else(|| "—".into())
}

/// The calibrated value's uncertainty as text: unknown with one seed per level.
pub fn uncertainty(c: &Calibration<FunnelResult>) -> String {
    if c.fit.seed_sd > 0.0 {
        format!("{:.3} J/m²", c.surface_energy.1)
    } else {
        "unknown (one seed per level: no seed scatter)".into()
    }
}

/// The verification's equivalence test and the uncertainty's parts, as a line of the table.
pub fn equivalence_line(c: &Calibration<FunnelResult>) -> String {
    let (fit, lab) = c.uncertainty_parts;
    let parts = format!(
        "Uncertainty: {fit:.4} J/m² through the fit (seed scatter and the fit's own misfit), {lab:.4} J/m² from the lab mean's standard error."
    );
    let failed = if c.failed_verifications > 0 {
        format!(
            " {} earlier verification(s) failed the test and became levels.",
            c.failed_verifications
        )
    } else {
        String::new()
    };
    match &c.tost {
        Some(t) => format!(
            "{parts} Equivalence with the lab (TOST, ±{}°): difference {:+.2}°, 90 % interval [{:+.2}, {:+.2}]° — **{}** (p = {:.3}).{failed}",
            t.margin,
            t.difference,
            t.interval.0,
            t.interval.1,
            if t.equivalent { "equivalent" } else { "not shown equivalent" },
            t.p
        ),
        None => format!("{parts} No equivalence test: it needs at least two verification seeds.{failed}"),
    }
}

/// The summary printed at the end.
pub fn summary(o: &CampaignOutcome) -> String {
    let c = &o.calibration;
    let g = c.surface_energy.0;
    let steps: f64 = c.trials.iter().map(|t| t.result.particle_steps).sum();
    let busy: f64 = c.trials.iter().map(|t| t.result.wall).sum();
    let verdict = match &c.tost {
        Some(t) if t.equivalent => format!("; equivalent to the lab within ±{}° (TOST)", t.margin),
        Some(t) => format!(
            "; NOT shown equivalent to the lab within ±{}° (TOST, p = {:.3})",
            t.margin, t.p
        ),
        None => String::new(),
    };
    format!(
        "calibrated surface energy {g:.3} J/m² ± {}; verification {:.2}° (SD {:.2}°, {} trials) against the lab's {:.2} ± {:.2}°{verdict}; {} trials measured, {} arched, {:.0} s wall ({:.2e} particle-steps/s per trial)",
        uncertainty(c),
        c.verification.mean,
        c.verification.sd,
        c.verification.n,
        c.lab.mean,
        c.lab.ci95,
        c.trials.len(),
        c.arched.len(),
        o.wall,
        steps / busy.max(1e-9)
    )
}

/// Writes every output into the campaign's folder; returns the files.
pub fn write_outputs(
    campaign: &LoadedCampaign,
    o: &CampaignOutcome,
) -> Result<Vec<PathBuf>, ReportError> {
    let dir = campaign.output_dir();
    let mut files = vec![];
    let mut write = |name: &str, text: &str| -> Result<(), ReportError> {
        let p = dir.join(name);
        std::fs::write(&p, text).map_err(|source| ReportError::Io {
            path: p.clone(),
            source,
        })?;
        files.push(p);
        Ok(())
    };
    write("trials.csv", &trials_csv(&o.calibration))?;
    write("table.md", &table(campaign, o))?;
    write(
        &format!("{}-calibrated.ron", campaign.def.name),
        &material_file(campaign, &o.calibration)?,
    )?;
    let plot = dir.join("calibration.png");
    draw(campaign, &o.calibration, &plot)?;
    files.push(plot);
    Ok(files)
}

/// One row a trial: γ, seed, the views, the mean and SD, the heap, how it ended, its cost, its log.
fn trials_csv(c: &Calibration<FunnelResult>) -> String {
    let mut csv = String::from(
        "surface_energy_j_m2,seed,verification,angle_px_deg,angle_mx_deg,angle_py_deg,angle_my_deg,mean_deg,sd_deg,heap_height_m,heap_particles,ending,sim_time_s,wall_s,particle_steps_per_s,log\n",
    );
    for t in &c.trials {
        let (r, q) = (&t.result, &t.request);
        let v = r.views();
        let cell = |x: Option<f64>| x.map(|a| format!("{a}")).unwrap_or_default();
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{:?},{},{},{},{}",
            q.surface_energy,
            q.seed,
            q.verification,
            cell(v[0]),
            cell(v[1]),
            cell(v[2]),
            cell(v[3]),
            r.repose.mean_deg,
            r.repose.sd_deg,
            r.repose.height,
            r.repose.particles,
            r.ending,
            r.time,
            r.wall,
            r.particle_steps / r.wall.max(1e-9),
            // relative to the campaign folder: trials/0003/trial.mcap
            r.log
                .iter()
                .rev()
                .take(3)
                .collect::<Vec<_>>()
                .into_iter()
                .rev()
                .collect::<PathBuf>()
                .display()
        );
    }
    csv
}

/// One trial's row of the table: γ, seed, the four views, the mean.
fn row(md: &mut String, t: &Trial<FunnelResult>, note: &str) {
    let v = t.result.views();
    let _ = writeln!(
        md,
        "| {:.3}{note} | {} | {} | {} | {} | {} | {:.2} |",
        t.request.surface_energy,
        t.request.seed,
        opt(v[0]),
        opt(v[1]),
        opt(v[2]),
        opt(v[3]),
        t.result.repose.mean_deg
    );
}

/// The table of every trial by level, the arched trials, the verification, the fit and the verdict.
fn table(campaign: &LoadedCampaign, o: &CampaignOutcome) -> String {
    let c = &o.calibration;
    let mut md = format!(
        "# {} — angle of repose against surface energy\n\n| γ (J/m²) | seed | +x | −x | +y | −y | mean (°) |\n|---|---|---|---|---|---|---|\n",
        campaign.def.name
    );
    for l in &c.levels() {
        for t in c
            .trials
            .iter()
            .filter(|t| !t.request.verification && t.request.surface_energy == l.surface_energy)
        {
            row(&mut md, t, "");
        }
        let s = stats(&l.angles);
        let _ = writeln!(
            md,
            "| **{:.3}** | level | | | | | **{:.2} ± {:.2}** |",
            l.surface_energy, s.mean, s.sd
        );
    }
    for a in &c.arched {
        let _ = writeln!(
            md,
            "| {:.3} | {} | arched: {} of {} particles stayed in the funnel (level bounds the bracket) | | | | — |",
            a.request.surface_energy, a.request.seed, a.arching.held, a.arching.total
        );
    }
    for t in c.trials.iter().filter(|t| t.request.verification) {
        row(&mut md, t, " (verification)");
    }
    let (f, g, lab, ver) = (&c.fit, c.surface_energy.0, &c.lab, &c.verification);
    let _ = write!(
        md,
        "\nFit: θ(γ) = {:.3} + {:.3} γ{} (rms residual {:.2}°, seed SD {:.2}°).\n\
         Lab: {:.2} ± {:.2}° (SD {:.2}°, {} trials; 95 % interval of the mean).\n\
         Calibrated surface energy: **{g:.3} J/m² ± {}** (1 σ from the seed scatter through the fit).\n\
         Verification at {g:.3} J/m², fresh seeds: **{:.2} ± {:.2}°** (SD {:.2}°, {} trials); \
         {:+.2}° from the lab mean, {} the lab's 95 % interval.\n\
         {}\n\
         Wall time {:.0} s.\n",
        f.coef[0],
        f.coef[1],
        if f.quadratic {
            format!(" + {:.3} γ²", f.coef[2])
        } else {
            String::new()
        },
        f.residual,
        f.seed_sd,
        lab.mean,
        lab.ci95,
        lab.sd,
        lab.n,
        uncertainty(c),
        ver.mean,
        if ver.n > 1 { ver.ci95 } else { 0.0 },
        ver.sd,
        ver.n,
        ver.mean - lab.mean,
        if (ver.mean - lab.mean).abs() <= lab.ci95 {
            "inside"
        } else {
            "outside"
        },
        equivalence_line(c),
        o.wall
    );
    md
}

/// The campaign's materials with the calibrated surface energy on the soil's self-interaction.
fn material_file(
    campaign: &LoadedCampaign,
    c: &Calibration<FunnelResult>,
) -> Result<String, ReportError> {
    let t = &campaign.def.trial;
    let g = c.surface_energy.0;
    let ron = |e: ron::Error| ReportError::Ron(e.to_string());
    let mut mat = format!(
        "// Calibrated by `soilbin calibrate {}`: surface energy {g:.4} J/m² (± {}) of \"{}\" against\n\
         // the lab angle {:.2} ± {:.2}° (verification {:.2}°). Valid for these particles and this stiffness.\n\
         Materials(\n    materials: {{\n",
        campaign.path.display(),
        uncertainty(c),
        t.soil,
        c.lab.mean,
        c.lab.ci95,
        c.verification.mean
    );
    for (name, m) in &campaign.materials {
        let _ = writeln!(
            mat,
            "        \"{name}\": {},",
            ron::to_string(m).map_err(ron)?
        );
    }
    mat.push_str("    },\n    interactions: [\n");
    for i in &campaign.interactions {
        let mut i = i.clone();
        if i.between.0 == t.soil && i.between.1 == t.soil {
            i.surface_energy = (g * 1e4).round() / 1e4;
        }
        let _ = writeln!(mat, "        {},", ron::to_string(&i).map_err(ron)?);
    }
    mat.push_str("    ],\n");
    let made_by = soilbin_scene::schema::MadeBy {
        version: env!("CARGO_PKG_VERSION").into(),
        git_commit: soilbin_scene::GIT_COMMIT.map(str::to_string),
        physics_revision: Some(soilbin_dem::PHYSICS_REVISION),
        contact_model: t.contact_model,
        by: format!("soilbin calibrate {}", campaign.path.display()),
    };
    let _ = writeln!(
        mat,
        "    made_by: Some({}),",
        ron::to_string(&made_by).map_err(ron)?
    );
    mat.push_str(")\n");
    Ok(mat)
}

/// Angle against surface energy: every trial marked, the level means, the fit and the lab band.
fn draw(
    campaign: &LoadedCampaign,
    c: &Calibration<FunnelResult>,
    plot: &std::path::Path,
) -> Result<(), ReportError> {
    let points: Vec<(String, f64, f64)> = c
        .trials
        .iter()
        .map(|t| {
            let label = if t.request.verification {
                "verification".into()
            } else {
                String::new()
            };
            (label, t.request.surface_energy, t.result.repose.mean_deg)
        })
        .collect();
    let f = &c.fit;
    let (lo, hi) = f.range;
    let curve: Vec<(f64, f64)> = (0..=50)
        .map(|k| {
            let x = lo + (hi - lo) * k as f64 / 50.0;
            (x, f.angle(x))
        })
        .collect();
    let means: Vec<(f64, f64)> = c
        .levels()
        .iter()
        .map(|l| (l.surface_energy, stats(&l.angles).mean))
        .collect();
    let band = |y: f64| vec![(lo, y), (hi, y)];
    let named = |name: &str, points: Vec<(f64, f64)>| Series {
        name: name.into(),
        points,
    };
    let series = vec![
        named("fit", curve),
        named("level means", means),
        named("lab mean + 95 %", band(c.lab.mean + c.lab.ci95)),
        named("lab mean − 95 %", band(c.lab.mean - c.lab.ci95)),
    ];
    plot_series(
        &series,
        &points,
        ("surface energy (J/m²)", "angle of repose (deg)"),
        plot,
        &format!(
            "{}: angle of repose against surface energy",
            campaign.def.name
        ),
        false,
    )?;
    Ok(())
}
