//! Issue 18's scale target: the settled 45k reference bed copied side by side into a bed of a
//! million spheres and more, timed beside the bed it was copied from (docs/performance.md, "Scale").
//!
//! `cargo bench --bench scale_bed -- [--data DIR] [--settled FILE] [--tiles 1x1,4x6,4x12]
//! [--steps 45k:2000,other:200] [--warm N] [--threads N] [--rolling Standard|RelativeSpin]`
//!
//! The 45k bed (0.5 × 0.1 m) is settled as `reference_bed` settles it (the same `--settled` cache),
//! then each tiling NX×NY is built from its positions and velocities alone — every copy, the 1×1
//! included, starts without contact histories, so the beds differ in size only — inside one floor
//! and four outer side planes (4×6 is a 2.0 × 0.6 m bin of 1.08 million spheres). Each is run
//! `--warm` steps (200: the dropped tangential springs settle) and then timed over `--steps` with
//! JKR γ = 1.43 J/m². Prints particle-steps/s, the cost per particle-step against the first tiling,
//! CPU seconds, the steal, bytes per particle (`Simulation::bytes_per_particle`) and the process's
//! peak resident memory.

#[path = "bed.rs"]
mod bed;

use bed::arg;
use soilbin_dem::*;
use std::time::Instant;

/// Peak resident set of this process (bytes), from /proc/self/status `VmHWM`.
fn peak_rss() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// `NXxNY` → (NX, NY).
fn tiling(s: &str) -> (usize, usize) {
    let (a, b) = s.split_once('x').expect("a tiling is NXxNY, e.g. 4x6");
    (
        a.parse().expect("NX a whole number"),
        b.parse().expect("NY a whole number"),
    )
}

fn main() {
    let (_, lx, ly, _) = bed::BEDS[1];
    let threads: usize = arg("--threads").and_then(|s| s.parse().ok()).unwrap_or(1);
    let warm: u64 = arg("--warm").and_then(|s| s.parse().ok()).unwrap_or(200);
    let tiles: Vec<(usize, usize)> = arg("--tiles")
        .unwrap_or_else(|| "1x1,4x6,4x12".into())
        .split(',')
        .map(tiling)
        .collect();
    // timed steps: the 1×1 bed and the others
    let steps_arg = arg("--steps").unwrap_or_else(|| "45k:2000,other:200".into());
    let steps_for = |n_tiles: usize| -> u64 {
        let key = if n_tiles == 1 { "45k" } else { "other" };
        steps_arg
            .split(',')
            .filter_map(|kv| kv.split_once(':'))
            .find(|(k, _)| *k == key)
            .and_then(|(_, v)| v.parse().ok())
            .unwrap_or(if n_tiles == 1 { 2000 } else { 200 })
    };
    let rolling = match arg("--rolling").as_deref() {
        Some("RelativeSpin") => RollingModel::RelativeSpin,
        _ => RollingModel::Standard,
    };
    let (_, soil, _) = bed::materials(0.0);
    let lattice = match arg("--data") {
        Some(dir) => bed::read_lattice(&std::path::Path::new(&dir).join("bed45k.data"), soil)
            .unwrap_or_else(|e| panic!("{e}")),
        None => bed::own_lattice(lx, ly, soil, 12345),
    };
    let mut settled = bed::build(lattice, lx, ly, 0.0, RollingModel::RelativeSpin).expect("bed");
    let t = Instant::now();
    if !bed::settle_cached(&mut settled, arg("--settled").as_deref(), "45k", 20_000) {
        println!("settled the 45k bed in {:.1} s", t.elapsed().as_secs_f64());
    }
    let p = settled.particles();
    let one: Vec<ParticleSpec> = (0..p.len())
        .map(|i| ParticleSpec {
            material: MaterialId(p.material[i]),
            radius: p.radius[i],
            position: p.position[i],
            velocity: p.velocity[i],
            angular_velocity: p.angular_velocity[i],
        })
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    println!(
        "| tiling | bin (m) | spheres | warm | steps | wall s | cpu s | particle-steps/s | cost per particle-step vs first | contacts/particle | bytes/particle | peak RSS (MB) | rebuilds | steal % | solid fraction |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut first_cost = None;
    for (nx, ny) in tiles {
        let mut specs = Vec::with_capacity(one.len() * nx * ny);
        for a in 0..nx {
            for b in 0..ny {
                let shift = glam::DVec3::new(a as f64 * lx, b as f64 * ly, 0.0);
                specs.extend(one.iter().map(|s| ParticleSpec {
                    position: s.position + shift,
                    ..*s
                }));
            }
        }
        let n = specs.len();
        let (bx, by) = (nx as f64 * lx, ny as f64 * ly);
        let steps = steps_for(nx * ny);
        let row = pool.install(|| {
            let mut sim = bed::build(specs, bx, by, bed::GAMMA, rolling).expect("tiled bed");
            sim.run(warm).expect("warm-up");
            let bed::Timed {
                wall,
                cpu,
                steal,
                rebuilds,
            } = bed::timed_run(&mut sim, steps);
            let cpp = 2.0 * sim.contact_count() as f64 / n as f64;
            let (_, phi) = bed::bed_stats(&sim, bx, by);
            (
                wall,
                cpu,
                steal,
                rebuilds,
                cpp,
                sim.bytes_per_particle(),
                phi,
            )
        });
        let (wall, cpu, steal, rebuilds, cpp, bpp, phi) = row;
        let rate = n as f64 * steps as f64 / wall;
        let cost = cpu / (n as f64 * steps as f64);
        let rel = cost / *first_cost.get_or_insert(cost);
        let rss = peak_rss().map_or("?".into(), |b| format!("{:.0}", b / 1e6));
        println!(
            "| {nx}×{ny} | {bx:.1} × {by:.1} | {n} | {warm} | {steps} | {wall:.2} | {cpu:.2} | {rate:.3e} | {rel:.3} | {cpp:.2} | {bpp:.0} | {rss} | {rebuilds} | {steal:.1} | {phi:.3} |"
        );
    }
}
