//! The speed comparison's own inputs (`benches/peers/`, docs/performance.md "The reference bed"):
//! the lattice generator against the bed's definition, and the LAMMPS and LIGGGHTS inputs run for a
//! few hundred steps on a 100-sphere lattice, settle then cohesive timing, as `benches/peers.sh`
//! runs them on the 45k bed.
//!
//! Needs `python3`; LAMMPS (`lmp`) and LIGGGHTS (`liggghts`) are each skipped with a message where
//! missing, mandatory where `SOILBIN_REQUIRE_LAMMPS=1` / `SOILBIN_REQUIRE_LIGGGHTS=1` (CI's
//! `.ci/run` installs both and sets both).

mod common;

use common::peer_code;
use soilbin_scene::lammps::{read_particle_file, FileParticle, ParticleFileFormat};
use std::path::{Path, PathBuf};
use std::process::Command;

const PITCH: f64 = 5.8e-3;
const JITTER: f64 = 0.15e-3;

fn peers() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/peers")
}

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn make_bed(out: &Path, lx: f64, ly: f64, nz: u32, seed: u64) {
    let st = Command::new("python3")
        .arg(peers().join("make_bed.py"))
        .arg(out)
        .args([lx.to_string(), ly.to_string(), nz.to_string()])
        .args(["--seed", &seed.to_string()])
        .output()
        .expect("python3 runs");
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
}

fn read(path: &Path, format: ParticleFileFormat) -> Vec<FileParticle> {
    read_particle_file(path, format).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_generator_draws_the_defined_lattice() {
    let d = scratch("peers-lattice");
    let (lx, ly) = (0.12, 0.05);
    make_bed(&d.join("a.data"), lx, ly, 31, 12345);
    let p = read(&d.join("a.data"), ParticleFileFormat::LammpsData);
    assert_eq!(p.len(), 20 * 8 * 31, "the 5k bed is 20 x 8 x 31");
    let (nx, ny) = (20usize, 8usize);
    let (x0, y0) = (
        0.5 * (lx - (nx - 1) as f64 * PITCH),
        0.5 * (ly - (ny - 1) as f64 * PITCH),
    );
    let tol = JITTER + 1e-11; // the file's 10 significant digits
    let mut jitter_max: f64 = 0.0;
    for (n, q) in p.iter().enumerate() {
        let (i, j, k) = (n % nx, (n / nx) % ny, n / (nx * ny));
        let site = [
            x0 + i as f64 * PITCH,
            y0 + j as f64 * PITCH,
            0.5 * PITCH + k as f64 * PITCH,
        ];
        for (c, s) in q.position.to_array().iter().zip(site) {
            assert!((c - s).abs() <= tol, "sphere {n}: {c} is off its site {s}");
            jitter_max = jitter_max.max((c - s).abs());
        }
        assert!((2.25e-3 - 1e-12..=2.75e-3 + 1e-12).contains(&q.radius));
        assert_eq!(q.density, Some(2650.0));
        assert_eq!(q.velocity, glam::DVec3::ZERO);
    }
    // a uniform jitter of ±0.15 mm over 14,880 draws reaches within 1 % of its bound
    assert!(jitter_max > 0.99 * JITTER, "jitter {jitter_max}");
    let mean_r = p.iter().map(|q| q.radius).sum::<f64>() / p.len() as f64;
    // uniform on [2.25, 2.75] mm: mean 2.5 mm, standard error 0.144 mm/√4960 = 2 µm
    assert!((mean_r - 2.5e-3).abs() < 1e-5, "mean radius {mean_r}");
    make_bed(&d.join("b.data"), lx, ly, 31, 12345);
    make_bed(&d.join("c.data"), lx, ly, 31, 7);
    let bytes = |f: &str| std::fs::read(d.join(f)).unwrap();
    assert_eq!(bytes("a.data"), bytes("b.data"), "one seed, one file");
    assert_ne!(
        bytes("a.data"),
        bytes("c.data"),
        "the seed moves the jitter"
    );
}

/// Runs one stage of `DIR/in.bed` and returns its log.
fn stage(exe: &str, dir: &str, vars: &[(&str, String)], log: &Path) -> String {
    let mut c = Command::new(exe);
    c.current_dir(peers().join(dir)).args(["-in", "in.bed"]);
    for (k, v) in vars {
        c.args(["-var", k, v]);
    }
    let out = c
        .arg("-log")
        .arg(log)
        .args(["-screen", "none"])
        .output()
        .unwrap();
    let text = std::fs::read_to_string(log).unwrap_or_default();
    assert!(
        out.status.success(),
        "{exe} failed: {}\n{}",
        String::from_utf8_lossy(&out.stderr),
        text.lines().rev().take(15).collect::<Vec<_>>().join("\n")
    );
    text
}

/// Settles a 5 x 5 x 4 lattice 2,000 steps without cohesion, then times 200 cohesive steps from
/// the restart: both stages run, the settled bed is lower than the lattice and keeps every sphere,
/// and the timing stage uses the cohesive law asked for.
fn settle_then_time(exe: &str, dir: &str, cohesion: (&str, &str), law: &str) {
    let d = scratch(&format!("peers-{dir}"));
    let (l, data, out) = (0.03, d.join("lattice.data"), d.join("bed"));
    make_bed(&data, l, l, 4, 12345);
    let lattice = read(&data, ParticleFileFormat::LammpsData);
    let common = |settle: &str, steps: &str, energy: &str| {
        vec![
            ("settle", settle.to_string()),
            ("data", data.display().to_string()),
            ("out", out.display().to_string()),
            ("Lx", l.to_string()),
            ("Ly", l.to_string()),
            (cohesion.0, energy.to_string()),
            ("steps", steps.to_string()),
        ]
    };
    stage(exe, dir, &common("1", "2000", "0"), &d.join("settle.log"));
    let bed = read(&d.join("bed.dump"), ParticleFileFormat::LammpsDump);
    assert_eq!(bed.len(), lattice.len());
    let top = |p: &[FileParticle]| p.iter().map(|q| q.position.z).fold(f64::MIN, f64::max);
    assert!(
        top(&bed) < top(&lattice) - 1e-3,
        "the bed did not settle: top {} from {}",
        top(&bed),
        top(&lattice)
    );
    for q in &bed {
        let r = q.radius;
        assert!(q.position.z > 0.5 * r && (0.5 * r..=l - 0.5 * r).contains(&q.position.x));
    }
    let log = stage(
        exe,
        dir,
        &common("0", "200", cohesion.1),
        &d.join("bench.log"),
    );
    assert!(
        log.contains(law),
        "{dir}: the timed stage did not use `{law}`"
    );
    let timed = log.lines().find(|s| s.starts_with("Loop time of")).unwrap();
    assert!(timed.contains("for 200 steps with 100 atoms"), "{timed}");
}

#[test]
fn the_lammps_input_settles_and_times_the_bed() {
    if let Some(lmp) = peer_code("lmp", "SOILBIN_REQUIRE_LAMMPS", "lammps") {
        let law = "pair_coeff * * jkr 2.6e7 0.36665 0.3 1.43 damping tsuji tangential mindlin";
        settle_then_time(lmp, "lammps", ("gam", "1.43"), law);
    }
}

#[test]
fn the_liggghts_input_settles_and_times_the_bed() {
    if let Some(lig) = peer_code("liggghts", "SOILBIN_REQUIRE_LIGGGHTS", "liggghts") {
        let law =
            "pair_style gran model hertz tangential history cohesion sjkr rolling_friction cdt";
        settle_then_time(lig, "liggghts", ("ced", "4.74e5"), law);
    }
}
