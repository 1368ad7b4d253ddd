//! JKR checks (a)–(e) of contact-model.md §6.9, γ in the EDEM / LAMMPS convention,
//! L = (R*γ²/E*²)^{1/3}. (e), the a(δ) solver against the quartic, is a unit test in
//! `crates/soilbin-dem/src/contact/jkr.rs`.

mod common;
use common::*;
use glam::DVec3;
use soilbin_dem::contact::{evaluate, jkr, ContactInput};
use soilbin_dem::material::effective_youngs;
use soilbin_dem::PairParams;
use soilbin_dem::*;
use std::f64::consts::PI;

const R: f64 = 2.5e-3;
const GAMMA: f64 = 1.43;

fn soil() -> Material {
    Material::from_shear(2650.0, 1.0e7, 0.3).unwrap()
}

fn params(e: f64) -> PairParams {
    PairParams::mix(&soil(), &soil(), &interaction(e, 0.0, 0.0, GAMMA))
}

fn quasi_static(
    law: &ContactLaw,
    p: &PairParams,
    delta: f64,
    h: &mut ContactHistory,
) -> Option<f64> {
    let input = ContactInput {
        normal: DVec3::X,
        overlap: delta,
        r_eff: R / 2.0,
        m_eff: 1e-4,
        lever_i: R,
        lever_j: R,
        v_rel: DVec3::ZERO,
        omega_rel: DVec3::ZERO,
        inv_inertia_sum: 1e9,
        dt: 1e-6,
        history_dt: 1e-6,
    };
    evaluate(law, p, &input, h).map(|o| o.normal_force)
}

/// (a) F(δ = 0) = −(8/3)πγR*, and (c) the quasi-static pull test of each lifecycle: force minimum
/// −3πγR* at −1.2277 L; break at −1.2277 L (LAMMPS), −2.5449 L with F ≈ −1.832πγR* (EDEM V1),
/// −2.5538 L with F = −(5/3)πγR* (displacement-controlled).
#[test]
fn quasi_static_pull_test_of_each_lifecycle() {
    let p = params(1.0);
    let r_eff = R / 2.0;
    let l = jkr::length_scale(r_eff, GAMMA, p.e_star);
    let pgr = PI * GAMMA * r_eff;
    for (mode, brk, f_brk, tol_f) in [
        (JkrLifecycle::Lammps, -1.2277, -3.0, 1e-4),
        (JkrLifecycle::EdemV1, -2.5449, -1.832, 2e-3),
        (JkrLifecycle::Displacement, -2.5538, -5.0 / 3.0, 0.03),
    ] {
        let law = ContactLaw {
            jkr_lifecycle: mode,
            ..Default::default()
        };
        let mut h = ContactHistory::default();
        quasi_static(&law, &p, 5.0 * l, &mut h).unwrap(); // form the contact
        let f0 = quasi_static(&law, &p, 0.0, &mut h).unwrap();
        assert!(
            (f0 / pgr + 8.0 / 3.0).abs() < 1e-9,
            "{mode:?}: F(0) = {} πγR*",
            f0 / pgr
        );
        // pull from δ = 5 L down in steps of 1e-5 L
        let n = 800_000;
        let (mut f_min, mut d_min, mut last) = (f64::INFINITY, 0.0, (0.0, 0.0));
        let mut broke_at = None;
        for k in 0..=n {
            let d = l * (5.0 - 8.0 * k as f64 / n as f64);
            match quasi_static(&law, &p, d, &mut h) {
                Some(f) => {
                    if f < f_min {
                        f_min = f;
                        d_min = d;
                    }
                    last = (d, f);
                }
                None => {
                    broke_at = Some(d);
                    break;
                }
            }
        }
        let b = broke_at.expect("contact must break") / l;
        assert!(
            (b - brk).abs() < 2e-4,
            "{mode:?}: breaks at {b} L, expected {brk} L"
        );
        assert!(
            (last.1 / pgr - f_brk).abs() < tol_f,
            "{mode:?}: force before break {} πγR*",
            last.1 / pgr
        );
        assert!(
            (f_min / pgr + 3.0).abs() < 1e-6,
            "{mode:?}: F_min {} πγR*",
            f_min / pgr
        );
        assert!(
            (d_min / l + 1.2277).abs() < 2e-3,
            "{mode:?}: F_min at {} L",
            d_min / l
        );
    }
}

/// Approach: EDEM V1 attracts before physical contact (down to δ_c); the hysteretic modes do not.
#[test]
fn only_edem_v1_attracts_before_contact() {
    let p = params(1.0);
    let l = jkr::length_scale(R / 2.0, GAMMA, p.e_star);
    let edem = ContactLaw::default();
    let f = quasi_static(&edem, &p, -2.0 * l, &mut ContactHistory::default()).unwrap();
    assert!(f < 0.0);
    assert!(quasi_static(&edem, &p, -2.6 * l, &mut ContactHistory::default()).is_none());
    for mode in [JkrLifecycle::Lammps, JkrLifecycle::Displacement] {
        let law = ContactLaw {
            jkr_lifecycle: mode,
            ..Default::default()
        };
        assert!(
            quasi_static(&law, &p, -0.5 * l, &mut ContactHistory::default()).is_none(),
            "{mode:?}"
        );
    }
}

fn head_on(mode: JkrLifecycle, v: f64, e: f64, steps: u64) -> Simulation {
    let s = setup(soil(), interaction(e, 0.0, 0.0, GAMMA));
    let law = ContactLaw {
        jkr_lifecycle: mode,
        ..Default::default()
    };
    let t_r = timestep::rayleigh_time(R, 2650.0, 1e7, 0.3);
    // start just outside the EDEM reach so every mode starts without contact
    let gap = 3.0 * jkr::length_scale(R / 2.0, GAMMA, effective_youngs(&soil(), &soil()));
    let mut sim = SimulationBuilder::new(s.mats.clone())
        .law(law)
        .time_step(TimeStep::Fixed(0.005 * t_r))
        .particle(ParticleSpec {
            velocity: DVec3::X * v / 2.0,
            ..ParticleSpec::at_rest(s.particle, R, DVec3::new(-R - gap / 2.0, 0.0, 0.0))
        })
        .particle(ParticleSpec {
            velocity: -DVec3::X * v / 2.0,
            ..ParticleSpec::at_rest(s.particle, R, DVec3::new(R + gap / 2.0, 0.0, 0.0))
        })
        .build()
        .unwrap();
    sim.run(steps).unwrap();
    sim
}

/// (d) Energy of an elastic (e = 1, μ = 0) head-on collision: the hysteretic modes lose exactly the
/// separation work W (3.5396 πγR*L for LAMMPS, 7.1672 πγR*L displacement-controlled), so
/// v'² = v² − 2W/m*; EDEM V1 (no hysteresis) conserves energy; below ½m*v² = W the pair sticks.
#[test]
fn separation_work_of_each_lifecycle() {
    let e_star = effective_youngs(&soil(), &soil());
    let r_eff = R / 2.0;
    let l = jkr::length_scale(r_eff, GAMMA, e_star);
    let mass = 2650.0 * 4.0 / 3.0 * PI * R.powi(3);
    let m_eff = mass / 2.0;
    let unit = PI * GAMMA * r_eff * l;
    for (mode, w) in [
        (JkrLifecycle::Lammps, 3.5396 * unit),
        (JkrLifecycle::Displacement, 7.1672 * unit),
        (JkrLifecycle::EdemV1, 0.0),
    ] {
        let v = (8.0 * 7.1672 * unit / m_eff).sqrt(); // ½ m* v² = 4 W_disp
        let sim = head_on(mode, v, 1.0, 40_000);
        let (_, v0, _) = state(&sim, 0);
        let (_, v1, _) = state(&sim, 1);
        let v_out = v1.x - v0.x;
        assert!(v_out > 0.0, "{mode:?}: separated");
        assert_eq!(sim.contact_count(), 0, "{mode:?}: contact over");
        let expect = (v * v - 2.0 * w / m_eff).sqrt();
        assert!(
            rel(v_out, expect) < 2e-3,
            "{mode:?}: v' = {v_out}, expected {expect} (v = {v})"
        );
        let d = sim.diagnostics();
        assert!(d.momentum.length() < 1e-15, "momentum");
    }
    // below the separation work the pair sticks (LAMMPS mode, ½ m* v² = W/2)
    let v = (3.5396 * unit / m_eff).sqrt();
    let sim = head_on(JkrLifecycle::Lammps, v, 1.0, 40_000);
    assert_eq!(sim.contact_count(), 1, "the pair stays together");
}

/// (b) A pair released touching and at rest, with damping, settles at the zero-force overlap
/// δ0 = a0²/(3R*), a0³ = 9πγR*²/E* (3.0937 L).
#[test]
fn damped_pair_settles_at_zero_force_overlap() {
    let e_star = effective_youngs(&soil(), &soil());
    let r_eff = R / 2.0;
    let a0 = (9.0 * PI * GAMMA * r_eff * r_eff / e_star).cbrt();
    let d0 = a0 * a0 / (3.0 * r_eff);
    let s = setup(soil(), interaction(0.3, 0.5, 0.0, GAMMA));
    let mut sim = SimulationBuilder::new(s.mats.clone())
        .time_step(TimeStep::Fixed(1e-6))
        .particle(ParticleSpec::at_rest(
            s.particle,
            R,
            DVec3::new(-R, 0.0, 0.0),
        ))
        .particle(ParticleSpec::at_rest(
            s.particle,
            R,
            DVec3::new(R, 0.0, 0.0),
        ))
        .build()
        .unwrap();
    sim.run(50_000).unwrap();
    let d = 2.0 * R - (state(&sim, 0).0 - state(&sim, 1).0).length();
    assert!(rel(d, d0) < 1e-4, "δ = {d:e}, δ0 = {d0:e}");
    assert!(
        force(&sim, 0).length() < 1e-6 * PI * GAMMA * r_eff,
        "residual force {}",
        force(&sim, 0)
    );
}
