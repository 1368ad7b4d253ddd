//! Hardening (issue 17): the defects found by trying soilbin as a new user would, each with the
//! test that failed on main before it was fixed — refusals that come at once with the figures, probes
//! checked against a restored state, messages that say what is wrong with a box or a cut-short file.

use soilbin_scene::{load, prepare};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_soilbin")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("soilbin-hardening-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A small factory-filled bin; COUNT, END, START and PROBES are replaced per test.
const BED: &str = r#"Scene(
    name: "bed",
    seed: 3,
    time: Time(step: Rayleigh(fraction: 0.2), end: END),
    materials: {
        "soil": Material(density: 2500.0, shear_modulus: 1.0e7, poisson: 0.3),
        "steel": Material(density: 7800.0, shear_modulus: 1.0e7, poisson: 0.3),
    },
    interactions: [
        Interaction(between: ("soil", "soil"), restitution: 0.5, static_friction: 0.5,
                    rolling_friction: 0.1, surface_energy: 0.2),
        Interaction(between: ("soil", "steel"), restitution: 0.5, static_friction: 0.5,
                    rolling_friction: 0.1),
    ],
    particles: [],
    factories: [
        Factory(name: "bed", material: "soil",
                region: Box(min: (0.0, 0.0, 0.0), max: (0.03, 0.03, 0.06)),
                radius: Uniform(min: 0.0018, max: 0.0022), count: COUNT),
    ],
    geometries: [
        Geometry(name: "bin", material: "steel",
                 shape: Box(min: (0.0, 0.0, 0.0), max: (0.03, 0.03, 0.08), open: [Top])),
    ],
    START
    output: Output(mcap: "LOG", frame_every: 0.01, probe_every: 0.002, probes: PROBES,
                   checkpoint_every: Some(0.01)),
)"#;

fn bed(count: &str, end: &str, start: &str, probes: &str, log: &str) -> String {
    BED.replace("COUNT", count)
        .replace("END", end)
        .replace("START", start)
        .replace("PROBES", probes)
        .replace("LOG", log)
}

/// Runs `soilbin CMD SCENE` (`--quiet` for `run`), killing it after `limit`: `None` when it had
/// to be killed.
fn soilbin(cmd: &str, scene: &Path, limit: Duration) -> (Option<Output>, Duration) {
    let t0 = Instant::now();
    let mut args = vec![cmd, scene.to_str().unwrap()];
    if cmd == "run" {
        args.push("--quiet");
    }
    let mut child = Command::new(bin())
        .args(&args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    loop {
        if child.try_wait().unwrap().is_some() {
            return (Some(child.wait_with_output().unwrap()), t0.elapsed());
        }
        if t0.elapsed() > limit {
            child.kill().ok();
            child.wait().ok();
            return (None, t0.elapsed());
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A count with extra zeros is refused by both `check` and `run` at once, with the particles and the
/// memory asked for against what the machine has; one that fits in memory but not in its region is
/// refused before the factory runs. On main (8fed9b8) both commands ran the factory for minutes.
#[test]
fn impossible_counts_are_refused_at_once_with_the_figures() {
    let dir = temp_dir("counts");
    for count in ["100000000", "4000000000"] {
        let p = dir.join(format!("bed-{count}.ron"));
        std::fs::write(&p, bed(count, "0.01", "", "[]", "bed.mcap")).unwrap();
        for cmd in ["check", "run"] {
            let (out, took) = soilbin(cmd, &p, Duration::from_secs(20));
            let out = out.unwrap_or_else(|| panic!("`soilbin {cmd}` with count {count} hung"));
            // a refusal reads the file and sums the factories: a second is generous even here
            assert!(took < Duration::from_secs(2), "{cmd} {count} took {took:?}");
            assert_eq!(
                out.status.code(),
                Some(2),
                "{cmd} {count}: {}",
                stderr(&out)
            );
            let err = stderr(&out);
            for f in [
                count,
                "GB of engine memory",
                "available",
                "factories[0]",
                "bed-",
            ] {
                assert!(err.contains(f), "{cmd} {count}: lacks `{f}`:\n{err}");
            }
        }
        assert!(
            !dir.join("bed.mcap").exists(),
            "a refused run writes no log"
        );
    }
    // fits in memory, not in the 30 × 30 × 60 mm region: refused by check, which never runs a factory
    let p = dir.join("overfull.ron");
    std::fs::write(&p, bed("100000", "0.01", "", "[]", "bed.mcap")).unwrap();
    let (out, took) = soilbin("check", &p, Duration::from_secs(20));
    let out = out.expect("check hung");
    assert!(took < Duration::from_secs(2), "{took:?}");
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    for f in [
        "asks for 100000 particles at once",
        "m³ of solid",
        "region",
        "64%",
    ] {
        assert!(err.contains(f), "lacks `{f}`:\n{err}");
    }
}

/// The plan of a scene (particles, memory, time step) comes without running a factory, and the memory
/// available is read from the machine (the cgroup's limit where there is one).
#[test]
fn a_scene_is_planned_before_anything_is_inserted() {
    let dir = temp_dir("plan");
    let p = dir.join("bed.ron");
    std::fs::write(&p, bed("400", "0.01", "", "[]", "bed.mcap")).unwrap();
    let ls = load(&p).unwrap();
    let prepared = prepare(&ls).unwrap();
    let plan = prepared.plan(&ls).unwrap();
    assert_eq!((plan.particles, plan.from_factories), (400, 400));
    assert_eq!(plan.bytes, 400.0 * soilbin_dem::PLANNED_BYTES_PER_PARTICLE);
    assert!(plan.time_step.dt > 0.0 && plan.time_step.rayleigh_fraction <= 0.2 + 1e-12);
    let available = soilbin_scene::machine::available_memory().expect("memory of this machine");
    assert!(available > 64 << 20, "{available} B");
}

/// A restart (`start_from`, `particles: []`) may list probes: their ids are checked against the
/// restored particles (and what the factories still add), not against the empty list. On main this
/// was refused with "expected a particle id below 0".
#[test]
fn probes_are_checked_against_the_restored_state() {
    let dir = temp_dir("probes");
    let write = |name: &str, text: String| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let first = write("first.ron", bed("200", "0.01", "", "[]", "first.mcap"));
    let (out, _) = soilbin("run", &first, Duration::from_secs(300));
    let out = out.unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let restart = |probes: &str, log: &str| {
        bed(
            "200",
            "0.02",
            "start_from: Some(\"first.mcap\"),",
            probes,
            log,
        )
    };
    let good = write("second.ron", restart("[0, 199]", "second.mcap"));
    for cmd in ["check", "run"] {
        let (out, _) = soilbin(cmd, &good, Duration::from_secs(300));
        let out = out.unwrap();
        assert_eq!(out.status.code(), Some(0), "{cmd}: {}", stderr(&out));
    }
    let read = soilbin_log::read_messages(&dir.join("second.mcap"), &["/particles/probe"]).unwrap();
    assert!(read.damage.is_none());
    // probes every 2 ms from 10 to 20 ms: both ids in each
    assert!(
        read.messages.len() >= 5,
        "{} probe records",
        read.messages.len()
    );
    let bad = write("bad.ron", restart("[0, 500]", "bad.mcap"));
    let (out, _) = soilbin("check", &bad, Duration::from_secs(60));
    let out = out.unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    for f in [
        "output.probes[1]",
        "found 500",
        "200 restored from start_from",
    ] {
        assert!(err.contains(f), "lacks `{f}`:\n{err}");
    }
}

/// An inverted factory box names the extent and both bounds, not `NaN`.
#[test]
fn an_inverted_box_says_which_bound_is_wrong() {
    let dir = temp_dir("box");
    let p = dir.join("inverted.ron");
    let text = bed("100", "0.01", "", "[]", "bed.mcap")
        .replace("max: (0.03, 0.03, 0.06)", "max: (-0.03, 0.03, 0.06)");
    std::fs::write(&p, text).unwrap();
    let (out, _) = soilbin("check", &p, Duration::from_secs(20));
    let out = out.unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(!err.contains("NaN"), "{err}");
    for f in ["factories[0]", "x extent", "-0.03", "min"] {
        assert!(err.contains(f), "lacks `{f}`:\n{err}");
    }
}

/// A file cut short anywhere inside its outer brackets is reported at its end as cut short (with
/// the innermost open bracket), never as an unknown field or a missing comma.
#[test]
fn a_cut_short_file_is_reported_as_such() {
    let full = bed("100", "0.01", "", "[]", "bed.mcap");
    let path = Path::new("cut.ron");
    let last_paren = full.rfind(')').unwrap();
    let mut cuts = 0;
    for (n, _) in full
        .char_indices()
        .step_by(37)
        .filter(|&(n, _)| n > 8 && n < last_paren)
    {
        let text = &full[..n];
        let e = soilbin_scene::parse(path, text).expect_err("a cut-short file parses");
        let msg = e.to_string();
        assert!(msg.contains("cut short"), "cut at {n}: {msg}");
        assert!(
            msg.contains("still open (opened at line"),
            "cut at {n}: {msg}"
        );
        assert_eq!(e.line, text.trim_end().lines().count(), "cut at {n}: {msg}");
        cuts += 1;
    }
    assert!(cuts > 20);
    // a whole file with a wrong field is still a wrong field
    let wrong = full.replace("seed: 3", "sed: 3");
    let msg = soilbin_scene::parse(path, &wrong).unwrap_err().to_string();
    assert!(msg.contains("sed") && !msg.contains("cut short"), "{msg}");
}

/// A campaign whose design and seeds would plan more trials than any study needs (a slip of the
/// keyboard) is refused when read, with the figures, before a folder is made.
#[test]
fn a_campaign_of_too_many_trials_is_refused_when_read() {
    let dir = temp_dir("campaign-size");
    std::fs::write(
        dir.join("bed.ron"),
        bed("100", "0.01", "", "[]", "bed.mcap"),
    )
    .unwrap();
    let campaign = r#"Campaign(
    name: "big",
    template: "bed.ron",
    parameters: [
        Parameter(path: "interactions[soil,soil].static_friction", range: (0.3, 0.7)),
    ],
    design: LatinHypercube(60000),
    seeds: 2,
    responses: { "height": BedHeight() },
    analysis: Table,
)"#;
    let path = dir.join("big.ron");
    std::fs::write(&path, campaign).unwrap();
    let err = soilbin_campaign::campaign::file::load_campaign_file(&path)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("design") && err.contains("120000 trials") && err.contains("at most 100000"),
        "{err}"
    );
    // one under the limit is read
    std::fs::write(&path, campaign.replace("60000", "50000")).unwrap();
    assert!(soilbin_campaign::campaign::file::load_campaign_file(&path).is_ok());
}

/// A path to a device, a folder or a fifo where a file is expected (an include, a restart's log, a
/// mesh, a log to replay) is refused at once, not read forever (`/dev/zero` never ends).
#[test]
fn devices_and_folders_named_as_files_are_refused_at_once() {
    let dir = temp_dir("devices");
    let base = bed("100", "0.01", "RESTART", "[]", "bed.mcap");
    let cases = [
        (
            "include",
            base.replace("    particles: [],", "    includes: [\"/dev/zero\"],\n    particles: [],"),
        ),
        (
            "start_from",
            base.replace("RESTART", "start_from: Some(\"/dev/zero\"),"),
        ),
        (
            "mesh",
            base.replace(
                "open: [Top])),",
                "open: [Top])),\n        Geometry(name: \"m\", material: \"steel\", shape: Mesh(stl: \"/dev/zero\")),",
            ),
        ),
        ("folder include", base.replace("    particles: [],", "    includes: [\"/\"],\n    particles: [],")),
    ];
    for (what, text) in cases {
        assert_ne!(text, base, "{what}: the scene was changed");
        let p = dir.join(format!("{}.ron", what.replace(' ', "-")));
        std::fs::write(&p, text.replace("RESTART", "")).unwrap();
        let (out, took) = soilbin("check", &p, Duration::from_secs(20));
        let out = out.unwrap_or_else(|| panic!("{what}: check hung"));
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{what}: {err}");
        assert!(err.contains("regular file"), "{what}: {err}");
        assert!(took < Duration::from_secs(2), "{what}: {took:?}");
    }
    let replay = Command::new(bin())
        .args(["replay", "/dev/zero"])
        .output()
        .unwrap();
    assert!(
        stderr(&replay).contains("regular file"),
        "{}",
        stderr(&replay)
    );
}
