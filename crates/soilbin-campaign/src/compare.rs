//! Bench measurements against the theory in a log (the `/mechanism/state` series: driving torque
//! and support reaction against carrier angle or time), as the reference paper's Table S3 — mean,
//! variance and peak of each — and both torque curves on one plot.

use crate::error::CompareError;
use soilbin_log::plot::{plot_series, Series};
use soilbin_log::Table;
use std::fmt::Write as _;
use std::path::Path;

/// One measured row: (x, torque, reaction); x is the carrier angle (deg) or time (s).
type Row = (f64, f64, f64);

/// Reads the measured CSV: a header naming `carrier_angle_deg` or `time_s`, then `torque_nm` and
/// `reaction_n`. Returns whether x is the carrier angle, and the rows. Errors name the file and line.
pub fn read_measured(path: &Path) -> Result<(bool, Vec<Row>), soilbin_log::CsvError> {
    let t = Table::read(path)?;
    let (x, by_angle) = match (t.column("carrier_angle_deg"), t.column("time_s")) {
        (Some(i), _) => ((i, "carrier_angle_deg"), true),
        (None, Some(i)) => ((i, "time_s"), false),
        _ => {
            return Err(t.error(Some(1), "expected a column carrier_angle_deg or time_s"));
        }
    };
    let c = t.columns(&["torque_nm", "reaction_n"])?;
    let rows = t
        .numbers(&[x, (c[0], "torque_nm"), (c[1], "reaction_n")])?
        .into_iter()
        .map(|r| (r[0], r[1], r[2]))
        .collect();
    Ok((by_angle, rows))
}

/// Mean, sample variance and peak (largest magnitude, signed) of a series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeriesStats {
    /// Mean.
    pub mean: f64,
    /// Sample variance (n − 1).
    pub variance: f64,
    /// The value of largest magnitude, with its sign.
    pub peak: f64,
}

/// The statistics of `v`.
pub fn series_stats(v: &[f64]) -> SeriesStats {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let variance = if v.len() > 1 {
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    let peak = v
        .iter()
        .copied()
        .fold(0.0f64, |a, b| if b.abs() > a.abs() { b } else { a });
    SeriesStats {
        mean,
        variance,
        peak,
    }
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

/// The comparison of measured rows with the theory at the same abscissae.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// True when paired by carrier angle, false by time.
    pub by_angle: bool,
    /// Rows inside the theory's range.
    pub rows: usize,
    /// Measured driving torque (N·m).
    pub measured_torque: SeriesStats,
    /// Measured support reaction (N).
    pub measured_reaction: SeriesStats,
    /// Theory's driving torque (N·m).
    pub theory_torque: SeriesStats,
    /// Theory's support reaction magnitude (N).
    pub theory_reaction: SeriesStats,
}

impl Comparison {
    /// The comparison as a Markdown table.
    pub fn table(&self) -> String {
        let mut out = format!(
            "{} rows compared ({}):\n| quantity | source | mean | variance | peak |\n|---|---|---|---|---|\n",
            self.rows,
            if self.by_angle { "by carrier angle" } else { "by time" }
        );
        for (name, m, t) in [
            (
                "driving torque (N·m)",
                self.measured_torque,
                self.theory_torque,
            ),
            (
                "support reaction (N)",
                self.measured_reaction,
                self.theory_reaction,
            ),
        ] {
            let _ = write!(
                out,
                "| {name} | measured | {:.4} | {:.4} | {:.4} |\n| {name} | theory | {:.4} | {:.4} | {:.4} |\n",
                m.mean, m.variance, m.peak, t.mean, t.variance, t.peak
            );
        }
        out
    }
}

/// Compares the measured CSV with the log's `/mechanism/state` and draws both torque curves into
/// `plot` (png or svg).
pub fn compare(measured: &Path, log: &Path, plot: &Path) -> Result<Comparison, CompareError> {
    let (by_angle, rows) = read_measured(measured)?;
    let read = soilbin_log::read_messages(log, &["/mechanism/state"])?;
    if read.messages.is_empty() {
        return Err(CompareError::NoTheory(log.to_path_buf()));
    }
    let mut theory_t = Vec::new();
    let mut theory_r = Vec::new();
    for m in &read.messages {
        let v: serde_json::Value =
            serde_json::from_slice(&m.data).map_err(|e| CompareError::BadRecord(e.to_string()))?;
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
    let paired: Vec<(f64, f64, f64, f64, f64)> = rows
        .iter()
        .filter_map(|&(x, t, r)| Some((x, t, r, interp(&theory_t, x)?, interp(&theory_r, x)?)))
        .collect();
    if paired.is_empty() {
        return Err(CompareError::OutsideRange);
    }
    let col = |k: usize| -> Vec<f64> { paired.iter().map(|p| [p.1, p.2, p.3, p.4][k]).collect() };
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
    )?;
    Ok(Comparison {
        by_angle,
        rows: paired.len(),
        measured_torque: series_stats(&col(0)),
        measured_reaction: series_stats(&col(1)),
        theory_torque: series_stats(&col(2)),
        theory_reaction: series_stats(&col(3)),
    })
}
