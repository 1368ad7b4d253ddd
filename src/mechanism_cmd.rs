//! `soilbin mechanism FILE`: the mechanism alone over one carrier revolution — kinematics and the
//! kineto-static loads at a constant speed, with a soil load (none, the synthetic load of the paper's
//! size, or a CSV), written to an MCAP log (`/mechanism/state`) and drawn as plots.

use soilbin_log::plot::{plot_series, Series};
use soilbin_log::{LogWriter, MechanismStateRecord, RunInfo};
use soilbin_mech::{cycle, SoilLoad};
use std::f64::consts::{PI, TAU};
use std::path::{Path, PathBuf};

/// Where the soil load comes from.
pub enum SoilSource {
    /// No soil.
    None,
    /// A smooth synthetic load of the reference paper's size over 216–339°, given in the paper's axes
    /// (its carrier turns clockwise): Fx peak −16.69 N at 291°, Fy peak −12.56 N at 251° reversing sign
    /// near 310°, torque about the planet axis −2.774 N·m at 291° (its Fig. 9), zero at entry and exit.
    /// This model's carrier turns counter-clockwise, so the load is mirrored in x: (−Fx, Fy, −T).
    Synthetic,
    /// A table: columns carrier_angle_deg, fx_n, fy_n, torque_nm (about the planet axis), linear
    /// between rows, zero outside.
    Table(Vec<[f64; 4]>),
}

/// Reads a soil-load CSV; errors name the file and line.
pub fn read_soil_csv(path: &Path) -> Result<Vec<[f64; 4]>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines
        .next()
        .ok_or_else(|| format!("{}: the file is empty", path.display()))?;
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    let want = ["carrier_angle_deg", "fx_n", "fy_n", "torque_nm"];
    let idx: Vec<usize> = want
        .iter()
        .map(|w| {
            cols.iter().position(|c| c == w).ok_or_else(|| {
                format!(
                    "{}:1: expected a header with columns {want:?}, found {cols:?}",
                    path.display()
                )
            })
        })
        .collect::<Result<_, _>>()?;
    let mut rows = Vec::new();
    for (n, line) in lines {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let mut row = [0.0; 4];
        for (k, &i) in idx.iter().enumerate() {
            let cell = cells.get(i).copied().unwrap_or("");
            row[k] = cell.parse().map_err(|_| {
                format!(
                    "{}:{}: column {} expected a number, found \"{cell}\"",
                    path.display(),
                    n + 1,
                    want[k]
                )
            })?;
        }
        rows.push(row);
    }
    if rows.len() < 2 {
        return Err(format!("{}: needs at least two rows", path.display()));
    }
    if rows.windows(2).any(|w| w[1][0] <= w[0][0]) {
        return Err(format!(
            "{}: carrier_angle_deg must increase row by row",
            path.display()
        ));
    }
    Ok(rows)
}

/// The soil load at carrier angle φ (deg in [0, 360)): (fx, fy, torque about the planet axis).
pub fn soil_at(src: &SoilSource, deg: f64) -> (f64, f64, f64) {
    match src {
        SoilSource::None => (0.0, 0.0, 0.0),
        SoilSource::Synthetic => {
            let (lo, hi) = cycle::SOIL_DEG;
            if !(lo..=hi).contains(&deg) {
                return (0.0, 0.0, 0.0);
            }
            let x = (deg - lo) / (hi - lo);
            // a sine bump sin(π x^p) peaks at x^p = 1/2: p puts the peak at the paper's angle
            let bump = |peak_deg: f64| {
                let xp = (peak_deg - lo) / (hi - lo);
                let p = 0.5f64.ln() / xp.ln();
                (PI * x.powf(p)).sin()
            };
            // Fy: peak at 251°, through zero at 310°, small and positive to the exit
            let (xp, x0) = ((251.0 - lo) / (hi - lo), (310.0 - lo) / (hi - lo));
            let q = 0.5f64.ln() / (xp / x0).ln();
            let fy = (PI * (x / x0).powf(q)).sin() * (PI * x).sin();
            let (fx_paper, fy_paper, t_paper) =
                (-16.69 * bump(291.0), -12.56 * fy, -2.774 * bump(291.0));
            // mirror x: the paper's clockwise carrier into this model's counter-clockwise one
            (-fx_paper, fy_paper, -t_paper)
        }
        SoilSource::Table(rows) => {
            if deg < rows[0][0] || deg > rows[rows.len() - 1][0] {
                return (0.0, 0.0, 0.0);
            }
            let k = rows
                .partition_point(|r| r[0] <= deg)
                .clamp(1, rows.len() - 1);
            let (a, b) = (rows[k - 1], rows[k]);
            let s = (deg - a[0]) / (b[0] - a[0]);
            (
                a[1] + s * (b[1] - a[1]),
                a[2] + s * (b[2] - a[2]),
                a[3] + s * (b[3] - a[3]),
            )
        }
    }
}

/// One plot to draw.
struct PlotJob {
    file: String,
    series: Vec<Series>,
    marks: Vec<(String, f64, f64)>,
    labels: (String, String),
    title: String,
    equal: bool,
}

/// Figures printed at the end and used by tests.
#[derive(Debug, Default)]
pub struct Summary {
    /// Largest driving torque and its carrier angle (N·m, deg).
    pub drive_peak: (f64, f64),
    /// Smallest driving torque (N·m, deg).
    pub drive_min: (f64, f64),
    /// Largest support reaction magnitude (N, deg).
    pub support_peak: (f64, f64),
    /// Largest mesh forces 1–2, 2–3 (N).
    pub mesh_peaks: (f64, f64),
    /// Largest power-balance residual relative to the peak drive power.
    pub power_residual: f64,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// Runs the mechanism over one revolution at `rpm`, logging to `log` and drawing plots into `plots`.
pub fn run(
    model: &soilbin_scene::MechanismModel,
    rpm: f64,
    soil: &SoilSource,
    log: &Path,
    plots: &Path,
    info: &RunInfo,
) -> Result<Summary, String> {
    let k = &model.solver;
    let omega = rpm * TAU / 60.0;
    let steps = 720;
    let mut w = LogWriter::create(log, info).map_err(|e| e.to_string())?;
    let mut s = Summary {
        drive_peak: (f64::NEG_INFINITY, 0.0),
        drive_min: (f64::INFINITY, 0.0),
        ..Default::default()
    };
    let mut tip = Vec::new();
    let (mut td, mut sup_x, mut sup_y, mut ro, mut rb, mut rc, mut m12, mut m23) = (
        vec![],
        vec![],
        vec![],
        vec![],
        vec![],
        vec![],
        vec![],
        vec![],
    );
    let (mut i13, mut rel) = (vec![], vec![]);
    let mut pmax: f64 = 0.0;
    let mut res: f64 = 0.0;
    let v3 = |a: [f64; 2]| [a[0], a[1], 0.0];
    let norm = |a: [f64; 2]| a[0].hypot(a[1]);
    for i in 0..=steps {
        let phi = TAU * i as f64 / steps as f64;
        let deg = phi.to_degrees();
        let st = k.train().state(phi);
        let (fx, fy, tq) = soil_at(soil, deg.rem_euclid(360.0));
        let load = SoilLoad {
            force: [fx, fy],
            torque_about_b: tq,
        };
        let l = k.solve(phi, omega, load);
        let t = phi / omega.abs();
        w.record(
            "/mechanism/state",
            t,
            &MechanismStateRecord {
                time_s: t,
                carrier_angle_deg: deg,
                carrier_speed_rpm: rpm,
                arm_angle_deg: st.arm.to_degrees(),
                planet_rel_angle_deg: st.planet_rel.to_degrees(),
                intermediate_rel_angle_deg: st.intermediate_rel.to_degrees(),
                i13: st.i13,
                tip_position_m: v3(st.tip),
                drive_torque_nm: l.drive_torque,
                bearing_o_n: v3(l.bearing_o),
                bearing_c_n: v3(l.bearing_c),
                bearing_b_n: v3(l.bearing_b),
                mesh_12_n: l.mesh_12.0,
                mesh_23_n: l.mesh_23.0,
                support_n: v3(l.support_force),
                soil_force_n: [fx, fy, 0.0],
                soil_torque_nm: tq,
            },
        )
        .map_err(|e| e.to_string())?;
        if l.drive_torque > s.drive_peak.0 {
            s.drive_peak = (l.drive_torque, deg);
        }
        if l.drive_torque < s.drive_min.0 {
            s.drive_min = (l.drive_torque, deg);
        }
        let sup = norm(l.support_force);
        if sup > s.support_peak.0 {
            s.support_peak = (sup, deg);
        }
        s.mesh_peaks.0 = s.mesh_peaks.0.max(l.mesh_12.0);
        s.mesh_peaks.1 = s.mesh_peaks.1.max(l.mesh_23.0);
        pmax = pmax.max(l.drive_power.abs());
        res = res.max(l.power_residual.abs());
        tip.push((st.tip[0] * 1e3, st.tip[1] * 1e3));
        td.push((deg, l.drive_torque));
        sup_x.push((deg, l.support_force[0]));
        sup_y.push((deg, l.support_force[1]));
        ro.push((deg, norm(l.bearing_o)));
        rb.push((deg, norm(l.bearing_b)));
        rc.push((deg, norm(l.bearing_c)));
        m12.push((deg, l.mesh_12.0));
        m23.push((deg, l.mesh_23.0));
        i13.push((deg, st.i13));
        rel.push((deg, st.planet_rel.to_degrees() / 100.0));
    }
    s.power_residual = res / pmax.max(1e-300);
    w.finish().map_err(|e| e.to_string())?;
    s.files.push(log.to_path_buf());
    std::fs::create_dir_all(plots).map_err(|e| format!("{}: {e}", plots.display()))?;
    let marks: Vec<(String, f64, f64)> = [0.0, 35.0, 108.0, 216.0, 251.0, 291.0, 306.0, 339.0]
        .iter()
        .map(|&d: &f64| {
            let p = k.train().state(d.to_radians()).tip;
            (format!("{d:.0}°"), p[0] * 1e3, p[1] * 1e3)
        })
        .collect();
    let ser = |name: &str, pts: &Vec<(f64, f64)>| Series {
        name: name.into(),
        points: pts.clone(),
    };
    let title = |t: &str| format!("{t} at {rpm} r/min");
    let mut marks = Some(marks);
    let mut job =
        |file: &str, series: Vec<Series>, labels: (&str, &str), title: String, equal: bool| {
            PlotJob {
                file: file.into(),
                series,
                marks: if equal {
                    marks.take().unwrap_or_default()
                } else {
                    vec![]
                },
                labels: (labels.0.into(), labels.1.into()),
                title,
                equal,
            }
        };
    let jobs = vec![
        job(
            "trajectory.png",
            vec![ser("claw tip (machine frame)", &tip)],
            ("x (mm)", "y (mm)"),
            "Claw-tip trajectory, carrier angles marked".into(),
            true,
        ),
        job(
            "ratios.png",
            vec![
                ser("i13", &i13),
                ser("planet angle rel. carrier / 100 (deg)", &rel),
            ],
            ("carrier angle (deg)", ""),
            title("Planet speed ratio and relative angle"),
            false,
        ),
        job(
            "bearing_forces.png",
            vec![
                ser("|R_O| carrier at O", &ro),
                ser("|R_B| planet pin", &rb),
                ser("|R_C| intermediate pin", &rc),
            ],
            ("carrier angle (deg)", "force (N)"),
            title("Bearing forces"),
            false,
        ),
        job(
            "mesh_forces.png",
            vec![
                ser("sun–intermediate", &m12),
                ser("intermediate–planet", &m23),
            ],
            ("carrier angle (deg)", "force (N)"),
            title("Gear mesh forces"),
            false,
        ),
        job(
            "drive_torque.png",
            vec![ser("driving torque", &td)],
            ("carrier angle (deg)", "torque (N·m)"),
            title("Driving torque"),
            false,
        ),
        job(
            "support_reaction.png",
            vec![ser("support x", &sup_x), ser("support y", &sup_y)],
            ("carrier angle (deg)", "force (N)"),
            title("Frame support reaction"),
            false,
        ),
    ];
    for j in jobs {
        let out = plots.join(&j.file);
        plot_series(
            &j.series,
            &j.marks,
            (&j.labels.0, &j.labels.1),
            &out,
            &j.title,
            j.equal,
        )?;
        s.files.push(out);
    }
    Ok(s)
}
