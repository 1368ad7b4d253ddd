//! The rapier3d multibody model of the gear train (issue 5) against the analytic kinematics and
//! the kineto-static solver: drive torque with the paper-sized synthetic soil load at 40 and
//! 240 r/min, gear-law residual and tip trajectory over ten revolutions, a drive that sags and
//! saturates under load, and refused options.
//!
//! Time alignment: each step's gear coupling is the chord over that step, so velocities live at
//! half steps and the drive impulse of step n is the one that turns v(n−½) into v(n+½): it belongs
//! to the pose at the start of the step, φ_n, where the kineto-static torque is evaluated.

use glam::DVec3;
use soilbin_mech::soil::SoilSource;
use soilbin_mech::*;
use std::f64::consts::TAU;

fn solver() -> KinetoStatics {
    let train = GearTrain::new(TrainParams::reference()).unwrap();
    KinetoStatics::new(train, MassModel::default(), 20f64.to_radians()).unwrap()
}

fn load_of(l: SoilLoad) -> ArmLoad {
    ArmLoad {
        force: DVec3::new(l.force[0], l.force[1], 0.0),
        torque_about_b: DVec3::new(0.0, 0.0, l.torque_about_b),
    }
}

struct Run {
    rms: f64,
    peak: f64,
    peak_deg: f64,
    max_residual: f64,
    max_tip_error: f64,
    max_arm_error: f64,
    max_speed_error: f64,
}

/// Runs `revs` revolutions at `rpm` with the given soil load and options' drive.
fn run(
    rpm: f64,
    soil: &SoilSource,
    dt: f64,
    revs: f64,
    tweak: impl Fn(&mut MultibodyOptions),
) -> Run {
    let ks = solver();
    let w = rpm * TAU / 60.0;
    let mut opts = MultibodyOptions::new(dt, 0.3, w);
    tweak(&mut opts);
    let mut mb = MultibodyMechanism::new(ks.clone(), opts).unwrap();
    let n = (revs * TAU / w / dt).round() as usize;
    let mut r = Run {
        rms: 0.0,
        peak: 0.0,
        peak_deg: 0.0,
        max_residual: 0.0,
        max_tip_error: 0.0,
        max_arm_error: 0.0,
        max_speed_error: 0.0,
    };
    let mut prev = mb.state();
    for _ in 0..n {
        let load = soil.load(prev.carrier);
        mb.set_arm_load(load_of(load));
        let s = mb.step();
        let l = ks.solve(prev.carrier, w, load);
        r.rms += (s.drive_torque - l.drive_torque).powi(2);
        if l.drive_torque.abs() > r.peak {
            r.peak = l.drive_torque.abs();
            r.peak_deg = prev.carrier.to_degrees().rem_euclid(360.0);
        }
        r.max_residual = r.max_residual.max(s.gear_residual.0.max(s.gear_residual.1));
        let a = ks.train().state(s.carrier);
        let tip = DVec3::new(a.tip[0], a.tip[1], 0.0);
        r.max_tip_error = r.max_tip_error.max((s.tip - tip).length());
        let darm = (s.arm_angle - a.arm + TAU / 2.0).rem_euclid(TAU) - TAU / 2.0;
        r.max_arm_error = r.max_arm_error.max(darm.abs());
        r.max_speed_error = r.max_speed_error.max((s.carrier_speed - w).abs());
        prev = s;
    }
    r.rms = (r.rms / n as f64).sqrt();
    r
}

/// rapier's drive torque (motor impulse / dt) against the kineto-static drive torque over a
/// revolution, with the synthetic soil load of the paper's size: RMS difference < 1 % of the peak
/// (measured 0.03 % at 40 r/min and 0.07 % at 240 r/min with dt = 1e-4 s; the residue is the
/// first-order time discretisation and the drive's sag, 2e-4 rad/s at D = 1e4 N·m·s).
#[test]
fn drive_torque_matches_kinetostatics() {
    for rpm in [40.0, 240.0] {
        for soil in [SoilSource::None, SoilSource::Synthetic] {
            let r = run(rpm, &soil, 1e-4, 1.0, |_| {});
            println!(
                "{rpm} r/min, {soil:?}: peak |T_d| {:.4} N·m at {:.1}°, rms(rapier − kineto-static) {:.2e} N·m = {:.3} % of peak",
                r.peak,
                r.peak_deg,
                r.rms,
                100.0 * r.rms / r.peak
            );
            assert!(
                r.rms < 0.01 * r.peak,
                "{rpm} r/min: rms {} peak {}",
                r.rms,
                r.peak
            );
        }
    }
}

/// Ten revolutions at 240 r/min: the gear law holds to < 1e-8 rad (chord re-linearisation), the
/// arm tip follows the analytic trajectory at rapier's own carrier angle within 1e-6 m, the arm
/// angle within 1e-8 rad. The tangent slope instead of the chord would leave ½ g'' Δq² per step.
#[test]
fn gear_law_and_tip_over_ten_revolutions() {
    let t0 = std::time::Instant::now();
    let r = run(240.0, &SoilSource::Synthetic, 1e-4, 10.0, |_| {});
    // printed, never asserted: 25,000 steps, each with a kineto-static solve beside it
    println!("wall time {:.2} s", t0.elapsed().as_secs_f64());
    println!(
        "10 revolutions at 240 r/min: max |q − g(q_c)| {:.2e} rad, max tip error {:.2e} m, max arm angle error {:.2e} rad",
        r.max_residual, r.max_tip_error, r.max_arm_error
    );
    assert!(r.max_residual < 1e-8, "{}", r.max_residual);
    assert!(r.max_tip_error < 1e-6, "{}", r.max_tip_error);
    assert!(r.max_arm_error < 1e-8, "{}", r.max_arm_error);
}

/// A soft drive sags by about T/D; a torque-limited one never gives more than its limit and falls
/// behind, while the gear law still holds.
#[test]
fn drive_sags_and_saturates() {
    let stiff = run(240.0, &SoilSource::Synthetic, 1e-4, 1.0, |_| {});
    let soft = run(240.0, &SoilSource::Synthetic, 1e-4, 1.0, |o| {
        o.drive.damping = 50.0
    });
    // sag ≈ |T|max / D = 5.55 / 50 ≈ 0.11 rad/s, within the dynamic lag of the softer drive
    println!(
        "speed error: D = 1e4 → {:.2e} rad/s, D = 50 → {:.3} rad/s",
        stiff.max_speed_error, soft.max_speed_error
    );
    assert!(stiff.max_speed_error < 1e-3);
    assert!(soft.max_speed_error > 0.05 && soft.max_speed_error < 0.3);

    let ks = solver();
    let w = 240.0 * TAU / 60.0;
    let mut opts = MultibodyOptions::new(1e-4, 0.3, w);
    opts.drive.max_torque = 3.0;
    let mut mb = MultibodyMechanism::new(ks, opts).unwrap();
    let (mut tmax, mut wmin, mut res) = (0.0f64, w, 0.0f64);
    for _ in 0..2500 {
        let s = mb.step();
        tmax = tmax.max(s.drive_torque.abs());
        wmin = wmin.min(s.carrier_speed);
        res = res.max(s.gear_residual.0.max(s.gear_residual.1));
    }
    println!("limit 3 N·m: max |T| {tmax:.6} N·m, slowest {wmin:.3} rad/s of {w:.3}");
    assert!(tmax <= 3.0 * (1.0 + 1e-9), "{tmax}");
    assert!(
        wmin < w - 0.1,
        "the saturated drive must fall behind: {wmin}"
    );
    assert!(res < 1e-7, "{res}");
}

/// Options the model cannot use are refused with the field and the reason.
#[test]
fn bad_options_are_errors() {
    let msg = |o: MultibodyOptions| {
        MultibodyMechanism::new(solver(), o)
            .err()
            .expect("must be refused")
            .to_string()
    };
    let base = MultibodyOptions::new(1e-4, 0.0, 4.0);
    assert!(msg(MultibodyOptions { dt: 0.0, ..base }).contains("dt"));
    let mut o = base;
    o.drive.damping = -1.0;
    assert!(msg(o).contains("drive.damping"));
    let mut o = base;
    o.planet_mass = 0.9;
    assert!(msg(o).contains("planet_mass"));
}

/// Bits of everything the state reports, for an exact comparison.
fn state_bits(s: &MultibodyState) -> Vec<u64> {
    let v = |d: DVec3| [d.x, d.y, d.z];
    let mut x = vec![
        s.time,
        s.carrier,
        s.carrier_speed,
        s.drive_torque,
        s.intermediate_rel,
        s.planet_rel,
        s.intermediate_rel_speed,
        s.planet_rel_speed,
        s.arm_angle,
    ];
    for d in [s.b, s.tip, s.arm_velocity.0, s.arm_velocity.1] {
        x.extend(v(d));
    }
    x.iter().map(|f| f.to_bits()).collect()
}

/// A snapshot taken half-way and restored into a mechanism built afresh continues bit for bit as the
/// uninterrupted one, under a load that changes every step; one built otherwise is refused, saying
/// what differs.
#[test]
fn a_snapshot_continues_bit_for_bit() {
    let ks = solver();
    let opts = MultibodyOptions::new(1e-4, 3.9, 240.0 * TAU / 60.0);
    let load = |k: usize| ArmLoad {
        force: DVec3::new(-20.0 - (k as f64 * 0.01).sin() * 5.0, 8.0, 0.0),
        torque_about_b: DVec3::new(0.0, 0.0, 0.3 * (k as f64 * 0.003).cos()),
    };
    let mut straight = MultibodyMechanism::new(ks.clone(), opts).unwrap();
    for k in 0..400 {
        straight.set_arm_load(load(k));
        straight.advance();
    }
    let bytes = straight.snapshot().unwrap();
    assert!(bytes.len() > 100, "{} bytes", bytes.len());
    let mut restarted = MultibodyMechanism::new(ks.clone(), opts).unwrap();
    assert_ne!(
        state_bits(&restarted.state()),
        state_bits(&straight.state())
    );
    restarted.restore(&bytes).unwrap();
    assert_eq!(
        state_bits(&restarted.state()),
        state_bits(&straight.state())
    );
    for k in 400..800 {
        straight.set_arm_load(load(k));
        straight.advance();
        restarted.set_arm_load(load(k));
        restarted.advance();
    }
    assert_eq!(
        state_bits(&restarted.state()),
        state_bits(&straight.state()),
        "the restored mechanism drifts from the uninterrupted one"
    );
    assert_eq!(restarted.snapshot().unwrap(), straight.snapshot().unwrap());

    let mut faster = opts;
    faster.drive.speed *= 2.0;
    let mut other = MultibodyMechanism::new(ks, faster).unwrap();
    let e = other.restore(&bytes).unwrap_err().to_string();
    assert!(e.contains("drive speed (rad/s)"), "{e}");
    assert!(other.restore(b"not a snapshot").is_err());
}
