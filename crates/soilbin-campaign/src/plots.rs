//! The plots a run draws beside its log: the soil resistance against carrier angle (the analogue of
//! the reference paper's Figure 9 a, b) and the driving torque of a co-simulation; the trajectory,
//! ratios, bearing and mesh forces, drive torque and support reaction of the mechanism alone.

use soilbin_log::plot::{plot_series, Series};
use soilbin_log::PlotError;
use soilbin_mech::{KinetoStatics, MechanismSample};
use std::path::{Path, PathBuf};

/// Carrier angles of the samples in degrees, unwrapped onto the run's own range so that a run
/// through 360° draws one curve.
fn unwrapped_degrees(samples: &[MechanismSample]) -> Vec<f64> {
    let mut angle: Vec<f64> = Vec::with_capacity(samples.len());
    let mut turns = 0.0;
    for s in samples {
        let a = s.carrier_angle.to_degrees().rem_euclid(360.0);
        if let Some(&last) = angle.last() {
            if a + turns < last - 180.0 {
                turns += 360.0;
            }
        }
        angle.push(a + turns);
    }
    angle
}

/// The soil-resistance and drive-torque plots of a co-simulation next to its log
/// (`<stem>-soil-force.png`, `<stem>-soil-torque.png`, `<stem>-drive-torque.png`); rapier's drive
/// torque beside the kineto-static one under two-way coupling.
pub fn soil_resistance_plots(
    log: &Path,
    samples: &[MechanismSample],
    two_way: bool,
) -> Result<Vec<PathBuf>, PlotError> {
    let stem = log
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "run".into());
    let dir = log.parent().unwrap_or(Path::new(""));
    let angle = unwrapped_degrees(samples);
    let series = |name: &str, f: &dyn Fn(&MechanismSample) -> f64| Series {
        name: name.into(),
        points: angle.iter().zip(samples).map(|(a, s)| (*a, f(s))).collect(),
    };
    let x = "carrier angle (deg)";
    let mut files = vec![];
    let mut draw = |file: String, s: Vec<Series>, y: &str, title: &str| -> Result<(), PlotError> {
        let p = dir.join(file);
        plot_series(&s, &[], (x, y), &p, title, false)?;
        files.push(p);
        Ok(())
    };
    draw(
        format!("{stem}-soil-force.png"),
        vec![
            series("Fx (mechanism x)", &|s| s.soil_force.x),
            series("Fy (up)", &|s| s.soil_force.y),
        ],
        "force on the arm (N)",
        "Soil resistance on the arm",
    )?;
    draw(
        format!("{stem}-soil-torque.png"),
        vec![series("torque about the planet axis", &|s| {
            s.soil_torque_about_b
        })],
        "torque (N·m)",
        "Soil torque on the arm about the planet axis",
    )?;
    let mut d = vec![series("kineto-static", &|s| s.kinetostatic_drive_torque())];
    if two_way {
        d.insert(0, series("rapier multibody drive", &|s| s.drive_torque));
    }
    draw(
        format!("{stem}-drive-torque.png"),
        d,
        "torque (N·m)",
        "Driving torque on the carrier under the soil load",
    )?;
    Ok(files)
}

/// One plot: file name, series, axis labels, title.
type PlotJob<'a> = (&'a str, Vec<Series>, (&'a str, &'a str), String);

/// The plots of the mechanism alone over a revolution at `rpm`, into `dir`: the claw-tip
/// trajectory with the study's carrier angles marked, the planet ratio, bearing and mesh forces, the
/// driving torque (the multibody's beside the kineto-static one) and the support reaction.
pub fn mechanism_plots(
    dir: &Path,
    solver: &KinetoStatics,
    samples: &[MechanismSample],
    rpm: f64,
) -> Result<Vec<PathBuf>, PlotError> {
    std::fs::create_dir_all(dir).map_err(|e| PlotError::Draw {
        path: dir.to_path_buf(),
        reason: e.to_string(),
    })?;
    let deg: Vec<f64> = samples
        .iter()
        .map(|s| s.carrier_angle.to_degrees().rem_euclid(360.0))
        .collect();
    let norm = |a: [f64; 2]| a[0].hypot(a[1]);
    let ser = |name: &str, f: &dyn Fn(&MechanismSample) -> f64| Series {
        name: name.into(),
        points: deg.iter().zip(samples).map(|(d, s)| (*d, f(s))).collect(),
    };
    let tip = Series {
        name: "claw tip (machine frame)".into(),
        points: samples
            .iter()
            .map(|s| (s.tip.x * 1e3, s.tip.y * 1e3))
            .collect(),
    };
    let marks: Vec<(String, f64, f64)> = [0.0, 35.0, 108.0, 216.0, 251.0, 291.0, 306.0, 339.0]
        .iter()
        .map(|&d: &f64| {
            let p = solver.train().state(d.to_radians()).tip;
            (format!("{d:.0}°"), p[0] * 1e3, p[1] * 1e3)
        })
        .collect();
    let title = |t: &str| format!("{t} at {rpm} r/min");
    let angle = "carrier angle (deg)";
    let jobs: Vec<PlotJob> = vec![
        (
            "ratios.png",
            vec![
                ser("i13", &|s| s.i13),
                ser("planet angle rel. carrier / 100 (deg)", &|s| {
                    s.planet_rel.to_degrees() / 100.0
                }),
            ],
            (angle, ""),
            title("Planet speed ratio and relative angle"),
        ),
        (
            "bearing_forces.png",
            vec![
                ser("|R_O| carrier at O", &|s| norm(s.loads.bearing_o)),
                ser("|R_B| planet pin", &|s| norm(s.loads.bearing_b)),
                ser("|R_C| intermediate pin", &|s| norm(s.loads.bearing_c)),
            ],
            (angle, "force (N)"),
            title("Bearing forces"),
        ),
        (
            "mesh_forces.png",
            vec![
                ser("sun–intermediate", &|s| s.loads.mesh_12.0),
                ser("intermediate–planet", &|s| s.loads.mesh_23.0),
            ],
            (angle, "force (N)"),
            title("Gear mesh forces"),
        ),
        (
            "drive_torque.png",
            vec![
                ser("rapier multibody (motor impulse / dt)", &|s| s.drive_torque),
                ser("kineto-static", &|s| s.kinetostatic_drive_torque()),
            ],
            (angle, "torque (N·m)"),
            title("Driving torque"),
        ),
        (
            "support_reaction.png",
            vec![
                ser("support x", &|s| s.loads.support_force[0]),
                ser("support y", &|s| s.loads.support_force[1]),
            ],
            (angle, "force (N)"),
            title("Frame support reaction"),
        ),
    ];
    let mut files = Vec::new();
    let out = dir.join("trajectory.png");
    plot_series(
        &[tip],
        &marks,
        ("x (mm)", "y (mm)"),
        &out,
        "Claw-tip trajectory, carrier angles marked",
        true,
    )?;
    files.push(out);
    for (file, series, labels, title) in jobs {
        let out = dir.join(file);
        plot_series(&series, &[], labels, &out, &title, false)?;
        files.push(out);
    }
    Ok(files)
}
