//! Beds shared with other codes (issue 15): particles read from a LAMMPS data file or dump into a
//! scene, frames written back as a LAMMPS dump, the errors a bad file gives; and what the Standard
//! rolling model's at-rest limiter changes on one spinning sphere.

use soilbin_scene::build;
use std::path::{Path, PathBuf};
use std::process::Command;

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("soilbin-pfiles-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Two spheres resting on a floor, one moving, as LAMMPS's `write_data` writes them (atom_style
/// sphere: id type diameter density x y z ix iy iz; velocities id vx vy vz wx wy wz).
const DATA: &str = "LAMMPS data file via write_data\n\n2 atoms\n2 atom types\n\n\
    0.0 0.1 xlo xhi\n0.0 0.1 ylo yhi\n0.0 0.2 zlo zhi\n\nAtoms # sphere\n\n\
    1 1 5.0e-3 2650 0.020 0.05 2.5e-3 0 0 0\n2 1 4.5e-3 2650 0.060 0.05 2.25e-3 0 0 0\n\n\
    Velocities\n\n2 0.1 0 0 0 40.0 0\n1 0 0 0 0 0 0\n";

fn scene(file: &str, format: &str, density: f64, rolling: &str) -> String {
    format!(
        r#"Scene(
    name: "from-file",
    seed: 1,
    time: Time(step: Fixed(2.5e-5), end: 0.05),
    materials: {{
        "soil": Material(density: {density}, youngs_modulus: 2.6e7, poisson: 0.3),
        "steel": Material(density: 7850.0, youngs_modulus: 2.6e7, poisson: 0.3),
    }},
    interactions: [
        Interaction(between: ("soil", "soil"), restitution: 0.5, static_friction: 0.5, rolling_friction: 0.1),
        Interaction(between: ("soil", "steel"), restitution: 0.5, static_friction: 0.5, rolling_friction: 0.1),
    ],
    particle_files: [ParticleFile(file: "{file}", format: {format}, material: "soil")],
    geometries: [
        Geometry(name: "floor", material: "steel",
                 shape: Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 0.0, 1.0))),
    ],
    contact_model: ContactModel(rolling: {rolling}),
    output: Output(mcap: "out.mcap", frame_every: 0.05),
)"#
    )
}

fn load(dir: &Path, name: &str, text: &str) -> soilbin_scene::LoadedScene {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    soilbin_scene::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// A data file's particles enter in the file's order with its radii, positions and velocities; the
/// run's last frame written as a dump reads back into a scene to the frame's f32 precision.
#[test]
fn lammps_data_in_dump_out_dump_in() {
    let dir = temp_dir("roundtrip");
    std::fs::write(dir.join("bed.data"), DATA).unwrap();
    let ls = load(
        &dir,
        "a.ron",
        &scene("bed.data", "LammpsData", 2650.0, "Standard"),
    );
    let sim = build(&ls).unwrap_or_else(|e| panic!("{e}")).sim;
    let p = sim.particles();
    assert_eq!(p.len(), 2);
    assert_eq!(p.radius[0], 2.5e-3);
    assert_eq!(p.radius[1], 2.25e-3);
    assert_eq!(p.position[1].x, 0.060);
    assert!(p.velocity[0].length() < 1e-3, "{:?}", p.velocity[0]);
    assert!((p.angular_velocity[1].y - 40.0).abs() < 1e-3);

    let bin = env!("CARGO_BIN_EXE_soilbin");
    let log = dir.join("a.mcap");
    let ok = Command::new(bin)
        .args(["run", dir.join("a.ron").to_str().unwrap(), "--quiet"])
        .args(["--out", log.to_str().unwrap()])
        .status()
        .unwrap();
    assert!(ok.success());
    let dump = dir.join("a.dump");
    let out = Command::new(bin)
        .args(["replay", log.to_str().unwrap(), "--lammps-dump"])
        .arg(&dump)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&dump).unwrap();
    assert_eq!(text.matches("ITEM: TIMESTEP").count(), 2, "{text}");
    assert!(text.contains("ITEM: ATOMS id type radius x y z speed"));

    let ls = load(
        &dir,
        "b.ron",
        &scene("a.dump", "LammpsDump", 2650.0, "Standard"),
    );
    let again = build(&ls).unwrap_or_else(|e| panic!("{e}")).sim;
    let q = again.particles();
    let mut run = build(&soilbin_scene::load(&dir.join("a.ron")).unwrap())
        .unwrap()
        .sim;
    run.run((0.05 / run.dt()).round() as u64).unwrap();
    let r = run.particles();
    for i in 0..2 {
        assert!((q.position[i] - r.position[i]).length() < 1e-8, "{i}");
        assert!((q.radius[i] - r.radius[i]).abs() < 1e-9, "{i}");
    }
}

/// A bad file names itself, its line and the scene's field; a density other than the material's is
/// refused with both figures.
#[test]
fn bad_particle_files_explain_themselves() {
    let dir = temp_dir("bad");
    std::fs::write(dir.join("bed.data"), DATA).unwrap();
    let ls = load(
        &dir,
        "dens.ron",
        &scene("bed.data", "LammpsData", 2600.0, "Standard"),
    );
    let e = build(&ls).unwrap_err().to_string();
    assert!(
        e.contains("particle_files[0].material") && e.contains("2650") && e.contains("2600"),
        "{e}"
    );
    std::fs::write(
        dir.join("short.data"),
        DATA.replace("0.060 0.05 2.25e-3 0 0 0", "0.060"),
    )
    .unwrap();
    let ls = load(
        &dir,
        "short.ron",
        &scene("short.data", "LammpsData", 2650.0, "Standard"),
    );
    let e = build(&ls).unwrap_err().to_string();
    assert!(
        e.contains("particle_files[0].file")
            && e.contains("short.data:13")
            && e.contains("id type diameter density x y z"),
        "{e}"
    );
    let ls = load(
        &dir,
        "missing.ron",
        &scene("none.dump", "LammpsDump", 2650.0, "Standard"),
    );
    let e = build(&ls).unwrap_err().to_string();
    assert!(
        e.contains("none.dump") && e.contains("cannot be read"),
        "{e}"
    );
}

/// A sphere rolling on a floor, left to stop: with the at-rest limiter (Standard) the rolling
/// torque brings ω to exactly zero and holds it; without it (StandardNoLimiter, EDEM as published)
/// the full torque keeps reversing ω each step, a chatter of at most one step's change, Δt μ_r F_n R / I.
#[test]
fn at_rest_limiter_stops_the_chatter() {
    let dir = temp_dir("limiter");
    let one = "LAMMPS data\n\n1 atoms\n\nAtoms\n\n1 1 5.0e-3 2650 0.05 0.05 2.4995e-3\n";
    std::fs::write(dir.join("one.data"), one).unwrap();
    let mut spins = Vec::new();
    for rolling in ["Standard", "StandardNoLimiter"] {
        // rolling on the floor without slip: ω about y, v = ω R along x
        let text = scene("one.data", "LammpsData", 2650.0, rolling);
        let ls = load(&dir, &format!("{rolling}.ron"), &text);
        let mut sim = build(&ls).unwrap().sim;
        sim.particles_mut().angular_velocity[0] = glam::DVec3::new(0.0, 2.0, 0.0);
        sim.particles_mut().velocity[0] = glam::DVec3::new(2.0 * 2.5e-3, 0.0, 0.0);
        sim.run(4000).unwrap();
        let mut max: f64 = 0.0;
        for _ in 0..200 {
            sim.step().unwrap();
            max = max.max(sim.particles().angular_velocity[0].length());
        }
        spins.push(max);
    }
    // one step's change of ω under the full torque: Δt μ_r m g R / (0.4 m R²) = Δt μ_r g / (0.4 R)
    let step_change = 2.5e-5 * 0.1 * 9.81 / (0.4 * 2.5e-3);
    assert!(spins[0] < 1e-9, "with the limiter ω = {}", spins[0]);
    assert!(
        spins[1] > 0.05 * step_change && spins[1] < 2.0 * step_change,
        "without it the chatter {} against one step's change {step_change}",
        spins[1]
    );
}
