//! The cost of mesh contact: the peers' 5k reference bed settled once, then the same particles held by
//! (a) the five analytic planes, (b) the analytic inner faces of a box and (c) the same bin as a
//! triangle mesh, timed with cohesion at 1 and 2 threads. Prints particle-steps per second and the wall
//! candidates and contacts per particle; appends JSON lines to target/bench/mesh_bin.jsonl.
//!
//! `cargo bench --bench mesh_bin -- [--settle-steps N] [--steps N] [--cell M]`

#[path = "bed.rs"]
mod bed;

use bed::arg;

use bed::BedWalls;
use soilbin_dem::*;
use std::io::Write;
use std::time::Instant;

fn main() {
    let settle_steps: u64 = arg("--settle-steps")
        .and_then(|s| s.parse().ok())
        .unwrap_or(20_000);
    let steps: u64 = arg("--steps").and_then(|s| s.parse().ok()).unwrap_or(4000);
    let cell: f64 = arg("--cell").and_then(|s| s.parse().ok()).unwrap_or(0.01);
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("load average {}", load.trim());
    let (name, lx, ly, _) = bed::BEDS[0];
    let (_, soil, _) = bed::materials(0.0);
    let particles = bed::own_lattice(lx, ly, soil, 12345);
    let n = particles.len();
    let height = 0.3;
    let mut settled = bed::build_with(
        particles,
        lx,
        ly,
        0.0,
        RollingModel::RelativeSpin,
        BedWalls::Box(height),
    )
    .expect("bed");
    settled.run(settle_steps).expect("settle");
    let p = settled.particles();
    let specs: Vec<ParticleSpec> = (0..p.len())
        .map(|i| ParticleSpec {
            material: soil,
            radius: p.radius[i],
            position: p.position[i],
            velocity: p.velocity[i],
            angular_velocity: p.angular_velocity[i],
        })
        .collect();
    let mesh = bed::bin_mesh(lx, ly, height, cell);
    println!(
        "{name} bed, {n} particles settled {settle_steps} steps; mesh bin of {} triangles ({cell} m cells)",
        mesh.len()
    );
    std::fs::create_dir_all("target/bench").ok();
    let mut jsonl = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open("target/bench/mesh_bin.jsonl")
        .expect("open jsonl");
    println!("| walls | threads | steps | wall s | particle-steps/s | wall candidates/particle | wall contacts/particle | wall-stage % |");
    println!("|---|---|---|---|---|---|---|---|");
    for (label, walls) in [
        ("5 planes", BedWalls::Planes),
        ("box (analytic)", BedWalls::Box(height)),
        ("mesh", BedWalls::Mesh { cell, height }),
    ] {
        for threads in [1usize, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            let (wall_s, sim) = pool.install(|| {
                let mut sim = bed::build_with(
                    specs.clone(),
                    lx,
                    ly,
                    bed::GAMMA,
                    RollingModel::Standard,
                    walls,
                )
                .expect("bed");
                sim.reset_stage_times();
                let t = Instant::now();
                sim.run(steps).expect("bench run");
                (t.elapsed().as_secs_f64(), sim)
            });
            let rate = n as f64 * steps as f64 / wall_s;
            let cand = sim.neighbours().walls.len() as f64 / n as f64;
            let cont = sim.wall_contact_count() as f64 / n as f64;
            let st = sim.stage_times();
            let wpct = 100.0 * st.wall_forces.as_secs_f64() / st.total().as_secs_f64();
            println!("| {label} | {threads} | {steps} | {wall_s:.2} | {rate:.3e} | {cand:.3} | {cont:.3} | {wpct:.1} |");
            writeln!(
                jsonl,
                "{{\"bed\":\"{name}\",\"walls\":\"{label}\",\"threads\":{threads},\"steps\":{steps},\"psteps_per_s\":{rate},\"wall_candidates_per_particle\":{cand},\"load\":\"{}\"}}",
                load.trim()
            )
            .ok();
        }
    }
}
