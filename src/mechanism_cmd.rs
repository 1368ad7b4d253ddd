//! `soilbin mechanism FILE`: the mechanism alone over one carrier revolution — kinematics and the
//! kineto-static loads at a constant speed, with a soil load (none, the synthetic load of the paper's
//! size, or a CSV), written to an MCAP log (`/mechanism/state`) and drawn as plots.

use glam::DVec3;
use soilbin_log::plot::{plot_series, Series};
use soilbin_log::{LogWriter, MechanismStateRecord, RunInfo};
pub use soilbin_mech::soil::SoilSource;
use soilbin_mech::{ArmLoad, MultibodyMechanism};
use std::f64::consts::TAU;
use std::path::{Path, PathBuf};

/// Reads a soil-load CSV; errors name the file and line.
pub fn read_soil_csv(path: &Path) -> Result<Vec<[f64; 4]>, String> {
    let t = soilbin_log::Table::read(path).map_err(|e| e.to_string())?;
    let want = ["carrier_angle_deg", "fx_n", "fy_n", "torque_nm"];
    let idx = t.columns(&want).map_err(|e| e.to_string())?;
    let cols: Vec<(usize, &str)> = idx.iter().copied().zip(want).collect();
    let rows: Vec<[f64; 4]> = t
        .numbers(&cols)
        .map_err(|e| e.to_string())?
        .into_iter()
        .map(|r| [r[0], r[1], r[2], r[3]])
        .collect();
    if rows.windows(2).any(|w| w[1][0] <= w[0][0]) {
        return Err(format!(
            "{}: carrier_angle_deg must increase row by row",
            t.file()
        ));
    }
    Ok(rows)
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
    /// Largest kineto-static driving torque magnitude (N·m).
    pub kinetostatic_peak: f64,
    /// RMS of rapier's drive torque − the kineto-static one over the revolution (N·m).
    pub multibody_rms: f64,
    /// Largest gear-law residual |q − g(q_c)| of the multibody (rad).
    pub gear_residual: f64,
    /// Largest power-balance residual relative to the peak drive power.
    pub power_residual: f64,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// Runs the mechanism over one revolution at `rpm` from φ = 0: the rapier multibody (step `dt`,
/// the file's drive) with the soil load on the arm, and at every sample the kineto-static loads at
/// the multibody's carrier angle and speed; logged to `log`, plots drawn into `plots`.
pub fn run(
    model: &soilbin_scene::MechanismModel,
    rpm: f64,
    dt: f64,
    soil: &SoilSource,
    log: &Path,
    plots: &Path,
    info: &RunInfo,
) -> Result<Summary, String> {
    let k = &model.solver;
    let omega = rpm * TAU / 60.0;
    let mut opts = model.multibody_options(dt, rpm);
    opts.start_angle = 0.0;
    let mut mb = MultibodyMechanism::new(k.clone(), opts).map_err(|e| e.to_string())?;
    let steps = (TAU / omega.abs() / dt).ceil() as usize;
    let every = (steps / 720).max(1);
    let mut w = LogWriter::create(log, info).map_err(|e| e.to_string())?;
    let mut s = Summary {
        drive_peak: (f64::NEG_INFINITY, 0.0),
        drive_min: (f64::INFINITY, 0.0),
        ..Default::default()
    };
    let mut tip = Vec::new();
    let (mut td, mut td_ks, mut sup_x, mut sup_y, mut ro, mut rb, mut rc, mut m12, mut m23) = (
        vec![],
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
    let (mut sq, mut n_sq) = (0.0, 0usize);
    let v3 = |a: [f64; 2]| [a[0], a[1], 0.0];
    let norm = |a: [f64; 2]| a[0].hypot(a[1]);
    let mut prev = mb.state();
    for i in 0..=steps {
        // the step's impulse belongs to the pose at its start (velocities live at half steps)
        let phi = prev.carrier;
        let load = soil.load(phi);
        mb.set_arm_load(ArmLoad {
            force: DVec3::new(load.force[0], load.force[1], 0.0),
            torque_about_b: DVec3::new(0.0, 0.0, load.torque_about_b),
        });
        let now = mb.step();
        let l = k.solve(phi, prev.carrier_speed, load);
        sq += (now.drive_torque - l.drive_torque).powi(2);
        n_sq += 1;
        s.gear_residual = s
            .gear_residual
            .max(now.gear_residual.0.max(now.gear_residual.1));
        let here = prev;
        prev = now;
        if i % every != 0 {
            continue;
        }
        let deg = phi.to_degrees();
        let st = k.train().state(phi);
        let t = here.time;
        let torque = now.drive_torque;
        w.record(
            "/mechanism/state",
            t,
            &MechanismStateRecord {
                time_s: t,
                carrier_angle_deg: deg,
                carrier_speed_rpm: here.carrier_speed * 60.0 / TAU,
                arm_angle_deg: here.arm_angle.to_degrees(),
                planet_rel_angle_deg: here.planet_rel.to_degrees(),
                intermediate_rel_angle_deg: here.intermediate_rel.to_degrees(),
                i13: st.i13,
                tip_position_m: here.tip.to_array(),
                drive_torque_nm: torque,
                kinetostatic_drive_torque_nm: l.drive_torque,
                gear_residual_rad: here.gear_residual.0.max(here.gear_residual.1),
                bearing_o_n: v3(l.bearing_o),
                bearing_c_n: v3(l.bearing_c),
                bearing_b_n: v3(l.bearing_b),
                mesh_12_n: l.mesh_12.0,
                mesh_23_n: l.mesh_23.0,
                support_n: v3(l.support_force),
                soil_force_n: [load.force[0], load.force[1], 0.0],
                soil_torque_nm: load.torque_about_b,
            },
        )
        .map_err(|e| e.to_string())?;
        let deg = deg.rem_euclid(360.0);
        if torque > s.drive_peak.0 {
            s.drive_peak = (torque, deg);
        }
        if torque < s.drive_min.0 {
            s.drive_min = (torque, deg);
        }
        s.kinetostatic_peak = s.kinetostatic_peak.max(l.drive_torque.abs());
        let sup = norm(l.support_force);
        if sup > s.support_peak.0 {
            s.support_peak = (sup, deg);
        }
        s.mesh_peaks.0 = s.mesh_peaks.0.max(l.mesh_12.0);
        s.mesh_peaks.1 = s.mesh_peaks.1.max(l.mesh_23.0);
        pmax = pmax.max(l.drive_power.abs());
        res = res.max(l.power_residual.abs());
        tip.push((here.tip.x * 1e3, here.tip.y * 1e3));
        td.push((deg, torque));
        td_ks.push((deg, l.drive_torque));
        sup_x.push((deg, l.support_force[0]));
        sup_y.push((deg, l.support_force[1]));
        ro.push((deg, norm(l.bearing_o)));
        rb.push((deg, norm(l.bearing_b)));
        rc.push((deg, norm(l.bearing_c)));
        m12.push((deg, l.mesh_12.0));
        m23.push((deg, l.mesh_23.0));
        i13.push((deg, st.i13));
        rel.push((deg, here.planet_rel.to_degrees() / 100.0));
    }
    s.multibody_rms = (sq / n_sq.max(1) as f64).sqrt();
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
            vec![
                ser("rapier multibody (motor impulse / dt)", &td),
                ser("kineto-static", &td_ks),
            ],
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
        )
        .map_err(|e| e.to_string())?;
        s.files.push(out);
    }
    Ok(s)
}
