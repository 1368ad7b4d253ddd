//! The peers' reference soil bed (docs/performance.md, "The reference bed"): settle 20,000 steps without cohesion, then
//! time 2,000 steps (45k) or 6,000 steps (5k) with surface energy 1.43 J/m² and without, at 1 and 2
//! threads. Prints particle-steps per second, contacts and bytes per particle, and where the time goes;
//! appends JSON lines to target/bench/reference_bed.jsonl for `benches/ratio.py`.
//!
//! `cargo bench --bench reference_bed -- [--bed 5k|45k] [--data DIR] [--settle-steps N] [--steps N]
//! [--model coh|nocoh] [--rolling Standard|RelativeSpin|StandardNoLimiter|Epsd] [--threads 1|2]
//! [--settled FILE] [--repeat N] [--kernel Auto,Scalar,Portable]` (`Epsd` with a damping ratio of 0.3, as
//! `benches/cross-code/pour.sh`; `--kernel` lists the pair kernels to time, alternated within each
//! repeat, Auto alone by default)
//! With `--data DIR`, DIR/bed5k.data and DIR/bed45k.data from `benches/peers/make_bed.py` are read (the peers'
//! exact lattice); otherwise soilbin draws the same lattice with its own generator.

#[path = "bed.rs"]
mod bed;

use bed::arg;

use soilbin_dem::*;
use std::io::Write;
use std::time::Instant;

/// The fastest repeat of a case: wall s, steal %, CPU s, the simulation, rebuilds.
type Best = (f64, f64, f64, Simulation, u64);

fn main() {
    let only = arg("--bed");
    let data = arg("--data");
    let settle_steps: u64 = arg("--settle-steps")
        .and_then(|s| s.parse().ok())
        .unwrap_or(20_000);
    let steps_override: Option<u64> = arg("--steps").and_then(|s| s.parse().ok());
    // optional filters, for profiling one case: `--model coh|nocoh`, `--rolling Standard|RelativeSpin`,
    // `--threads 1|2`
    let only_model = arg("--model");
    let only_rolling = arg("--rolling");
    let only_threads: Option<usize> = arg("--threads").and_then(|s| s.parse().ok());
    // `--repeat N`: time each case N times and keep the fastest (the machine is shared: the
    // hypervisor's steal, printed per case, moves single runs by tens of per cent)
    let repeat: usize = arg("--repeat")
        .and_then(|s| s.parse().ok())
        .unwrap_or(1)
        .max(1);
    let kernels: Vec<PairKernel> = arg("--kernel")
        .unwrap_or_else(|| "Auto".into())
        .split(',')
        .map(|k| match k {
            "Auto" => PairKernel::Auto,
            "Scalar" => PairKernel::Scalar,
            "Portable" => PairKernel::Portable,
            other => panic!("--kernel {other}: expected Auto, Scalar or Portable"),
        })
        .collect();
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "machine: {} logical CPUs, load average {}",
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
        load.trim()
    );
    std::fs::create_dir_all("target/bench").ok();
    let mut jsonl = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open("target/bench/reference_bed.jsonl")
        .expect("open jsonl");
    println!("| bed | N | model | rolling | kernel | threads | steps | wall s | particle-steps/s | contacts/particle | bytes/particle | rebuilds | pair % | wall % | gather % | drift % | rebuild % | steal % | cpu s |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (name, lx, ly, timed) in bed::BEDS {
        if only.as_deref().is_some_and(|o| o != name) {
            continue;
        }
        let (_, soil, _) = bed::materials(0.0);
        let particles = match &data {
            Some(dir) => bed::read_lattice(
                &std::path::Path::new(dir).join(format!("bed{name}.data")),
                soil,
            )
            .unwrap_or_else(|e| panic!("{e}")),
            None => bed::own_lattice(lx, ly, soil, 12345),
        };
        let n = particles.len();
        // Settle (all threads), cohesion off, relative-spin rolling as LIGGGHTS settles its bed.
        let mut settled =
            bed::build(particles, lx, ly, 0.0, RollingModel::RelativeSpin).expect("bed");
        // `--settled FILE`: reuse a settled bed written by an earlier run (same code or not: for
        // A/B timing of two builds on the very same state), else settle and write it there
        let t0 = Instant::now();
        bed::settle_cached(
            &mut settled,
            arg("--settled").as_deref(),
            name,
            settle_steps,
        );
        let ts = t0.elapsed().as_secs_f64();
        let d = settled.diagnostics();
        let (surface, phi) = bed::bed_stats(&settled, lx, ly);
        println!(
            "<!-- {name}: settled {settle_steps} steps in {ts:.1} s ({:.2e} p-steps/s, {} threads), surface {surface:.4} m, solid fraction {phi:.3}, mean |v| {:.2e}, max |v| {:.2e} m/s -->",
            n as f64 * settle_steps as f64 / ts,
            rayon::current_num_threads(),
            d.mean_speed,
            d.max_speed
        );
        let steps = steps_override.unwrap_or(timed);
        let mut cases = vec![
            ("coh", bed::GAMMA, RollingModel::Standard),
            ("nocoh", 0.0, RollingModel::Standard),
            ("coh", bed::GAMMA, RollingModel::RelativeSpin),
        ];
        // the other rolling models run only when `--rolling` names them (thread scaling of every
        // model; the peers have no counterpart in `peers.sh`)
        match only_rolling.as_deref() {
            Some("StandardNoLimiter") => {
                cases.push(("coh", bed::GAMMA, RollingModel::StandardNoLimiter))
            }
            Some("Epsd") => {
                cases.push(("coh", bed::GAMMA, RollingModel::Epsd { damping_ratio: 0.3 }))
            }
            _ => {}
        }
        for (model, gamma, rolling) in cases {
            let roll = match rolling {
                RollingModel::Epsd { .. } => "Epsd".to_string(),
                other => format!("{other:?}"),
            };
            if only_model.as_deref().is_some_and(|m| m != model)
                || only_rolling.as_deref().is_some_and(|r| r != roll)
            {
                continue;
            }
            for threads in [1usize, 2] {
                if only_threads.is_some_and(|t| t != threads) {
                    continue;
                }
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .expect("pool");
                let mut best: Vec<Option<Best>> = kernels.iter().map(|_| None).collect();
                for (ki, &kernel) in (0..repeat).flat_map(|_| kernels.iter().enumerate()) {
                    let (wall, steal, cpu, sim, rebuilds) = pool.install(|| {
                        let mut sim = settled.clone();
                        sim.set_pair_kernel(kernel);
                        sim.set_materials(bed::materials(gamma).0)
                            .expect("materials");
                        sim.set_law(ContactLaw {
                            rolling,
                            ..Default::default()
                        })
                        .expect("law");
                        let t = bed::timed_run(&mut sim, steps);
                        (t.wall, t.steal, t.cpu, sim, t.rebuilds)
                    });
                    if best[ki].as_ref().is_none_or(|b| wall < b.0) {
                        best[ki] = Some((wall, steal, cpu, sim, rebuilds));
                    }
                }
                for (kernel, best) in kernels.iter().zip(best) {
                    let Some((wall, steal, cpu, sim, rebuilds)) = best else {
                        continue;
                    };
                    let kernel = format!("{kernel:?}");
                    let st = sim.stage_times();
                    let tot = st.total().as_secs_f64().max(1e-12);
                    let pct = |d: std::time::Duration| 100.0 * d.as_secs_f64() / tot;
                    let rate = n as f64 * steps as f64 / wall;
                    let cpp = 2.0 * sim.contact_count() as f64 / n as f64;
                    let bpp = sim.bytes_per_particle();
                    println!(
                    "| {name} | {n} | {model} | {roll} | {kernel} | {threads} | {steps} | {wall:.2} | {rate:.3e} | {cpp:.2} | {bpp:.0} | {rebuilds} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} | {steal:.0} | {cpu:.2} |",
                    pct(st.pair_forces), pct(st.wall_forces), pct(st.gather_kick), pct(st.kick_drift), pct(st.rebuild + st.wall_rebuild + st.rebuild_check)
                );
                    writeln!(
                    jsonl,
                    "{{\"code\":\"soilbin\",\"bed\":\"{name}\",\"n\":{n},\"model\":\"{model}\",\"rolling\":\"{roll}\",\"kernel\":\"{kernel}\",\"threads\":{threads},\"steps\":{steps},\"wall_s\":{wall},\"psteps_per_s\":{rate},\"contacts_per_particle\":{cpp},\"bytes_per_particle\":{bpp},\"rebuilds\":{rebuilds},\"steal_percent\":{},\"repeat\":{repeat},\"load\":\"{}\"}}",
                    if steal.is_finite() { format!("{steal:.1}") } else { "null".into() },
                    load.trim()
                )
                .ok();
                }
            }
        }
    }
}
