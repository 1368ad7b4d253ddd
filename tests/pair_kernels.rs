//! The batched pair law (four contacts at a time, AVX2 where the CPU has it, else plain arrays)
//! against the scalar law, pair by pair: a pour of two materials (JKR and Hertz pairs, with and
//! without rolling friction) into a bin, under each contact-law option the batch covers, must end
//! in the same bits whichever kernel ran it, and a run may switch kernels midway.

mod common;
use common::*;
use glam::DVec3;
use soilbin_dem::*;

/// A falling, spinning lattice of two materials: "soil" (cohesive with itself) and "grit" (Hertz
/// against everything), so every batch mixes JKR and Hertz lanes, new and warm JKR roots, sliding
/// and sticking springs and pairs with and without rolling friction.
fn pour(law: ContactLaw) -> Simulation {
    let mut mats = MaterialSet::new();
    let soil = mats
        .add("soil", Material::from_shear(2650.0, 1.0e7, 0.3).unwrap())
        .unwrap();
    let grit = mats
        .add("grit", Material::from_shear(2500.0, 3.0e7, 0.25).unwrap())
        .unwrap();
    let wall = mats.add("wall", Material::rigid(0.25)).unwrap();
    for (a, b, inter) in [
        (soil, soil, interaction(0.5, 0.5, 0.1, 1.43)),
        (soil, grit, interaction(0.4, 0.6, 0.05, 0.0)),
        (grit, grit, interaction(0.3, 0.3, 0.0, 0.0)),
        (soil, wall, interaction(0.5, 0.5, 0.1, 0.0)),
        (grit, wall, interaction(0.5, 0.4, 0.0, 0.0)),
        (wall, wall, Interaction::elastic()),
    ] {
        mats.set_interaction(a, b, inter).unwrap();
    }
    let ps = lattice(
        soil,
        [10, 10, 12],
        5.4e-3,
        DVec3::splat(3e-3),
        (2.2e-3, 2.8e-3),
        11,
    );
    let mut sim = SimulationBuilder::new(mats)
        .law(law)
        .gravity(DVec3::new(0.0, 0.0, -9.81))
        .time_step(TimeStep::Fixed(2.5e-5))
        .wall(Wall::fixed(
            "bin",
            BoxInner::bin(DVec3::ZERO, DVec3::new(0.06, 0.06, 0.3)),
            wall,
        ))
        .particles(ps.into_iter().enumerate().map(|(k, mut p)| {
            if k % 3 == 1 {
                p.material = grit;
            }
            p.velocity = DVec3::new(0.01 * (k % 5) as f64, 0.0, -0.6 - 0.002 * (k % 7) as f64);
            p.angular_velocity = DVec3::new((k % 3) as f64, 0.0, (k % 5) as f64 - 2.0);
            p
        }))
        .build()
        .unwrap();
    sim.set_pair_kernel(PairKernel::Scalar);
    sim
}

/// Every particle's position, velocity and spin, as bits, by id.
fn bits(sim: &Simulation) -> Vec<[u64; 9]> {
    (0..sim.particles().len() as u32)
        .map(|id| {
            let (x, v, w) = state(sim, id);
            [x.x, x.y, x.z, v.x, v.y, v.z, w.x, w.y, w.z].map(f64::to_bits)
        })
        .collect()
}

fn laws() -> Vec<(&'static str, ContactLaw)> {
    let lammps = lammps_options();
    let displacement = ContactLaw {
        jkr_lifecycle: JkrLifecycle::Displacement,
        ..ContactLaw::default()
    };
    let epsd = ContactLaw {
        rolling: RollingModel::Epsd { damping_ratio: 0.3 },
        ..ContactLaw::default()
    };
    let relative_spin = ContactLaw {
        rolling: RollingModel::RelativeSpin,
        ..ContactLaw::default()
    };
    vec![
        ("default (EDEM)", ContactLaw::default()),
        ("relative-spin rolling", relative_spin),
        ("LAMMPS options", lammps),
        ("displacement lifecycle", displacement),
        ("EPSD (pair by pair)", epsd),
    ]
}

#[test]
fn batched_and_scalar_laws_give_the_same_bits() {
    for (name, law) in laws() {
        let mut scalar = pour(law);
        scalar.run(1200).unwrap();
        let want = bits(&scalar);
        let contacts = scalar.contact_count();
        assert!(
            contacts > 1000,
            "{name}: the pour must form contacts ({contacts})"
        );
        eprintln!(
            "{name}: {contacts} contacts, {} rebuilds",
            scalar.neighbours().rebuilds
        );
        assert!(
            scalar.neighbours().rebuilds > 3,
            "{name}: and cross rebuilds"
        );
        for kernel in [PairKernel::Auto, PairKernel::Portable] {
            let mut sim = pour(law);
            sim.set_pair_kernel(kernel);
            sim.run(1200).unwrap();
            assert_eq!(sim.contact_count(), contacts, "{name}, {kernel:?}");
            assert!(
                bits(&sim) == want,
                "{name}: {kernel:?} differs from the scalar law"
            );
            let (a, b) = (&sim.neighbours().pairs, &scalar.neighbours().pairs);
            assert!(
                a.history == b.history && a.out == b.out && a.row_total == b.row_total,
                "{name}: {kernel:?} histories or pair outputs differ"
            );
        }
    }
}

#[test]
fn a_run_may_change_kernels_midway() {
    let law = ContactLaw::default();
    let mut scalar = pour(law);
    scalar.run(500).unwrap();
    let mut mixed = pour(law);
    for (steps, kernel) in [
        (150, PairKernel::Auto),
        (150, PairKernel::Scalar),
        (200, PairKernel::Portable),
    ] {
        mixed.set_pair_kernel(kernel);
        mixed.run(steps).unwrap();
    }
    assert!(bits(&mixed) == bits(&scalar));
}
