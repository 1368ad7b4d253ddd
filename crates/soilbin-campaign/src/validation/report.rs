//! The blade comparison's tables (Markdown) and plots (PNG): every case against Godwin &
//! O'Dogherty's tine (the model), McKyes & Ali's and the static log-spiral tine, fed the
//! peak envelopes and then the critical state; the fits draft = H₀ + k v² beside the models'.

use super::{by_depth, mean_depth, speed2_fit, speed2_fit_by_seed, BladeCase, Mean, Strength};
use crate::error::PlanError;
use soilbin_log::plot::{plot_series, Series};
use soilbin_soil::godwin::godwin_odogherty;
use soilbin_soil::{Soil, Tine, TineForces};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn pm(m: &Mean) -> String {
    if m.half.is_finite() {
        format!("{:.2} ± {:.2}", m.mean, m.half)
    } else {
        format!("{:.2}", m.mean)
    }
}

/// "value | DEM / value" for a model's figure.
fn against(dem: f64, model: f64) -> String {
    format!("{model:.2} | {:.3}", dem / model)
}

/// The comparison as Markdown.
pub fn report(title: &str, width_m: f64, s: &Strength, cases: &[BladeCase]) -> String {
    let soil = &s.soil;
    let mut md = format!(
        "# {title}: the {:.0} mm blade against the narrow-tine models\n\n\
         Fed the shear boxes' peak envelopes — c = {:.3} kPa (fit {:.3} ± {:.3}), φ = {:.1}° ({:.1} \
         to {:.1}), δ = {:.1}° ({:.1} to {:.1}), c_a = {:.3} kPa (fit {:.3} ± {:.3}) — and the beds' \
         bulk density {:.0} kg/m³: Godwin & O'Dogherty (2007; the curved failure on Godwin & Spoor's \
         crescents, McKyes' inertial factor on w + 0.6 d), McKyes & Ali (1977; planar wedge and \
         crescents, with the inertial term) and the static log-spiral tine (McKyes & Ali's crescents \
         on the spiral's rupture distance). β and r are McKyes & Ali's.\n\n\
         | depth (mm) | speed (m/s) | seeds | DEM draft (N) | DEM lift (N) | Godwin–O'Dogherty (N) | DEM / it | its lift (N) | McKyes–Ali (N) | DEM / it | β (deg) | r (mm) | log spiral, static (N) | DEM / it |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        width_m * 1e3,
        soil.cohesion_pa / 1e3,
        s.soil_envelope.cohesion.0 / 1e3,
        s.soil_envelope.cohesion.1 / 1e3,
        soil.friction_angle_deg,
        s.soil_envelope.angle_deg.1,
        s.soil_envelope.angle_deg.2,
        soil.interface_angle_deg,
        s.interface_envelope.angle_deg.1,
        s.interface_envelope.angle_deg.2,
        soil.adhesion_pa / 1e3,
        s.interface_envelope.cohesion.0 / 1e3,
        s.interface_envelope.cohesion.1 / 1e3,
        soil.bulk_density_kg_m3,
    );
    for c in cases {
        let h = c.draft.mean;
        let _ = writeln!(
            md,
            "| {:.1} | {:.2} | {} | {} | {} | {} | {:.2} | {} | {:.1} | {:.0} | {} |",
            c.depth_m * 1e3,
            c.speed_m_s,
            c.draft.n,
            pm(&c.draft),
            pm(&c.lift),
            against(h, c.godwin.draft_n),
            c.godwin.lift_n,
            against(h, c.model.draft_n),
            c.model.rupture_angle_deg,
            c.model.rupture_distance_m * 1e3,
            against(h, c.log_spiral.draft_n),
        );
    }
    md.push_str(
        "\nThe quasi-static draft H₀ and the speed² coefficient k of draft = H₀ + k v² at each depth \
         (least squares over the speeds; ± the 95 % interval of each bed's own fit where two beds or \
         more have every speed), beside the models':\n\n\
         | depth (mm) | DEM H₀ (N) | DEM k (N s²/m²) | Godwin–O'Dogherty H₀ (N) | DEM / it | its k | DEM / it | McKyes–Ali H₀ (N) | DEM / it | its k | DEM / it | log spiral H₀ (N) | DEM / it | spiral's r (mm) |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for (_, g) in by_depth(cases) {
        if let Some((h0, k)) = speed2_fit(&g) {
            let depth = mean_depth(&g);
            let (go, mk) = (&g[0].godwin, &g[0].model);
            // with two beds or more at every speed, each bed's own fit gives the interval
            let (dem_h0, dem_k) = match speed2_fit_by_seed(&g) {
                Some((a, b)) => (pm(&a), format!("{:.3} ± {:.3}", b.mean, b.half)),
                None => (format!("{h0:.2}"), format!("{k:.3}")),
            };
            let _ = writeln!(
                md,
                "| {:.1} | {dem_h0} | {dem_k} | {} | {} | {} | {} | {} | {:.0} |",
                depth * 1e3,
                against(h0, go.static_draft_n),
                against(k, go.speed2_coefficient),
                against(h0, mk.static_draft_n),
                against(k, mk.speed2_coefficient),
                against(h0, g[0].log_spiral.draft_n),
                go.rupture_distance_m * 1e3,
            );
        }
    }
    if let Some(cs) = &s.critical {
        critical_tables(&mut md, cs, cases);
    }
    acceptance(&mut md, cases);
    md
}

/// The range of `ratios` and how many lie within ±`band` (a fraction) of 1.
fn within(ratios: &[f64], band: f64) -> String {
    if ratios.is_empty() {
        return "—".into();
    }
    let lo = ratios.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = ratios.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let n = ratios.iter().filter(|r| (*r - 1.0).abs() <= band).count();
    format!(
        "{lo:.3}–{hi:.3}, {n} of {} within ±{:.0} %",
        ratios.len(),
        band * 1e2
    )
}

/// The acceptance (docs/validation.md) against Godwin & O'Dogherty's tine, fed the peak
/// and the critical state: the steady draft of every case within ±25 %, the speed² coefficient at
/// every depth within ±30 %.
fn acceptance(md: &mut String, cases: &[BladeCase]) {
    md.push_str(
        "\nAcceptance against Godwin & O'Dogherty (DEM / model: range, and how many within the band):\n\n\
         | fed | steady draft, every case (±25 %) | quasi-static draft H₀, every depth (±25 %) | speed² coefficient k, every depth (±30 %) |\n\
         |---|---|---|---|\n",
    );
    type Pick = fn(&BladeCase) -> Option<TineForces>;
    let fed: [(&str, Pick); 2] = [
        ("peak", |c| Some(c.godwin)),
        ("critical state", |c| c.godwin_critical),
    ];
    for (name, pick) in fed {
        let draft: Vec<f64> = cases
            .iter()
            .filter_map(|c| pick(c).map(|m| c.draft.mean / m.draft_n))
            .collect();
        let (mut h0, mut k) = (vec![], vec![]);
        for g in by_depth(cases).values() {
            if let (Some((dem_h0, dem_k)), Some(m)) = (speed2_fit(g), pick(g[0])) {
                h0.push(dem_h0 / m.static_draft_n);
                k.push(dem_k / m.speed2_coefficient);
            }
        }
        if !draft.is_empty() {
            let _ = writeln!(
                md,
                "| {name} | {} | {} | {} |",
                within(&draft, 0.25),
                within(&h0, 0.25),
                within(&k, 0.30)
            );
        }
    }
}

/// The DEM against the tines fed the critical-state soil: each case, then the fits.
fn critical_tables(md: &mut String, cs: &Soil, cases: &[BladeCase]) {
    let _ = write!(
        md,
        "\nCritical state: the ultimate envelopes (the last fifth of each box's travel) reduced for \
         flow at constant volume (ψ = 0; Davis 1968, tan φ* = sin φ) — c* = {:.3} kPa, φ* = {:.1}°, \
         δ = {:.1}°, c_a = {:.3} kPa — on Godwin & O'Dogherty's tine and on the static log-spiral \
         tine:\n\n\
         | depth (mm) | speed (m/s) | DEM draft (N) | Godwin–O'Dogherty, critical state (N) | DEM / it | log spiral, critical state (N) | DEM / it | trial wall time (s) |\n\
         |---|---|---|---|---|---|---|---|\n",
        cs.cohesion_pa / 1e3,
        cs.friction_angle_deg,
        cs.interface_angle_deg,
        cs.adhesion_pa / 1e3,
    );
    let both = |c: &BladeCase| c.godwin_critical.zip(c.critical);
    for c in cases {
        if let Some((go, ls)) = both(c) {
            let h = c.draft.mean;
            let _ = writeln!(
                md,
                "| {:.1} | {:.2} | {h:.2} | {} | {} | {:.0}{} |",
                c.depth_m * 1e3,
                c.speed_m_s,
                against(h, go.draft_n),
                against(h, ls.draft_n),
                c.wall_s,
                if c.resumed {
                    " (resumed: the last segment's)"
                } else {
                    ""
                }
            );
        }
    }
    md.push_str(
        "\n| depth (mm) | DEM H₀ (N) | Godwin–O'Dogherty, critical state H₀ (N) | DEM / it | DEM k (N s²/m²) | its k | DEM / it | log spiral, critical state (N) | DEM / it |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for (_, g) in by_depth(cases) {
        let (Some((h0, k)), Some((go, ls))) = (speed2_fit(&g), both(g[0])) else {
            continue;
        };
        let depth = mean_depth(&g);
        let _ = writeln!(
            md,
            "| {:.1} | {h0:.2} | {} | {k:.3} | {} | {} |",
            depth * 1e3,
            against(h0, go.static_draft_n),
            against(k, go.speed2_coefficient),
            against(h0, ls.draft_n),
        );
    }
}

/// Godwin & O'Dogherty's draft on a `width_m` blade `d` deep at `v` (NaN outside its range).
fn godwin_draft(width_m: f64, soil: &Soil, d: f64, v: f64) -> f64 {
    let t = Tine {
        width_m,
        depth_m: d,
        rake_deg: 90.0,
    };
    godwin_odogherty(&t, soil, v, 9.81).map_or(f64::NAN, |f: TineForces| f.draft_n)
}

/// Draft against depth (Godwin & O'Dogherty's curves fed the peak and the critical state, and the
/// DEM points, per speed) and against v² (per depth), written into `out`; returns the files.
pub fn plots(
    cases: &[BladeCase],
    width_m: f64,
    soil: &Soil,
    critical: Option<&Soil>,
    out: &Path,
) -> Result<Vec<PathBuf>, PlanError> {
    let err = |e: soilbin_log::PlotError| PlanError::Log(e.to_string());
    let mut soils = vec![("peak", soil)];
    soils.extend(critical.map(|c| ("critical state", c)));
    let mut speeds: Vec<f64> = cases.iter().map(|c| c.speed_m_s).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    let d_max = cases.iter().map(|c| c.depth_m).fold(0.0, f64::max) * 1.15;
    let mut series = vec![];
    for (name, s) in &soils {
        series.extend(speeds.iter().map(|&v| {
            Series {
                name: format!("{name}, {v} m/s"),
                points: (1..=20)
                    .map(|k| {
                        let d = d_max * k as f64 / 20.0;
                        (d * 1e3, godwin_draft(width_m, s, d, v))
                    })
                    .collect(),
            }
        }));
    }
    let marks: Vec<(String, f64, f64)> = cases
        .iter()
        .map(|c| (format!("{}", c.speed_m_s), c.depth_m * 1e3, c.draft.mean))
        .collect();
    let depth_plot = out.join("blade-draft-depth.png");
    plot_series(
        &series,
        &marks,
        ("depth (mm)", "steady draft (N)"),
        &depth_plot,
        "draft against depth: Godwin & O'Dogherty fed the peak and the critical state, DEM points \
         labelled with their speed (m/s)",
        false,
    )
    .map_err(err)?;
    let v_max = speeds.last().copied().unwrap_or(1.0);
    let mut series = vec![];
    for (name, s) in &soils {
        series.extend(by_depth(cases).values().map(|g| {
            let d = mean_depth(g);
            Series {
                name: format!("{name}, {:.0} mm", d * 1e3),
                points: (0..=20)
                    .map(|k| {
                        let v = v_max * k as f64 / 20.0;
                        (v * v, godwin_draft(width_m, s, d, v))
                    })
                    .collect(),
            }
        }));
    }
    let marks: Vec<(String, f64, f64)> = cases
        .iter()
        .map(|c| {
            (
                format!("{:.0}", c.depth_m * 1e3),
                c.speed_m_s.powi(2),
                c.draft.mean,
            )
        })
        .collect();
    let speed_plot = out.join("blade-draft-speed.png");
    plot_series(
        &series,
        &marks,
        ("speed² (m²/s²)", "steady draft (N)"),
        &speed_plot,
        "draft against speed²: Godwin & O'Dogherty fed the peak and the critical state, DEM points \
         labelled with their depth (mm)",
        false,
    )
    .map_err(err)?;
    Ok(vec![depth_plot, speed_plot])
}

#[cfg(test)]
mod tests {
    use super::within;

    #[test]
    fn the_band_counts_both_sides_and_its_edges() {
        assert_eq!(
            within(&[0.8, 1.0, 1.3, 0.75], 0.25),
            "0.750–1.300, 3 of 4 within ±25 %"
        );
        assert_eq!(within(&[], 0.3), "—");
    }
}
