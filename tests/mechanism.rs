//! The gear train and arm kinematics (issue 5) against closed forms and the spec's Python oracle
//! (`spec/tools/mechanism_check.py`, run at N = 72,000 grid points; its linear interpolation and
//! trapezoid integration are good to about 1e-4 mm and 1e-4°, the tolerances below leave a margin).

use soilbin_mech::*;
use std::f64::consts::{PI, TAU};

fn reference() -> GearTrain {
    GearTrain::new(TrainParams::reference()).unwrap()
}

/// Closure gives A = 2a for n = 1 whatever the deformation (spec §1.5); r(0) = a(1+k) and the near
/// vertex r(π/m) = a(1−k); dr/dθ and d²r/dθ² match central differences.
#[test]
fn pitch_curve_closed_forms() {
    for m in [0.8, 1.0, 1.2, 1.44, 2.0] {
        let c = PitchCurve::new(0.029, 0.16, m, 1).unwrap();
        let a_c = closure_center_distance(&c, 1.0).unwrap();
        assert!((a_c - 0.058).abs() < 1e-12, "m = {m}: A = {a_c}");
        assert!((c.radius(0.0) - 0.029 * 1.16).abs() < 1e-15);
        assert!((c.radius(PI / m) - 0.029 * 0.84).abs() < 1e-15);
        for t in [0.3, 1.1, 2.9, 4.0, 5.5] {
            let h = 1e-6;
            let fd = (c.radius(t + h) - c.radius(t - h)) / (2.0 * h);
            assert!((fd - c.radius_derivative(t)).abs() < 1e-10, "{fd}");
            let fd2 = (c.radius_derivative(t + h) - c.radius_derivative(t - h)) / (2.0 * h);
            assert!((fd2 - c.radius_second_derivative(t)).abs() < 1e-8);
        }
    }
    // the reference curve: convex, κ_min = 0.02931 1/mm (oracle)
    let c = TrainParams::reference().curve;
    let (kappa, _) = c.min_curvature(20_000);
    assert!((kappa - 29.31).abs() < 0.01, "κ_min = {kappa} 1/m");
}

/// The impossible gears are refused with the reason.
#[test]
fn bad_gear_parameters_are_errors() {
    let msg = PitchCurve::new(0.029, 0.16, 0.5, 1)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("deformation") && msg.contains("1/2"), "{msg}");
    let msg = PitchCurve::new(0.029, 1.0, 1.0, 1).unwrap_err().to_string();
    assert!(msg.contains("eccentricity"), "{msg}");
    let msg = PitchCurve::new(0.029, 0.6, 3.0, 1).unwrap_err().to_string();
    assert!(
        msg.contains("not convex") && msg.contains("undercut"),
        "{msg}"
    );
    let mut p = TrainParams::reference();
    p.center_distance = Some(0.030);
    let msg = GearTrain::new(p).unwrap_err().to_string();
    assert!(msg.contains("cannot span"), "{msg}");
    p.center_distance = Some(0.0585);
    let msg = GearTrain::new(p).unwrap_err().to_string();
    assert!(
        msg.contains("does not close") && msg.contains("0.058000"),
        "{msg}"
    );
}

/// The mate is the same gear, rotated (spec §1.5): the intermediate's traced pitch curve equals the
/// sun's turned by a constant angle, to round-off of the tables.
#[test]
fn mate_is_the_same_gear_rotated() {
    let t = reference();
    let c = t.params.curve;
    // find the rotation from the far vertex: where R2 is largest
    let (mut best, mut at) = (0.0, 0.0);
    for i in 0..36_000 {
        let x = TAU * i as f64 / 36_000.0;
        let r = t.intermediate_radius(x).0;
        if r > best {
            best = r;
            at = x;
        }
    }
    let worst = (0..720)
        .map(|i| {
            let x = TAU * i as f64 / 720.0;
            (t.intermediate_radius(x + at).0 - c.radius(x)).abs()
        })
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-6,
        "mate differs from the rotated gear by {worst} m"
    );
}

/// Closure of the planet: it turns exactly once relative to the carrier per revolution, so the arm
/// only swings; i12 spans r_min/r_max … r_max/r_min exactly; i13's range and the arm swing match the
/// oracle (0.5265–1.6952; −126.1° … −57.1°).
#[test]
fn train_ratios_and_closure() {
    let t = reference();
    assert!((t.planet_turn_per_revolution() - TAU).abs() < 1e-9);
    assert!((t.carrier_radius - 0.10968015476952058).abs() < 1e-12);
    let (mut i12, mut i13, mut arm) = ((9.0f64, 0.0f64), (9.0f64, 0.0f64), (9.0f64, -9.0f64));
    for i in 0..7200 {
        let s = t.state(TAU * i as f64 / 7200.0);
        i12 = (i12.0.min(s.i12), i12.1.max(s.i12));
        i13 = (i13.0.min(s.i13), i13.1.max(s.i13));
        arm = (arm.0.min(s.arm), arm.1.max(s.arm));
    }
    assert!((i12.0 - 24.36 / 33.64).abs() < 1e-6 && (i12.1 - 33.64 / 24.36).abs() < 1e-6);
    assert!(
        (i13.0 - 0.526491).abs() < 2e-4 && (i13.1 - 1.695191).abs() < 2e-4,
        "{i13:?}"
    );
    assert!((arm.0.to_degrees() + 126.1).abs() < 0.06 && (arm.1.to_degrees() + 57.1).abs() < 0.06);
    // a revolution later everything repeats, the arm at the same absolute angle
    let (a, b) = (t.state(1.0), t.state(1.0 + TAU));
    assert!((b.arm - a.arm).abs() < 1e-9 && (b.tip[0] - a.tip[0]).abs() < 1e-10);
}

/// Tip position, arm angle and ratios at the marked carrier angles against the oracle.
#[test]
fn tip_positions_match_the_oracle() {
    let t = reference();
    // (φ°, x mm, y mm, arm °, i12, i13) from mechanism_check.py at N = 72,000
    let oracle = [
        (
            0.0f64, -54.10195, -272.57920, -121.00000, 1.363412, 1.359972,
        ),
        (35.0, -96.52059, -194.75644, -125.87752, 1.100118, 0.924741),
        (108.0, -97.78486, -207.20336, -101.59063, 0.727201, 0.532246),
        (216.0, 77.40551, -335.61771, -58.50336, 0.887674, 0.834576),
        (251.0, 125.62284, -377.74156, -59.51380, 1.026399, 1.258194),
        (291.0, 96.35443, -415.23620, -79.66530, 1.215560, 1.664772),
        (306.0, 64.79123, -406.73295, -89.94183, 1.281138, 1.695185),
        (339.0, -12.89470, -335.67088, -111.25670, 1.373605, 1.554110),
    ];
    for (deg, x, y, arm, i12, i13) in oracle {
        let s = t.state(deg.to_radians());
        let (sx, sy) = (s.tip[0] * 1e3, s.tip[1] * 1e3);
        assert!(
            (sx - x).abs() < 5e-3 && (sy - y).abs() < 5e-3,
            "{deg}°: ({sx}, {sy}) vs ({x}, {y})"
        );
        assert!(
            (s.arm.to_degrees() - arm).abs() < 1e-3,
            "{deg}°: arm {}",
            s.arm.to_degrees()
        );
        assert!(
            (s.i12 - i12).abs() < 1e-5 && (s.i13 - i13).abs() < 1e-4,
            "{deg}°: {} {}",
            s.i12,
            s.i13
        );
    }
}

/// The soil window: with the ground at the mean height of the tip at 216° and 339°, the tip is below
/// ground exactly between them, 79.6 mm deep at most, lowest at 290.7° (oracle).
#[test]
fn soil_window_and_depth() {
    let t = reference();
    let y = |deg: f64| t.state(deg.to_radians()).tip[1];
    let ground = 0.5 * (y(216.0) + y(339.0));
    let cross = |lo: f64, hi: f64| {
        let (mut a, mut b) = (lo, hi);
        for _ in 0..60 {
            let mid = 0.5 * (a + b);
            if (y(a) - ground) * (y(mid) - ground) <= 0.0 {
                b = mid;
            } else {
                a = mid;
            }
        }
        0.5 * (a + b)
    };
    let (enter, leave) = (cross(200.0, 230.0), cross(320.0, 350.0));
    assert!(
        (enter - 216.0).abs() < 0.05 && (leave - 339.0).abs() < 0.05,
        "{enter} {leave}"
    );
    let (mut low, mut at) = (0.0, 0.0);
    for i in 0..36_000 {
        let d = 360.0 * i as f64 / 36_000.0;
        if y(d) < low {
            low = y(d);
            at = d;
        }
    }
    assert!(
        ((ground - low) * 1e3 - 79.62).abs() < 0.05,
        "depth {} mm",
        (ground - low) * 1e3
    );
    assert!((at - 290.65).abs() < 0.05, "lowest at {at}°");
    for d in [100.0, 200.0, 345.0, 10.0] {
        assert!(y(d) > ground, "above ground at {d}°");
    }
}

/// Velocity and acceleration of the tip are the derivatives of its position (closed forms of §2.2
/// against central differences), and dα2/dφ = i12.
#[test]
fn tip_derivatives_are_consistent() {
    let t = reference();
    let h = 1e-5;
    for deg in [5.0f64, 77.0, 125.0, 216.0, 290.0, 333.0] {
        let x = deg.to_radians();
        let (a, s, b) = (t.state(x - h), t.state(x), t.state(x + h));
        for k in 0..2 {
            let v = (b.tip[k] - a.tip[k]) / (2.0 * h);
            assert!(
                (v - s.tip_d[k]).abs() < 1e-8,
                "{deg}° v{k}: {v} vs {}",
                s.tip_d[k]
            );
            let acc = (b.tip_d[k] - a.tip_d[k]) / (2.0 * h);
            assert!(
                (acc - s.tip_dd[k]).abs() < 1e-6,
                "{deg}° a{k}: {acc} vs {}",
                s.tip_dd[k]
            );
        }
        let w = (b.intermediate_rel - a.intermediate_rel) / (2.0 * h);
        assert!((w - s.i12).abs() < 1e-8);
        let di13 = (b.i13 - a.i13) / (2.0 * h);
        assert!((di13 - s.di13).abs() < 1e-5, "{deg}°: {di13} vs {}", s.di13);
    }
}

/// Small-eccentricity check (spec §1.6): collinear plain ellipses, k = 0.02, swing ≈ ±4k rad; k = 0
/// makes the arm translate and the tip circle at R_B.
#[test]
fn small_eccentricity_limits() {
    let mut p = TrainParams::reference();
    p.curve = PitchCurve::new(0.029, 0.02, 1.0, 1).unwrap();
    p.center_angle = PI;
    let t = GearTrain::new(p).unwrap();
    let (lo, hi) = (0..3600)
        .map(|i| t.state(TAU * i as f64 / 3600.0).arm)
        .fold((9.0f64, -9.0f64), |(a, b), x| (a.min(x), b.max(x)));
    let amplitude = 0.5 * (hi - lo);
    assert!(
        (amplitude - 4.0 * 0.02).abs() < 3.5e-3,
        "swing ±{amplitude} rad"
    );
    p.curve = PitchCurve::new(0.029, 0.0, 1.0, 1).unwrap();
    let t = GearTrain::new(p).unwrap();
    for i in 0..36 {
        let s = t.state(TAU * i as f64 / 36.0);
        assert!((s.arm - p.arm_install_angle).abs() < 1e-10);
        assert!((s.i13 - 1.0).abs() < 1e-12);
    }
}

/// The spec's estimated soil model (§4): |F| = 25 N + 0.4 N/mm × depth, opposite to the tip's velocity
/// relative to the soil, the machine moving so that soil entry and exit coincide (264 mm a turn).
fn oracle_soil(k: &KinetoStatics, phi: f64, omega: f64) -> SoilLoad {
    let t = k.train();
    let y = |deg: f64| t.state(deg.to_radians()).tip;
    let ground = 0.5 * (y(216.0)[1] + y(339.0)[1]);
    let dx = y(339.0)[0] - y(216.0)[0];
    let spacing = dx.abs() * 360.0 / 123.0; // m per revolution
    let v_machine = -dx.signum() * spacing * omega / TAU;
    let s = t.state(phi);
    let depth_mm = ((ground - s.tip[1]) * 1e3).max(0.0);
    if depth_mm <= 0.0 {
        return SoilLoad::default();
    }
    let v = k.tip_velocity(phi, omega);
    let vr = [v[0] + v_machine, v[1]];
    let n = (vr[0] * vr[0] + vr[1] * vr[1]).sqrt().max(1e-12);
    let mag = 25.0 + 0.4 * depth_mm;
    let f = [-mag * vr[0] / n, -mag * vr[1] / n];
    let r = [s.tip[0] - s.b[0], s.tip[1] - s.b[1]];
    SoilLoad {
        force: f,
        torque_about_b: r[0] * f[1] - r[1] * f[0],
    }
}

fn solver(alpha_deg: f64) -> KinetoStatics {
    KinetoStatics::new(reference(), MassModel::default(), alpha_deg.to_radians()).unwrap()
}

/// Power balance (drive power = d(KE)/dt − gravity, soil and cam power) to 1e-6 of the peak drive
/// power, and the global moment about O to round-off, at 40 and 240 r/min with the oracle's loads; the
/// driving torque range and the peak mesh forces match the oracle (−1.834 … 9.737 N·m, f23 ≤ 789.3 N,
/// f12 ≤ 967.4 N at 40 r/min; −1.744 … 13.311 N·m at 240 r/min).
#[test]
fn kinetostatics_balance_and_oracle() {
    let k = solver(20.0);
    let (m2, c2, j2) = k.intermediate_mass();
    assert!(
        (m2 - 0.205).abs() < 1e-3 && ((c2[0].hypot(c2[1])) * 1e3 - 4.57).abs() < 0.02,
        "{m2} {c2:?}"
    );
    assert!(
        (j2 + m2 * (c2[0] * c2[0] + c2[1] * c2[1]) - 8.940e-5).abs() < 2e-7,
        "{j2}"
    );
    for (rpm, lo, hi, f23_max, f12_max) in [
        (40.0, -1.834, 9.737, Some(789.3), Some(967.4)),
        (240.0, -1.744, 13.311, None, None),
    ] {
        let omega = rpm * TAU / 60.0;
        let n = 7200;
        let (mut tmin, mut tmax, mut pmax, mut res, mut mres) =
            (9e9f64, -9e9f64, 0.0f64, 0.0f64, 0.0f64);
        let (mut f23m, mut f12m) = (0.0f64, 0.0f64);
        let mut flips = 0;
        let mut last_flank = 0.0;
        for i in 0..n {
            let phi = TAU * i as f64 / n as f64;
            let l = k.solve(phi, omega, oracle_soil(&k, phi, omega));
            tmin = tmin.min(l.drive_torque);
            tmax = tmax.max(l.drive_torque);
            pmax = pmax.max(l.drive_power.abs());
            res = res.max(l.power_residual.abs());
            mres = mres.max(l.moment_residual.abs());
            f23m = f23m.max(l.mesh_23.0);
            f12m = f12m.max(l.mesh_12.0);
            if last_flank != 0.0 && l.flank_23 != last_flank {
                flips += 1;
            }
            last_flank = l.flank_23;
        }
        eprintln!(
            "{rpm} r/min: Td {tmin:.4}..{tmax:.4} N·m, f23 ≤ {f23m:.1} N, f12 ≤ {f12m:.1} N, \
             power residual {res:.2e} W of {pmax:.2} W, moment residual {mres:.1e} N·m, flank changes {flips}"
        );
        assert!(
            res <= 1e-6 * pmax,
            "{rpm} r/min: power residual {res:e} W of {pmax} W"
        );
        assert!(mres < 1e-9, "{rpm} r/min: moment residual {mres:e}");
        assert!(
            (tmin - lo).abs() < 0.02 && (tmax - hi).abs() < 0.02,
            "{rpm} r/min: Td {tmin}..{tmax}"
        );
        if let (Some(a), Some(b)) = (f23_max, f12_max) {
            assert!(
                (f23m - a).abs() < 1.5 && (f12m - b).abs() < 1.5,
                "f23 {f23m} f12 {f12m}"
            );
            assert_eq!(flips, 2, "the 2–3 mesh changes flank twice a turn");
        }
    }
}

/// Line-of-action checks the power balance cannot make (spec §5): with α = 0 each mesh force lies
/// along the common pitch tangent; with circular gears (k = 0) the radial / tangential ratio is tan α.
#[test]
fn line_of_action_direction() {
    let k = solver(0.0);
    for i in 0..36 {
        let phi = TAU * i as f64 / 36.0;
        let l = k.solve(phi, 4.0, oracle_soil(&k, phi, 4.0));
        for (w, t) in [(l.mesh_12.1, l.tangents.0), (l.mesh_23.1, l.tangents.1)] {
            assert!(
                (w[0] * t[1] - w[1] * t[0]).abs() < 1e-12,
                "α = 0: force along the tangent"
            );
        }
    }
    let mut p = TrainParams::reference();
    p.curve = PitchCurve::new(0.029, 0.0, 1.0, 1).unwrap();
    let circ = KinetoStatics::new(
        GearTrain::new(p).unwrap(),
        MassModel::default(),
        20f64.to_radians(),
    )
    .unwrap();
    for i in 0..36 {
        let phi = TAU * i as f64 / 36.0;
        let l = circ.solve(
            phi,
            4.0,
            SoilLoad {
                force: [3.0, -10.0],
                torque_about_b: 1.5,
            },
        );
        let s = circ.train().state(phi);
        let u = [s.b[0] - s.c[0], s.b[1] - s.c[1]];
        let nu = (u[0] * u[0] + u[1] * u[1]).sqrt();
        let u = [u[0] / nu, u[1] / nu];
        let w = l.mesh_23.1;
        let radial = (w[0] * u[0] + w[1] * u[1]).abs();
        let tangential = (w[0] * -u[1] + w[1] * u[0]).abs();
        assert!((radial / tangential - 20f64.to_radians().tan()).abs() < 1e-12);
    }
}

/// The parametric arm builds into a DEM triangle mesh with no degenerate triangle, its claw tip at
/// (L, 0, 0), and its volume and centre of mass from the closed-mesh integrals.
#[test]
fn parametric_arm_mesh_for_contact() {
    let arm = ParametricArm::new(318.0 * 1e-3, 0.03, 0.05).unwrap();
    let t = arm.triangles();
    let (mesh, report) = soilbin_dem::TriangleMesh::from_triangles(&t).unwrap();
    assert_eq!(report.degenerate_dropped, 0);
    assert_eq!(mesh.len(), 14);
    assert_eq!(mesh.vertices().len(), 9);
    let mp = mass_properties(&t, 2700.0).unwrap();
    assert!((mp.mass / 2700.0 - arm.volume()).abs() < 1e-15);
    // the box part's centroid is at (L − c)/2, the pyramid's at x1 + c/4
    let (x1, c) = (318.0 * 1e-3 - 0.05, 0.05);
    let (vb, vp) = (0.03f64.powi(2) * x1, 0.03f64.powi(2) * c / 3.0);
    let cx = (vb * x1 / 2.0 + vp * (x1 + c / 4.0)) / (vb + vp);
    assert!((mp.com.x - cx).abs() < 1e-12, "{} vs {cx}", mp.com.x);
}
