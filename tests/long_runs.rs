//! Long runs (issue 17), a million steps each: too long for CI, run by hand with
//! `cargo test --release --test long_runs -- --ignored --nocapture` (docs/hardening.md gives the
//! figures and the bounds' reasoning).
//!
//! - A closed, frictionless, elastic box (restitution 1: no damping; no friction, no rolling
//!   resistance, no cohesion, no gravity) keeps its total energy — kinetic, rotational and the Hertz
//!   elastic energy stored in the overlaps, U = (2/5) F δ — within a bound set from the
//!   integrator's error on one impact.
//! - A cohesive bed (JKR, 1.43 J/m²) settled and then held at rest neither drifts nor creeps: its
//!   particles' displacement over the hold, its height and its kinetic energy stay within bounds.

mod common;

use common::*;
use glam::DVec3;
use soilbin_dem::*;

/// Hertz elastic energy of an overlap δ with E*, R*: ∫ (4/3) E* √R* δ^{3/2} dδ = (2/5) F δ.
fn hertz_energy(e_star: f64, r_eff: f64, overlap: f64) -> f64 {
    if overlap <= 0.0 {
        return 0.0;
    }
    0.4 * contact::hertz::elastic_force(
        e_star,
        contact::hertz::contact_radius(r_eff, overlap),
        overlap,
    ) * overlap
}

/// Total mechanical energy of particles in the closed box [0, side]³ (no gravity).
fn total_energy(sim: &Simulation, mat: &Material, side: f64) -> f64 {
    let p = sim.particles();
    let nu2 = 1.0 - mat.poisson * mat.poisson;
    let e_pair = mat.youngs_modulus / (2.0 * nu2);
    let e_wall = mat.youngs_modulus / nu2;
    let mut e = 0.0;
    for i in 0..p.len() {
        e += 0.5 * p.mass(i) * p.velocity[i].length_squared()
            + 0.5 * p.inertia(i) * p.angular_velocity[i].length_squared();
        let (x, r) = (p.position[i], p.radius[i]);
        for a in 0..3 {
            e += hertz_energy(e_wall, r, r - x[a]) + hertz_energy(e_wall, r, r - (side - x[a]));
        }
        for j in i + 1..p.len() {
            let d = (p.position[j] - x).length();
            let rj = p.radius[j];
            e += hertz_energy(e_pair, r * rj / (r + rj), r + rj - d);
        }
    }
    e
}

/// Two spheres meeting head on at `speed` each, in the box's material and time step: the relative
/// change of the total energy across the impact (the integrator's error on one contact).
fn one_impact_error(
    mat: &Material,
    mats: &MaterialSet,
    particle: MaterialId,
    dt: f64,
    speed: f64,
) -> f64 {
    let side = 0.04;
    let spec = |x: f64, v: f64| ParticleSpec {
        velocity: DVec3::new(v, 0.0, 0.0),
        ..ParticleSpec::at_rest(particle, 2e-3, DVec3::new(x, 0.02, 0.02))
    };
    let mut sim = SimulationBuilder::new(mats.clone())
        .time_step(TimeStep::Fixed(dt))
        .particles(vec![spec(0.0165, speed), spec(0.0235, -speed)])
        .build()
        .unwrap();
    let e0 = total_energy(&sim, mat, side);
    let mut touched = false;
    for _ in 0..100_000 {
        sim.run(1).unwrap();
        let touching = sim.contact_count() > 0;
        if touched && !touching {
            break;
        }
        touched |= touching;
    }
    assert!(touched, "the spheres met");
    (total_energy(&sim, mat, side) - e0).abs() / e0
}

#[test]
#[ignore = "a million steps: run by hand (docs/hardening.md)"]
fn a_closed_elastic_box_keeps_its_energy_for_a_million_steps() {
    let mat = Material::from_shear(2650.0, 1.0e7, 0.3).unwrap();
    let s = setup(mat, interaction(1.0, 0.0, 0.0, 0.0));
    let side = 0.04;
    let mut rng = Rng(17);
    let mut specs = lattice(
        s.particle,
        [6, 6, 6],
        6e-3,
        DVec3::splat(5e-3),
        (1.8e-3, 2.2e-3),
        5,
    );
    for p in &mut specs {
        p.velocity = DVec3::new(
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
        ) * 0.2;
    }
    let box_all = BoxInner {
        min: DVec3::ZERO,
        max: DVec3::splat(side),
        open: [false; 6],
    };
    let mut sim = SimulationBuilder::new(s.mats.clone())
        .time_step(TimeStep::Rayleigh { fraction: 0.2 })
        .wall(Wall::fixed("box", box_all, s.wall))
        .particles(specs)
        .build()
        .unwrap();
    let dt = sim.dt();
    let impact = one_impact_error(&mat, &s.mats, s.particle, dt, 0.2);
    let e0 = total_energy(&sim, &mat, side);
    let mut worst = 0.0f64;
    let steps = 1_000_000u64;
    let every = 1_000;
    for _ in 0..steps / every {
        sim.run(every).unwrap();
        worst = worst.max((total_energy(&sim, &mat, side) - e0).abs() / e0);
    }
    let end = (total_energy(&sim, &mat, side) - e0) / e0;
    // Velocity Verlet is symplectic: free flight is exact, and the error a contact makes is bounded
    // (a shadow energy), of either sign, and does not accumulate. So the total energy never strays
    // further than the error of the contacts in progress, each a fraction of the total: the bound is
    // twice the relative error of one binary impact at the same step and speed, and the energy at the
    // end must be back within one (no drift over a million steps).
    println!(
        "elastic box: 216 spheres, dt {dt:.3e} s, {steps} steps ({:.1} s), one impact's relative error {impact:.2e}, worst |ΔE|/E {worst:.2e}, at the end {end:+.2e}",
        steps as f64 * dt
    );
    assert!(
        worst < 2.0 * impact,
        "energy strayed by {worst:e} of E0 (one impact: {impact:e})"
    );
    assert!(
        end.abs() < impact,
        "energy drifted by {end:e} of E0 (one impact: {impact:e})"
    );
}

#[test]
#[ignore = "a million steps: run by hand (docs/hardening.md)"]
fn a_cohesive_bed_at_rest_neither_drifts_nor_creeps() {
    let s = setup(
        Material::from_shear(2650.0, 1.0e7, 0.3).unwrap(),
        interaction(0.5, 0.5, 0.1, 1.43),
    );
    let specs = lattice(
        s.particle,
        [7, 7, 8],
        4.6e-3,
        DVec3::new(2.6e-3, 2.6e-3, 3e-3),
        (1.8e-3, 2.2e-3),
        9,
    );
    let n = specs.len();
    let mut sim = SimulationBuilder::new(s.mats.clone())
        .gravity(DVec3::new(0.0, 0.0, -9.81))
        .time_step(TimeStep::Rayleigh { fraction: 0.2 })
        .wall(Wall::fixed(
            "bin",
            BoxInner::bin(DVec3::ZERO, DVec3::new(0.0325, 0.0325, 0.1)),
            s.wall,
        ))
        .particles(specs)
        .build()
        .unwrap();
    let dt = sim.dt();
    // settle 0.5 s, then hold a million steps
    sim.run((0.5 / dt) as u64).unwrap();
    let snapshot = |sim: &Simulation| {
        let p = sim.particles();
        let mut v: Vec<(u32, DVec3)> = (0..p.len()).map(|i| (p.id[i], p.position[i])).collect();
        v.sort_by_key(|e| e.0);
        v
    };
    let kinetic = |sim: &Simulation| {
        let p = sim.particles();
        (0..p.len())
            .map(|i| 0.5 * p.mass(i) * p.velocity[i].length_squared())
            .sum::<f64>()
    };
    let height = |sim: &Simulation| {
        let p = sim.particles();
        (0..p.len())
            .map(|i| p.position[i].z + p.radius[i])
            .fold(0.0, f64::max)
    };
    let (x0, h0, k0) = (snapshot(&sim), height(&sim), kinetic(&sim));
    let steps = 1_000_000u64;
    sim.run(steps).unwrap();
    let (x1, h1, k1) = (snapshot(&sim), height(&sim), kinetic(&sim));
    let moved = x0
        .iter()
        .zip(&x1)
        .map(|(a, b)| (a.1 - b.1).length())
        .fold(0.0, f64::max);
    let r: f64 = 2e-3;
    let m = 2650.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    println!(
        "cohesive bed: {n} spheres, dt {dt:.3e} s, held {steps} steps ({:.1} s): largest displacement {:.2e} m ({:.2e} R), height {:.4} → {:.4} mm, kinetic energy {k0:.2e} → {k1:.2e} J (m g R = {:.2e} J)",
        steps as f64 * dt,
        moved,
        moved / r,
        h0 * 1e3,
        h1 * 1e3,
        m * 9.81 * r
    );
    assert_eq!(sim.particles().len(), n, "no particle lost");
    // At rest the contacts' springs carry the weight; the Hertz overlap at the floor under the
    // column above it, δ = (3 F / (4 E* √R*))^(2/3) with F = (layers) m g, E* = E / (2 (1 − ν²)) and
    // R* = R/2, sets the scale of any elastic give (about 5 µm here). A bed that neither drifts nor
    // creeps moves its particles and its surface by less than 1 % of it over the hold: a slip-spring
    // leak or a rolling-resistance drift would be a flow, a sizeable part of δ or more.
    let layers = h0 / (2.0 * r);
    let e_star = 2.0 * 1.0e7 * 1.3 / (2.0 * (1.0 - 0.09));
    let weight = layers * m * 9.81;
    let overlap = (3.0 * weight / (4.0 * e_star * (0.5 * r).sqrt())).powf(2.0 / 3.0);
    println!(
        "  floor overlap under {layers:.1} layers: {overlap:.2e} m; displacement {:.2e} of it",
        moved / overlap
    );
    assert!(
        moved < 0.01 * overlap,
        "a particle moved {moved:e} m over the hold"
    );
    assert!(
        (h1 - h0).abs() < 0.01 * overlap,
        "the bed's height changed by {:e} m",
        h1 - h0
    );
    // and nothing is set in motion: the kinetic energy stays below a millionth of m g R per particle
    assert!(
        k1 < 1e-6 * m * 9.81 * r * n as f64,
        "kinetic energy {k1:e} J at the end"
    );
}
