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
        expanded: text.to_string(),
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

    // CSV of a JSON topic, VTK of the frames
    let csv = dir.join("floor.csv");
    let out = Command::new(bin())
        .args([
            "replay",
            log.to_str().unwrap(),
            "--topic",
            "/geometry/floor/wrench",
            "--csv",
        ])
        .arg(&csv)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let header = text.lines().next().unwrap();
    assert!(
        header.starts_with("time_s,") && header.contains("force_n_x,force_n_y,force_n_z"),
        "{header}"
    );
    let rows = text.lines().count() - 1;
    let wrenches = s
        .topics
        .iter()
        .find(|t| t.0 == "/geometry/floor/wrench")
        .unwrap()
        .2;
    assert_eq!(rows as u64, wrenches);
    // the falling sphere pushes the floor down; the only pull is the short damping-tension phase just
    // before it leaves (no tensile clamp by default, contact-model spec §1.2), a few % of the peak
    let col = header.split(',').position(|h| h == "force_n_z").unwrap();
    let fz: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
        .collect();
    let (lo, hi) = fz
        .iter()
        .fold((0.0f64, 0.0f64), |(a, b), &f| (a.min(f), b.max(f)));
    assert!(lo < 0.0 && hi < 0.1 * -lo, "{fz:?}");
    for ext in ["png", "svg"] {
        let plot = dir.join(format!("floor.{ext}"));
        let out = Command::new(bin())
            .args([
                "replay",
                log.to_str().unwrap(),
                "--topic",
                "/geometry/floor/wrench",
                "--x",
                "time_s",
                "--y",
                "force_n_z,force_n_x",
                "--plot",
            ])
            .arg(&plot)
            .output()
            .unwrap();
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let bytes = std::fs::read(&plot).unwrap();
        assert!(bytes.len() > 5000, "{ext} plot of {} bytes", bytes.len());
        if ext == "png" {
            assert_eq!(&bytes[1..4], b"PNG");
        } else {
            let text = String::from_utf8_lossy(&bytes);
            assert!(text.contains("<svg") && text.contains("force_n_z"));
        }
    }
    let wrong = Command::new(bin())
        .args([
            "replay",
            log.to_str().unwrap(),
            "--topic",
            "/geometry/floor/wrench",
            "--x",
            "time_s",
            "--y",
            "lift_n",
            "--plot",
        ])
        .arg(dir.join("x.png"))
        .output()
        .unwrap();
    assert_eq!(wrong.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&wrong.stderr).contains("lift_n"));
    let vtk = dir.join("vtk");
    let out = Command::new(bin())
        .args(["replay", log.to_str().unwrap(), "--vtk"])
        .arg(&vtk)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let frames = s.topics.iter().find(|t| t.0 == "/particles").unwrap().2 as usize;
    let vtp = std::fs::read_dir(&vtk)
        .unwrap()
        .filter(|e| {
            let name = e.as_ref().unwrap().file_name();
            let name = name.to_string_lossy();
            name.starts_with("frame_") && name.ends_with(".vtp")
        })
        .count();
    assert_eq!(vtp, frames);
    // the geometries beside them, one file a frame
    let parts = std::fs::read_to_string(vtk.join("parts.pvd")).unwrap();
    assert_eq!(parts.matches("<DataSet").count(), frames);
    let pvd = std::fs::read_to_string(vtk.join("particles.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), frames);
    let first = std::fs::read_to_string(vtk.join("frame_00000.vtp")).unwrap();
    assert!(first.contains("NumberOfPoints=\"2\""));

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
    // 50 m/s into the floor: the Hertz overlap would reach 0.75 R, past the bound 0.5 R
    let text = GOOD.replace("velocity: (0.0, 0.0, -0.5)", "velocity: (0.0, 0.0, -50.0)");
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

    // 500 m/s: more than half a radius per step, the energy is blowing up
    let text = GOOD.replace("velocity: (0.0, 0.0, -0.5)", "velocity: (0.0, 0.0, -500.0)");
    std::fs::write(&scene, &text).unwrap();
    let out = Command::new(bin())
        .args(["run", scene.to_str().unwrap(), "--quiet"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("blowing up") && err.contains("particle id 0"),
        "{err}"
    );
    assert!(soilbin_log::read_summary(&dir.join("out.mcap")).is_ok());
}

/// Every `.ron` under `dir` and its subfolders but `materials/` (material files are checked where a
/// scene includes them), in a fixed order.
fn shipped_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() && !p.ends_with("materials") {
            shipped_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "ron") {
            out.push(p);
        }
    }
}

#[test]
fn shipped_scenes_check() {
    let mut files = vec![];
    shipped_files(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes"),
        &mut files,
    );
    // the validation and convergence folders are walked too
    assert!(files
        .iter()
        .any(|p| p.to_string_lossy().contains("convergence")));
    for p in &files {
        let text = std::fs::read_to_string(p).unwrap();
        let body: String = text
            .lines()
            .filter(|l| !l.trim_start().starts_with("//"))
            .collect();
        let body = body.trim_start();
        if body.starts_with("Mechanism") {
            let m = soilbin_scene::load_mechanism(p).unwrap_or_else(|e| panic!("{e}"));
            soilbin_scene::mechanism_model(&m).unwrap_or_else(|e| panic!("{e}"));
        } else if body.starts_with("Campaign") {
            soilbin_campaign::campaign::file::load_campaign_file(p)
                .unwrap_or_else(|e| panic!("{e}"));
        } else {
            let ls = soilbin_scene::load(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            build(&ls).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        }
    }
}

const POUR: &str = r#"Scene(
    name: "pour",
    seed: 7,
    time: Time(step: Rayleigh(fraction: 0.2), end: END),
    materials: {
        "soil": Material(density: 2500.0, shear_modulus: 1.0e7, poisson: 0.3),
        "steel": Material(density: 7800.0, shear_modulus: 1.0e7, poisson: 0.3),
    },
    interactions: [
        Interaction(between: ("soil", "soil"), restitution: 0.5, static_friction: 0.5,
                    rolling_friction: 0.1, surface_energy: 0.3),
        Interaction(between: ("soil", "steel"), restitution: 0.5, static_friction: 0.5,
                    rolling_friction: 0.1),
    ],
    factories: [
        Factory(name: "pour", material: "soil",
                region: Cylinder(base: (0.0, 0.0, 0.03), axis: (0.0, 0.0, 1.0), radius: 0.02, height: 0.03),
                radius: Normal(mean: 0.0018, std: 0.0002, min: 0.0015, max: 0.0021),
                count: 500, rate: Some(2000.0), velocity: (0.0, 0.0, -0.2)),
    ],
    geometries: [
        Geometry(name: "cup", material: "steel",
                 shape: Cylinder(base: (0.0, 0.0, 0.0), axis: (0.0, 0.0, 1.0), radius: 0.025, height: 0.08)),
        Geometry(name: "turntable", material: "steel",
                 shape: Disc(center: (0.0, 0.0, 0.0), normal: (0.0, 0.0, 1.0), radius: 0.025),
                 motion: Prescribed(speed_rpm: 30.0)),
    ],
    START
    output: Output(mcap: "LOG", frame_every: 0.05, probe_every: 0.01, checkpoint_every: Some(0.04)),
)"#;

fn last_checkpoint(log: &Path) -> Vec<u8> {
    let read = soilbin_log::read_messages(log, &["/checkpoint"]).unwrap();
    assert!(read.damage.is_none());
    read.messages.last().expect("a checkpoint").data.clone()
}

/// Running to 2T in one go, and to T then `start_from` the log to 2T, end in identical checkpoint
/// bytes — with a factory still pouring, a turning disc, cohesion and contact histories in flight.
#[test]
fn restart_from_a_log_continues_bit_for_bit() {
    let dir = temp_dir("restart");
    let write = |name: &str, end: &str, start: &str, log: &str| {
        let p = dir.join(name);
        let text = POUR
            .replace("END", end)
            .replace("START", start)
            .replace("LOG", log);
        std::fs::write(&p, text).unwrap();
        p
    };
    let run = |scene: &Path| {
        let out = Command::new(bin())
            .args(["run", scene.to_str().unwrap(), "--quiet"])
            .output()
            .unwrap();
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    run(&write("once.ron", "0.2", "", "once.mcap"));
    run(&write("first.ron", "0.1", "", "first.mcap"));
    run(&write(
        "second.ron",
        "0.2",
        "start_from: Some(\"first.mcap\"),",
        "second.mcap",
    ));
    let (a, b) = (
        last_checkpoint(&dir.join("once.mcap")),
        last_checkpoint(&dir.join("second.mcap")),
    );
    assert!(a.len() > 10_000);
    assert!(a == b, "the restarted run differs from the straight one");
    // the log has checkpoints every 0.04 s and at the end
    let n = soilbin_log::read_messages(&dir.join("once.mcap"), &["/checkpoint"])
        .unwrap()
        .messages
        .len();
    assert_eq!(n, 5, "0.04, 0.08, 0.12, 0.16 and the end (0.20)");

    // a scene that does not match its checkpoint is refused, naming what differs
    let bad = POUR
        .replace("END", "0.2")
        .replace("START", "start_from: Some(\"first.mcap\"),")
        .replace("LOG", "bad.mcap")
        .replace("name: \"turntable\"", "name: \"plate\"");
    let p = dir.join("bad.ron");
    std::fs::write(&p, bad).unwrap();
    let out = Command::new(bin())
        .args(["run", p.to_str().unwrap(), "--quiet"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("start_from") && err.contains("geometries") && err.contains("turntable"),
        "{err}"
    );
}

/// A truncated log is read as far as it is intact, with a message saying where it stops.
#[test]
fn truncated_log_reads_up_to_the_damage() {
    let dir = temp_dir("truncated");
    let scene = dir.join("two.ron");
    std::fs::write(&scene, GOOD).unwrap();
    let out = Command::new(bin())
        .args(["run", scene.to_str().unwrap(), "--quiet"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let log = dir.join("out.mcap");
    let full = soilbin_log::read_messages(&log, &[]).unwrap();
    assert!(full.damage.is_none());
    let bytes = std::fs::read(&log).unwrap();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let part = soilbin_log::read_messages(&cut, &[]).unwrap();
    let why = part.damage.expect("the cut must be noticed");
    assert!(
        part.read > 0 && part.read < full.read,
        "{} of {}",
        part.read,
        full.read
    );
    assert!(
        why.contains("truncated") && why.contains("messages"),
        "{why}"
    );
    let replay = Command::new(bin())
        .args(["replay", cut.to_str().unwrap()])
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&replay.stdout),
        String::from_utf8_lossy(&replay.stderr)
    );
    assert!(text.contains("truncated"), "{text}");
}

/// SIGTERM (as Ctrl-C) stops a run cleanly: exit 1, the simulated time reached in the message, and a
/// finished log (summary readable) that ends with a checkpoint one can restart from.
#[test]
fn sigterm_finishes_the_log() {
    let dir = temp_dir("sigterm");
    let scene = dir.join("long.ron");
    std::fs::write(
        &scene,
        POUR.replace("END", "50.0")
            .replace("START", "")
            .replace("LOG", "long.mcap"),
    )
    .unwrap();
    let child = Command::new(bin())
        .args(["run", scene.to_str().unwrap(), "--quiet"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let status = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("stopped by a signal at t ="), "{err}");
    let s = soilbin_log::read_summary(&dir.join("long.mcap")).unwrap();
    assert!(s.span_s.1 > 0.0 && s.span_s.1 < 50.0);
    assert!(s.topics.iter().any(|t| t.0 == "/checkpoint" && t.2 >= 1));
}

/// `soilbin mechanism` runs the shipped mechanism over a revolution (rapier multibody and the
/// kineto-static solver beside it): a log with /mechanism/state and the six plots; bad parameters and a bad soil-load CSV are answered with the field or line.
#[test]
fn mechanism_command() {
    let dir = temp_dir("mechanism");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/mechanism-reference.ron");
    let log = dir.join("m.mcap");
    let plots = dir.join("plots");
    let out = Command::new(bin())
        .args([
            "mechanism",
            scene.to_str().unwrap(),
            "--soil-load",
            "synthetic",
            "--out",
        ])
        .arg(&log)
        .arg("--plots")
        .arg(&plots)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("driving torque") && text.contains("power balance"),
        "{text}"
    );
    // the rapier multibody's drive torque against the kineto-static one, as printed
    let pct: f64 = text
        .split(" % of its peak")
        .next()
        .and_then(|a| a.rsplit('(').next())
        .and_then(|x| x.trim().parse().ok())
        .unwrap_or_else(|| panic!("no multibody comparison in {text}"));
    assert!(pct < 1.0, "rapier vs kineto-static: {pct} % of the peak");
    let s = soilbin_log::read_summary(&log).unwrap();
    assert!(
        s.topics
            .iter()
            .any(|t| t.0 == "/mechanism/state" && (700..=760).contains(&t.2)),
        "{:?}",
        s.topics
    );
    for f in [
        "trajectory",
        "ratios",
        "bearing_forces",
        "mesh_forces",
        "drive_torque",
        "support_reaction",
    ] {
        let p = plots.join(format!("{f}.png"));
        assert!(
            std::fs::metadata(&p)
                .map(|m| m.len() > 10_000)
                .unwrap_or(false),
            "{}",
            p.display()
        );
    }
    // a CSV soil load reproduces the same run when it holds the same numbers
    let csv = dir.join("soil.csv");
    std::fs::write(
        &csv,
        "carrier_angle_deg,fx_n,fy_n,torque_nm\n0,0,0,0\n216,0,0,0\n280,5,-3,0.5\nx,1,2,3\n",
    )
    .unwrap();
    let out = Command::new(bin())
        .args([
            "mechanism",
            scene.to_str().unwrap(),
            "--soil-load",
            csv.to_str().unwrap(),
            "--plots",
        ])
        .arg(&plots)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("soil.csv:5") && err.contains("carrier_angle_deg"),
        "{err}"
    );
    let bad = dir.join("bad.ron");
    std::fs::write(
        &bad,
        std::fs::read_to_string(&scene)
            .unwrap()
            .replace("deformation: 1.44", "deformation: 0.5"),
    )
    .unwrap();
    let out = Command::new(bin())
        .args(["mechanism", bad.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("gears.deformation") && err.contains("1/2") && err.contains("bad.ron:"),
        "{err}"
    );
}

/// A scene can include material files (a calibrated soil): their materials and interactions join the
/// scene's; a bad value is located in the included file; a name given twice is refused.
#[test]
fn material_includes() {
    let dir = temp_dir("includes");
    let soil = r#"// calibrated soil
Materials(
    materials: {
        "glass": Material(density: 2500.0, youngs_modulus: 4.8e7, poisson: 0.20),
    },
    interactions: [
        Interaction(between: ("glass", "glass"), restitution: 0.9, static_friction: 0.3,
                    rolling_friction: 0.01, surface_energy: 0.0),
    ],
)"#;
    std::fs::write(dir.join("glass.ron"), soil).unwrap();
    let scene = GOOD
        .replace(
            "        \"glass\": Material(density: 2500.0, youngs_modulus: 4.8e7, poisson: 0.20),\n",
            "",
        )
        .replace(
            "        Interaction(between: (\"glass\", \"glass\"), restitution: 0.9, static_friction: 0.3,\n                    rolling_friction: 0.01, surface_energy: 0.0),\n",
            "",
        )
        .replace("    seed: 1,\n", "    seed: 1,\n    includes: [\"glass.ron\"],\n");
    assert!(!scene.contains("\"glass\": Material") && scene.contains("includes"));
    let path = dir.join("with-include.ron");
    std::fs::write(&path, &scene).unwrap();
    let ls = soilbin_scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    assert!(ls.scene.materials.contains_key("glass") && ls.scene.interactions.len() == 2);
    assert!(ls.expanded.contains("calibrated soil"));
    build(&ls).unwrap_or_else(|e| panic!("{e}"));
    // a bad value in the include is reported in the include
    std::fs::write(
        dir.join("glass.ron"),
        soil.replace("restitution: 0.9", "restitution: 1.9"),
    )
    .unwrap();
    let err = soilbin_scene::load(&path).unwrap_err().to_string();
    assert!(
        err.contains("glass.ron:7") && err.contains("interactions[0].restitution"),
        "{err}"
    );
    // a material defined twice
    std::fs::write(
        dir.join("glass.ron"),
        soil.replace("\"glass\": Material", "\"steel\": Material"),
    )
    .unwrap();
    let err = soilbin_scene::load(&path).unwrap_err().to_string();
    assert!(
        err.contains("includes[0]") && err.contains("\"steel\" is defined both"),
        "{err}"
    );
    // a missing include
    std::fs::remove_file(dir.join("glass.ron")).unwrap();
    let err = soilbin_scene::load(&path).unwrap_err().to_string();
    assert!(
        err.contains("includes[0]") && err.contains("glass.ron"),
        "{err}"
    );
}

/// The mechanism's masses can be overridden field by field; a bad value names `masses.<field>` with
/// its line, and a planet share that does not fit inside m3 is refused.
#[test]
fn mechanism_masses_override() {
    let dir = temp_dir("masses");
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/mechanism-reference.ron"),
    )
    .unwrap();
    let model = |text: &str| {
        let p = dir.join("m.ron");
        std::fs::write(&p, text).unwrap();
        let lm = soilbin_scene::load_mechanism(&p).map_err(|e| e.to_string())?;
        soilbin_scene::mechanism_model(&lm).map_err(|e| e.to_string())
    };
    let m = model(&base).unwrap();
    assert_eq!(*m.solver.mass(), soilbin_mech::MassModel::default());
    assert_eq!(m.planet_mass, 0.41);
    let heavier = base.replace("arm_mass: 0.81,", "arm_mass: 1.2,");
    let m = model(&heavier).unwrap();
    assert_eq!(m.solver.mass().arm_mass, 1.2);
    assert_eq!(m.solver.mass().arm_inertia, 8.6e-3);
    let bad = base.replace("spring_rate: 2000.0,", "spring_rate: -5.0,");
    let msg = model(&bad).unwrap_err();
    assert!(
        msg.contains("masses.spring_rate") && msg.contains("-5"),
        "{msg}"
    );
    let line = base
        .lines()
        .position(|l| l.contains("spring_rate"))
        .unwrap()
        + 1;
    assert!(msg.contains(&format!(":{line}:")), "line {line}: {msg}");
    let bad = base.replace("planet_mass: 0.41,", "planet_mass: 0.9,");
    let msg = model(&bad).unwrap_err();
    assert!(msg.contains("masses.planet_mass"), "{msg}");
}

/// A log records its scene with each included material file's text after it
/// (`LoadedScene::expanded`); `parse_expanded` reads that back into the scene as loaded, which the
/// plain parser cannot (the responses of a `soilbin run` log, `soilbin.measure` in Python, read it).
#[test]
fn a_logged_scene_with_includes_reads_back_as_loaded() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for name in ["soil-bin-dense-calibrated.ron", "soil-bin-settle.ron"] {
        let ls = soilbin_scene::load(&root.join("scenes").join(name)).unwrap();
        assert!(ls.expanded.contains("// ---- included from "), "{name}");
        let log = Path::new("trial.mcap");
        let back =
            soilbin_scene::parse_expanded(log, &ls.expanded).unwrap_or_else(|e| panic!("{e}"));
        assert!(
            back == ls.scene,
            "{name}: the scene read back differs from the one loaded"
        );
        assert!(!back.interactions.is_empty() && !back.materials.is_empty());
        assert!(
            parse(log, &ls.expanded).is_err(),
            "{name}: the plain parser took it"
        );
        // a scene without includes reads back as itself
        let plain = soilbin_scene::parse_expanded(log, &ls.text).unwrap();
        assert!(plain.materials.is_empty() && plain.includes == ls.scene.includes);
    }
}

/// A calibrated material file warns a scene that includes it only when this build computes other
/// physics: another `soilbin_dem::PHYSICS_REVISION` where the file records one (whatever the commit),
/// else — for a file that records none — another commit.
#[test]
fn calibrated_files_warn_only_under_other_physics() {
    let dir = temp_dir("made-by");
    let shipped = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/materials/soil-calibrated.ron"),
    )
    .unwrap();
    let here = soilbin_dem::PHYSICS_REVISION;
    let line = shipped
        .lines()
        .find(|l| l.trim_start().starts_with("physics_revision:"))
        .expect("the shipped calibrated soil records its physics revision");
    let scene = r#"Scene(
    name: "made-by",
    seed: 1,
    time: Time(step: Rayleigh(fraction: 0.2), end: 0.01),
    materials: {},
    includes: ["soil.ron"],
    particles: [Particle(material: "soil", radius: 0.002, position: (0.0, 0.0, 0.0021))],
    geometries: [Geometry(name: "floor", material: "steel",
                          shape: Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 0.0, 1.0)))],
    output: Output(mcap: "out.mcap", frame_every: 1.0e-3),
)"#;
    let warnings = |made_by: &str| {
        let mat = shipped
            .replace(line, made_by)
            .replace("1d9cddab134a", "000000000000");
        std::fs::write(dir.join("soil.ron"), &mat).unwrap();
        std::fs::write(dir.join("scene.ron"), scene).unwrap();
        let ls = soilbin_scene::load(&dir.join("scene.ron")).unwrap_or_else(|e| panic!("{e}"));
        soilbin_scene::include_warnings(&ls)
    };
    // the same revision at another commit: quiet
    let same = format!("        physics_revision: Some({here}),");
    assert!(warnings(&same).is_empty(), "{:?}", warnings(&same));
    // another revision: warned, with both revisions named
    let other = format!("        physics_revision: Some({}),", here + 1);
    let w = warnings(&other);
    assert!(
        w.len() == 1 && w[0].contains(&format!("physics revision {}", here + 1)),
        "{w:?}"
    );
    // no revision, another commit: warned as before (a build outside git knows no commit)
    let w = warnings("");
    if soilbin_scene::GIT_COMMIT.is_some() {
        assert!(
            w.len() == 1 && w[0].contains("records no physics revision"),
            "{w:?}"
        );
    }
}
