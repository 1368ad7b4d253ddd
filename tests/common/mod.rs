//! Helpers shared by the physics tests: small scenes built inline.
#![allow(dead_code)]

use glam::DVec3;
use soilbin_dem::*;
use std::process::Command;

/// State of one particle by stable id: (position, velocity, angular velocity).
pub fn state(sim: &Simulation, id: u32) -> (DVec3, DVec3, DVec3) {
    let p = sim.particles();
    let i = sim.index_of(id).expect("particle id");
    (p.position[i], p.velocity[i], p.angular_velocity[i])
}

/// Total force on particle `id` at the last evaluation.
pub fn force(sim: &Simulation, id: u32) -> DVec3 {
    let i = sim.index_of(id).unwrap();
    sim.particles().force[i]
}

/// One material (and its self interaction) plus, optionally, a rigid wall material.
pub struct Setup {
    pub mats: MaterialSet,
    pub particle: MaterialId,
    pub wall: MaterialId,
}

pub fn setup(material: Material, inter: Interaction) -> Setup {
    let mut mats = MaterialSet::new();
    let particle = mats.add("particle", material).unwrap();
    let wall = mats.add("rigid wall", Material::rigid(0.25)).unwrap();
    mats.set_interaction(particle, particle, inter).unwrap();
    mats.set_interaction(particle, wall, inter).unwrap();
    mats.set_interaction(wall, wall, Interaction::elastic())
        .unwrap();
    Setup {
        mats,
        particle,
        wall,
    }
}

pub fn interaction(e: f64, mu: f64, mu_r: f64, gamma: f64) -> Interaction {
    Interaction {
        restitution: e,
        static_friction: mu,
        rolling_friction: mu_r,
        surface_energy: gamma,
    }
}

/// Result of one impact, recorded step by step.
#[derive(Debug, Default, Clone)]
pub struct Impact {
    pub max_overlap: f64,
    pub max_force: f64,
    pub duration: f64,
    /// (overlap, |normal force|) samples while in contact.
    pub curve: Vec<(f64, f64)>,
}

/// Runs until a contact of particle 0 has begun and ended (its force went non-zero, then zero),
/// recording overlap with `overlap(sim)`; `max_steps` bounds the run.
pub fn run_impact(
    sim: &mut Simulation,
    overlap: impl Fn(&Simulation) -> f64,
    max_steps: u64,
) -> Impact {
    let mut imp = Impact::default();
    let mut started = false;
    let mut t_start = 0.0;
    for _ in 0..max_steps {
        sim.step().unwrap();
        let f = force(sim, 0).length();
        if f > 0.0 {
            if !started {
                started = true;
                t_start = sim.time() - sim.dt();
            }
            let d = overlap(sim);
            imp.max_overlap = imp.max_overlap.max(d);
            imp.max_force = imp.max_force.max(f);
            imp.curve.push((d, f));
        } else if started {
            imp.duration = sim.time() - sim.dt() - t_start;
            return imp;
        }
    }
    panic!("contact did not end within {max_steps} steps (started: {started})");
}

pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// A deterministic generator for test scenes (SplitMix64).
pub struct Rng(pub u64);
impl Rng {
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

/// A jittered simple-cubic lattice of `nx × ny × nz` particles of radius R ∈ [r_lo, r_hi].
pub fn lattice(
    mat: MaterialId,
    n: [usize; 3],
    spacing: f64,
    origin: DVec3,
    r: (f64, f64),
    seed: u64,
) -> Vec<ParticleSpec> {
    let mut rng = Rng(seed);
    let mut out = Vec::new();
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let radius = rng.uniform(r.0, r.1);
                let jitter = DVec3::new(
                    rng.uniform(-1.0, 1.0),
                    rng.uniform(-1.0, 1.0),
                    rng.uniform(-1.0, 1.0),
                ) * 0.03
                    * spacing;
                let x = origin + DVec3::new(i as f64, j as f64, k as f64) * spacing + jitter;
                out.push(ParticleSpec::at_rest(mat, radius, x));
            }
        }
    }
    out
}

/// A peer code's executable `exe` (`lmp`, `liggghts`) when it runs here; `None` (with the reason printed) when it is missing and not required.
pub fn peer_code(exe: &'static str, require: &str, package: &str) -> Option<&'static str> {
    // `liggghts -h` prints its help and exits 1: a run is one that prints it
    let runs = Command::new(exe).arg("-h").output().is_ok_and(|o| {
        String::from_utf8_lossy(&o.stdout)
            .to_lowercase()
            .contains("command line options")
    });
    if runs {
        return Some(exe);
    }
    if std::env::var(require).is_ok_and(|v| v == "1") {
        panic!("{require}=1 but `{exe}` does not run (apt-get install -y {package})");
    }
    eprintln!("skipped: `{exe}` is not installed; apt-get install -y {package} to run this test");
    None
}

/// A vertical paddle of two triangles in the x–z plane: 40 mm wide (x from −20 to 20 mm), `height`
/// tall from z = 0.
pub fn paddle(height: f64) -> TriangleMesh {
    TriangleMesh::from_triangles(&[
        [
            DVec3::new(-0.02, 0.0, 0.0),
            DVec3::new(0.02, 0.0, 0.0),
            DVec3::new(0.02, 0.0, height),
        ],
        [
            DVec3::new(-0.02, 0.0, 0.0),
            DVec3::new(0.02, 0.0, height),
            DVec3::new(-0.02, 0.0, height),
        ],
    ])
    .unwrap()
    .0
}

/// A JSON topic of a log through `soilbin replay --topic … --csv` (the binary `bin`): the CSV's
/// header and its rows as numbers.
pub fn topic_csv(
    bin: &str,
    log: &std::path::Path,
    topic: &str,
    csv: &std::path::Path,
) -> (Vec<String>, Vec<Vec<f64>>) {
    let out = Command::new(bin)
        .args(["replay", log.to_str().unwrap(), "--topic", topic, "--csv"])
        .arg(csv)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

/// The numbers of the Markdown row of `soilbin compare`'s report holding `quantity` and `| source |`.
pub fn report_row(report: &str, quantity: &str, source: &str) -> Vec<f64> {
    let line = report
        .lines()
        .find(|l| l.contains(quantity) && l.contains(&format!("| {source} |")))
        .unwrap_or_else(|| panic!("{quantity} {source} in {report}"));
    line.split('|')
        .filter_map(|c| c.trim().parse().ok())
        .collect()
}

/// LAMMPS's contact-law options as soilbin offers them: its JKR lifecycle, the pull-off-shifted
/// Coulomb cap, the damped slip spring rescaled on unloading, Standard rolling without the limiter.
pub fn lammps_options() -> ContactLaw {
    ContactLaw {
        jkr_lifecycle: JkrLifecycle::Lammps,
        friction_cap: FrictionCap::PullOffShifted,
        tangential: TangentialModel {
            slip_spring: SlipSpring::WithDamping,
            rescale_on_unloading: true,
        },
        rolling: RollingModel::StandardNoLimiter,
        ..ContactLaw::default()
    }
}
