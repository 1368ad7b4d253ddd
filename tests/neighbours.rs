//! Neighbour lists and contact history: completeness against brute force, history carried across
//! rebuilds and reorders (with the pair orientation), JKR pairs across a gap never dropped.

mod common;
use common::*;
use glam::DVec3;
use soilbin_dem::neighbor::RebuildTrigger;
use soilbin_dem::*;
use std::collections::{HashMap, HashSet};

fn soil() -> Material {
    Material::from_shear(2650.0, 1.0e7, 0.3).unwrap()
}

/// A cohesive lattice of `n` spheres (2.25–2.75 mm, `spacing` apart, seed `seed`) falling into a
/// square bin `side` wide, at 2.5e-5 s a step.
fn lattice_in_bin(n: [usize; 3], spacing: f64, side: f64, seed: u64) -> Simulation {
    let s = setup(soil(), interaction(0.5, 0.5, 0.1, 1.43));
    let ps = lattice(
        s.particle,
        n,
        spacing,
        DVec3::splat(3e-3),
        (2.25e-3, 2.75e-3),
        seed,
    );
    SimulationBuilder::new(s.mats.clone())
        .gravity(DVec3::new(0.0, 0.0, -9.81))
        .time_step(TimeStep::Fixed(2.5e-5))
        .wall(Wall::fixed(
            "bin",
            BoxInner::bin(DVec3::ZERO, DVec3::new(side, side, 0.2)),
            s.wall,
        ))
        .particles(ps)
        .build()
        .unwrap()
}

/// Every touching pair (and every JKR pair within reach) is in the list, after many rebuilds.
#[test]
fn pair_list_contains_every_contact_of_a_brute_force_search() {
    let mut sim = lattice_in_bin([12, 12, 12], 5.2e-3, 0.07, 7);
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

/// A sphere shot through a resting bed: under the checked rule (`RebuildTrigger::CheckedMovers`,
/// every new run) the list is rebuilt only when a pair within reach is missing, so at every step a
/// brute-force search finds none missing; the wall list, rebuilt by the particles' summed steps, holds every
/// sphere within reach of the bin. The same state run under the skin/2 rule (every run before
/// checkpoint layout 8) rebuilds more often and follows the same trajectory up to rounding.
#[test]
fn a_sphere_shot_through_a_bed_leaves_no_pair_unlisted_with_fewer_rebuilds() {
    let mut sim = lattice_in_bin([8, 8, 5], 5.0e-3, 0.045, 5);
    assert_eq!(sim.neighbours().trigger, RebuildTrigger::CheckedMovers);
    sim.run(2000).unwrap();
    // the striker: the sphere nearest the bed's middle, sent across it at 3.1 m/s
    let p = sim.particles();
    let centre = DVec3::new(0.0225, 0.0225, 0.012);
    let striker = (0..p.len())
        .min_by(|&a, &b| {
            let d = |i: usize| (p.position[i] - centre).length();
            d(a).total_cmp(&d(b))
        })
        .unwrap();
    let (striker_id, start) = (p.id[striker], p.position[striker]);
    sim.particles_mut().velocity[striker] = DVec3::new(3.0, 0.8, 0.0);
    let mut old_rule = sim.clone();
    let mut saved = old_rule.state();
    saved.neighbours.trigger = RebuildTrigger::HalfSkin;
    saved.neighbours.wall_travel = 0.0;
    old_rule.restore(saved).unwrap();

    let count = |sim: &Simulation| (sim.neighbours().rebuilds, sim.neighbours().rebuilds_avoided);
    let (full0, avoided0) = count(&sim);
    let old0 = old_rule.neighbours().rebuilds;
    let gap_wall = sim.neighbours().gap_wall;
    let steps = 400;
    for _ in 0..steps {
        sim.step().unwrap();
        old_rule.step().unwrap();
        let missing = sim.neighbours().pairs_missing(sim.particles());
        assert!(
            missing.is_empty(),
            "pairs within reach off the list: {missing:?}"
        );
        // every sphere within reach of the bin's walls is a candidate of the wall list
        let (p, wl) = (sim.particles(), &sim.neighbours().walls);
        let bin = &sim.walls()[0];
        let mut found = Vec::new();
        for i in 0..p.len() {
            found.clear();
            bin.candidates(p.position[i], p.radius[i] + gap_wall, &mut found);
            let listed = &wl.feature[wl.start[i] as usize..wl.start[i + 1] as usize];
            for f in &found {
                assert!(
                    listed.contains(f),
                    "sphere {i} near face {f} off the wall list"
                );
            }
        }
    }
    let (full, avoided) = count(&sim);
    let (full, avoided) = (full - full0, avoided - avoided0);
    let old = old_rule.neighbours().rebuilds - old0;
    assert!(
        avoided >= 20,
        "steps whose list was checked and kept: {avoided}"
    );
    assert!(
        2 * full <= old,
        "full rebuilds: {full} under the checked rule, {old} under skin/2"
    );
    // the two rules list the same contacts; only the summation order differs
    let (xa, _, _) = state(&sim, striker_id);
    let (xb, _, _) = state(&old_rule, striker_id);
    assert!(
        (xa - xb).length() < 1e-9,
        "the striker's path differs by {:e} m",
        (xa - xb).length()
    );
    // it ploughs on, pushing its neighbours, for many skins (2 full rebuilds against 15 when written)
    assert!(
        (xa - start).length() > 2e-3,
        "the striker moved {:?}",
        xa - start
    );
}
