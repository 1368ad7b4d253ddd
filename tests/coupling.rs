//! Two-way coupling (issue 6): a free rigid body on rapier, dropped onto a particle bed through the
//! DEM wall it moves. Claims: the impulse the particles give the body is its change of momentum less
//! gravity's impulse (to 1e-9 of the impulses involved), and the particles receive exactly the
//! opposite (velocity Verlet bookkeeping over the same steps); an exchange every 3 DEM steps keeps
//! the body's bookkeeping exact too.

mod common;

use common::*;
use glam::{DQuat, DVec3};
use soilbin_cosim::coupling::{Coupling, FreeBody};
use soilbin_dem::*;

/// A cube of side `a` centred on the body origin, outward triangles.
fn cube(a: f64) -> Vec<[DVec3; 3]> {
    let h = 0.5 * a;
    let mut t = Vec::new();
    for axis in 0..3 {
        for s in [-1.0, 1.0] {
            let n = DVec3::from_array(std::array::from_fn(|k| if k == axis { s } else { 0.0 }));
            let u = DVec3::from_array(std::array::from_fn(|k| {
                if k == (axis + 1) % 3 {
                    h
                } else {
                    0.0
                }
            }));
            let v = n.cross(u).normalize() * h;
            let c = n * h;
            let (p0, p1, p2, p3) = (c - u - v, c + u - v, c + u + v, c - u + v);
            t.push([p0, p1, p2]);
            t.push([p0, p2, p3]);
        }
    }
    t
}

struct Bed {
    sim: Simulation,
    body_wall: WallId,
    walls: u16,
}

fn bed() -> Bed {
    let s = setup(
        Material::from_shear(2500.0, 1.0e7, 0.3).unwrap(),
        interaction(0.5, 0.5, 0.05, 0.0),
    );
    let w = 0.03;
    let mut b = SimulationBuilder::new(s.mats.clone())
        .gravity(DVec3::new(0.0, 0.0, -9.81))
        .wall(Wall::fixed(
            "floor",
            Plane::new(DVec3::ZERO, DVec3::Z),
            s.wall,
        ));
    for (p, n) in [
        (DVec3::new(-w / 2.0, 0.0, 0.0), DVec3::X),
        (DVec3::new(w / 2.0, 0.0, 0.0), DVec3::NEG_X),
        (DVec3::new(0.0, -w / 2.0, 0.0), DVec3::Y),
        (DVec3::new(0.0, w / 2.0, 0.0), DVec3::NEG_Y),
    ] {
        b = b.wall(Wall::fixed("side", Plane::new(p, n), s.wall));
    }
    let (mesh, _) = TriangleMesh::from_triangles(&cube(0.016)).unwrap();
    let body = Wall {
        motion: Motion::Driven,
        ..Wall::fixed("body", mesh, s.wall)
            .with_pose(Pose::new(DQuat::IDENTITY, DVec3::new(0.0, 0.0, 0.5)))
    };
    b = b.wall(body);
    let fill = Factory::new(
        "bed",
        s.particle,
        Region::Box {
            min: DVec3::new(-w / 2.0, -w / 2.0, 0.0),
            max: DVec3::new(w / 2.0, w / 2.0, 0.03),
        },
        RadiusDistribution::Uniform {
            min: 1.6e-3,
            max: 2.0e-3,
        },
        Amount::Count(220),
    )
    .with_seed(11);
    let mut sim = b.factory(fill).build().unwrap();
    let dt = sim.dt();
    sim.run((0.12 / dt) as u64).unwrap();
    Bed {
        sim,
        body_wall: WallId(5),
        walls: 6,
    }
}

fn particle_momentum(sim: &Simulation) -> DVec3 {
    let p = sim.particles();
    (0..p.len()).map(|i| p.velocity[i] / p.inv_mass[i]).sum()
}

fn total_mass(sim: &Simulation) -> f64 {
    let p = sim.particles();
    (0..p.len()).map(|i| 1.0 / p.inv_mass[i]).sum()
}

#[test]
fn dropped_body_momentum_bookkeeping() {
    let g = DVec3::new(0.0, 0.0, -9.81);
    for every in [1u32, 3] {
        let mut bed = bed();
        let sim = &mut bed.sim;
        let top = sim
            .particles()
            .position
            .iter()
            .zip(&sim.particles().radius)
            .map(|(x, r)| x.z + r)
            .fold(0.0, f64::max);
        let a = 0.016;
        let mass = 7850.0 * a * a * a;
        let inertia = DVec3::splat(mass * a * a / 6.0);
        let body = FreeBody::new(
            Pose::new(
                DQuat::from_rotation_x(0.2) * DQuat::from_rotation_y(0.1),
                DVec3::new(0.001, -0.002, top + 0.5 * a + 0.003),
            ),
            mass,
            DVec3::ZERO,
            inertia,
            DVec3::new(0.05, 0.0, -0.4),
            DVec3::new(0.0, 3.0, 0.0),
            g,
        )
        .unwrap();
        let p0_body = body.momentum();
        let mut c = Coupling::new(body, bed.body_wall, every).unwrap();
        let dt = sim.dt();
        let steps = (0.04 / dt) as usize;
        let fixed = |sim: &Simulation| -> DVec3 {
            (0..bed.walls)
                .map(|k| sim.wall_wrench(WallId(k)).force)
                .sum()
        };
        let m_p = total_mass(sim);
        let p0_particles = particle_momentum(sim);
        // particle-side force at the current state: −(all wall forces) + gravity
        let f_particles = |sim: &Simulation| -fixed(sim) + m_p * g;
        let mut f_prev = f_particles(sim);
        let (mut on_body, mut on_particles, mut peak) = (DVec3::ZERO, DVec3::ZERO, 0.0f64);
        for _ in 0..steps {
            on_body += sim.wall_wrench(bed.body_wall).force * dt;
            c.before_step(sim).unwrap();
            sim.step().unwrap();
            let f = f_particles(sim);
            on_particles += 0.5 * (f_prev + f) * dt;
            f_prev = f;
            peak = peak.max(sim.wall_wrench(bed.body_wall).force.length());
        }
        let time = c.every() as f64 * dt * (steps as f64 / c.every() as f64).ceil();
        let gravity = mass * g * time;
        let d_body = c.body.momentum() - p0_body;
        let scale = c.impulse().0.length().max(gravity.length());
        assert!(
            peak > 5.0 * mass * 9.81,
            "the body must hit the bed: peak {peak} N"
        );
        // the body: Δp = (impulse handed over) + gravity's, exactly
        let r1 = (d_body - c.impulse().0 - gravity).length() / scale;
        println!(
            "every {every}: body Δp {d_body:?}, particles' impulse {:?}, gravity {gravity:?}; residual {r1:.2e}",
            c.impulse().0
        );
        assert!(r1 < 1e-9, "body bookkeeping {r1:e}");
        if every == 1 {
            // what the test itself summed from the DEM wrenches is what the body received
            let r2 = (on_body - c.impulse().0).length() / scale;
            assert!(r2 < 1e-9, "handed impulse {r2:e}");
            // the particles: Δp = −(impulse on all walls, body included) + gravity, velocity Verlet
            let d_particles = particle_momentum(sim) - p0_particles;
            let r3 = (d_particles - on_particles).length() / on_particles.length().max(scale);
            println!("particles Δp {d_particles:?} vs {on_particles:?}: {r3:.2e}");
            assert!(r3 < 1e-9, "particle bookkeeping {r3:e}");
        }
    }
}
