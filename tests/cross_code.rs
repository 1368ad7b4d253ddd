//! soilbin against LAMMPS on one bed (issue 15 item 4, the reduced case of `benches/cross-code/`):
//! LAMMPS settles a small lattice with sds rolling and writes it as a data file; both codes read that
//! file and pull the same 30 mm blade 80 mm through it at 0.5 m/s, without and with JKR cohesion,
//! with the contact laws matched (`benches/cross-code/blade.ron` against `in.blade`). The steady
//! drafts must agree within the tolerance below.
//!
//! Needs LAMMPS (`apt-get install -y lammps`, executable `lmp`): skipped with a message where it is
//! missing, mandatory where `SOILBIN_REQUIRE_LAMMPS=1` (CI's `.ci/run` installs it and sets it).

mod common;

use common::peer_code;
use soilbin_scene::lammps::{read_particle_file, ParticleFileFormat};
use std::path::{Path, PathBuf};
use std::process::Command;

const LX: f64 = 0.2;
const LY: f64 = 0.08;
const DT: f64 = 2.5e-5;
const SPEED: f64 = 0.5;
const STEPS: u64 = 6400; // 80 mm of travel
/// The compared part: 20–80 mm of travel (the same window in both codes; the draft still grows as
/// soil heaps ahead of the blade in this short bin).
const WINDOW: (f64, f64) = (0.02 / SPEED, 0.08 / SPEED);

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The peers' lattice (benches/peers/make_bed.py layout: 5.8 mm spacing, ±0.15 mm jitter, radius uniform in
/// 2.25–2.75 mm, density 2650 kg/m³), 12 layers, from a fixed sequence.
fn write_lattice(path: &Path) -> usize {
    let (s, jit) = (5.8e-3, 0.15e-3);
    let nx = ((LX - s) / s) as usize + 1;
    let ny = ((LY - s) / s) as usize + 1;
    let mut state: u64 = 12345;
    let mut u = |lo: f64, hi: f64| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((state >> 11) as f64 / (1u64 << 53) as f64)
    };
    let (x0, y0) = (
        0.5 * (LX - (nx - 1) as f64 * s),
        0.5 * (LY - (ny - 1) as f64 * s),
    );
    let mut rows = Vec::new();
    for k in 0..12 {
        for j in 0..ny {
            for i in 0..nx {
                let d = 2.0 * u(2.25e-3, 2.75e-3);
                let (x, y, z) = (
                    x0 + i as f64 * s + u(-jit, jit),
                    y0 + j as f64 * s + u(-jit, jit),
                    0.5 * s + k as f64 * s + u(-jit, jit),
                );
                rows.push(format!(
                    "{} 1 {d:.9e} 2650.0 {x:.9e} {y:.9e} {z:.9e}",
                    rows.len() + 1
                ));
            }
        }
    }
    let text = format!(
        "cross-code test lattice\n\n{} atoms\n2 atom types\n\n0.0 {LX} xlo xhi\n0.0 {LY} ylo yhi\n\
         0.0 0.2 zlo zhi\n\nAtoms\n\n{}\n",
        rows.len(),
        rows.join("\n")
    );
    std::fs::write(path, text).unwrap();
    rows.len()
}

fn lmp(exe: &str, input: &str, vars: &[(&str, String)], log: &Path) {
    let mut c = Command::new(exe);
    c.current_dir(root().join("benches/cross-code"))
        .args(["-in", input, "-log"])
        .arg(log)
        .args(["-screen", "none"]);
    for (k, v) in vars {
        c.args(["-var", k, v]);
    }
    let st = c.status().unwrap();
    assert!(st.success(), "LAMMPS {input} failed; see {}", log.display());
}

/// Bed surface (m): mean over 1 cm columns of the highest z + r (benches/cross-code/bed_stats.py).
fn surface(bed: &Path) -> f64 {
    let p = read_particle_file(bed, ParticleFileFormat::LammpsData).unwrap();
    let (nx, ny) = ((LX / 0.01).round() as usize, (LY / 0.01).round() as usize);
    let mut top = vec![0.0f64; nx * ny];
    for q in &p {
        let i = ((q.position.x / 0.01) as usize).min(nx - 1);
        let j = ((q.position.y / 0.01) as usize).min(ny - 1);
        top[i * ny + j] = top[i * ny + j].max(q.position.z + q.radius);
    }
    top.iter().sum::<f64>() / top.len() as f64
}

fn mean_in_window(samples: &[(f64, f64)]) -> f64 {
    let v: Vec<f64> = samples
        .iter()
        .filter(|(t, _)| *t >= WINDOW.0 - 1e-9 && *t <= WINDOW.1 + 1e-9)
        .map(|s| s.1)
        .collect();
    assert!(v.len() > 50, "{} samples in the window", v.len());
    v.iter().sum::<f64>() / v.len() as f64
}

/// LAMMPS's draft: the summed contacts force of the blade on the particles along x, every 20 steps.
fn lammps_draft(force_file: &Path) -> f64 {
    let text = std::fs::read_to_string(force_file).unwrap();
    let s: Vec<(f64, f64)> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let w: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            (w[0] * DT, w[1])
        })
        .collect();
    mean_in_window(&s)
}

/// soilbin's draft: minus the x force of the particles on the blade, every 20 steps.
fn soilbin_draft(dir: &Path, gamma: f64, ztip: f64) -> f64 {
    let text = std::fs::read_to_string(root().join("benches/cross-code/blade.ron"))
        .unwrap()
        .replace("TEND", &format!("{}", STEPS as f64 * DT))
        .replace("GAM", &format!("{gamma}"))
        .replace("(LX, LY,", &format!("({LX}, {LY},"))
        .replace("Y0", "0.025")
        .replace("Y1", "0.055")
        .replace("ZTIP", &format!("{ztip}"))
        .replace("VB", &format!("{SPEED}"));
    let path = dir.join(format!("blade-g{gamma}.ron"));
    std::fs::write(&path, text).unwrap();
    let ls = soilbin_scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let mut sim = soilbin_scene::build(&ls)
        .unwrap_or_else(|e| panic!("{e}"))
        .sim;
    let blade = sim.wall_id("blade").unwrap();
    let mut s = Vec::new();
    for _ in 0..STEPS / 20 {
        sim.run(20).unwrap();
        s.push((sim.time(), -sim.wall_wrench(blade).force.x));
    }
    mean_in_window(&s)
}

/// The steady draft of one blade in both codes. Tolerance: ±15 %. The full-size comparison
/// (blade.sh, docs/validation.md) is held to the issue's ±10 %; this bed is 5,304 spheres in 200 × 80 mm with the
/// blade 30 mm wide and 30 mm deep, where a 60 mm window holds only a few hundred grain-scale
/// force fluctuations, and the contact laws still differ in two documented details (tangential
/// stiffness 8G*√(R*δ) against LAMMPS's 8G*a under JKR; EPSD rolling against sds).
#[test]
fn blade_draft_matches_lammps() {
    let Some(exe) = peer_code("lmp", "SOILBIN_REQUIRE_LAMMPS", "lammps") else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("soilbin-crosscode-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let lattice = dir.join("lattice.data");
    let n = write_lattice(&lattice);
    let settle = dir.join("settle");
    lmp(
        exe,
        "in.pour",
        &[
            ("data", lattice.display().to_string()),
            ("Lx", LX.to_string()),
            ("Ly", LY.to_string()),
            ("roll", "sds".into()),
            ("nsettle", "12000".into()),
            ("out", settle.display().to_string()),
        ],
        &dir.join("settle.log"),
    );
    let bed = dir.join("bed.data");
    std::fs::copy(dir.join("settle.data"), &bed).unwrap();
    let h = surface(&bed);
    assert!(h > 0.03 && h < 0.07, "bed surface {h} m from {n} spheres");
    let ztip = h - 0.03;
    let mut report = Vec::new();
    for gamma in [0.0, 1.43] {
        let out = dir.join(format!("lmp-g{gamma}"));
        lmp(
            exe,
            "in.blade",
            &[
                ("bed", bed.display().to_string()),
                ("Lx", LX.to_string()),
                ("Ly", LY.to_string()),
                ("gam", gamma.to_string()),
                ("y0", "0.025".into()),
                ("y1", "0.055".into()),
                ("ztip", ztip.to_string()),
                ("vb", SPEED.to_string()),
                ("nrun", STEPS.to_string()),
                ("out", out.display().to_string()),
            ],
            &dir.join(format!("lmp-g{gamma}.log")),
        );
        let l = lammps_draft(&dir.join(format!("lmp-g{gamma}.force")));
        let s = soilbin_draft(&dir, gamma, ztip);
        report.push(format!(
            "γ {gamma} J/m²: LAMMPS {l:.3} N, soilbin {s:.3} N, ratio {:.3}",
            s / l
        ));
        assert!(
            l > 0.05,
            "LAMMPS draft {l} N: the blade did not meet the bed"
        );
    }
    let text = report.join("; ");
    eprintln!("{text}");
    for r in &report {
        let ratio: f64 = r.rsplit(' ').next().unwrap().parse().unwrap();
        assert!((ratio - 1.0).abs() <= 0.15, "{text}");
    }
}
