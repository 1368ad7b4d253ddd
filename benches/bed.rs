//! The peers' reference soil bed (docs/performance.md, "The reference bed"), built for soilbin: material values, walls,
//! time step and skin exactly as the LAMMPS / LIGGGHTS runs use them. Shared by the bench and the
//! small-bed example; reads the peers' lattice data file (id type diameter density x y z).
#![allow(dead_code)]

use glam::DVec3;
use soilbin_dem::*;
use std::path::Path;

/// Bed footprints: (name, Lx, Ly, timed steps).
pub const BEDS: [(&str, f64, f64, u64); 2] = [("5k", 0.12, 0.05, 6000), ("45k", 0.5, 0.1, 2000)];
/// Time step of the peers (s): 0.20 T_R of R_min.
pub const DT: f64 = 2.5e-5;
/// Verlet skin of the peers (m).
pub const SKIN: f64 = 1.0e-3;
/// Surface energy of the cohesive benchmark (J/m², EDEM convention).
pub const GAMMA: f64 = 1.43;

/// The soil and its interactions (walls are made of the same material, no cohesion at walls).
pub fn materials(gamma: f64) -> (MaterialSet, MaterialId, MaterialId) {
    let mut m = MaterialSet::new();
    let soil = m
        .add("soil", Material::new(2650.0, 2.6e7, 0.3).expect("valid"))
        .expect("add");
    let wall = m
        .add("wall", Material::new(2650.0, 2.6e7, 0.3).expect("valid"))
        .expect("add");
    let pp = Interaction {
        restitution: 0.5,
        static_friction: 0.5,
        rolling_friction: 0.1,
        surface_energy: gamma,
    };
    m.set_interaction(soil, soil, pp).expect("pp");
    m.set_interaction(
        soil,
        wall,
        Interaction {
            surface_energy: 0.0,
            ..pp
        },
    )
    .expect("pw");
    m.set_interaction(
        wall,
        wall,
        Interaction {
            surface_energy: 0.0,
            ..pp
        },
    )
    .expect("ww");
    (m, soil, wall)
}

/// Reads a LAMMPS data file written by `benches/peers/make_bed.py`.
pub fn read_lattice(path: &Path, soil: MaterialId) -> Result<Vec<ParticleSpec>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut out = Vec::new();
    let mut in_atoms = false;
    for (n, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.starts_with("Atoms") {
            in_atoms = true;
            continue;
        }
        if !in_atoms || t.is_empty() {
            continue;
        }
        let f: Vec<f64> = t
            .split_whitespace()
            .map(|x| x.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| format!("{}:{}: {e}", path.display(), n + 1))?;
        if f.len() < 7 {
            return Err(format!(
                "{}:{}: expected id type diameter density x y z",
                path.display(),
                n + 1
            ));
        }
        out.push(ParticleSpec::at_rest(
            soil,
            0.5 * f[2],
            DVec3::new(f[4], f[5], f[6]),
        ));
    }
    Ok(out)
}

/// The same lattice as make_bed.py (5.8 mm spacing, ±0.15 mm jitter, R ∈ [2.25, 2.75] mm, 31 layers),
/// drawn with soilbin's own generator (not Python's: positions differ, statistics do not).
pub fn own_lattice(lx: f64, ly: f64, soil: MaterialId, seed: u64) -> Vec<ParticleSpec> {
    let (s, jit) = (5.8e-3, 0.15e-3);
    let nx = ((lx - s) / s) as usize + 1;
    let ny = ((ly - s) / s) as usize + 1;
    let (x0, y0, z0) = (
        0.5 * (lx - (nx - 1) as f64 * s),
        0.5 * (ly - (ny - 1) as f64 * s),
        0.5 * s,
    );
    let mut state = seed;
    let mut u = |lo: f64, hi: f64| {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    };
    let mut out = Vec::new();
    for k in 0..31 {
        for j in 0..ny {
            for i in 0..nx {
                let r = u(2.25e-3, 2.75e-3);
                let x = DVec3::new(
                    x0 + i as f64 * s + u(-jit, jit),
                    y0 + j as f64 * s + u(-jit, jit),
                    z0 + k as f64 * s + u(-jit, jit),
                );
                out.push(ParticleSpec::at_rest(soil, r, x));
            }
        }
    }
    out
}

/// What holds the bed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BedWalls {
    /// Floor and four side planes (the peers' `wall/gran` planes).
    Planes,
    /// The analytic inner faces of an open box of this height (m).
    Box(f64),
    /// The same bin as a triangle mesh of square cells of about this edge (m), and this height (m).
    Mesh { cell: f64, height: f64 },
}

/// A bin's floor and four sides as one triangle mesh, each face cut into square-ish cells.
pub fn bin_mesh(lx: f64, ly: f64, h: f64, cell: f64) -> TriangleMesh {
    let mut t = Vec::new();
    let mut face = |o: DVec3, u: DVec3, v: DVec3| {
        let nu = (u.length() / cell).ceil().max(1.0) as usize;
        let nv = (v.length() / cell).ceil().max(1.0) as usize;
        let p = |i: usize, j: usize| o + u * (i as f64 / nu as f64) + v * (j as f64 / nv as f64);
        for i in 0..nu {
            for j in 0..nv {
                t.push([p(i, j), p(i + 1, j), p(i + 1, j + 1)]);
                t.push([p(i, j), p(i + 1, j + 1), p(i, j + 1)]);
            }
        }
    };
    let (x, y, z) = (DVec3::X * lx, DVec3::Y * ly, DVec3::Z * h);
    face(DVec3::ZERO, x, y);
    face(DVec3::ZERO, x, z);
    face(y, x, z);
    face(DVec3::ZERO, y, z);
    face(x, y, z);
    TriangleMesh::from_triangles(&t).expect("bin mesh").0
}

/// The bed: floor and four side planes (the peers' `wall/gran` planes), gravity −9.81 z.
pub fn build(
    particles: Vec<ParticleSpec>,
    lx: f64,
    ly: f64,
    gamma: f64,
    rolling: RollingModel,
) -> DemResult<Simulation> {
    build_with(particles, lx, ly, gamma, rolling, BedWalls::Planes)
}

/// The bed held by `walls`.
pub fn build_with(
    particles: Vec<ParticleSpec>,
    lx: f64,
    ly: f64,
    gamma: f64,
    rolling: RollingModel,
    walls: BedWalls,
) -> DemResult<Simulation> {
    let (mats, _, wall) = materials(gamma);
    let planes = [
        ("floor", DVec3::ZERO, DVec3::Z),
        ("x0", DVec3::ZERO, DVec3::X),
        ("x1", DVec3::new(lx, 0.0, 0.0), -DVec3::X),
        ("y0", DVec3::ZERO, DVec3::Y),
        ("y1", DVec3::new(0.0, ly, 0.0), -DVec3::Y),
    ];
    let mut b = SimulationBuilder::new(mats)
        .law(ContactLaw {
            rolling,
            ..Default::default()
        })
        .gravity(DVec3::new(0.0, 0.0, -9.81))
        .time_step(TimeStep::Fixed(DT))
        .skin(SKIN)
        .particles(particles);
    match walls {
        BedWalls::Planes => {
            for (name, p, n) in planes {
                b = b.wall(Wall::fixed(name, Plane::new(p, n), wall));
            }
        }
        BedWalls::Box(h) => {
            b = b.wall(Wall::fixed(
                "bin",
                BoxInner::bin(DVec3::ZERO, DVec3::new(lx, ly, h)),
                wall,
            ));
        }
        BedWalls::Mesh { cell, height } => {
            b = b.wall(Wall::fixed(
                "bin mesh",
                bin_mesh(lx, ly, height, cell),
                wall,
            ));
        }
    }
    b.build()
}

/// Bed surface height (m): mean top of the particles above the 95th height percentile, and solid
/// fraction below 90 % of that height.
pub fn bed_stats(sim: &Simulation, lx: f64, ly: f64) -> (f64, f64) {
    let p = sim.particles();
    let mut tops: Vec<f64> = (0..p.len())
        .map(|i| p.position[i].z + p.radius[i])
        .collect();
    tops.sort_by(|a, b| a.total_cmp(b));
    let k = (0.95 * tops.len() as f64) as usize;
    let surface = tops[k..].iter().sum::<f64>() / (tops.len() - k).max(1) as f64;
    let h = 0.9 * surface;
    let vol: f64 = (0..p.len())
        .filter(|&i| p.position[i].z < h)
        .map(|i| 4.0 / 3.0 * std::f64::consts::PI * p.radius[i].powi(3))
        .sum();
    (surface, vol / (lx * ly * h))
}

/// The value after `--name` on the command line, if any.
pub fn arg(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|k| args.get(k + 1).cloned())
}

/// The machine's CPU time counters from /proc/stat, in ticks: (all, stolen by the hypervisor).
/// `None` where /proc/stat cannot be read.
pub fn cpu_ticks() -> Option<(u64, u64)> {
    let text = std::fs::read_to_string("/proc/stat").ok()?;
    let line = text.lines().find(|l| l.starts_with("cpu "))?;
    let v: Vec<u64> = line
        .split_whitespace()
        .skip(1)
        .filter_map(|x| x.parse().ok())
        .collect();
    // user nice system idle iowait irq softirq steal (guest times are inside user)
    let all = v.iter().take(8).sum();
    Some((all, *v.get(7)?))
}

/// Percentage of the machine's CPU time stolen by the hypervisor between two [`cpu_ticks`] readings.
pub fn steal_percent(before: Option<(u64, u64)>, after: Option<(u64, u64)>) -> f64 {
    match (before, after) {
        (Some((a0, s0)), Some((a1, s1))) if a1 > a0 => 100.0 * (s1 - s0) as f64 / (a1 - a0) as f64,
        _ => f64::NAN,
    }
}

/// CPU time this process has used so far (s, user + system, from /proc/self/stat; NaN where it
/// cannot be read). Unlike wall time it leaves out what the hypervisor stole.
pub fn process_cpu_seconds() -> f64 {
    let Ok(text) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // fields after the parenthesised command name: state is field 3, utime 14, stime 15
    let Some(rest) = text.rsplit_once(')').map(|(_, r)| r) else {
        return f64::NAN;
    };
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |k: usize| f.get(k).and_then(|x| x.parse::<f64>().ok());
    match (ticks(11), ticks(12)) {
        (Some(u), Some(s)) => (u + s) / 100.0, // USER_HZ is 100 on Linux
        _ => f64::NAN,
    }
}

/// What [`timed_run`] measured.
pub struct Timed {
    /// Wall-clock seconds.
    pub wall: f64,
    /// This process's CPU seconds.
    pub cpu: f64,
    /// Percentage of the machine's CPU time stolen meanwhile.
    pub steal: f64,
    /// Neighbour rebuilds during the run.
    pub rebuilds: u64,
}

/// Runs `steps` steps of `sim` with its stage timers reset first, timing wall clock, CPU and steal.
pub fn timed_run(sim: &mut Simulation, steps: u64) -> Timed {
    sim.reset_stage_times();
    let r0 = sim.neighbours().rebuilds;
    let c0 = cpu_ticks();
    let cpu0 = process_cpu_seconds();
    let t = std::time::Instant::now();
    sim.run(steps).expect("timed run");
    let wall = t.elapsed().as_secs_f64();
    Timed {
        wall,
        cpu: process_cpu_seconds() - cpu0,
        steal: steal_percent(c0, cpu_ticks()),
        rebuilds: sim.neighbours().rebuilds - r0,
    }
}

/// Restores a settled bed cached by an earlier run at `FILE.NAME.v8` (the engine's state as
/// checkpoint layout 8 holds it), `FILE.NAME.v7` (layout 7), `FILE.NAME.v5` (layouts 5 and 6) or
/// `FILE.NAME` (the older one), written by builds before it — so that two builds are timed on the
/// very same state. The older caches continue under the rebuild rule and (before layout 7) with the
/// grid's axes in the world order the builds that wrote them ran with; a new settle runs with
/// today's. Without a cache, runs `steps` and writes `FILE.NAME.v8` (with `file`). Returns whether
/// the state came from a cache.
pub fn settle_cached(sim: &mut Simulation, file: Option<&str>, name: &str, steps: u64) -> bool {
    let read = |ext: &str| file.and_then(|f| std::fs::read(format!("{f}.{name}{ext}")).ok());
    if let Some(bytes) = read(".v8") {
        let state: SimState = bincode::deserialize(&bytes).expect("settled bed cache");
        sim.restore(state).expect("restore settled bed");
    } else if let Some(bytes) = read(".v7") {
        let state: SimStateV7 = bincode::deserialize(&bytes).expect("settled bed cache");
        sim.restore(state.into()).expect("restore settled bed");
    } else if let Some(bytes) = read(".v5") {
        let state: SimStateV6 = bincode::deserialize(&bytes).expect("settled bed cache");
        sim.restore(state.into()).expect("restore settled bed");
    } else if let Some(bytes) = read("") {
        let state: LegacySimState = bincode::deserialize(&bytes).expect("settled bed cache");
        sim.restore(state.into()).expect("restore settled bed");
    } else {
        sim.run(steps).expect("settle");
        if let Some(f) = file {
            let bytes = bincode::serialize(&sim.state()).expect("encode");
            std::fs::write(format!("{f}.{name}.v8"), bytes).expect("write settled bed cache");
        }
        return false;
    }
    true
}
