//! Settles the peers' small soil bed (4,960 spheres, 0.12 × 0.05 m bin, 0.5 s without cohesion, as in
//! shared/peers/README.md) and prints its figures. The README's main command until the CLI lands.
//!
//! Rolling friction is the relative-spin (CDT) model here: with EDEM Standard and the at-rest limiter
//! the columns of the initial lattice stand (docs/physics.md, "Rolling friction and lattice columns").
//!
//! `cargo run --release --example settle_small_bed [-- STEPS]`

#[path = "../benches/bed.rs"]
mod bed;

use std::time::Instant;

fn main() {
    let steps: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(20_000);
    let (_, lx, ly, _) = bed::BEDS[0];
    let (_, soil, _) = bed::materials(0.0);
    let lattice = bed::own_lattice(lx, ly, soil, 12345);
    let mut sim = match bed::build(
        lattice,
        lx,
        ly,
        0.0,
        soilbin_dem::RollingModel::RelativeSpin,
    ) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    let n = sim.particles().len();
    let ts = sim.model().time_step;
    println!(
        "soil bed: {n} spheres, R 2.25–2.75 mm, bin {lx} × {ly} m, Δt = {:.3e} s = {:.3} T_R",
        ts.dt, ts.rayleigh_fraction
    );
    let t0 = Instant::now();
    let report = steps / 10;
    for k in 1..=steps {
        if let Err(e) = sim.step() {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
        if k % report == 0 {
            let d = sim.diagnostics();
            println!(
                "t = {:.3} s  KE = {:.3e} J  mean |v| = {:.2e} m/s  max |v| = {:.2e} m/s  contacts/particle = {:.2}",
                sim.time(),
                d.kinetic(),
                d.mean_speed,
                d.max_speed,
                2.0 * sim.contact_count() as f64 / n as f64
            );
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    let (surface, phi) = bed::bed_stats(&sim, lx, ly);
    let floor = sim.wall_wrench(soilbin_dem::WallId(0));
    let weight: f64 = (0..n).map(|i| sim.particles().mass(i) * 9.81).sum();
    println!("bed surface {:.4} m, solid fraction {:.3}", surface, phi);
    println!(
        "floor carries {:.2} N of the {:.2} N weight (the side walls carry the rest by friction)",
        -floor.force.z, weight
    );
    println!(
        "{} neighbour rebuilds, {:.0} bytes per particle",
        sim.neighbours().rebuilds,
        sim.bytes_per_particle()
    );
    println!(
        "{:.1} s wall time on {} threads: {:.2e} particle-steps/s",
        wall,
        rayon::current_num_threads(),
        n as f64 * steps as f64 / wall
    );
}
