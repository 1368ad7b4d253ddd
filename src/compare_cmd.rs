//! `soilbin compare MEASURED.csv LOG.mcap`: bench measurements against the theory in a log (the
//! `/mechanism/state` series: driving torque and support reaction against carrier angle), as the
//! reference paper's Table S3 — mean, variance and peak of each — and both curves on one plot.

use soilbin_log::plot::{plot_series, Series};
use std::path::Path;

/// One measured row: (x, torque, reaction); x is the carrier angle (deg) or time (s).
type Row = (f64, f64, f64);

/// Reads the measured CSV: a header naming `carrier_angle_deg` or `time_s`, then `torque_nm` and
/// `reaction_n`. Errors name the file and line.
pub fn read_measured(path: &Path) -> Result<(bool, Vec<Row>), String> {
    let t = soilbin_log::Table::read(path).map_err(|e| e.to_string())?;
    let (x, by_angle) = match (t.column("carrier_angle_deg"), t.column("time_s")) {
        (Some(i), _) => ((i, "carrier_angle_deg"), true),
        (None, Some(i)) => ((i, "time_s"), false),
        _ => {
            return Err(format!(
                "{}:1: expected a column carrier_angle_deg or time_s",
                t.file()
            ))
        }
    };
    let c = t
        .columns(&["torque_nm", "reaction_n"])
        .map_err(|e| e.to_string())?;
    let rows = t
        .numbers(&[x, (c[0], "torque_nm"), (c[1], "reaction_n")])
        .map_err(|e| e.to_string())?
        .into_iter()
        .map(|r| (r[0], r[1], r[2]))
        .collect();
    Ok((by_angle, rows))
}

/// Mean, variance (sample) and peak (largest magnitude, signed) of a series.
pub fn stats(v: &[f64]) -> (f64, f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    let peak = v
        .iter()
        .copied()
        .fold(0.0f64, |a, b| if b.abs() > a.abs() { b } else { a });
    (mean, var, peak)
}

/// Linear interpolation of (x, y) samples sorted by x; `None` outside.
fn interp(s: &[(f64, f64)], x: f64) -> Option<f64> {
    if s.is_empty() || x < s[0].0 || x > s[s.len() - 1].0 {
        return None;
    }
    let k = s.partition_point(|p| p.0 <= x).clamp(1, s.len() - 1);
    let (a, b) = (s[k - 1], s[k]);
    if b.0 == a.0 {
        return Some(a.1);
    }
    Some(a.1 + (x - a.0) / (b.0 - a.0) * (b.1 - a.1))
}

/// The comparison: a printed table and the plot `plot` (png or svg).
pub fn run(measured: &Path, log: &Path, plot: &Path) -> Result<String, String> {
    let (by_angle, rows) = read_measured(measured)?;
    let read = soilbin_log::read_messages(log, &["/mechanism/state"]).map_err(|e| e.to_string())?;
    if read.messages.is_empty() {
        return Err(format!("{} has no /mechanism/state series", log.display()));
    }
    let mut theory_t = Vec::new();
    let mut theory_r = Vec::new();
    for m in &read.messages {
        let v: serde_json::Value = serde_json::from_slice(&m.data).map_err(|e| e.to_string())?;
        let x = if by_angle {
            v["carrier_angle_deg"].as_f64()
        } else {
            v["time_s"].as_f64()
        }
        .unwrap_or(f64::NAN);
        let td = v["drive_torque_nm"].as_f64().unwrap_or(f64::NAN);
        let s = &v["support_n"];
        let r = s[0]
            .as_f64()
            .unwrap_or(0.0)
            .hypot(s[1].as_f64().unwrap_or(0.0));
        theory_t.push((x, td));
        theory_r.push((x, r));
    }
    theory_t.sort_by(|a, b| a.0.total_cmp(&b.0));
    theory_r.sort_by(|a, b| a.0.total_cmp(&b.0));
    // theory at the measured abscissae (inside the theory's range)
    let mut paired = Vec::new();
    for &(x, t, r) in &rows {
        if let (Some(tt), Some(tr)) = (interp(&theory_t, x), interp(&theory_r, x)) {
            paired.push((x, t, r, tt, tr));
        }
    }
    if paired.is_empty() {
        return Err("the measured abscissae lie outside the log's range".into());
    }
    let col = |k: usize| -> Vec<f64> { paired.iter().map(|p| [p.1, p.2, p.3, p.4][k]).collect() };
    let (mt, mr, tt, tr) = (
        stats(&col(0)),
        stats(&col(1)),
        stats(&col(2)),
        stats(&col(3)),
    );
    let mut out = String::new();
    out.push_str(&format!(
        "{} rows compared ({}):\n",
        paired.len(),
        if by_angle {
            "by carrier angle"
        } else {
            "by time"
        }
    ));
    out.push_str("| quantity | source | mean | variance | peak |\n|---|---|---|---|---|\n");
    for (name, m, t) in [
        ("driving torque (N·m)", mt, tt),
        ("support reaction (N)", mr, tr),
    ] {
        out.push_str(&format!(
            "| {name} | measured | {:.4} | {:.4} | {:.4} |\n| {name} | theory | {:.4} | {:.4} | {:.4} |\n",
            m.0, m.1, m.2, t.0, t.1, t.2
        ));
    }
    let xl = if by_angle {
        "carrier angle (deg)"
    } else {
        "time (s)"
    };
    let series = vec![
        Series {
            name: "measured torque (N·m)".into(),
            points: paired.iter().map(|p| (p.0, p.1)).collect(),
        },
        Series {
            name: "theory torque (N·m)".into(),
            points: paired.iter().map(|p| (p.0, p.3)).collect(),
        },
    ];
    plot_series(
        &series,
        &[],
        (xl, "torque (N·m)"),
        plot,
        "Driving torque: bench against theory",
        false,
    )
    .map_err(|e| e.to_string())?;
    out.push_str(&format!("plot: {}\n", plot.display()));
    Ok(out)
}
