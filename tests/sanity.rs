//! Energy and sanity checks (contact-model.md §6.10).

mod common;
use common::*;
use glam::DVec3;
use soilbin_dem::material::effective_youngs;
use soilbin_dem::*;
use std::f64::consts::PI;

const G: f64 = 9.81;

fn steel() -> Material {
    Material::new(7850.0, 2.0e11, 0.3).unwrap()
}

fn soil() -> Material {
    Material::from_shear(2650.0, 1.0e7, 0.3).unwrap()
}

/// Kinetic energy of a frictionless elastic collision is conserved to O(Δt²).
#[test]
fn elastic_frictionless_collision_conserves_energy_to_second_order() {
    let s = setup(steel(), interaction(1.0, 0.0, 0.0, 0.0));
    let r = 5e-3;
    let mut errors = vec![];
    for dt in [4e-8, 2e-8] {
        let mut sim = SimulationBuilder::new(s.mats.clone())
            .time_step(TimeStep::Fixed(dt))
            .particle(ParticleSpec {
                velocity: DVec3::new(1.0, 0.3, 0.0),
                ..ParticleSpec::at_rest(s.particle, r, DVec3::new(-r * 1.0001, 0.0, 0.0))
            })
            .particle(ParticleSpec {
                velocity: DVec3::new(-1.0, 0.0, 0.0),
                ..ParticleSpec::at_rest(s.particle, r, DVec3::new(r * 1.0001, 1e-3, 0.0))
            })
            .build()
            .unwrap();
        let ke0 = sim.diagnostics().kinetic();
        let p0 = sim.diagnostics().momentum;
        run_impact(
            &mut sim,
            |s| 2.0 * r - (state(s, 0).0 - state(s, 1).0).length(),
            10_000_000,
        );
        let d = sim.diagnostics();
        errors.push((d.kinetic() - ke0).abs() / ke0);
        assert!((d.momentum - p0).length() < 1e-15, "momentum");
    }
    assert!(errors[0] < 1e-6, "energy error {:e}", errors[0]);
    assert!(
        errors[1] < errors[0] / 3.0,
        "second order: {:e} → {:e}",
        errors[0],
        errors[1]
    );
}

/// A frictional impact with e ≤ 1 never increases translational + rotational kinetic energy
/// (guards against the total-spring energy creation of Thornton et al. 2013).
#[test]
fn frictional_impacts_never_gain_kinetic_energy() {
    let r = 2.5e-3;
    for e in [0.5, 0.9, 1.0] {
        for mu in [0.1, 0.5] {
            let s = setup(steel(), interaction(e, mu, 0.0, 0.0));
            for theta in [5.0, 20.0, 35.0, 50.0, 70.0, 85.0f64] {
                for spin in [-2000.0, 0.0, 1000.0] {
                    let th = theta.to_radians();
                    let mut sim = SimulationBuilder::new(s.mats.clone())
                        .time_step(TimeStep::Fixed(2e-8))
                        .wall(Wall::fixed(
                            "floor",
                            Plane::new(DVec3::ZERO, DVec3::Z),
                            s.wall,
                        ))
                        .particle(ParticleSpec {
                            velocity: DVec3::new(2.0 * th.sin(), 0.0, -2.0 * th.cos()),
                            angular_velocity: DVec3::new(0.0, spin, 0.0),
                            ..ParticleSpec::at_rest(
                                s.particle,
                                r,
                                DVec3::new(0.0, 0.0, r * (1.0 + 1e-9)),
                            )
                        })
                        .build()
                        .unwrap();
                    let ke0 = sim.diagnostics().kinetic();
                    run_impact(&mut sim, |s| r - state(s, 0).0.z, 10_000_000);
                    let ke1 = sim.diagnostics().kinetic();
                    assert!(
                        ke1 <= ke0 * (1.0 + 1e-9),
                        "e {e} μ {mu} θ {theta} ω {spin}: KE {ke0} → {ke1}"
                    );
                }
            }
        }
    }
}

fn resting_sphere(
    s: &Setup,
    law: ContactLaw,
    r: f64,
    v: DVec3,
    w: DVec3,
    floor: Plane,
    dt: f64,
) -> Simulation {
    let m = s.mats.get(s.particle).unwrap();
    let mass = m.density * 4.0 / 3.0 * PI * r.powi(3);
    let e_star = m.youngs_modulus / (1.0 - m.poisson * m.poisson);
    let d_eq = (3.0 * mass * G / (4.0 * e_star * r.sqrt())).powf(2.0 / 3.0);
    let pos = floor.point + floor.normal * (r - d_eq);
    SimulationBuilder::new(s.mats.clone())
        .law(law)
        .gravity(DVec3::new(0.0, 0.0, -G))
        .time_step(TimeStep::Fixed(dt))
        .wall(Wall::fixed("floor", floor, s.wall))
        .particle(ParticleSpec {
            velocity: v,
            angular_velocity: w,
            ..ParticleSpec::at_rest(s.particle, r, pos)
        })
        .build()
        .unwrap()
}

/// A sphere resting on a wall settles at δ_eq = (3mg/(4E*√R))^{2/3}.
#[test]
fn resting_overlap_matches_hertz() {
    let s = setup(soil(), interaction(0.5, 0.5, 0.1, 0.0));
    let r = 2.5e-3;
    let mut sim = SimulationBuilder::new(s.mats.clone())
        .gravity(DVec3::new(0.0, 0.0, -G))
        .time_step(TimeStep::Fixed(2e-6))
        .wall(Wall::fixed(
            "floor",
            Plane::new(DVec3::ZERO, DVec3::Z),
            s.wall,
        ))
        .particle(ParticleSpec::at_rest(
            s.particle,
            r,
            DVec3::new(0.0, 0.0, r),
        ))
        .build()
        .unwrap();
    sim.run(100_000).unwrap();
    let m = soil();
    let mass = m.density * 4.0 / 3.0 * PI * r.powi(3);
    let e_star = m.youngs_modulus / (1.0 - m.poisson * m.poisson);
    let d_eq = (3.0 * mass * G / (4.0 * e_star * r.sqrt())).powf(2.0 / 3.0);
    let d = r - state(&sim, 0).0.z;
    assert!(rel(d, d_eq) < 1e-6, "δ {d:e} vs {d_eq:e}");
    let w = sim.wall_wrench(WallId(0));
    assert!(
        rel(-w.force.z, mass * G) < 1e-9,
        "wall carries the weight: {}",
        w.force.z
    );
}

/// Sliding from u0 without spin: rolling starts at u = 5u0/7 after t = 2u0/(7μg).
#[test]
fn sliding_sphere_ends_rolling_at_five_sevenths() {
    let (mu, u0, r) = (0.3, 1.0, 5e-3);
    let s = setup(steel(), interaction(0.5, mu, 0.0, 0.0));
    let mut sim = resting_sphere(
        &s,
        ContactLaw::default(),
        r,
        DVec3::X * u0,
        DVec3::ZERO,
        Plane::new(DVec3::ZERO, DVec3::Z),
        2e-7,
    );
    let t_roll = 2.0 * u0 / (7.0 * mu * G);
    let mut t_stick = None;
    while sim.time() < 2.0 * t_roll {
        sim.step().unwrap();
        let (_, v, w) = state(&sim, 0);
        if t_stick.is_none() && (v.x - r * w.y).abs() < 1e-3 * u0 {
            t_stick = Some(sim.time());
        }
    }
    let (_, v, w) = state(&sim, 0);
    assert!(
        rel(v.x, 5.0 * u0 / 7.0) < 1e-3,
        "u = {} vs {}",
        v.x,
        5.0 * u0 / 7.0
    );
    assert!(rel(r * w.y, v.x) < 1e-3, "rolling without slip");
    let t = t_stick.expect("slip ends");
    assert!(rel(t, t_roll) < 0.01, "slip ends at {t} vs {t_roll}");
}

/// Spin-down in place (μ = 0) under the constant rolling torque: ω = ω0 − (5μ_r g/(2R)) t, then rest
/// without chatter (the §3.4 limiter).
#[test]
fn spin_down_is_linear_then_rests_without_chatter() {
    let (mu_r, w0, r) = (0.1, 20.0, 5e-3);
    let s = setup(steel(), interaction(0.5, 0.0, mu_r, 0.0));
    let mut sim = resting_sphere(
        &s,
        ContactLaw::default(),
        r,
        DVec3::ZERO,
        DVec3::new(w0, 0.0, 0.0),
        Plane::new(DVec3::ZERO, DVec3::Z),
        1e-6,
    );
    let rate = 5.0 * mu_r * G / (2.0 * r);
    let t_stop = w0 / rate;
    while sim.time() < 0.5 * t_stop {
        sim.step().unwrap();
    }
    let w = state(&sim, 0).2.x;
    let expect = w0 - rate * sim.time();
    assert!(rel(w, expect) < 1e-3, "ω {w} vs {expect}");
    while sim.time() < 1.2 * t_stop {
        sim.step().unwrap();
    }
    for _ in 0..2000 {
        sim.step().unwrap();
        assert!(
            state(&sim, 0).2.length() < 1e-12,
            "chatter: ω = {}",
            state(&sim, 0).2
        );
    }
}

/// A rolling sphere (no slip) decelerates at (5/7) μ_r g.
#[test]
fn rolling_sphere_decelerates_at_five_sevenths_mu_r_g() {
    let (mu_r, v0, r) = (0.05, 0.5, 5e-3);
    let s = setup(steel(), interaction(0.5, 0.5, mu_r, 0.0));
    let mut sim = resting_sphere(
        &s,
        ContactLaw::default(),
        r,
        DVec3::X * v0,
        DVec3::new(0.0, v0 / r, 0.0),
        Plane::new(DVec3::ZERO, DVec3::Z),
        1e-6,
    );
    sim.run(2000).unwrap(); // let the contact settle
    let (t1, v1) = (sim.time(), state(&sim, 0).1.x);
    sim.run(100_000).unwrap();
    let (t2, v2) = (sim.time(), state(&sim, 0).1.x);
    let a = (v1 - v2) / (t2 - t1);
    assert!(
        rel(a, 5.0 / 7.0 * mu_r * G) < 2e-3,
        "deceleration {a} vs {}",
        5.0 / 7.0 * mu_r * G
    );
}

/// A sphere on an incline stays at rest iff μ_r ≥ tan θ (constant-torque model, lever R).
#[test]
fn incline_holds_iff_rolling_friction_exceeds_slope() {
    let (mu_r, r) = (0.2, 5e-3);
    let s = setup(steel(), interaction(0.5, 0.9, mu_r, 0.0));
    for (tan, holds) in [(0.8 * mu_r, true), (1.2 * mu_r, false)] {
        let th = f64::atan(tan);
        let normal = DVec3::new(-th.sin(), 0.0, th.cos());
        let mut sim = resting_sphere(
            &s,
            ContactLaw::default(),
            r,
            DVec3::ZERO,
            DVec3::ZERO,
            Plane::new(DVec3::ZERO, normal),
            1e-6,
        );
        let x0 = state(&sim, 0).0;
        sim.run(50_000).unwrap();
        let (x, v, _) = state(&sim, 0);
        if holds {
            assert!(
                v.length() < 1e-6,
                "tan θ = {tan}: must hold, v = {}",
                v.length()
            );
            assert!(
                (x - x0).length() < 1e-6,
                "tan θ = {tan}: crept {:e} m",
                (x - x0).length()
            );
        } else {
            // rolls down at (5/7) g (sin θ − μ_r cos θ)
            let a = 5.0 / 7.0 * G * (th.sin() - mu_r * th.cos());
            let expect = a * sim.time();
            assert!(
                rel(v.length(), expect) < 0.02,
                "tan θ = {tan}: v {} vs {expect}",
                v.length()
            );
        }
    }
}

/// Hertz contact time over many particles sizes is what the time-step rule used.
#[test]
fn rayleigh_step_rule_is_applied() {
    let s = setup(soil(), interaction(0.5, 0.5, 0.1, 0.0));
    let sim = SimulationBuilder::new(s.mats.clone())
        .particle(ParticleSpec::at_rest(s.particle, 2.25e-3, DVec3::ZERO))
        .particle(ParticleSpec::at_rest(s.particle, 2.75e-3, DVec3::X * 0.01))
        .reference_speed(0.1)
        .build()
        .unwrap();
    let ts = sim.model().time_step;
    assert!(rel(ts.rayleigh_time, 1.243e-4) < 1e-3);
    assert!(rel(ts.dt, 0.2 * ts.rayleigh_time) < 1e-12, "{ts:?}");
    let e = SimulationBuilder::new(s.mats.clone())
        .particle(ParticleSpec::at_rest(s.particle, 2.25e-3, DVec3::ZERO))
        .time_step(TimeStep::Fixed(6e-5))
        .build()
        .unwrap_err();
    assert!(e.to_string().contains("Rayleigh"), "{e}");
    let _ = effective_youngs(&soil(), &soil());
}
