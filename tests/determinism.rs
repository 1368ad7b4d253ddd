//! Same state, same bits after N steps with 1, 2 and 4 rayon threads: a cohesive pour of 3,000+
//! particles with rolling friction into a bin (contacts forming, neighbour rebuilds, reorders).

mod common;
use common::*;
use glam::DVec3;
use soilbin_dem::*;

fn pour(threads: usize) -> (Vec<[u64; 9]>, u64, usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let s = setup(
            Material::from_shear(2650.0, 1.0e7, 0.3).unwrap(),
            interaction(0.5, 0.5, 0.1, 1.43),
        );
        let ps = lattice(
            s.particle,
            [15, 15, 14],
            5.6e-3,
            DVec3::new(3e-3, 3e-3, 3e-3),
            (2.25e-3, 2.75e-3),
            42,
        );
        let n = ps.len();
        let mut sim = SimulationBuilder::new(s.mats.clone())
            .gravity(DVec3::new(0.0, 0.0, -9.81))
            .time_step(TimeStep::Fixed(2.5e-5))
            .wall(Wall::fixed(
                "bin",
                BoxInner::bin(DVec3::ZERO, DVec3::new(0.09, 0.09, 0.3)),
                s.wall,
            ))
            .particles(ps.into_iter().enumerate().map(|(k, mut p)| {
                p.velocity = DVec3::new(0.0, 0.0, -0.5 - 0.001 * (k % 7) as f64);
                p.angular_velocity = DVec3::new(0.0, 0.0, (k % 5) as f64);
                p
            }))
            .build()
            .unwrap();
        sim.run(600).unwrap();
        let mut out = Vec::with_capacity(n);
        for id in 0..n as u32 {
            let (x, v, w) = state(&sim, id);
            out.push([x.x, x.y, x.z, v.x, v.y, v.z, w.x, w.y, w.z].map(f64::to_bits));
        }
        (out, sim.neighbours().rebuilds, sim.contact_count())
    })
}

#[test]
fn bit_identical_across_thread_counts() {
    let (one, rebuilds, contacts) = pour(1);
    assert!(rebuilds > 3, "the pour must cross rebuilds ({rebuilds})");
    assert!(contacts > 1000, "the pour must form contacts ({contacts})");
    for t in [2, 4] {
        let (other, _, _) = pour(t);
        assert!(one == other, "{t} threads differ from 1 thread");
    }
}
