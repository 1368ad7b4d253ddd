//! Neighbour lists and contact history: completeness against brute force, history carried across
//! rebuilds and reorders (with the pair orientation), JKR pairs across a gap never dropped.

mod common;
use common::*;
use glam::DVec3;
use soilbin_dem::*;
use std::collections::{HashMap, HashSet};

fn soil() -> Material {
    Material::from_shear(2650.0, 1.0e7, 0.3).unwrap()
}

/// Every touching pair (and every JKR pair within reach) is in the list, after many rebuilds.
#[test]
fn pair_list_contains_every_contact_of_a_brute_force_search() {
    let s = setup(soil(), interaction(0.5, 0.5, 0.1, 1.43));
    let ps = lattice(
        s.particle,
        [12, 12, 12],
        5.2e-3,
        DVec3::splat(3e-3),
        (2.25e-3, 2.75e-3),
        7,
    );
    let mut sim = SimulationBuilder::new(s.mats.clone())
        .gravity(DVec3::new(0.0, 0.0, -9.81))
        .time_step(TimeStep::Fixed(2.5e-5))
        .wall(Wall::fixed(
            "bin",
            BoxInner::bin(DVec3::ZERO, DVec3::new(0.07, 0.07, 0.2)),
            s.wall,
        ))
        .particles(ps)
        .build()
        .unwrap();
    sim.run(1500).unwrap();
    assert!(
        sim.neighbours().rebuilds > 3,
        "the test must cross rebuilds: {}",
        sim.neighbours().rebuilds
    );
    let p = sim.particles();
    let gap = sim.neighbours().gap_pair;
    let listed: HashSet<(u32, u32)> = {
        let pl = &sim.neighbours().pairs;
        (0..pl.len())
            .map(|k| {
                let (a, b) = (p.id[pl.first_of(k)], p.id[pl.second[k] as usize]);
                (a.min(b), a.max(b))
            })
            .collect()
    };
    let mut touching = 0;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let d = (p.position[i] - p.position[j]).length();
            if d < p.radius[i] + p.radius[j] + gap {
                touching += 1;
                let key = (p.id[i].min(p.id[j]), p.id[i].max(p.id[j]));
                assert!(
                    listed.contains(&key),
                    "pair {key:?} at overlap {} missing",
                    p.radius[i] + p.radius[j] - d
                );
            }
        }
    }
    assert!(
        touching > p.len(),
        "a packed bed has more than one contact per particle: {touching}"
    );
}

fn springs_by_id(sim: &Simulation) -> HashMap<(u32, u32), DVec3> {
    let p = sim.particles();
    let pl = &sim.neighbours().pairs;
    (0..pl.len())
        .filter(|&k| pl.history[k].spring != DVec3::ZERO)
        .map(|k| {
            let (a, b) = (p.id[pl.first_of(k)], p.id[pl.second[k] as usize]);
            // orient as (smaller id relative to larger id)
            let sp = if a < b {
                pl.history[k].spring
            } else {
                -pl.history[k].spring
            };
            ((a.min(b), a.max(b)), sp)
        })
        .collect()
}

/// Forcing rebuilds (which reorder the particles) leaves the trajectory unchanged up to the rounding
/// of a different summation order: the history is carried with its orientation. (Bit-identity holds
/// for the thread count, tests/determinism.rs, not for a different rebuild schedule.)
#[test]
fn history_survives_rebuilds_and_reorders() {
    let s = setup(soil(), interaction(0.5, 0.5, 0.1, 1.43));
    let ps = lattice(
        s.particle,
        [8, 8, 6],
        5.0e-3,
        DVec3::splat(3e-3),
        (2.25e-3, 2.75e-3),
        3,
    );
    let build = || {
        SimulationBuilder::new(s.mats.clone())
            .gravity(DVec3::new(2.0, 1.0, -9.81))
            .time_step(TimeStep::Fixed(2.5e-5))
            .wall(Wall::fixed(
                "bin",
                BoxInner::bin(DVec3::ZERO, DVec3::new(0.045, 0.045, 0.2)),
                s.wall,
            ))
            .particles(ps.clone())
            // a huge skin: the reference run never needs to rebuild
            .skin(2.0e-3)
            .build()
            .unwrap()
    };
    let mut a = build();
    let mut b = build();
    a.run(400).unwrap();
    b.run(400).unwrap();
    let before = springs_by_id(&b);
    assert!(
        before.len() > 50,
        "sliding contacts with history: {}",
        before.len()
    );
    // scramble b's order: reverse the arrays, then rebuild (which sorts them again, possibly swapping pairs)
    b.rebuild_neighbours();
    let after = springs_by_id(&b);
    assert_eq!(before, after, "history changed at a rebuild");
    for _ in 0..200 {
        a.step().unwrap();
        b.step().unwrap();
        b.rebuild_neighbours();
    }
    let (mut dx, mut dv): (f64, f64) = (0.0, 0.0);
    for id in 0..ps.len() as u32 {
        let (xa, va, _) = state(&a, id);
        let (xb, vb, _) = state(&b, id);
        dx = dx.max((xa - xb).length());
        dv = dv.max((va - vb).length());
    }
    // a lost or mis-oriented spring changes velocities by mm/s within a step; rounding stays far below
    assert!(
        dx < 1e-12 && dv < 1e-9,
        "trajectories differ after forced rebuilds: |Δx| {dx:e} m, |Δv| {dv:e} m/s"
    );
}

/// A hysteretic JKR pair pulled into the gap keeps its "touching" state through a rebuild.
#[test]
fn jkr_pair_across_a_gap_is_never_dropped() {
    let s = setup(soil(), interaction(1.0, 0.0, 0.0, 1.43));
    let r = 2.5e-3;
    let law = ContactLaw {
        jkr_lifecycle: JkrLifecycle::Lammps,
        ..Default::default()
    };
    let l = contact::jkr::length_scale(r / 2.0, 1.43, material::effective_youngs(&soil(), &soil()));
    let mut sim = SimulationBuilder::new(s.mats.clone())
        .law(law)
        .time_step(TimeStep::Fixed(1e-6))
        .particle(ParticleSpec {
            velocity: DVec3::X * 0.02,
            ..ParticleSpec::at_rest(s.particle, r, DVec3::new(-r + 1e-6, 0.0, 0.0))
        })
        .particle(ParticleSpec {
            velocity: -DVec3::X * 0.02,
            ..ParticleSpec::at_rest(s.particle, r, DVec3::new(r - 1e-6, 0.0, 0.0))
        })
        .build()
        .unwrap();
    sim.run(50).unwrap();
    // now pull apart slowly until the pair is across the gap at δ ≈ −0.6 L
    for _ in 0..100_000 {
        {
            let p = sim.particles_mut();
            let i0 = p.id.iter().position(|&x| x == 0).unwrap();
            let i1 = 1 - i0;
            p.velocity[i0] = -DVec3::X * 1e-4;
            p.velocity[i1] = DVec3::X * 1e-4;
        }
        sim.step().unwrap();
        let d = 2.0 * r - (state(&sim, 0).0 - state(&sim, 1).0).length();
        if d < -0.6 * l {
            break;
        }
    }
    let d = 2.0 * r - (state(&sim, 0).0 - state(&sim, 1).0).length();
    assert!(d < -0.5 * l && d > -1.2 * l, "δ/L = {}", d / l);
    let f_before = force(&sim, 0);
    assert!(
        f_before.x > 0.0,
        "attraction across the gap pulls particle 0 (at −x) to +x: {f_before}"
    );
    sim.rebuild_neighbours();
    sim.step().unwrap();
    let f_after = force(&sim, 0);
    assert!(
        f_after.x > 0.0 && rel(f_after.x, f_before.x) < 0.05,
        "after the rebuild: {f_after} vs {f_before}"
    );
}
