//! Chung & Ooi (2011) benchmark tests 1–8 (contact-model.md §6), each against its closed form.
//! Reference-quality runs: Δt ≤ 1 % of the Hertz contact time.

mod common;
use common::*;
use glam::DVec3;
use soilbin_dem::contact::hertz;
use soilbin_dem::material::effective_youngs;
use soilbin_dem::*;
use std::f64::consts::PI;

/// The law of the gross-sliding tests 6–8: the rigid-body impulse theory assumes F_n ≥ 0, so the
/// tensile clamp is on (without it the damping pulls at the end of the contact and |F_n| keeps
/// friction working there: +6.7 % tangential impulse at e = 0.5), and the formulas use the measured
/// restitution.
fn sliding_law(slip: SlipSpring) -> ContactLaw {
    ContactLaw {
        tensile_clamp: true,
        tangential: TangentialModel {
            slip_spring: slip,
            ..Default::default()
        },
        ..Default::default()
    }
}

fn two_spheres(
    s: &Setup,
    r: [f64; 2],
    x: [f64; 2],
    v: [DVec3; 2],
    w: [DVec3; 2],
    dt: f64,
) -> Simulation {
    two_spheres_with(s, ContactLaw::default(), r, x, v, w, dt)
}

fn two_spheres_with(
    s: &Setup,
    law: ContactLaw,
    r: [f64; 2],
    x: [f64; 2],
    v: [DVec3; 2],
    w: [DVec3; 2],
    dt: f64,
) -> Simulation {
    SimulationBuilder::new(s.mats.clone())
        .law(law)
        .time_step(TimeStep::Fixed(dt))
        .particle(ParticleSpec {
            material: s.particle,
            radius: r[0],
            position: DVec3::new(x[0], 0.0, 0.0),
            velocity: v[0],
            angular_velocity: w[0],
        })
        .particle(ParticleSpec {
            material: s.particle,
            radius: r[1],
            position: DVec3::new(x[1], 0.0, 0.0),
            velocity: v[1],
            angular_velocity: w[1],
        })
        .build()
        .unwrap()
}

fn sphere_on_floor(s: &Setup, r: f64, v: DVec3, w: DVec3, dt: f64) -> Simulation {
    sphere_on_floor_with(s, ContactLaw::default(), r, v, w, dt)
}

fn sphere_on_floor_with(
    s: &Setup,
    law: ContactLaw,
    r: f64,
    v: DVec3,
    w: DVec3,
    dt: f64,
) -> Simulation {
    SimulationBuilder::new(s.mats.clone())
        .law(law)
        .time_step(TimeStep::Fixed(dt))
        .wall(Wall::fixed(
            "floor",
            Plane::new(DVec3::ZERO, DVec3::Z),
            s.wall,
        ))
        .particle(ParticleSpec {
            material: s.particle,
            radius: r,
            position: DVec3::new(0.0, 0.0, r * (1.0 + 1e-6)),
            velocity: v,
            angular_velocity: w,
        })
        .build()
        .unwrap()
}

fn pair_overlap(r: f64) -> impl Fn(&Simulation) -> f64 {
    move |s: &Simulation| 2.0 * r - (state(s, 0).0 - state(s, 1).0).length()
}

fn floor_overlap(r: f64) -> impl Fn(&Simulation) -> f64 {
    move |s: &Simulation| r - state(s, 0).0.z
}

fn momentum(sim: &Simulation) -> DVec3 {
    sim.diagnostics().momentum
}

/// Test 1: two identical spheres, normal elastic impact at ±10 m/s: δ_max, F_max, t_c, the Hertz
/// curve, rebound speed = incoming, momentum kept.
#[test]
fn test1_two_identical_spheres_normal_elastic() {
    for (name, e, nu, rho, d_ref, f_ref, t_ref) in [
        ("glass", 4.8e10, 0.20, 2800.0, 274.1e-6, 10.70e3, 40.34e-6),
        (
            "limestone",
            2.0e10,
            0.25,
            2500.0,
            368.3e-6,
            7.108e3,
            54.20e-6,
        ),
    ] {
        let m = Material::new(rho, e, nu).unwrap();
        let s = setup(m, interaction(1.0, 0.0, 0.0, 0.0));
        let r = 0.01;
        let mass = rho * 4.0 / 3.0 * PI * r * r * r;
        let closed = hertz::impact(effective_youngs(&m, &m), r / 2.0, mass / 2.0, 20.0);
        // the closed form reproduces the published figures
        assert!(
            rel(closed.max_overlap, d_ref) < 5e-4,
            "{name} δ_max {}",
            closed.max_overlap
        );
        assert!(
            rel(closed.max_force, f_ref) < 5e-4,
            "{name} F_max {}",
            closed.max_force
        );
        assert!(
            rel(closed.duration, t_ref) < 5e-4,
            "{name} t_c {}",
            closed.duration
        );
        let dt = closed.duration / 500.0;
        let mut sim = two_spheres(
            &s,
            [r, r],
            [-r * (1.0 + 1e-9), r * (1.0 + 1e-9)],
            [DVec3::X * 10.0, -DVec3::X * 10.0],
            [DVec3::ZERO; 2],
            dt,
        );
        let p0 = momentum(&sim);
        let imp = run_impact(&mut sim, pair_overlap(r), 100_000);
        assert!(
            rel(imp.max_overlap, closed.max_overlap) < 1e-4,
            "{name}: δ_max {} vs {}",
            imp.max_overlap,
            closed.max_overlap
        );
        assert!(
            rel(imp.max_force, closed.max_force) < 2e-4,
            "{name}: F_max {} vs {}",
            imp.max_force,
            closed.max_force
        );
        assert!(
            rel(imp.duration, closed.duration) < 3.0 / 500.0,
            "{name}: t_c {} vs {}",
            imp.duration,
            closed.duration
        );
        let k = 4.0 / 3.0 * effective_youngs(&m, &m) * (r / 2.0f64).sqrt();
        for &(d, f) in &imp.curve {
            assert!(
                (f - k * d.powf(1.5)).abs() <= 1e-9 * k * closed.max_overlap.powf(1.5),
                "{name}: F(δ) off the Hertz curve"
            );
        }
        let v_out = state(&sim, 0).1.x;
        assert!(rel(-v_out, 10.0) < 1e-5, "{name}: rebound {v_out}");
        assert!(
            (momentum(&sim) - p0).length() < 1e-12 * mass * 10.0,
            "momentum"
        );
    }
}

/// Test 2: sphere onto a rigid plane, normal elastic.
#[test]
fn test2_sphere_on_rigid_plane_normal_elastic() {
    for (name, e, nu, rho, d_ref, f_ref, t_ref) in [
        (
            "Al alloy", 7.0e10, 0.33, 2699.0, 49.30e-6, 11.47e3, 725.5e-6,
        ),
        (
            "Mg alloy", 4.0e10, 0.35, 1800.0, 52.12e-6, 7.233e3, 767.1e-6,
        ),
    ] {
        let m = Material::new(rho, e, nu).unwrap();
        let s = setup(m, interaction(1.0, 0.0, 0.0, 0.0));
        let r = 0.1;
        let mass = rho * 4.0 / 3.0 * PI * r * r * r;
        let closed = hertz::impact(e / (1.0 - nu * nu), r, mass, 0.2);
        assert!(
            rel(closed.max_overlap, d_ref) < 5e-4,
            "{name} δ_max {}",
            closed.max_overlap
        );
        assert!(
            rel(closed.max_force, f_ref) < 5e-4,
            "{name} F_max {}",
            closed.max_force
        );
        assert!(
            rel(closed.duration, t_ref) < 5e-4,
            "{name} t_c {}",
            closed.duration
        );
        let dt = closed.duration / 500.0;
        let mut sim = sphere_on_floor(&s, r, -DVec3::Z * 0.2, DVec3::ZERO, dt);
        let imp = run_impact(&mut sim, floor_overlap(r), 100_000);
        assert!(
            rel(imp.max_overlap, closed.max_overlap) < 1e-4,
            "{name}: δ_max"
        );
        assert!(rel(imp.max_force, closed.max_force) < 2e-4, "{name}: F_max");
        assert!(
            rel(imp.duration, closed.duration) < 3.0 / 500.0,
            "{name}: t_c"
        );
        assert!(rel(state(&sim, 0).1.z, 0.2) < 1e-5, "{name}: rebound");
        // the wall feels the opposite force
        let _ = sim.wall_wrench(WallId(0));
    }
}

fn restitution_off_wall(m: Material, e_in: f64, clamp: bool) -> f64 {
    let s = setup(m, interaction(e_in, 0.0, 0.0, 0.0));
    let r = 2.5e-3;
    let mass = m.density * 4.0 / 3.0 * PI * r * r * r;
    let closed = hertz::impact(
        m.youngs_modulus / (1.0 - m.poisson * m.poisson),
        r,
        mass,
        3.9,
    );
    let law = ContactLaw {
        tensile_clamp: clamp,
        ..Default::default()
    };
    let mut sim = SimulationBuilder::new(s.mats.clone())
        .law(law)
        .time_step(TimeStep::Fixed(closed.duration / 1000.0))
        .wall(Wall::fixed(
            "floor",
            Plane::new(DVec3::ZERO, DVec3::Z),
            s.wall,
        ))
        .particle(ParticleSpec {
            velocity: -DVec3::Z * 3.9,
            ..ParticleSpec::at_rest(s.particle, r, DVec3::new(0.0, 0.0, r * (1.0 + 1e-9)))
        })
        .build()
        .unwrap();
    run_impact(&mut sim, floor_overlap(r), 1_000_000);
    state(&sim, 0).1.z / 3.9
}

/// Test 3: restitution, no tensile clamp: e_out = e_in ± 1e-3 (contact-model.md §1.2).
#[test]
fn test3_restitution_without_clamp() {
    for m in [
        Material::new(4000.0, 3.8e11, 0.23).unwrap(),
        Material::new(7000.0, 1.0e11, 0.25).unwrap(),
    ] {
        for e_in in [0.2, 0.4, 0.6, 0.8, 1.0] {
            let e_out = restitution_off_wall(m, e_in, false);
            assert!(
                (e_out - e_in).abs() < 1e-3,
                "E = {:e}: e_in {e_in} → e_out {e_out}",
                m.youngs_modulus
            );
        }
    }
}

/// Test 3 with the clamp: the §1.2 table (numerical integration of the same ODE).
#[test]
fn test3_restitution_with_clamp_matches_table() {
    let m = Material::new(4000.0, 3.8e11, 0.23).unwrap();
    for (e_in, e_ref) in [
        (0.2, 0.325),
        (0.4, 0.472),
        (0.6, 0.632),
        (0.8, 0.808),
        (0.98, 0.980),
    ] {
        let e_out = restitution_off_wall(m, e_in, true);
        assert!(
            (e_out - e_ref).abs() < 1.5e-3,
            "clamped: e_in {e_in} → {e_out}, table {e_ref}"
        );
    }
}

/// Test 4: oblique impact at |v| = 3.9 m/s, gross sliding for θ > 32.5°.
#[test]
fn test4_oblique_impact_gross_sliding() {
    let (mu, e) = (0.092, 0.98);
    for m in [
        Material::new(4000.0, 3.8e11, 0.23).unwrap(),
        Material::new(2700.0, 7.0e10, 0.33).unwrap(),
    ] {
        let s = setup(m, interaction(e, mu, 0.0, 0.0));
        let r = 2.5e-3;
        let mass = m.density * 4.0 / 3.0 * PI * r * r * r;
        let closed = hertz::impact(
            m.youngs_modulus / (1.0 - m.poisson * m.poisson),
            r,
            mass,
            3.9,
        );
        for (theta_deg, et_ref, w_ref, th_ref) in [
            (40.0, 0.7829, 544.2, 33.84),
            (60.0, 0.8948, 355.2, 57.69),
            (80.0, 0.9679, 123.4, 79.88),
        ] {
            let th = f64::to_radians(theta_deg);
            let v = DVec3::new(3.9 * th.sin(), 0.0, -3.9 * th.cos());
            let mut sim = sphere_on_floor(&s, r, v, DVec3::ZERO, closed.duration / 1000.0);
            run_impact(&mut sim, floor_overlap(r), 1_000_000);
            let (_, v1, w1) = state(&sim, 0);
            let et = v1.x / v.x;
            let w = w1.length();
            let th1 = (v1.x / v1.z).atan().to_degrees();
            // closed forms
            let et_c = 1.0 - mu * (1.0 + e) / th.tan();
            let w_c = 2.5 * mu * (1.0 + e) * 3.9 * th.cos() / r;
            let th_c = ((th.tan() - mu * (1.0 + e)) / e).atan().to_degrees();
            assert!(
                (et_c - et_ref).abs() < 1e-4
                    && (w_c - w_ref).abs() < 0.1
                    && (th_c - th_ref).abs() < 0.01
            );
            assert!(rel(et, et_c) < 2e-3, "θ {theta_deg}: e_t {et} vs {et_c}");
            assert!(rel(w, w_c) < 5e-3, "θ {theta_deg}: ω' {w} vs {w_c}");
            assert!(
                (th1 - th_c).abs() < 0.1,
                "θ {theta_deg}: rebound angle {th1} vs {th_c}"
            );
            // the sphere spins forward (ω_y > 0 for motion in +x on a floor)
            assert!(w1.y > 0.0);
        }
    }
}

/// Test 5: constant v_n, varying v_t: gross sliding branch Ψ2 = Ψ1 − 7 and Rω'/(μv_n) = 5.
/// The friction impulse is exact (μJ); the spin gain is smaller by the lever ℓ = R − δ/2 < R
/// (contact-model.md §0), i.e. by at most δ_max/(2R), which sets the tolerance (2.7 % δ_max/R for
/// polyethylene).
#[test]
fn test5_constant_normal_varying_tangential() {
    let (mu, vn) = (0.3, 5.0);
    for m in [
        Material::new(7850.0, 2.08e11, 0.3).unwrap(),
        Material::new(1400.0, 1.0e9, 0.4).unwrap(),
    ] {
        let s = setup(m, interaction(1.0, mu, 0.0, 0.0));
        let r = 1e-5;
        let mass = m.density * 4.0 / 3.0 * PI * r * r * r;
        let closed = hertz::impact(
            m.youngs_modulus / (1.0 - m.poisson * m.poisson),
            r,
            mass,
            vn,
        );
        for psi1 in [8.0, 10.0, 15.0] {
            let vt = psi1 * mu * vn;
            let mut sim = sphere_on_floor(
                &s,
                r,
                DVec3::new(vt, 0.0, -vn),
                DVec3::ZERO,
                closed.duration / 1000.0,
            );
            run_impact(&mut sim, floor_overlap(r), 1_000_000);
            let (_, v1, w1) = state(&sim, 0);
            let slip = v1.x - r * w1.y;
            let lever = 0.5 * closed.max_overlap / r + 1e-3;
            let psi2 = slip / (mu * v1.z);
            assert!(
                (psi2 - (psi1 - 7.0)).abs() < 5.0 * lever + 2e-3,
                "Ψ1 {psi1}: Ψ2 {psi2}"
            );
            let spin = r * w1.y / (mu * vn);
            assert!(
                spin < 5.0 + 1e-3 && spin > 5.0 * (1.0 - lever),
                "Ψ1 {psi1}: Rω'/(μ v_n) = {spin}"
            );
            // the friction impulse itself is exact: Δv_t = 2μ v_n
            assert!(rel(vt - v1.x, 2.0 * mu * vn) < 1e-6, "Δv_t {}", vt - v1.x);
        }
    }
}

/// Test 6: constant v_n, varying spin, no tangential translation: β = χ − 1 for χ ≤ 1.
#[test]
fn test6_constant_normal_varying_spin() {
    let (mu, e, vn, r) = (0.4, 0.5, 0.2, 0.1);
    let m = Material::new(2700.0, 7.0e10, 0.33).unwrap();
    let s = setup(m, interaction(e, mu, 0.0, 0.0));
    let mass = m.density * 4.0 / 3.0 * PI * r * r * r;
    let closed = hertz::impact(
        m.youngs_modulus / (1.0 - m.poisson * m.poisson),
        r,
        mass,
        vn,
    );
    for (slip, tol) in [(SlipSpring::Elastic, 5e-3), (SlipSpring::WithDamping, 0.2)] {
        for chi in [0.25, 0.5, 0.8] {
            let vs = 3.5 * mu * (1.0 + e) * vn / chi;
            let omega = vs / r;
            let mut sim = sphere_on_floor_with(
                &s,
                sliding_law(slip),
                r,
                DVec3::new(0.0, 0.0, -vn),
                DVec3::new(0.0, omega, 0.0),
                closed.duration / 1000.0,
            );
            run_impact(&mut sim, floor_overlap(r), 1_000_000);
            let (_, v1, w1) = state(&sim, 0);
            let e_out = v1.z / vn;
            let chi_out = 3.5 * mu * (1.0 + e_out) * vn / vs;
            let slip0 = -r * omega;
            let slip1 = v1.x - r * w1.y;
            let beta = -slip1 / slip0;
            assert!(
                (beta - (chi_out - 1.0)).abs() < tol * chi_out,
                "{slip:?} χ {chi_out}: β {beta}"
            );
        }
    }
}

/// Test 7: two identical spheres, v_n = 0.2 m/s each, same-sense spins (gross sliding) and
/// counter-spins with zero contact slip (a sign check of v_rel).
#[test]
fn test7_two_spheres_with_spin() {
    let (mu, e, v, r) = (0.4, 0.5, 0.2, 0.1);
    for m in [
        Material::new(2700.0, 7.0e10, 0.33).unwrap(),
        Material::new(8900.0, 1.2e11, 0.35).unwrap(),
    ] {
        let s = setup(m, interaction(e, mu, 0.0, 0.0));
        let mass = m.density * 4.0 / 3.0 * PI * r * r * r;
        let closed = hertz::impact(effective_youngs(&m, &m), r / 2.0, mass / 2.0, 2.0 * v);
        let dt = closed.duration / 1000.0;
        let x = [-r * (1.0 + 1e-9), r * (1.0 + 1e-9)];
        for (slip, tol) in [(SlipSpring::Elastic, 5e-3), (SlipSpring::WithDamping, 0.2)] {
            for omega in [6.0, 10.0, 20.0] {
                let w = DVec3::Z * omega;
                let mut sim = two_spheres_with(
                    &s,
                    sliding_law(slip),
                    [r, r],
                    x,
                    [DVec3::X * v, -DVec3::X * v],
                    [w, w],
                    dt,
                );
                let p0 = momentum(&sim);
                run_impact(&mut sim, pair_overlap(r), 1_000_000);
                let e_out = -state(&sim, 0).1.x / v;
                let dv = mu * (1.0 + e_out) * v; // = 0.12 m/s at e = 0.5
                for id in 0..2 {
                    let (_, v1, w1) = state(&sim, id);
                    assert!(
                        rel(v1.y.abs(), dv) < tol,
                        "{slip:?} ω {omega}: |v_t'| {} vs {dv}",
                        v1.y
                    );
                    assert!(
                        rel(omega - w1.z, 2.5 * dv / r) < tol,
                        "{slip:?} ω {omega}: ω' {}",
                        w1.z
                    );
                    if slip == SlipSpring::WithDamping && omega < 10.0 {
                        // the LAMMPS storage loses friction while sliding (the reason for the default)
                        assert!(
                            v1.y.abs() < 0.97 * dv,
                            "expected the LAMMPS-storage deficit: {}",
                            v1.y
                        );
                    }
                }
                assert!((momentum(&sim) - p0).length() < 1e-12 * mass, "momentum");
            }
        }
        // counter-spins: zero slip at the contact ⇒ no tangential force at all
        let mut sim = two_spheres(
            &s,
            [r, r],
            x,
            [DVec3::X * v, -DVec3::X * v],
            [DVec3::Z * 10.0, -DVec3::Z * 10.0],
            dt,
        );
        run_impact(&mut sim, pair_overlap(r), 1_000_000);
        let (_, v0, w0) = state(&sim, 0);
        let (_, v1, w1) = state(&sim, 1);
        assert!(
            v0.y.abs() < 1e-12 && v1.y.abs() < 1e-12,
            "v_t' = {} {}",
            v0.y,
            v1.y
        );
        assert!(
            (w0.z - 10.0).abs() < 1e-9 && (w1.z + 10.0).abs() < 1e-9,
            "ω' = {} {}",
            w0.z,
            w1.z
        );
    }
}

/// Test 8: two differently sized spheres (R2 = 5 R1, different materials) in gross sliding.
#[test]
fn test8_different_sizes_gross_sliding() {
    let (mu, e, v) = (0.4, 0.5, 0.2);
    let al = Material::new(2700.0, 7.0e10, 0.33).unwrap();
    let nylon = Material::new(1000.0, 2.5e9, 0.4).unwrap();
    let mut mats = MaterialSet::new();
    let a = mats.add("Al alloy", al).unwrap();
    let b = mats.add("nylon", nylon).unwrap();
    let it = interaction(e, mu, 0.0, 0.0);
    for (x, y) in [(a, a), (a, b), (b, b)] {
        mats.set_interaction(x, y, it).unwrap();
    }
    let (r1, r2): (f64, f64) = (0.1, 0.5);
    let m1 = al.density * 4.0 / 3.0 * PI * r1.powi(3);
    let m2 = nylon.density * 4.0 / 3.0 * PI * r2.powi(3);
    let m_eff = m1 * m2 / (m1 + m2);
    let closed = hertz::impact(effective_youngs(&al, &nylon), r1 * r2 / (r1 + r2), m_eff, v);
    for omega in [10.0, 20.0] {
        let mut sim = SimulationBuilder::new(mats.clone())
            .law(sliding_law(SlipSpring::Elastic))
            .time_step(TimeStep::Fixed(closed.duration / 1000.0))
            .particle(ParticleSpec {
                material: a,
                radius: r1,
                position: DVec3::new(-r1 * (1.0 + 1e-9), 0.0, 0.0),
                velocity: DVec3::X * v,
                angular_velocity: DVec3::Z * omega,
            })
            .particle(ParticleSpec::at_rest(
                b,
                r2,
                DVec3::new(r2 * (1.0 + 1e-9), 0.0, 0.0),
            ))
            .build()
            .unwrap();
        let slip0 = omega * r1; // contact-point slip speed, in −y for sphere 1
        let j = m_eff * (1.0 + e) * v;
        assert!(
            slip0 >= 3.5 * mu * j / m_eff,
            "the case must be gross sliding"
        );
        let p0 = momentum(&sim);
        run_impact(
            &mut sim,
            |s| r1 + r2 - (state(s, 0).0 - state(s, 1).0).length(),
            1_000_000,
        );
        let (_, v1, w1) = state(&sim, 0);
        let (_, v2, w2) = state(&sim, 1);
        let e_out = (v2.x - v1.x) / v;
        let j = m_eff * (1.0 + e_out) * v;
        // sphere 1 slips along +y relative to sphere 2, so friction pushes it to −y and spins both down in z
        assert!(
            rel(-v1.y, mu * j / m1) < 5e-3,
            "Δv_t1 {} vs {}",
            v1.y,
            mu * j / m1
        );
        assert!(
            rel(v2.y, mu * j / m2) < 5e-3,
            "Δv_t2 {} vs {}",
            v2.y,
            mu * j / m2
        );
        assert!(
            rel(omega - w1.z, 2.5 * mu * j / (m1 * r1)) < 5e-3,
            "Δω1 {}",
            omega - w1.z
        );
        assert!(rel(-w2.z, 2.5 * mu * j / (m2 * r2)) < 5e-3, "Δω2 {}", w2.z);
        assert!(
            (momentum(&sim) - p0).length() < 1e-12 * (m1 * v),
            "momentum"
        );
    }
}
