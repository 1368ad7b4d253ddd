//! Checkpoints (issue 4): running to 2T in one go and running to T, saving the state through the
//! checkpoint codec (`soilbin_log::checkpoint`), building the scene afresh, restoring and running to 2T give identical bytes —
//! with a rate factory still pouring, a rotating mesh, cohesion and contact histories in flight.

mod common;

use common::*;
use glam::{DQuat, DVec3};
use soilbin_dem::*;
use soilbin_log::checkpoint::{self, Names};

fn scene() -> Simulation {
    scene_with(ContactLaw::default())
}

fn scene_with(law: ContactLaw) -> Simulation {
    let s = setup(
        Material::from_shear(2500.0, 1.0e7, 0.3).unwrap(),
        interaction(0.5, 0.5, 0.1, 0.3),
    );
    // a paddle (two triangles) turning in the pour, a floor, and a pour by rate
    let paddle = paddle(0.01);
    let spin = PrescribedMotion::rotation(DVec3::new(0.0, 0.0, 0.005), DVec3::Z, 4.0);
    SimulationBuilder::new(s.mats.clone())
        .gravity(DVec3::new(0.0, 0.0, -9.81))
        .law(law)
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
                "pour",
                s.particle,
                Region::Box {
                    min: DVec3::new(-0.025, -0.025, 0.03),
                    max: DVec3::new(0.025, 0.025, 0.06),
                },
                RadiusDistribution::Uniform {
                    min: 1.5e-3,
                    max: 2e-3,
                },
                Amount::Count(600),
            )
            .with_schedule(Schedule::Rate {
                start: 0.0,
                per_second: 1800.0,
            })
            .with_seed(9),
        )
        .build()
        .unwrap()
}

/// The checkpoint payload of `sim` (the codec `soilbin run` writes to `/checkpoint`).
fn bytes(sim: &Simulation) -> Vec<u8> {
    checkpoint::encode(&Names::default(), &sim.state()).unwrap()
}

#[test]
fn restart_gives_identical_bytes() {
    let mut once = scene();
    let n = (0.15 / once.dt()) as u64;
    once.run(2 * n).unwrap();

    let mut first = scene();
    first.run(n).unwrap();
    let saved = bytes(&first);
    drop(first);
    let mut second = scene();
    second
        .restore(checkpoint::decode(&saved, &Names::default()).unwrap())
        .unwrap();
    second.run(n).unwrap();

    assert!(once.particles().len() > 400, "the pour is under way");
    assert!(
        once.factories().next().is_some_and(|(_, s)| !s.done),
        "still pouring at 2T"
    );
    assert!(once.contact_count() > 50, "histories in flight");
    assert_eq!(
        bytes(&once),
        bytes(&second),
        "restart must be bit-identical"
    );
}

/// EPSD keeps its rolling springs beside the pair histories (checkpoint layout 5): they are saved,
/// restored and carried across rebuilds with their orientation, so a restart with springs in
/// flight still continues to the bit.
#[test]
fn restart_with_epsd_springs_gives_identical_bytes() {
    let law = ContactLaw {
        rolling: RollingModel::Epsd { damping_ratio: 0.3 },
        ..ContactLaw::default()
    };
    let mut once = scene_with(law);
    let n = (0.15 / once.dt()) as u64;
    once.run(2 * n).unwrap();
    let mut first = scene_with(law);
    first.run(n).unwrap();
    let pl = &first.neighbours().pairs;
    assert_eq!(pl.rolling.len(), pl.len(), "one spring a pair");
    let loaded = pl.rolling.iter().filter(|m| m.length() > 0.0).count();
    assert!(loaded >= 3, "springs in flight at T: {loaded}");
    let saved = bytes(&first);
    // control: the same restart with the springs dropped ends elsewhere, so the comparison below
    // sees whether they were carried
    let mut dropped: SimState = checkpoint::decode(&saved, &Names::default()).unwrap();
    dropped.neighbours.pairs.rolling.fill(DVec3::ZERO);
    let mut without = scene_with(law);
    without.restore(dropped).unwrap();
    without.run(n).unwrap();
    drop(first);
    let mut second = scene_with(law);
    second
        .restore(checkpoint::decode(&saved, &Names::default()).unwrap())
        .unwrap();
    second.run(n).unwrap();
    assert!(once.neighbours().rebuilds > 3, "the springs cross rebuilds");
    assert_eq!(
        bytes(&once),
        bytes(&second),
        "restart must be bit-identical"
    );
    assert_ne!(bytes(&once), bytes(&without), "the springs change the run");
    // the other models hold none
    let mut standard = scene();
    standard.run(n).unwrap();
    assert!(standard.neighbours().pairs.rolling.is_empty());
}

#[test]
fn restore_refuses_another_scene() {
    let mut a = scene();
    a.run(10).unwrap();
    let state = a.state();
    let s = setup(
        Material::from_shear(2500.0, 1.0e7, 0.3).unwrap(),
        interaction(0.5, 0.5, 0.1, 0.3),
    );
    let mut other = SimulationBuilder::new(s.mats)
        .wall(Wall::fixed(
            "floor",
            Plane::new(DVec3::ZERO, DVec3::Z),
            s.wall,
        ))
        .build()
        .unwrap();
    let err = other.restore(state).unwrap_err().to_string();
    assert!(
        err.contains("geometries") && err.contains("paddle"),
        "{err}"
    );
}

/// A checkpoint whose contact lists index past the particles (a damaged file that still decodes)
/// is refused on restore, before the pair stage's unchecked loads could read it; each fault alone.
#[test]
fn restore_refuses_lists_that_do_not_fit_the_particles() {
    let mut a = scene();
    // a tenth of a second: the pour has landed on the floor
    a.run((0.1 / a.dt()) as u64).unwrap();
    let good = a.state();
    let n = good.particles.len();
    assert!(
        !good.neighbours.pairs.is_empty(),
        "the scene must hold pairs"
    );
    type Fault = fn(&mut SimState, usize);
    let faults: [(&str, Fault); 4] = [
        ("a second particle past the last", |s, n| {
            s.neighbours.pairs.second[0] = n as u32
        }),
        ("a row start past the pairs", |s, _| {
            let m = s.neighbours.pairs.second.len() as u32;
            s.neighbours.pairs.row_start[1] = m + 1
        }),
        ("a pair index past the pairs", |s, _| {
            let m = s.neighbours.pairs.second.len() as u32;
            s.neighbours.pairs.second_pairs[0] = m
        }),
        ("a history short of the pairs", |s, _| {
            s.neighbours.pairs.history.pop();
        }),
    ];
    for (what, fault) in faults {
        let mut state = good.clone();
        fault(&mut state, n);
        let err = scene().restore(state).unwrap_err().to_string();
        assert!(err.contains("do not fit together"), "{what}: {err}");
    }
    scene().restore(good).unwrap();
}
