//! Surface-energy calibration (issue 7), the reduced CI campaign (`calibration/ci-reduced.ron`:
//! 900 spheres of 4–5 mm, one seed per level). Claims: the angle of repose rises with surface
//! energy over the measured levels; the inversion is bracketed (the calibrated value lies inside the
//! measured range, levels where the funnel arched bound it from above); every trial leaves a scene and
//! a readable MCAP with its particle frames; the material file parses and carries the calibrated
//! value; a campaign with an impossible funnel is refused with its line.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_soilbin")
}

fn campaign_in(dir: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("calibration/ci-reduced.ron"))
        .unwrap()
        .replace(
            "\"../scenes/materials/soil.ron\"",
            &format!("{:?}", root.join("scenes/materials/soil.ron")),
        )
        .replace("\"../out/calibration/ci-reduced\"", "\"out\"");
    let p = dir.join("campaign.ron");
    std::fs::write(&p, edit(text)).unwrap();
    p
}

#[test]
fn reduced_campaign_brackets_and_inverts() {
    let dir = std::env::temp_dir().join(format!("soilbin-calibration-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let campaign = campaign_in(&dir, |t| t);
    let out = Command::new(bin())
        .args(["calibrate", campaign.to_str().unwrap(), "--quiet"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    println!("{stdout}");
    let gamma: f64 = stdout
        .split("calibrated surface energy ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no calibrated value in {stdout}"));
    let folder = dir.join("out");
    let csv = std::fs::read_to_string(folder.join("trials.csv")).unwrap();
    let mut levels: Vec<(f64, f64)> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|c| c[2] == "false")
        .map(|c| (c[0].parse().unwrap(), c[7].parse().unwrap()))
        .collect();
    levels.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert!(levels.len() >= 2, "{levels:?}");
    for w in levels.windows(2) {
        assert!(
            w[1].1 > w[0].1,
            "the angle must rise with surface energy: {levels:?}"
        );
    }
    let (lo, hi) = (levels[0].0, levels[levels.len() - 1].0);
    assert!(
        gamma > lo && gamma < hi,
        "calibrated {gamma} J/m² outside the measured {lo}–{hi}"
    );
    // the output folder is a campaign directory: every trial its scene and a log holding frames
    let st = Command::new(bin())
        .args(["campaign", "status", folder.to_str().unwrap()])
        .output()
        .unwrap();
    let status = String::from_utf8_lossy(&st.stdout);
    let trials = csv.lines().count() - 1;
    assert!(
        status.contains(&format!("{trials} trials: {trials} done")),
        "{status}"
    );
    let logs: Vec<PathBuf> = std::fs::read_dir(folder.join("trials"))
        .unwrap()
        .map(|e| e.unwrap().path().join("trial.mcap"))
        .collect();
    assert_eq!(logs.len(), trials);
    for l in &logs {
        assert!(l.with_file_name("scene.ron").exists(), "{}", l.display());
        let s = soilbin_log::read_summary(l).unwrap();
        assert!(
            s.topics.iter().any(|t| t.0 == "/particles" && t.2 >= 2),
            "{}",
            l.display()
        );
        assert_eq!(s.metadata["rest"]["at_rest"], "true", "{}", l.display());
    }
    // run again: every trial is found done, none is rerun, the answer is the same
    let again = Command::new(bin())
        .args(["calibrate", campaign.to_str().unwrap(), "--quiet"])
        .output()
        .unwrap();
    let again = String::from_utf8_lossy(&again.stdout);
    assert!(
        again.contains(&format!("calibrated surface energy {gamma} ")),
        "{again}"
    );
    assert_eq!(
        std::fs::read_to_string(folder.join("trials.csv")).unwrap(),
        csv
    );
    // the material file carries the value
    let mat = folder.join("ci-reduced-calibrated.ron");
    let text = std::fs::read_to_string(&mat).unwrap();
    let m: soilbin_scene::schema::MaterialsFile =
        soilbin_scene::parse::parse_as(&mat, &text).unwrap();
    let soil = m
        .interactions
        .iter()
        .find(|i| i.between == ("soil".into(), "soil".into()))
        .unwrap();
    assert!(
        (soil.surface_energy - gamma).abs() < 1e-3,
        "{}",
        soil.surface_energy
    );
    for f in ["table.md", "calibration.png"] {
        assert!(
            std::fs::metadata(folder.join(f))
                .map(|m| m.len() > 500)
                .unwrap_or(false),
            "{f}"
        );
    }
}

/// Runs `soilbin calibrate` on the reduced campaign edited by `edit` in a folder of its own, expects
/// it refused as bad input (exit 2) with the error at the line of `field`; returns the message and
/// the folder.
fn refused(name: &str, edit: impl Fn(String) -> String, field: &str) -> (String, PathBuf) {
    let dir =
        std::env::temp_dir().join(format!("soilbin-calibration-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let campaign = campaign_in(&dir, edit);
    let out = Command::new(bin())
        .args(["calibrate", campaign.to_str().unwrap(), "--quiet"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    let text = std::fs::read_to_string(&campaign).unwrap();
    let line = text.lines().position(|l| l.contains(field)).unwrap() + 1;
    assert!(err.contains(&format!(":{line}:")), "line {line}: {err}");
    (err, dir)
}

#[test]
fn impossible_funnel_is_refused_with_its_line() {
    let (err, _) = refused(
        "bad",
        |t| t.replace("outlet_diameter: 0.10", "outlet_diameter: 0.02"),
        "outlet_diameter",
    );
    assert!(
        err.contains("trial.funnel.outlet_diameter") && err.contains("4 mean particle diameters"),
        "{err}"
    );
}

/// A fill whose heap would reach the outlet is refused before anything runs, at its line: 2,000
/// spheres of 4–5 mm make a 50° heap about 0.128 m high, above the reduced funnel's 0.1 m outlet.
#[test]
fn a_buried_outlet_is_refused_with_its_line() {
    let (err, dir) = refused(
        "buried",
        |t| t.replace("count: 900", "count: 2000"),
        "outlet_height",
    );
    assert!(
        err.contains("trial.funnel.outlet_height") && err.contains("0.128 m high"),
        "{err}"
    );
    assert!(!dir.join("out").exists(), "nothing may run or be written");
}

/// The shipped calibration campaigns load and their trials build (the default one's 13,000-sphere
/// funnel trial included), without running them.
#[test]
fn shipped_calibration_campaigns_check() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for name in ["sweet-potato-soil.ron", "ci-reduced.ron"] {
        let c = soilbin_campaign::calibration::file::load_campaign(
            &root.join("calibration").join(name),
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let scene = soilbin_campaign::calibration::funnel::trial_scene(&c, 0.1, 1, "x.mcap");
        let text = ron::ser::to_string(&scene).unwrap();
        let ls = soilbin_scene::LoadedScene {
            path: root.join("calibration").join("trial.ron"),
            text: text.clone(),
            scene,
            expanded: text,
        };
        let built = soilbin_scene::build(&ls).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(
            built.sim.particles().len() as u64,
            c.def.trial.count,
            "{name}"
        );
    }
}

/// The funnel trial's stopping rule survives a restart (what lets a killed calibration trial
/// resume): run to rest straight, and stopped 0.2 s before that point — inside the window of rest
/// the rule looks back over — then continued from the checkpoint, the trial stops at the same step
/// and ends in the same checkpoint, bit for bit. The rule's checks travel in the checkpoint; without
/// them the continued run would need a further window of rest and stop later.
#[test]
fn a_funnel_trial_restarted_stops_where_the_straight_one_does() {
    use soilbin_campaign::scene_run::{open_scene, RunOptions, SceneRun};
    let dir = std::env::temp_dir().join(format!("soilbin-rest-restart-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let c = soilbin_campaign::calibration::file::load_campaign(&campaign_in(&dir, |t| t)).unwrap();
    let write = |name: &str, edit: &dyn Fn(&mut soilbin_scene::Scene)| {
        let mut scene =
            soilbin_campaign::calibration::funnel::trial_scene(&c, 0.0, 1, &format!("{name}.mcap"));
        edit(&mut scene);
        let p = dir.join(format!("{name}.ron"));
        std::fs::write(&p, ron::ser::to_string(&scene).unwrap()).unwrap();
        p
    };
    let run = |path: &Path, end: Option<f64>| {
        let setup = open_scene(path).unwrap_or_else(|e| panic!("{e}"));
        let options = RunOptions { out: None, end };
        let o = SceneRun::new(setup, &options)
            .unwrap()
            .run(&mut |_| {})
            .unwrap();
        assert!(o.stopped.is_none(), "{:?}", o.stopped);
        o
    };
    let last_checkpoint = |log: &Path| {
        soilbin_log::read_messages(log, &["/checkpoint"])
            .unwrap()
            .messages
            .last()
            .unwrap()
            .data
            .clone()
    };
    let straight = run(&write("straight", &|_| {}), None);
    let max_time = c.def.trial.max_time;
    assert!(
        straight.report.at_rest && straight.report.time < max_time - 0.5,
        "the reduced trial comes to rest well before {max_time} s: {:?}",
        straight.report.time
    );
    // where the run's time went: the engine's stages over the run, inside its wall clock, and the
    // rebuilds of a heap that is still pouring
    let engine = &straight.report.engine;
    assert!(engine.rebuilds > 0, "a pouring heap rebuilds its lists");
    assert!(engine.stages.pair_forces > std::time::Duration::ZERO);
    assert!(
        engine.stages.total().as_secs_f64() <= straight.report.wall_clock,
        "{engine:?} beyond {} s",
        straight.report.wall_clock
    );
    let line = straight.report.engine_line();
    // the rebuilds' counts and seconds, full, of the tool lists alone and the checks that decide them
    let st = &engine.stages;
    let parts = format!(
        "({} full {:.2} s, {} of the tool lists alone {:.2} s, the checks {:.2} s)",
        engine.rebuilds,
        st.rebuild.as_secs_f64(),
        engine.wall_rebuilds,
        st.wall_rebuild.as_secs_f64(),
        st.rebuild_check.as_secs_f64()
    );
    assert!(line.contains(&parts), "{line}");
    assert!(st.rebuild_check > std::time::Duration::ZERO, "{st:?}");
    let cut = straight.report.time - 0.2;
    let first = run(&write("first", &|_| {}), Some(cut));
    assert!(!first.report.at_rest && first.report.time < straight.report.time);
    let second = run(
        &write("second", &|s| s.start_from = Some("first.mcap".into())),
        None,
    );
    assert!(second.report.at_rest);
    assert_eq!(
        second.report.steps, straight.report.steps,
        "stopped at another step"
    );
    assert!(
        last_checkpoint(&second.log) == last_checkpoint(&straight.log),
        "the continued trial ends in another state"
    );
}
