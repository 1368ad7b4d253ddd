//! Geometry (issue 3): triangle meshes against analytic surfaces, moving walls, the rotating drum.
//!
//! Each test states the physical claim it checks in its doc comment.

mod common;

use common::*;
use glam::{DQuat, DVec3};
use soilbin_dem::*;

/// A parallelogram from `o` spanned by `u` and `v`, cut into `nu × nv` cells of two triangles each.
fn grid(o: DVec3, u: DVec3, v: DVec3, nu: usize, nv: usize) -> Vec<[DVec3; 3]> {
    let mut t = Vec::new();
    let p = |i: usize, j: usize| o + u * (i as f64 / nu as f64) + v * (j as f64 / nv as f64);
    for i in 0..nu {
        for j in 0..nv {
            t.push([p(i, j), p(i + 1, j), p(i + 1, j + 1)]);
            t.push([p(i, j), p(i + 1, j + 1), p(i, j + 1)]);
        }
    }
    t
}

fn mesh(t: &[[DVec3; 3]]) -> TriangleMesh {
    TriangleMesh::from_triangles(t).unwrap().0
}

fn soil(e: f64, mu: f64, mu_r: f64) -> Setup {
    setup(
        Material::from_shear(2500.0, 1.0e7, 0.3).unwrap(),
        interaction(e, mu, mu_r, 0.0),
    )
}

/// Largest |a − b| / max(|b|, floor) over paired force samples. The floor (the sphere's weight) keeps
/// grazing touches, where a round-off of 1e-18 m in position is 1e-9 of a 1e-9 m overlap, from
/// counting as a relative difference of the force law.
fn worst_relative(a: &[DVec3], b: &[DVec3], floor: f64) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (*x - *y).length() / y.length().max(floor))
        .fold(0.0, f64::max)
}

fn weight(sim: &Simulation) -> f64 {
    9.81 / sim.particles().inv_mass[0]
}

/// Runs `steps` steps recording the contact force on wall 0 and the triangles that carried force.
fn record(sim: &mut Simulation, steps: usize) -> (Vec<DVec3>, std::collections::BTreeSet<usize>) {
    let mut f = Vec::with_capacity(steps);
    let mut touched = std::collections::BTreeSet::new();
    for _ in 0..steps {
        sim.step().unwrap();
        f.push(sim.wall_wrench(WallId(0)).force);
        if let Some(per) = sim.wall_feature_forces(WallId(0)) {
            touched.extend(
                per.iter()
                    .enumerate()
                    .filter(|(_, x)| **x != DVec3::ZERO)
                    .map(|(k, _)| k),
            );
        }
    }
    (f, touched)
}

/// A sphere sliding down a tilted plane made of 200 triangles feels the force history of the analytic
/// plane to 1e-9 relative, while it crosses many triangle boundaries (its tangential spring is carried).
#[test]
fn tilted_triangle_plane_matches_analytic_plane() {
    let s = soil(0.5, 0.3, 0.02);
    let tilt = DQuat::from_rotation_x(25f64.to_radians());
    let n = tilt * DVec3::Z;
    let r = 3e-3;
    let start_body = DVec3::new(-0.03, 0.03, r * 0.999);
    let v_body = DVec3::new(0.3, 0.0, -0.05);
    let sphere = ParticleSpec {
        material: s.particle,
        radius: r,
        position: tilt * start_body,
        velocity: tilt * v_body,
        angular_velocity: DVec3::ZERO,
    };
    let base = || {
        SimulationBuilder::new(s.mats.clone())
            .gravity(DVec3::new(0.0, 0.0, -9.81))
            .particle(sphere)
    };
    let tri = mesh(&grid(
        DVec3::new(-0.05, -0.05, 0.0),
        DVec3::new(0.1, 0.0, 0.0),
        DVec3::new(0.0, 0.1, 0.0),
        10,
        10,
    ));
    let mut on_mesh = base()
        .wall(
            Wall::fixed("mesh", tri, s.wall)
                .with_pose(Pose::new(tilt, DVec3::ZERO))
                .with_feature_totals(),
        )
        .build()
        .unwrap();
    let mut on_plane = base()
        .wall(Wall::fixed("plane", Plane::new(DVec3::ZERO, n), s.wall))
        .build()
        .unwrap();
    let steps = (0.15 / on_mesh.dt()) as usize;
    let (fm, touched) = record(&mut on_mesh, steps);
    let (fp, _) = record(&mut on_plane, steps);
    assert!(
        fp.iter().filter(|f| f.length() > 0.0).count() > steps / 2,
        "it stays in contact"
    );
    let worst = worst_relative(&fm, &fp, weight(&on_plane));
    assert!(worst <= 1e-9, "worst relative force difference {worst:e}");
    assert!(
        touched.len() >= 8,
        "crossed only {} triangles",
        touched.len()
    );
}

/// Rolling (ω = v/R) and sliding spheres on a flat mesh of 64 triangles: the same forces as on the
/// analytic plane to 1e-9, so the tangential history is continuous across every coplanar edge.
#[test]
fn flat_mesh_keeps_history_across_coplanar_edges() {
    let s = soil(0.5, 0.4, 0.05);
    let r = 2.5e-3;
    for (v, w) in [
        (DVec3::new(0.4, 0.13, 0.0), DVec3::new(-0.13, 0.4, 0.0) / r), // rolling without slip
        (DVec3::new(0.6, -0.2, 0.0), DVec3::ZERO),                     // sliding, then rolling
    ] {
        let sphere = ParticleSpec {
            material: s.particle,
            radius: r,
            position: DVec3::new(-0.035, 0.0, r * 0.9995),
            velocity: v,
            angular_velocity: w,
        };
        let base = || {
            SimulationBuilder::new(s.mats.clone())
                .gravity(DVec3::new(0.0, 0.0, -9.81))
                .particle(sphere)
        };
        let tri = mesh(&grid(
            DVec3::new(-0.04, -0.02, 0.0),
            DVec3::new(0.08, 0.0, 0.0),
            DVec3::new(0.0, 0.04, 0.0),
            8,
            4,
        ));
        let mut on_mesh = base()
            .wall(Wall::fixed("mesh", tri, s.wall).with_feature_totals())
            .build()
            .unwrap();
        let mut on_plane = base()
            .wall(Wall::fixed(
                "plane",
                Plane::new(DVec3::ZERO, DVec3::Z),
                s.wall,
            ))
            .build()
            .unwrap();
        let steps = (0.12 / on_mesh.dt()) as usize;
        let (fm, touched) = record(&mut on_mesh, steps);
        let (fp, _) = record(&mut on_plane, steps);
        let worst = worst_relative(&fm, &fp, weight(&on_plane));
        assert!(worst <= 1e-9, "worst relative force difference {worst:e}");
        assert!(
            touched.len() >= 6,
            "crossed only {} triangles",
            touched.len()
        );
        let tangential = fp.iter().map(|f| f.truncate().length()).fold(0.0, f64::max);
        assert!(
            tangential > 0.0,
            "the test must exercise a tangential force"
        );
    }
}

/// The analytic convex 90° ledge: the solid is x ≤ 0, z ≤ 0; its surface is the top (z = 0, x ≤ 0),
/// the side (x = 0, z ≤ 0) and the ridge line between them.
#[derive(Debug, Clone, Copy)]
struct Ledge;

impl WallShape for Ledge {
    fn candidates(&self, c: DVec3, reach: f64, out: &mut Vec<u32>) {
        if self.closest(0, c).is_some_and(|sp| sp.distance < reach) {
            out.push(0);
        }
    }
    fn closest(&self, _f: u32, c: DVec3) -> Option<SurfacePoint> {
        let q = DVec3::new(c.x.min(0.0), c.y, c.z.min(0.0));
        let q = if c.x <= 0.0 && c.z <= 0.0 {
            return None; // inside the solid: not exercised here
        } else if c.x <= 0.0 {
            DVec3::new(c.x, c.y, 0.0)
        } else if c.z <= 0.0 {
            DVec3::new(0.0, c.y, c.z)
        } else {
            q
        };
        SurfacePoint::towards(c, q, Location::Face)
    }
    fn bounding_radius(&self) -> f64 {
        f64::INFINITY
    }
    fn clone_box(&self) -> Box<dyn WallShape> {
        Box::new(*self)
    }
}

/// A sphere sliding over the 90° convex ridge of a mesh (48 triangles, the ridge cut into 4 edges)
/// feels the analytic ledge's force at every step: no spike at the ridge or at any edge (frictionless,
/// so the comparison does not depend on where the tangential spring restarts).
#[test]
fn convex_ridge_has_no_force_spike() {
    let s = soil(0.6, 0.0, 0.0);
    let r = 2e-3;
    let mut t = grid(
        DVec3::new(-0.03, -0.01, 0.0),
        DVec3::new(0.03, 0.0, 0.0),
        DVec3::new(0.0, 0.02, 0.0),
        6,
        4,
    );
    t.extend(grid(
        DVec3::new(0.0, -0.01, 0.0),
        DVec3::new(0.0, 0.0, -0.03),
        DVec3::new(0.0, 0.02, 0.0),
        6,
        4,
    ));
    assert_eq!(t.len(), 96);
    let sphere = ParticleSpec {
        material: s.particle,
        radius: r,
        position: DVec3::new(-0.01, 0.0013, r * 0.999),
        velocity: DVec3::new(0.15, 0.0, 0.0),
        angular_velocity: DVec3::ZERO,
    };
    let base = || {
        SimulationBuilder::new(s.mats.clone())
            .gravity(DVec3::new(0.0, 0.0, -9.81))
            .particle(sphere)
    };
    let mut on_mesh = base()
        .wall(Wall::fixed("ledge mesh", mesh(&t), s.wall).with_feature_totals())
        .build()
        .unwrap();
    let mut on_ledge = base()
        .wall(Wall::fixed("ledge", Ledge, s.wall))
        .build()
        .unwrap();
    let steps = (0.12 / on_mesh.dt()) as usize;
    let mut over_ridge = 0;
    let (mut fm, mut fl) = (Vec::new(), Vec::new());
    for _ in 0..steps {
        on_mesh.step().unwrap();
        on_ledge.step().unwrap();
        fm.push(on_mesh.wall_wrench(WallId(0)).force);
        fl.push(on_ledge.wall_wrench(WallId(0)).force);
        let x = on_ledge.particles().position[0];
        if x.x > 0.0 && x.z > 0.0 && on_ledge.wall_wrench(WallId(0)).force != DVec3::ZERO {
            over_ridge += 1;
        }
        assert!(
            on_mesh.wall_contact_count() <= 1,
            "one contact at a time on a convex ridge"
        );
    }
    assert!(
        over_ridge > 10,
        "the sphere must pivot on the ridge ({over_ridge} steps)"
    );
    let worst = worst_relative(&fm, &fl, weight(&on_ledge));
    assert!(worst <= 1e-3, "worst relative difference {worst:e}");
    let x_end = on_mesh.particles().position[0];
    assert!(
        x_end.x > r && x_end.z < 0.0,
        "it went over the edge: {x_end}"
    );
}

/// A sphere pressed into a concave 90° mesh corner (placed at a grid vertex, so six triangles are
/// candidates) feels the floor and the wall once each: two contacts, the analytic box corner's force.
#[test]
fn mesh_corner_feels_both_walls_once() {
    let s = soil(0.5, 0.3, 0.0);
    let r = 2e-3;
    let delta = 1e-5;
    let mut t = grid(
        DVec3::new(0.0, -0.01, 0.0),
        DVec3::new(0.01, 0.0, 0.0),
        DVec3::new(0.0, 0.02, 0.0),
        2,
        4,
    );
    t.extend(grid(
        DVec3::new(0.0, -0.01, 0.0),
        DVec3::new(0.0, 0.02, 0.0),
        DVec3::new(0.0, 0.0, 0.01),
        4,
        2,
    ));
    let at = DVec3::new(r - delta, 0.0, r - delta); // y = 0 is a grid line: a vertex row
    let sphere = ParticleSpec::at_rest(s.particle, r, at);
    let on_mesh = SimulationBuilder::new(s.mats.clone())
        .particle(sphere)
        .wall(Wall::fixed("corner", mesh(&t), s.wall))
        .build()
        .unwrap();
    let in_box = SimulationBuilder::new(s.mats.clone())
        .particle(sphere)
        .wall(Wall::fixed(
            "box",
            BoxInner::bin(DVec3::new(0.0, -0.01, 0.0), DVec3::new(0.01, 0.01, 0.01)),
            s.wall,
        ))
        .build()
        .unwrap();
    assert!(
        on_mesh.neighbours().walls.len() >= 6,
        "several triangles are candidates"
    );
    assert_eq!(on_mesh.wall_contact_count(), 2);
    assert_eq!(in_box.wall_contact_count(), 2);
    let (fm, fb) = (on_mesh.particles().force[0], in_box.particles().force[0]);
    assert!((fm - fb).length() <= 1e-12 * fb.length(), "{fm} vs {fb}");
    // the two forces are equal and along +x and +z
    assert!((fm.x - fm.z).abs() <= 1e-12 * fm.x && fm.x > 0.0 && fm.y.abs() < 1e-15 * fm.x);
}

/// Restitution off a translating mesh, measured in the mesh frame, equals the input, and the impact
/// is the same as the fixed mesh hit at the relative velocity (Galilean invariance, normal and
/// tangential).
#[test]
fn translating_mesh_restitution_in_mesh_frame() {
    let e = 0.6;
    let s = soil(e, 0.3, 0.0);
    let r = 2e-3;
    let u = DVec3::new(0.2, -0.1, 0.5); // mesh velocity
    let v_rel = DVec3::new(0.3, 0.1, -0.8); // sphere velocity relative to the mesh
    let floor = mesh(&grid(
        DVec3::new(-0.02, -0.02, 0.0),
        DVec3::new(0.04, 0.0, 0.0),
        DVec3::new(0.0, 0.04, 0.0),
        4,
        4,
    ));
    let run = |moving: bool| {
        let wall = Wall::fixed("floor", floor.clone(), s.wall);
        let (wall, v) = if moving {
            (
                wall.with_motion(Motion::Prescribed(PrescribedMotion::translation(u))),
                v_rel + u,
            )
        } else {
            (wall, v_rel)
        };
        let mut sim = SimulationBuilder::new(s.mats.clone())
            .time_step(TimeStep::Rayleigh { fraction: 0.02 }) // ~100 steps per contact
            .wall(wall)
            .particle(ParticleSpec {
                material: s.particle,
                radius: r,
                position: DVec3::new(0.0, 0.0, r * 1.0001),
                velocity: v,
                angular_velocity: DVec3::ZERO,
            })
            .build()
            .unwrap();
        let mut touched = false;
        for _ in 0..200_000 {
            sim.step().unwrap();
            let f = sim.wall_wrench(WallId(0)).force;
            if f != DVec3::ZERO {
                touched = true;
            } else if touched {
                break;
            }
        }
        let w = &sim.walls()[0];
        let p = sim.particles();
        (
            p.velocity[0] - w.velocity,
            p.angular_velocity[0],
            p.position[0] - w.pose.translation,
        )
    };
    let (v_moving, w_moving, x_moving) = run(true);
    let (v_fixed, w_fixed, x_fixed) = run(false);
    let e_out = v_moving.z / -v_rel.z;
    assert!((e_out - e).abs() < 1e-3, "e = {e_out}");
    assert!(
        (v_moving - v_fixed).length() < 1e-9 * v_rel.length(),
        "{v_moving} vs {v_fixed}"
    );
    assert!((w_moving - w_fixed).length() < 1e-9 * (w_fixed.length() + 1.0));
    assert!(
        (x_moving - x_fixed).length() < 1e-9,
        "{x_moving} vs {x_fixed}"
    );
    assert!(
        v_moving.truncate().length() < v_rel.truncate().length(),
        "friction acted"
    );
}

/// A rotating drum (prescribed rotation, caps turning with it) at steady state: the torque of the
/// particles on the drum about its axis balances the gravity torque of the charge, M g × (offset of its
/// centre of mass), within 2 % over the averaging window.
#[test]
fn rotating_drum_torque_balances_the_charge() {
    let s = soil(0.5, 0.5, 0.05);
    let (radius, length) = (0.03, 0.012);
    let omega = 3.0; // rad/s about +y
    let axis_point = DVec3::new(0.0, 0.0, 0.0);
    let to_y = DQuat::from_rotation_x(-std::f64::consts::FRAC_PI_2); // body z → world y
    let spin = Motion::Prescribed(PrescribedMotion::rotation(axis_point, DVec3::Y, omega));
    let drum = Wall::fixed("drum", Cylinder::new(radius, 0.0, length).unwrap(), s.wall)
        .with_pose(Pose::new(to_y, axis_point))
        .with_motion(spin);
    let cap0 = Wall::fixed("cap0", Plane::new(axis_point, DVec3::Y), s.wall).with_motion(spin);
    let cap1 = Wall::fixed(
        "cap1",
        Plane::new(axis_point + DVec3::Y * length, -DVec3::Y),
        s.wall,
    )
    .with_motion(spin);
    let fill = Factory::new(
        "charge",
        s.particle,
        Region::Box {
            min: DVec3::new(-0.02, 0.0, -0.02),
            max: DVec3::new(0.02, length, 0.02),
        },
        RadiusDistribution::Uniform {
            min: 1.4e-3,
            max: 1.6e-3,
        },
        Amount::Count(160),
    )
    .with_seed(3);
    // the pairwise (relative-spin) rolling model: its torques act and react, so the charge's angular
    // momentum changes only through the walls and gravity (EDEM Standard torques each particle on its
    // own and would leave a residual)
    let law = ContactLaw {
        rolling: RollingModel::RelativeSpin,
        ..ContactLaw::default()
    };
    let mut sim = SimulationBuilder::new(s.mats.clone())
        .law(law)
        .gravity(DVec3::new(0.0, 0.0, -9.81))
        .wall(drum)
        .wall(cap0)
        .wall(cap1)
        .factory(fill)
        .build()
        .unwrap();
    assert_eq!(sim.particles().len(), 160);
    let dt = sim.dt();
    sim.run((0.6 / dt) as u64).unwrap(); // settle and reach the steady rolling regime
    let window = (0.4 / dt) as u64;
    let ang = |sim: &Simulation| {
        let p = sim.particles();
        (0..p.len())
            .map(|i| {
                let m = 1.0 / p.inv_mass[i];
                ((p.position[i] - axis_point).cross(m * p.velocity[i])
                    + p.angular_velocity[i] / p.inv_inertia[i])
                    .y
            })
            .sum::<f64>()
    };
    let l0 = ang(&sim);
    let (mut drive, mut gravity) = (0.0, 0.0);
    for _ in 0..window {
        sim.step().unwrap();
        for k in 0..3 {
            drive += sim.wall_wrench(WallId(k)).about(axis_point).torque.y;
        }
        let p = sim.particles();
        let g = DVec3::new(0.0, 0.0, -9.81);
        gravity += (0..p.len())
            .map(|i| ((p.position[i] - axis_point).cross(g / p.inv_mass[i])).y)
            .sum::<f64>();
    }
    let (drive, gravity) = (drive / window as f64, gravity / window as f64);
    let dl_dt = (ang(&sim) - l0) / (window as f64 * dt);
    // on the charge: −(torque on the walls) + gravity torque = dL/dt ≈ 0
    assert!(
        gravity.abs() > 0.0 && drive * gravity > 0.0,
        "{drive} vs {gravity}"
    );
    let mismatch = (drive - gravity).abs() / gravity.abs();
    assert!(
        mismatch < 0.02,
        "drum torque {drive:e} vs charge {gravity:e}: {mismatch:.4}"
    );
    // and the bookkeeping is exact once the small change of the charge's angular momentum is counted
    let residual = (gravity - drive - dl_dt).abs() / gravity.abs();
    assert!(
        residual < 1e-3,
        "angular momentum balance residual {residual:e}"
    );
    // the charge is carried up the rising side (+ω about y lifts the +x... side): a real offset
    let p = sim.particles();
    let com_x = p.position.iter().map(|x| x.x).sum::<f64>() / p.len() as f64;
    assert!(com_x.abs() > 0.1 * radius, "centre of mass offset {com_x}");
}

/// A factory fills a box to the requested count with no overlap with each other or the walls; the
/// same seed gives the same positions, another seed others; an over-full request fails and says how
/// many fitted.
#[test]
fn factory_fills_a_box_deterministically() {
    let s = soil(0.5, 0.5, 0.0);
    let bin = BoxInner::bin(DVec3::ZERO, DVec3::new(0.04, 0.04, 0.08));
    let make = |seed: u64, count: u64| {
        let f = Factory::new(
            "fill",
            s.particle,
            Region::Box {
                min: DVec3::ZERO,
                max: DVec3::new(0.04, 0.04, 0.04),
            },
            RadiusDistribution::TruncatedNormal {
                mean: 1.5e-3,
                std_dev: 0.2e-3,
                min: 1.1e-3,
                max: 1.9e-3,
            },
            Amount::Count(count),
        )
        .with_seed(seed);
        SimulationBuilder::new(s.mats.clone())
            .wall(Wall::fixed("bin", bin, s.wall))
            .factory(f)
            .build()
    };
    let a = make(11, 800).unwrap();
    let b = make(11, 800).unwrap();
    let c = make(12, 800).unwrap();
    let (pa, pb, pc) = (a.particles(), b.particles(), c.particles());
    assert_eq!(pa.len(), 800);
    let sorted = |p: &Particles| {
        let mut v: Vec<(u32, DVec3, f64)> = (0..p.len())
            .map(|i| (p.id[i], p.position[i], p.radius[i]))
            .collect();
        v.sort_by_key(|e| e.0);
        v
    };
    assert_eq!(sorted(pa), sorted(pb), "same seed, same particles");
    assert_ne!(sorted(pa), sorted(pc), "another seed, other positions");
    for i in 0..pa.len() {
        let (x, r) = (pa.position[i], pa.radius[i]);
        assert!(x.cmpge(DVec3::splat(r)).all() && x.cmple(DVec3::splat(0.04 - r)).all());
        for j in 0..i {
            let d = (pa.position[j] - x).length();
            assert!(d >= r + pa.radius[j], "overlap between {i} and {j}");
        }
    }
    assert_eq!(a.contact_count(), 0);
    assert_eq!(a.wall_contact_count(), 0);
    // 20000 spheres of about 3 mm are 4.7 times the 40 mm cube's volume: refused before any is
    // placed (issue 17)
    match make(11, 20_000) {
        Err(DemError::Overfull {
            solid_volume,
            region_volume,
            ..
        }) => assert!(solid_volume > 4.0 * region_volume, "{solid_volume}"),
        other => panic!("expected an overfull region, got {other:?}"),
    }
    // 2500 are 58 % of it, under any random packing's bound, but over what random sequential
    // insertion places (about 38 %): the factory tries, and says how many fitted
    match make(11, 2_500) {
        Err(DemError::Insertion { fitted, .. }) => {
            assert!(fitted > 800 && fitted < 2_500, "fitted {fitted}");
            let msg = make(11, 2_500).err().unwrap().to_string();
            assert!(msg.contains(&format!("only {fitted} particles")), "{msg}");
        }
        other => panic!("expected an insertion error, got {other:?}"),
    }
}

/// More random tries per sphere change no fill that fitted with fewer (each sphere keeps the first
/// free centre of the same stream) and let a fill that ran out of tries place more: how a scene near
/// random insertion's limit is given room without moving any documented trial's particles.
#[test]
fn more_insertion_tries_keep_every_fill_that_fitted() {
    let s = soil(0.5, 0.5, 0.0);
    let bin = BoxInner::bin(DVec3::ZERO, DVec3::new(0.04, 0.04, 0.08));
    let make = |count: u64, attempts: u32| {
        let mut f = Factory::new(
            "fill",
            s.particle,
            Region::Box {
                min: DVec3::ZERO,
                max: DVec3::new(0.04, 0.04, 0.04),
            },
            RadiusDistribution::Uniform {
                min: 1.2e-3,
                max: 1.8e-3,
            },
            Amount::Count(count),
        )
        .with_seed(5);
        f.attempts = attempts;
        SimulationBuilder::new(s.mats.clone())
            .wall(Wall::fixed("bin", bin, s.wall))
            .factory(f)
            .build()
    };
    let key = |p: &Particles| {
        let mut v: Vec<(u32, [u64; 4])> = (0..p.len())
            .map(|i| {
                let x = p.position[i];
                let b = [x.x, x.y, x.z, p.radius[i]].map(f64::to_bits);
                (p.id[i], b)
            })
            .collect();
        v.sort_by_key(|e| e.0);
        v
    };
    let few = make(1_000, 2_000).expect("1000 spheres fit with 2000 tries");
    let many = make(1_000, 200_000).expect("and with more");
    assert_eq!(key(few.particles()), key(many.particles()), "bit for bit");
    let fitted = |attempts: u32| match make(2_000, attempts) {
        Err(DemError::Insertion { fitted, .. }) => fitted,
        other => panic!("2000 spheres (46 %) are over random insertion's limit: {other:?}"),
    };
    let (f200, f20k) = (fitted(200), fitted(20_000));
    assert!(f20k > f200, "20000 tries fitted {f20k}, 200 tries {f200}");
}

/// A rate factory inserts by mass over time from its start, and a driven wall cannot be given a state
/// while it has a prescribed motion.
#[test]
fn rate_factory_and_driven_wall_seam() {
    let s = soil(0.5, 0.5, 0.0);
    let f = Factory::new(
        "pour",
        s.particle,
        Region::Cylinder {
            base: DVec3::new(0.0, 0.0, 0.05),
            axis: DVec3::Z,
            radius: 0.015,
            height: 0.02,
        },
        RadiusDistribution::MassFractions(vec![(1.5e-3, 0.6), (2e-3, 0.4)]),
        Amount::Mass(2e-3),
    )
    .with_schedule(Schedule::Rate {
        start: 0.01,
        per_second: 0.02,
    })
    .with_velocity(DVec3::new(0.0, 0.0, -0.5))
    .with_seed(5);
    let mut sim = SimulationBuilder::new(s.mats.clone())
        .gravity(DVec3::new(0.0, 0.0, -9.81))
        .wall(Wall::fixed(
            "floor",
            Plane::new(DVec3::ZERO, DVec3::Z),
            s.wall,
        ))
        .wall(
            Wall::fixed("plate", Disc::new(0.01, 0.0).unwrap(), s.wall)
                .with_pose(Pose::from_translation(DVec3::new(0.0, 0.0, 0.02)))
                .with_motion(Motion::Driven),
        )
        .factory(f)
        .build()
        .unwrap();
    assert_eq!(sim.particles().len(), 0, "nothing before the start time");
    sim.run((0.06 / sim.dt()) as u64).unwrap();
    let (_, st) = sim.factories().next().unwrap();
    // due by t = 0.06 s: 0.02 kg/s × 0.05 s = 1e-3 kg, within one particle's mass
    let m_big = 4.0 / 3.0 * std::f64::consts::PI * 2e-3f64.powi(3) * 2500.0;
    assert!((st.mass - 1e-3).abs() <= m_big, "mass {}", st.mass);
    assert!(!st.done);
    let mass_now: f64 = sim.particles().inv_mass.iter().map(|m| 1.0 / m).sum();
    assert!((mass_now - st.mass).abs() < 1e-12);
    // the driven plate takes a state; a prescribed wall refuses one
    sim.set_wall_state(
        WallId(1),
        Pose::from_translation(DVec3::new(0.0, 0.0, 0.021)),
        DVec3::new(0.0, 0.0, 0.1),
        DVec3::ZERO,
    )
    .unwrap();
    sim.step().unwrap();
    let mut spun = SimulationBuilder::new(s.mats.clone())
        .wall(
            Wall::fixed("plate", Disc::new(0.01, 0.0).unwrap(), s.wall).with_motion(
                Motion::Prescribed(PrescribedMotion::rotation(DVec3::ZERO, DVec3::Z, 1.0)),
            ),
        )
        .build()
        .unwrap();
    let err = spun
        .set_wall_state(WallId(0), Pose::IDENTITY, DVec3::ZERO, DVec3::ZERO)
        .unwrap_err();
    assert!(err.to_string().contains("prescribed motion"), "{err}");
}

/// With the EDEM Standard rolling model the wall receives the reaction of the rolling torque: for a
/// sphere spun down on a floor, the change of its angular momentum about a floor point equals minus the
/// time integral of the torque on the floor about that point, plus that of gravity.
#[test]
fn standard_rolling_torque_reacts_on_the_wall() {
    let s = soil(0.5, 0.5, 0.1);
    let r = 2e-3;
    let mut sim = SimulationBuilder::new(s.mats.clone())
        .gravity(DVec3::new(0.0, 0.0, -9.81))
        .wall(Wall::fixed(
            "floor",
            Plane::new(DVec3::ZERO, DVec3::Z),
            s.wall,
        ))
        .particle(ParticleSpec {
            material: s.particle,
            radius: r,
            position: DVec3::new(0.0, 0.0, r * 0.9999),
            velocity: DVec3::new(0.05, 0.0, 0.0),
            angular_velocity: DVec3::new(3.0, 0.0, 40.0),
        })
        .build()
        .unwrap();
    let c = DVec3::ZERO;
    let l = |sim: &Simulation| {
        let p = sim.particles();
        let m = 1.0 / p.inv_mass[0];
        (p.position[0] - c).cross(m * p.velocity[0]) + p.angular_velocity[0] / p.inv_inertia[0]
    };
    let l0 = l(&sim);
    let dt = sim.dt();
    let mut impulse = DVec3::ZERO;
    // trapezoid over the step ends: forces are evaluated at the step ends in velocity Verlet
    let moment = |sim: &Simulation| {
        let p = sim.particles();
        let g = DVec3::new(0.0, 0.0, -9.81) / p.inv_mass[0];
        -sim.wall_wrench(WallId(0)).about(c).torque + (p.position[0] - c).cross(g)
    };
    let mut before = moment(&sim);
    let steps = (0.05 / dt) as usize;
    for _ in 0..steps {
        sim.step().unwrap();
        let after = moment(&sim);
        impulse += 0.5 * dt * (before + after);
        before = after;
    }
    let dl = l(&sim) - l0;
    assert!(
        dl.length() > 0.5 * l0.length(),
        "the spin must change: {dl} of {l0}"
    );
    assert!(
        (dl - impulse).length() < 1e-6 * l0.length(),
        "ΔL {dl} vs angular impulse {impulse}"
    );
}
