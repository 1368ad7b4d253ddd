//! A wall moving through resting particles rebuilds its own candidate list, not the particles' sort
//! and pair list (`Neighbours::rebuild_walls`): the run that does so must feel the same contacts as one
//! that rebuilds everything before every step (its lists are always fresh). A paddle (a vertical
//! plate) turning in a settled bed, and a plate closing on a resting sphere.

mod common;

use common::*;
use glam::{DQuat, DVec3};
use soilbin_dem::*;

fn scene() -> Simulation {
    let s = setup(
        Material::from_shear(2500.0, 1.0e7, 0.3).unwrap(),
        interaction(0.5, 0.5, 0.1, 0.3),
    );
    let paddle = paddle(0.012);
    // still while the bed settles, then turning in it: its tip outruns the spheres it stirs
    let spin =
        PrescribedMotion::rotation(DVec3::new(0.0, 0.0, 0.005), DVec3::Z, 20.0).between(0.15, 1.0);
    SimulationBuilder::new(s.mats.clone())
        .gravity(DVec3::new(0.0, 0.0, -9.81))
        .wall(Wall::fixed(
            "bin",
            BoxInner::bin(DVec3::new(-0.03, -0.03, 0.0), DVec3::new(0.03, 0.03, 0.1)),
            s.wall,
        ))
        .wall(
            Wall::fixed("paddle", paddle, s.wall)
                .with_pose(Pose::new(DQuat::IDENTITY, DVec3::new(0.0, 0.0, 0.002)))
                .with_motion(Motion::Prescribed(spin)),
        )
        .factory(
            Factory::new(
                "bed",
                s.particle,
                Region::Box {
                    min: DVec3::new(-0.028, -0.028, 0.0),
                    max: DVec3::new(0.028, 0.028, 0.02),
                },
                RadiusDistribution::Uniform {
                    min: 1.5e-3,
                    max: 2e-3,
                },
                Amount::Count(500),
            )
            .with_seed(3),
        )
        .build()
        .unwrap()
}

#[test]
fn a_moving_wall_rebuilds_its_list_alone_and_misses_no_contact() {
    let mut sim = scene();
    // let the bed fall and settle round the paddle first
    sim.run((0.15 / sim.dt()) as u64).unwrap();
    let mut fresh = sim.clone();
    let paddle = sim.wall_id("paddle").unwrap();
    let (full0, walls0) = (sim.neighbours().rebuilds, sim.neighbours().wall_rebuilds);
    let steps = 800;
    let mut worst: f64 = 0.0;
    let mut loaded = 0;
    let mut contacts = 0;
    for _ in 0..steps {
        sim.step().unwrap();
        fresh.rebuild_neighbours();
        fresh.step().unwrap();
        // every sphere the fresh lists find on the paddle is a candidate of the run's list
        let touching = on_wall(&fresh, paddle.0, true);
        let candidates = on_wall(&sim, paddle.0, false);
        let missed: Vec<_> = touching.difference(&candidates).collect();
        assert!(
            missed.is_empty(),
            "spheres {missed:?} touch the paddle off its list"
        );
        contacts += touching.len();
        let (a, b) = (
            sim.wall_wrench(paddle).force,
            fresh.wall_wrench(paddle).force,
        );
        if b.length() > 1e-3 {
            loaded += 1;
            worst = worst.max((a - b).length() / b.length());
        }
    }
    let walls = sim.neighbours().wall_rebuilds - walls0;
    let full = sim.neighbours().rebuilds - full0;
    assert!(
        walls >= 5,
        "the paddle's list was rebuilt alone {walls} times ({full} full)"
    );
    assert!(
        contacts > steps,
        "{contacts} sphere–paddle contacts in {steps} steps"
    );
    assert!(
        loaded > steps / 2,
        "the paddle is loaded in {loaded} of {steps} steps"
    );
    // the two runs differ only by summation order (the fresh one re-sorts every step); a missed
    // contact would take a whole sphere's force, ~1e-2 of the paddle's load or more, off the sum
    assert!(worst < 1e-6, "paddle force differs by {worst:e} (relative)");
}

/// Ids of the spheres on wall `w`'s list: all its candidates, or only those it pushed this step.
fn on_wall(sim: &Simulation, w: u16, touching: bool) -> std::collections::BTreeSet<u32> {
    let wl = &sim.neighbours().walls;
    let id = &sim.particles().id;
    (0..wl.len())
        .filter(|&k| wl.wall[k] == w && (!touching || wl.out[k].force != DVec3::ZERO))
        .map(|k| id[wl.particle[k] as usize])
        .collect()
}

/// A plate closing on a sphere at rest, at 2 m/s, with no gravity: the sphere never moves, so only
/// the plate's list is rebuilt, every skin of its travel (the sphere's travel, zero, leaves the whole
/// skin to the plate; skin/2 under the rule of runs before checkpoint layout 8). The contact must
/// start the step the plate reaches the sphere, t* = gap / v — a reach short of the plate's travel
/// between rebuilds would find it up to a skin late.
#[test]
fn a_plate_meets_a_resting_sphere_on_time() {
    // several gaps, so that the last rebuild before the contact falls at every phase of the travel
    for gap in [7.6e-3, 7.7e-3, 7.83e-3, 7.9e-3, 8.0e-3] {
        plate_meets_sphere(gap);
    }
}

fn plate_meets_sphere(gap: f64) {
    let s = setup(
        Material::from_shear(2500.0, 1.0e7, 0.3).unwrap(),
        interaction(0.5, 0.5, 0.0, 0.0),
    );
    let (r, v) = (2e-3, 2.0);
    let plate = TriangleMesh::from_triangles(&[
        [
            DVec3::new(-0.01, -0.01, 0.0),
            DVec3::new(0.01, -0.01, 0.0),
            DVec3::new(0.01, 0.01, 0.0),
        ],
        [
            DVec3::new(-0.01, -0.01, 0.0),
            DVec3::new(0.01, 0.01, 0.0),
            DVec3::new(-0.01, 0.01, 0.0),
        ],
    ])
    .unwrap()
    .0;
    let mut sim = SimulationBuilder::new(s.mats.clone())
        .gravity(DVec3::ZERO)
        .particle(ParticleSpec::at_rest(s.particle, r, DVec3::ZERO))
        .wall(
            Wall::fixed("plate", plate, s.wall)
                .with_pose(Pose::new(DQuat::IDENTITY, DVec3::new(0.0, 0.0, -r - gap)))
                .with_motion(Motion::Prescribed(PrescribedMotion::translation(
                    DVec3::new(0.0, 0.0, v),
                ))),
        )
        .build()
        .unwrap();
    let dt = sim.dt();
    let mut touched = None;
    for k in 1..=((2.0 * gap / v) / dt) as u64 {
        sim.step().unwrap();
        if sim.wall_contact_count() > 0 {
            touched = Some(k as f64 * dt);
            break;
        }
    }
    let t = touched.expect("the plate reached the sphere");
    assert!(
        (t - gap / v).abs() <= 1.01 * dt,
        "contact at {t} s, the plate arrives at {} s (dt {dt})",
        gap / v
    );
    let nb = sim.neighbours();
    // the plate travels one gap, 7.6–8 mm, to the contact: a rebuild every 0.8 mm skin makes 9
    assert!(
        nb.wall_rebuilds >= 9,
        "{} wall-list rebuilds",
        nb.wall_rebuilds
    );
    assert_eq!(nb.rebuilds, 1, "only the build's own full rebuild");
}
