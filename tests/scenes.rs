//! Scene files (issue 4): a table of bad scenes with the message each must give (file, line, field,
//! expected vs found), and the `soilbin` binary's exit codes and log on good, bad and unstable runs.

use soilbin_scene::{build, parse, LoadedScene};
use std::path::{Path, PathBuf};
use std::process::Command;

const GOOD: &str = r#"Scene(
    name: "two-spheres",
    seed: 1,
    gravity: (0.0, 0.0, -9.81),
    time: Time(step: Rayleigh(fraction: 0.2), end: 2.0e-3),
    materials: {
        "glass": Material(density: 2500.0, youngs_modulus: 4.8e7, poisson: 0.20),
        "steel": Material(density: 7800.0, shear_modulus: 8.0e7, poisson: 0.30),
    },
    interactions: [
        Interaction(between: ("glass", "glass"), restitution: 0.9, static_friction: 0.3,
                    rolling_friction: 0.01, surface_energy: 0.0),
        Interaction(between: ("glass", "steel"), restitution: 0.8, static_friction: 0.3,
                    rolling_friction: 0.01, surface_energy: 0.0),
    ],
    particles: [
        Particle(material: "glass", radius: 0.002, position: (0.0, 0.0, 0.0021),
                 velocity: (0.0, 0.0, -0.5)),
        Particle(material: "glass", radius: 0.002, position: (0.01, 0.0, 0.0021)),
    ],
    geometries: [
        Geometry(name: "floor", material: "steel",
                 shape: Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 0.0, 1.0))),
    ],
    output: Output(mcap: "out.mcap", frame_every: 1.0e-3, probes: [0]),
)"#;

fn loaded(text: &str) -> Result<LoadedScene, soilbin_scene::SceneError> {
    let path = PathBuf::from("bad.ron");
    let scene = parse(&path, text)?;
    Ok(LoadedScene {
        path,
        text: text.to_string(),
        scene,
    })
}

fn error_of(text: &str) -> String {
    match loaded(text).and_then(|ls| build(&ls).map(|_| ())) {
        Ok(()) => panic!("expected an error for:\n{text}"),
        Err(e) => e.to_string(),
    }
}

/// Every bad scene names the file and line, the field, and what was expected.
#[test]
fn bad_scenes_explain_themselves() {
    assert!(
        build(&loaded(GOOD).unwrap()).is_ok(),
        "the base scene is valid"
    );
    let cases: &[(&str, &str, &[&str])] = &[
        // (replace, with, fragments of the message)
        ("restitution: 0.9", "restitution: 1.5", &["interactions[0].restitution", "(0, 1]", "found 1.5", "bad.ron:11"]),
        ("restitution: 0.8", "restitution: 0.0", &["interactions[1].restitution", "found 0"]),
        ("poisson: 0.20", "poisson: 0.7", &["materials.glass.poisson", "(−1, 0.5)", "bad.ron:7"]),
        ("density: 2500.0, ", "density: -1.0, ", &["materials.glass.density", "positive", "found -1"]),
        ("youngs_modulus: 4.8e7, ", "", &["materials.glass", "exactly one of youngs_modulus and shear_modulus"]),
        ("radius: 0.002, position: (0.01", "radius: -0.002, position: (0.01", &["particles[1].radius", "positive", "bad.ron:19"]),
        ("material: \"glass\", radius: 0.002, position: (0.01", "material: \"sand\", radius: 0.002, position: (0.01", &["particles[1].material", "\"sand\"", "glass"]),
        ("Interaction(between: (\"glass\", \"steel\")", "Interaction(between: (\"glass\", \"glass\")", &["interactions[1]", "already given by interactions[0]"]),
        ("        Interaction(between: (\"glass\", \"steel\"), restitution: 0.8, static_friction: 0.3,\n                    rolling_friction: 0.01, surface_energy: 0.0),\n", "", &["interactions", "(\"glass\", \"steel\")", "can touch"]),
        ("step: Rayleigh(fraction: 0.2)", "step: Fixed(1.0e-3)", &["time.step", "refused"]),
        ("step: Rayleigh(fraction: 0.2)", "step: Rayleigh(fraction: 0.9)", &["time.step.fraction", "(0, 0.4]"]),
        ("end: 2.0e-3", "end: -1.0", &["time.end", "positive"]),
        ("frame_every: 1.0e-3", "frame_every: 0.0", &["output.frame_every", "positive"]),
        ("probes: [0]", "probes: [0, 7]", &["output.probes[1]", "below 2", "found 7"]),
        ("normal: (0.0, 0.0, 1.0)", "normal: (0.0, 0.0, 0.0)", &["geometries[0].shape.normal", "non-zero direction"]),
        ("shape: Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 0.0, 1.0))", "shape: Mesh(stl: \"missing/arm.stl\")", &["geometries[0].shape.stl", "missing/arm.stl", "cannot open"]),
        ("seed: 1,", "seed: 1, colour: \"red\",", &["Unexpected field named `colour`", "expected one of", "bad.ron:3"]),
        ("restitution: 0.9,", "restitution: \"high\",", &["interactions[0].restitution", "bad.ron:11"]),
        ("    seed: 1,\n", "", &["seed"]),
        ("Plane(point", "Plain(point", &["Plain", "bad.ron:23"]),
        ("(0.0, 0.0, 0.0021),\n", "(0.0, 0.0, 0.0021,\n", &["bad.ron:"]),
    ];
    assert!(cases.len() >= 15);
    for (from, to, fragments) in cases {
        assert!(
            GOOD.contains(from),
            "case text not in the base scene: {from}"
        );
        let text = GOOD.replacen(from, to, 1);
        let msg = error_of(&text);
        for f in *fragments {
            assert!(msg.contains(f), "message for `{to}` lacks `{f}`:\n{msg}");
        }
        assert!(msg.contains("bad.ron"), "names the file:\n{msg}");
    }
}

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_soilbin")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("soilbin-scenes-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `soilbin run` on a good scene exits 0 and writes a log whose summary lists every contract topic;
/// `check` on a bad one exits 2 with the message on stderr.
#[test]
fn cli_runs_checks_and_logs() {
    let dir = temp_dir("good");
    let scene = dir.join("two.ron");
    std::fs::write(&scene, GOOD).unwrap();
    let out = Command::new(bin())
        .args(["run", scene.to_str().unwrap(), "--quiet", "--threads", "2"])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let log = dir.join("out.mcap");
    let s = soilbin_log::read_summary(&log).unwrap();
    let topics: Vec<&str> = s.topics.iter().map(|t| t.0.as_str()).collect();
    for t in [
        "/particles",
        "/particles/probe",
        "/diagnostics",
        "/geometry/floor/wrench",
        "/geometry/floor/pose",
        "/scene/geometry",
    ] {
        assert!(topics.contains(&t), "{t} missing from {topics:?}");
    }
    assert!((s.span_s.1 - 2.0e-3).abs() < 1e-5, "span {:?}", s.span_s); // within one step
    assert_eq!(s.metadata["scene"]["ron"], GOOD);
    let replay = Command::new(bin())
        .args(["replay", log.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(replay.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&replay.stdout).contains("two-spheres"));

    let bad = dir.join("bad.ron");
    std::fs::write(&bad, GOOD.replace("restitution: 0.9", "restitution: 2.0")).unwrap();
    let out = Command::new(bin())
        .args(["check", bad.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("interactions[0].restitution") && err.contains("bad.ron:11"),
        "{err}"
    );
    let missing = Command::new(bin())
        .args(["run", "/nonexistent/scene.ron"])
        .output()
        .unwrap();
    assert_eq!(missing.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("/nonexistent/scene.ron"));
}

/// A run that goes unstable stops with a diagnosis (which particle, where, why), exit 1, and a log
/// that is still complete (summary readable, up to the failure).
#[test]
fn unstable_run_stops_with_a_diagnosis_and_a_valid_log() {
    let dir = temp_dir("unstable");
    let scene = dir.join("fast.ron");
    // 300 m/s into the floor: the overlap passes half the radius within one step
    let text = GOOD.replace("velocity: (0.0, 0.0, -0.5)", "velocity: (0.0, 0.0, -300.0)");
    std::fs::write(&scene, &text).unwrap();
    let out = Command::new(bin())
        .args(["run", scene.to_str().unwrap(), "--quiet"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("unstable") && err.contains("particle id 0") && err.contains("wall 0"),
        "{err}"
    );
    let s = soilbin_log::read_summary(&dir.join("out.mcap")).unwrap();
    assert!(s.topics.iter().any(|t| t.0 == "/diagnostics" && t.2 >= 2));
    assert!(s.span_s.1 < 2.0e-3);
}

#[test]
fn shipped_scenes_check() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "ron") {
            let ls = soilbin_scene::load(&p).unwrap_or_else(|e| panic!("{e}"));
            build(&ls).unwrap_or_else(|e| panic!("{e}"));
        }
    }
}
