//! `soilbin replay` and `soilbin repose`: what a log holds, exported to CSV, plots, VTK or a LAMMPS
//! dump, and the angle of repose of its heap.

use crate::CliError;
use soilbin_campaign::campaign::heap::repose_of_log;
use soilbin_campaign::campaign::responses::ResponseError;
use soilbin_cosim::repose::ReposeOptions;
use std::path::{Path, PathBuf};

/// `soilbin repose LOG`.
pub fn repose(
    log: &Path,
    time: Option<f64>,
    options: ReposeOptions,
    plate_radius: Option<f64>,
    json: bool,
) -> Result<(), CliError> {
    let r = repose_of_log(log, time, &options, plate_radius).map_err(|e| match e {
        ResponseError::Repose(_) => CliError::failed(e),
        other => CliError::input(other),
    })?;
    if let Some(d) = &r.damage {
        eprintln!("warning: {}: {d}", log.display());
    }
    let m = &r.repose;
    let view = |k: usize| {
        m.views[k]
            .angle_deg
            .map(|a| format!("{a:.3}"))
            .unwrap_or_else(|| "null".into())
    };
    if json {
        println!(
            "{{\"time_s\":{},\"mean_deg\":{:.4},\"sd_deg\":{:.4},\"views\":{{\"+x\":{},\"-x\":{},\"+y\":{},\"-y\":{}}},\"particles\":{},\"height_m\":{:.5}}}",
            r.time, m.mean_deg, m.sd_deg, view(0), view(1), view(2), view(3), m.particles, m.height
        );
        return Ok(());
    }
    println!(
        "heap at t = {:.4} s: {} particles, height {:.1} mm, axis ({:.1}, {:.1}) mm",
        r.time,
        m.particles,
        m.height * 1e3,
        m.axis.0 * 1e3,
        m.axis.1 * 1e3
    );
    for v in m.views.iter().chain(&m.sectors) {
        match (&v.angle_deg, &v.rejected) {
            (Some(a), _) => println!("  {:>9}: {a:.2}° ({} bins, R² {:.3})", v.name, v.bins, v.r2),
            (None, Some(why)) => println!("  {:>9}: rejected, {why}", v.name),
            _ => {}
        }
    }
    println!(
        "angle of repose {:.2}° ± {:.2}° (mean ± SD of the four views)",
        m.mean_deg, m.sd_deg
    );
    Ok(())
}

/// `soilbin replay LOG`: the summary, a topic to CSV or a plot, the frames to VTK.
pub fn replay(
    log: &Path,
    topic: Option<String>,
    csv: Option<PathBuf>,
    (vtk, dump): (Option<PathBuf>, Option<PathBuf>),
    plot: Option<(PathBuf, String, String, Vec<PathBuf>)>,
) -> Result<(), CliError> {
    let read = soilbin_log::read_messages(log, &[]).map_err(CliError::input)?;
    if let Some(d) = &read.damage {
        eprintln!("warning: {}: {d}", log.display());
    }
    let name = soilbin_log::read_summary(log)
        .ok()
        .and_then(|s| s.metadata.get("scene").and_then(|m| m.get("name")).cloned())
        .unwrap_or_else(|| "(no summary)".into());
    let msgs = &read.messages;
    if let Some(t) = &topic {
        let of: Vec<soilbin_log::Message> =
            msgs.iter().filter(|m| &m.topic == t).cloned().collect();
        if of.is_empty() {
            return Err(CliError::input(format!(
                "the log has no message on topic {t}"
            )));
        }
        if let Some(path) = &csv {
            let text = soilbin_log::json_to_csv(&of).map_err(CliError::input)?;
            std::fs::write(path, text)
                .map_err(|e| CliError::failed(format!("{}: {e}", path.display())))?;
            println!("{} rows of {t} written to {}", of.len(), path.display());
        }
        if let Some((path, x, y, beside)) = &plot {
            let ys: Vec<&str> = y
                .split(',')
                .map(str::trim)
                .filter(|s| !s.is_empty())
                .collect();
            let title = format!("{t} ({})", log.display());
            if beside.is_empty() {
                soilbin_log::plot::plot(&of, x, &ys, path, &title).map_err(CliError::input)?;
            } else {
                let logs: Vec<&Path> = std::iter::once(log)
                    .chain(beside.iter().map(PathBuf::as_path))
                    .collect();
                soilbin_log::plot::plot_logs(&logs, t, x, &ys, path).map_err(CliError::input)?;
            }
            println!(
                "plot of {t}: {} against {x} written to {}",
                ys.join(", "),
                path.display()
            );
        }
    }
    let frames: Vec<soilbin_log::Message> = msgs
        .iter()
        .filter(|m| m.topic == "/particles")
        .cloned()
        .collect();
    if let Some(path) = &dump {
        let n = soilbin_log::write_lammps_dump(path, &frames).map_err(CliError::failed)?;
        println!("{n} particle frames written to {}", path.display());
    }
    if let Some(dir) = &vtk {
        let n = soilbin_log::write_vtk(dir, &frames).map_err(CliError::failed)?;
        let times: Vec<f64> = frames.iter().map(|m| m.time_s).collect();
        let parts = soilbin_log::write_vtk_parts(dir, msgs, &times).map_err(CliError::failed)?;
        println!(
            "{n} particle frames written to {} (open particles.pvd{})",
            dir.display(),
            if parts > 0 {
                " and parts.pvd, the geometries posed"
            } else {
                ""
            }
        );
    }
    if topic.is_some() || vtk.is_some() || dump.is_some() || plot.is_some() {
        return Ok(());
    }
    println!("log {} of scene \"{name}\"", log.display());
    let (t0, t1) = msgs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), m| {
            (a.min(m.time_s), b.max(m.time_s))
        });
    if msgs.is_empty() {
        println!("no messages");
    } else {
        println!("simulated span {t0:.6} s to {t1:.6} s");
    }
    let mut counts: std::collections::BTreeMap<(&str, &str), u64> = Default::default();
    for m in msgs {
        *counts
            .entry((m.topic.as_str(), m.schema.as_str()))
            .or_default() += 1;
    }
    println!("| topic | schema | messages |\n|---|---|---|");
    for ((t, schema), n) in &counts {
        println!("| {t} | {schema} | {n} |");
    }
    if let Some(last) = msgs.iter().rev().find(|m| m.topic == "/diagnostics") {
        println!("final diagnostics: {}", String::from_utf8_lossy(&last.data));
    }
    Ok(())
}
