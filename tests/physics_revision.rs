//! `soilbin_dem::PHYSICS_REVISION` names the physics. A calibrated material file records the
//! revision it was calibrated under, and a scene that includes it is warned only when this build's
//! revision differs (docs/calibration.md, "Which builds a calibration holds for"). So the number
//! must change whenever the physics does, and this test makes it: it drives the contact law and the
//! integrator through paths whose results cannot depend on the order of a sum — one contact under
//! every law option, and two spheres on a floor — and compares a hash of every output's bits with
//! the hash recorded for the current revision. Changes that only reorder sums (neighbour order,
//! threads, the batched kernel) keep it; a change to any law's arithmetic breaks it, and then the
//! revision is bumped and the new hash recorded below, never the old one edited.
//!
//! The hashes are of IEEE results from the law's own operations and the platform's `sqrt`, `powf`
//! and `cbrt`; they are recorded on x86-64 Linux (glibc), the only platform where the test runs.

mod common;
use common::*;
use glam::DVec3;
use soilbin_dem::contact::{evaluate, ContactInput};
use soilbin_dem::*;

/// (revision, the contact law's hash, the two-sphere motion's hash), one row per revision.
const FINGERPRINTS: &[(u32, u64, u64)] = &[
    // 2026-12-24: the laws as they were at 1d9cdda and 5eb2477 (the shipped calibrations' makers)
    (1, 0x577b_c7d1_9d92_ddaf, 0x1adb_5ec1_da54_8c9d),
];

/// FNV-1a over the bits of each value, in order.
struct Hash(u64);

impl Hash {
    fn new() -> Self {
        Hash(0xcbf2_9ce4_8422_2325)
    }
    fn f(&mut self, x: f64) {
        for b in x.to_bits().to_le_bytes() {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
    fn v(&mut self, x: DVec3) {
        self.f(x.x);
        self.f(x.y);
        self.f(x.z);
    }
}

fn laws() -> Vec<ContactLaw> {
    let lammps = lammps_options();
    vec![
        ContactLaw::default(),
        lammps,
        ContactLaw {
            jkr_lifecycle: JkrLifecycle::Displacement,
            tensile_clamp: true,
            ..ContactLaw::default()
        },
        ContactLaw {
            rolling: RollingModel::Epsd { damping_ratio: 0.3 },
            ..ContactLaw::default()
        },
        ContactLaw {
            rolling: RollingModel::RelativeSpin,
            ..ContactLaw::default()
        },
    ]
}

/// One contact driven through approach, loading, sliding, spinning, unloading and separation (a
/// JKR neck for the cohesive pairs), its normal turning, for a JKR, a Hertz and a wall pair under
/// every law: each step's output and history.
fn law_hash(restitution: f64) -> u64 {
    let soil = Material::from_shear(2650.0, 1.0e7, 0.3).unwrap();
    let grit = Material::from_shear(2500.0, 3.0e7, 0.25).unwrap();
    let wall = Material::rigid(0.25);
    let pairs = [
        PairParams::mix(&soil, &soil, &interaction(restitution, 0.55, 0.1, 1.43)),
        PairParams::mix(&soil, &grit, &interaction(0.4, 0.6, 0.05, 0.0)),
        PairParams::mix(&soil, &wall, &interaction(0.5, 0.5, 0.3, 0.0)),
    ];
    let mut hash = Hash::new();
    for law in laws() {
        for p in &pairs {
            let mut h = ContactHistory::default();
            for k in 0..400 {
                let s = k as f64 / 300.0;
                let turn = 0.3 * s;
                let c = ContactInput {
                    normal: DVec3::new(turn.sin(), 0.0, turn.cos()),
                    overlap: 6.0e-5 * (std::f64::consts::PI * s).sin() - 4.0e-6,
                    r_eff: 1.25e-3,
                    m_eff: 7.0e-5,
                    lever_i: 2.5e-3,
                    lever_j: if k % 2 == 0 { 2.5e-3 } else { 0.0 },
                    v_rel: DVec3::new(0.05 * (7.0 * s).cos(), 0.02, -0.01 * (3.0 * s).cos()),
                    omega_rel: DVec3::new(3.0 * s, -2.0, 5.0 * (2.0 * s).sin()),
                    inv_inertia_sum: 2.0 / 1.7e-10,
                    dt: 2.0e-5,
                    history_dt: 2.0e-5,
                };
                match evaluate(&law, p, &c, &mut h) {
                    Some(o) => {
                        for x in [o.force, o.torque_i, o.torque_j] {
                            hash.v(x);
                        }
                        for x in [o.rolling_limit_i, o.rolling_limit_j, o.normal_force] {
                            hash.f(x);
                        }
                    }
                    None => hash.f(-1.0),
                }
                hash.v(h.spring);
                hash.v(h.rolling);
                hash.f(h.radius);
                hash.f(h.jkr_root);
            }
        }
    }
    hash.0
}

/// Two cohesive spheres, thrown at each other obliquely and spinning, meeting and rolling on a
/// floor under gravity, under the default law and EPSD: every step's state.
fn motion_hash() -> u64 {
    let mut hash = Hash::new();
    for law in [laws()[0], laws()[3]] {
        let s = setup(
            Material::from_shear(2650.0, 1.0e7, 0.3).unwrap(),
            interaction(0.5, 0.55, 0.1, 1.43),
        );
        let (soil, wall) = (s.particle, s.wall);
        let mut a = ParticleSpec::at_rest(soil, 2.5e-3, DVec3::new(0.0, 0.0, 3.0e-3));
        a.velocity = DVec3::new(0.2, 0.01, -0.1);
        a.angular_velocity = DVec3::new(5.0, -3.0, 20.0);
        let mut b = ParticleSpec::at_rest(soil, 2.0e-3, DVec3::new(8.0e-3, 1.0e-3, 2.5e-3));
        b.velocity = DVec3::new(-0.15, 0.0, 0.0);
        let mut sim = SimulationBuilder::new(s.mats)
            .law(law)
            .gravity(DVec3::new(0.0, 0.0, -9.81))
            .time_step(TimeStep::Fixed(2.0e-5))
            .wall(Wall::fixed(
                "floor",
                Plane::new(DVec3::ZERO, DVec3::Z),
                wall,
            ))
            .particles([a, b])
            .build()
            .unwrap();
        for _ in 0..3000 {
            sim.run(1).unwrap();
            for id in 0..2 {
                let (x, v, w) = state(&sim, id);
                hash.v(x);
                hash.v(v);
                hash.v(w);
            }
        }
    }
    hash.0
}

#[test]
fn the_physics_revision_names_the_physics() {
    if !(cfg!(target_arch = "x86_64") && cfg!(target_os = "linux")) {
        eprintln!("skipped: the fingerprints are recorded on x86-64 Linux");
        return;
    }
    let (law, motion) = (law_hash(0.5), motion_hash());
    let revision = soilbin_dem::PHYSICS_REVISION;
    let row = FINGERPRINTS.iter().find(|r| r.0 == revision);
    assert!(
        row == Some(&(revision, law, motion)),
        "the physics is not that of revision {revision} ({row:?}): this build's law hash is \
         {law:#018x} and its motion hash {motion:#018x}. If the change is meant, bump \
         soilbin_dem::PHYSICS_REVISION to {} and add the row ({}, {law:#018x}, {motion:#018x})",
        revision + 1,
        revision + 1
    );
    // and the hash sees the law's last bit: restitution 0.5 + 1e-12 hashes differently
    assert_ne!(law_hash(0.5 + 1.0e-12), law);
}
