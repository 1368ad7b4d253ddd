//! Where a scene's time goes: builds a scene (restored from its `start_from` log if it names one; no
//! mechanism, no log) and steps it to its end, printing
//! per time window the stage timers (kick and drift, neighbour rebuilds, pair forces, walls, gather),
//! the number of full and wall-only rebuilds, the particles and the candidate pairs. Issue 18's
//! workflow target (settling `scenes/soil-bin-settle.ron`) is read from it.
//!
//! `cargo bench --bench scene_stages -- SCENE [--windows N] [--threads N] [--end T]`

#[path = "bed.rs"]
mod bed;

use bed::arg;
use std::time::Instant;

fn ms(d: std::time::Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn main() {
    let scene = std::env::args()
        .skip(1)
        .find(|a| a.ends_with(".ron"))
        .unwrap_or_else(|| "scenes/soil-bin-settle.ron".into());
    let windows: u64 = arg("--windows").and_then(|s| s.parse().ok()).unwrap_or(6);
    let threads: usize = arg("--threads").and_then(|s| s.parse().ok()).unwrap_or(2);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    // built as `soilbin run` builds it, restored from its `start_from` log when it names one
    let setup = match pool.install(|| soilbin_campaign::scene_run::open_scene(scene.as_ref())) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let end: f64 = arg("--end")
        .and_then(|s| s.parse().ok())
        .unwrap_or(setup.loaded.scene.time.end);
    let mut sim = setup.built.sim;
    let steps = ((end - sim.time()) / sim.dt()).round() as u64;
    let per = steps.div_ceil(windows);
    println!(
        "{scene}: {steps} steps of {:.3e} s, {threads} threads; ms per window",
        sim.dt()
    );
    println!("| t end (s) | particles | pairs | rebuilds | wall-only | kick+drift | rebuilds and checks | pairs | walls | gather | wall (s) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    let (mut done, mut total_wall, mut p_steps) = (0u64, 0.0, 0.0);
    let mut sum = soilbin_dem::StageTimes::default();
    while done < steps {
        let k = per.min(steps - done);
        let (r0, w0) = (sim.neighbours().rebuilds, sim.neighbours().wall_rebuilds);
        sim.reset_stage_times();
        let t0 = Instant::now();
        if let Err(e) = pool.install(|| sim.run(k)) {
            eprintln!("{e}");
            std::process::exit(1);
        }
        let wall = t0.elapsed().as_secs_f64();
        done += k;
        total_wall += wall;
        p_steps += (k as f64) * sim.particles().len() as f64;
        let t = sim.stage_times();
        sum.kick_drift += t.kick_drift;
        // the rebuilds, full and of the wall list alone, and the checks that decide them
        let rebuild = t.rebuild + t.wall_rebuild + t.rebuild_check;
        sum.rebuild += rebuild;
        sum.pair_forces += t.pair_forces;
        sum.wall_forces += t.wall_forces;
        sum.gather_kick += t.gather_kick;
        println!(
            "| {:.3} | {} | {} | {} | {} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} | {:.1} |",
            sim.time(),
            sim.particles().len(),
            sim.neighbours().pairs.len(),
            sim.neighbours().rebuilds - r0,
            sim.neighbours().wall_rebuilds - w0,
            ms(t.kick_drift),
            ms(rebuild),
            ms(t.pair_forces),
            ms(t.wall_forces),
            ms(t.gather_kick),
            wall
        );
    }
    println!(
        "total: {total_wall:.1} s, {:.3e} particle-steps/s, {} rebuilds; kick+drift {:.1} s, rebuild {:.1} s, pairs {:.1} s, walls {:.1} s, gather {:.1} s",
        p_steps / total_wall,
        sim.neighbours().rebuilds,
        sum.kick_drift.as_secs_f64(),
        sum.rebuild.as_secs_f64(),
        sum.pair_forces.as_secs_f64(),
        sum.wall_forces.as_secs_f64(),
        sum.gather_kick.as_secs_f64()
    );
}
