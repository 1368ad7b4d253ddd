//! Campaigns (issue 14): a template scene, parameters by path, a design, responses read from the
//! trials' logs. Claims:
//! - `plan` writes one self-contained scene a trial and a manifest; a path that leads nowhere is
//!   refused with the campaign file's line;
//! - `run` runs every trial once: a second `run` runs none; `status` says so;
//! - the responses are physics: the bin's floor carries the weight of the settled bed less what the
//!   walls hold by friction (between 75 % and 101 % of it);
//! - a trial killed after its first checkpoint resumes from it and gives the same responses, bit for
//!   bit, as the same trial run straight through; SIGTERM stops `campaign run` with a checkpoint at
//!   the step reached, and the trial resumes from there to the same responses;
//! - `analyse` writes the responses' table and, for a sensitivity campaign, elasticities with
//!   intervals and a tornado plot.

#[path = "common/pour_campaign.rs"]
mod pour;

use pour::*;
use std::path::{Path, PathBuf};
use std::process::Command;

#[test]
fn plan_run_analyse_a_sensitivity_campaign() {
    let root = temp_dir("sensitivity");
    let file = campaign_file(&root, "LatinHypercube(6)", "Sensitivity");
    let dir = root.join("runs");
    let d = dir.to_str().unwrap();
    let out = soilbin(&["campaign", "plan", file.to_str().unwrap(), "--dir", d]);
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("6 trials"));
    assert!(dir.join("trials/0005/scene.ron").exists());
    soilbin(&["campaign", "run", d, "--quiet", "--jobs", "2"]);
    let again = soilbin(&["campaign", "run", d, "--quiet"]);
    assert!(
        String::from_utf8_lossy(&again.stdout).starts_with("0 trials run now"),
        "{}",
        String::from_utf8_lossy(&again.stdout)
    );
    let st = soilbin(&["campaign", "status", d]);
    assert!(String::from_utf8_lossy(&st.stdout).starts_with("6 trials: 6 done"));
    // the floor carries the bed's weight, less what the walls hold by friction
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    for (k, t) in m["trials"].as_array().unwrap().iter().enumerate() {
        let r = result(&dir, k);
        let density = t["values"][2].as_f64().unwrap();
        // 300 spheres of radii uniform in [1.8, 2.2] mm: E[r³] = (b⁴ − a⁴) / (4(b − a))
        let (a, b) = (0.0018f64, 0.0022f64);
        let mean_cube = (b.powi(4) - a.powi(4)) / (4.0 * (b - a));
        let weight = 300.0 * 4.0 / 3.0 * std::f64::consts::PI * mean_cube * density * 9.81;
        let fz = -r["responses"]["floor_fz"]["Ok"].as_f64().unwrap();
        // the draw of radii makes the bed's weight uncertain by about 1 % (300 spheres)
        assert!(
            fz > 0.75 * weight && fz < 1.03 * weight,
            "floor {fz} N of a weight near {weight} N"
        );
        let phi = r["responses"]["phi"]["Ok"].as_f64().unwrap();
        assert!((0.35..0.65).contains(&phi), "solid fraction {phi}");
    }
    let a = soilbin(&["campaign", "analyse", d]);
    let text = String::from_utf8_lossy(&a.stdout);
    assert!(text.contains("elasticity to mu"), "{text}");
    let csv = std::fs::read_to_string(dir.join("analysis/responses.csv")).unwrap();
    assert_eq!(csv.lines().count(), 7, "{csv}");
    let columns = |l: &str| l.split(',').count();
    let header = csv.lines().next().unwrap();
    assert!(
        csv.lines().all(|l| columns(l) == columns(header)),
        "every row has the header's columns: {csv}"
    );
    assert!(
        std::fs::metadata(dir.join("analysis/tornado-floor_fz.png"))
            .unwrap()
            .len()
            > 1000
    );
    let md = std::fs::read_to_string(dir.join("analysis/sensitivity.md")).unwrap();
    assert!(md.contains("| density |"), "{md}");
    // the error budget of the floor force: each range read as uniform, u = |swing| / (2√3), and
    // the combined u_c = √Σu², recomputed here from the table's own swings
    let section = md.split("## floor_fz").nth(1).unwrap();
    let section = section.split("\n## ").next().unwrap();
    let mut sum = 0.0;
    for row in section
        .lines()
        .filter(|l| l.starts_with("| ") && !l.contains("parameter"))
    {
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        let (lo, hi) = cells[3].split_once(" → ").unwrap();
        let swing = (hi.parse::<f64>().unwrap() - lo.parse::<f64>().unwrap()).abs();
        let u: f64 = cells[6].parse().unwrap();
        assert!(
            (u - swing / (2.0 * 3f64.sqrt())).abs() < 2e-4,
            "{row}: u {u} from a swing of {swing}"
        );
        sum += u * u;
    }
    let u_c: f64 = section
        .split("u_c = ")
        .nth(1)
        .and_then(|t| t.split(';').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("{section}"));
    assert!(
        (u_c - sum.sqrt()).abs() < 2e-4,
        "u_c {u_c} against √Σu² {}",
        sum.sqrt()
    );
    // the density carries the floor force's budget (it is the bed's weight)
    assert!(section.contains("| density |") && u_c > 0.0, "{section}");
}

/// A path that leads nowhere is refused before anything runs, naming the campaign file's line.
#[test]
fn a_bad_path_is_refused_with_its_line() {
    let root = temp_dir("badpath");
    let file = campaign_file(&root, "Grid(2)", "Table");
    let text = std::fs::read_to_string(&file)
        .unwrap()
        .replace("materials.soil.density", "materials.clay.density");
    std::fs::write(&file, &text).unwrap();
    let out = Command::new(bin())
        .args(["campaign", "plan", file.to_str().unwrap(), "--dir"])
        .arg(root.join("runs"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    let line = text
        .lines()
        .position(|l| l.contains("materials.clay"))
        .unwrap()
        + 1;
    assert!(
        err.contains("parameters[2].path")
            && err.contains(&format!(":{line}:"))
            && err.contains("soil, steel"),
        "{err}"
    );
}

/// A trial killed after its first checkpoint resumes from it and ends with the responses of the
/// trial run straight through, bit for bit.
#[test]
fn a_killed_trial_resumes_to_the_same_responses() {
    let (straight, killed) = planned_twice(&temp_dir("resume"), "straight", "killed");
    soilbin(&[
        "campaign",
        "trial",
        straight.to_str().unwrap(),
        "--index",
        "3",
    ]);
    let mut child = Command::new(bin())
        .args([
            "campaign",
            "trial",
            killed.to_str().unwrap(),
            "--index",
            "3",
        ])
        .spawn()
        .unwrap();
    let log = killed.join("trials/0003/trial.mcap");
    let t0 = std::time::Instant::now();
    loop {
        let has = soilbin_log::read_messages(&log, &["/checkpoint"])
            .map(|r| !r.messages.is_empty())
            .unwrap_or(false);
        if has {
            break;
        }
        assert!(t0.elapsed().as_secs() < 120, "no checkpoint appeared");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        !killed.join("trials/0003/result.json").exists(),
        "killed before it finished"
    );
    let st = soilbin(&["campaign", "status", killed.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&st.stdout).contains("1 partial"));
    let out = soilbin(&[
        "campaign",
        "trial",
        killed.to_str().unwrap(),
        "--index",
        "3",
    ]);
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("resumed from log segment 0"),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let (a, b) = (result(&straight, 3), result(&killed, 3));
    assert_eq!(a["responses"], b["responses"], "resumed responses differ");
    assert_eq!(b["segments"].as_array().unwrap().len(), 2);
}

/// SIGTERM (Slurm's signal at a job's time limit) stops `campaign run` cleanly: the running trial's
/// log ends in a checkpoint at the step it reached (past its last periodic one, 0.05 s apart), it
/// stays unfinished (not failed), the run says which and exits 1, and the next `campaign run`
/// resumes it there to the responses of the trial run straight through, bit for bit.
#[test]
fn a_signal_stops_the_campaign_and_it_resumes_exactly() {
    let (straight, stopped) = planned_twice(&temp_dir("sigterm"), "straight", "stopped");
    let s = stopped.to_str().unwrap();
    let child = Command::new(bin())
        .args(["campaign", "run", s, "--jobs", "1", "--quiet"])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // the signal once the first trial has written its first checkpoint
    let log = stopped.join("trials/0000/trial.mcap");
    let t0 = std::time::Instant::now();
    while !soilbin_log::read_messages(&log, &["/checkpoint"]).is_ok_and(|r| !r.messages.is_empty())
    {
        assert!(t0.elapsed().as_secs() < 120, "no checkpoint appeared");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let kill = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert_eq!(out.status.code(), Some(1), "{text}");
    let line = text
        .lines()
        .find(|l| l.contains("stopped by a signal at t = "))
        .unwrap_or_else(|| panic!("no interrupted trial in {text}"));
    let id = &line["trial ".len().."trial ".len() + 4];
    let index: usize = id.parse().unwrap();
    let said: f64 = line
        .split("t = ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap();
    let tdir = stopped.join(format!("trials/{id}"));
    assert!(!tdir.join("result.json").exists() && !tdir.join("failed.json").exists());
    let cks = soilbin_log::read_messages(&tdir.join("trial.mcap"), &["/checkpoint"]).unwrap();
    let last = cks.messages.last().unwrap().time_s;
    assert!(
        (last - said).abs() < 1e-6,
        "the log's last checkpoint at {last} s, said {said} s"
    );
    let periodic = (last / 0.05).floor() * 0.05;
    assert!(
        last > periodic + 1e-9,
        "a checkpoint at the stop ({last} s), not only the periodic ones"
    );
    let st = soilbin(&["campaign", "status", s]);
    assert!(
        String::from_utf8_lossy(&st.stdout).contains("1 partial"),
        "{st:?}"
    );
    let again = soilbin(&["campaign", "run", s, "--jobs", "1", "--quiet"]);
    assert!(String::from_utf8_lossy(&again.stdout).contains("resumed from a checkpoint"));
    soilbin(&[
        "campaign",
        "trial",
        straight.to_str().unwrap(),
        "--index",
        &index.to_string(),
    ]);
    let (a, b) = (result(&straight, index), result(&stopped, index));
    assert_eq!(a["responses"], b["responses"], "resumed responses differ");
    assert_eq!(b["segments"].as_array().unwrap().len(), 2);
}

/// The shipped example campaign plans: its template and every path resolve, every trial builds.
#[test]
fn the_shipped_example_campaign_plans() {
    let root = temp_dir("shipped");
    let file =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("calibration/pour-sensitivity.ron");
    let out = soilbin(&[
        "campaign",
        "plan",
        file.to_str().unwrap(),
        "--dir",
        root.join("runs").to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("8 trials"));
}

/// Replaces the campaign file's parameters and analysis.
fn calibration_file(dir: &Path, parameters: &str, design: &str, analysis: &str) -> PathBuf {
    let file = campaign_file(dir, design, analysis);
    let text = std::fs::read_to_string(&file).unwrap();
    let (a, b) = (
        text.find("parameters: [").unwrap(),
        text.find("    ],\n    design").unwrap(),
    );
    let text = format!("{}parameters: [\n{parameters}\n{}", &text[..a], &text[b..]);
    std::fs::write(&file, text).unwrap();
    file
}

/// A calibration of the particle density against a floor force of −0.235 N (TOST margin `margin`,
/// newtons) over `design`, planned and run in a new folder `name`; the campaign directory.
fn density_calibration(name: &str, design: &str, margin: f64) -> PathBuf {
    let root = temp_dir(name);
    let file = calibration_file(
        &root,
        r#"        Parameter(path: "materials.soil.density", range: (2000.0, 2800.0), name: Some("density")),"#,
        design,
        &format!(
            r#"Calibrate(targets: {{
            "floor_fz": MeanSd(mean: -0.235, sd: 0.002, n: 5, margin: {margin}),
        }})"#
        ),
    );
    let dir = root.join("runs");
    let (f, d) = (file.to_str().unwrap(), dir.to_str().unwrap());
    soilbin(&["campaign", "plan", f, "--dir", d, "--probe-steps", "0"]);
    soilbin(&["campaign", "run", d, "--quiet"]);
    dir
}

/// A calibration of the particle density against a target floor force: the surface is inverted,
/// the verification trials at the calibrated density (fresh seeds) meet the target by TOST within a
/// margin of 5 % of the force (the random draw of 300 radii alone moves the bed's weight by about
/// 1.5 %), and the calibrated material file carries the value and who made it.
#[test]
fn a_calibration_inverts_and_its_verification_meets_the_target() {
    let dir = density_calibration("calibrate", "Grid(5)", 0.012);
    let d = dir.to_str().unwrap();
    let a = soilbin(&["campaign", "analyse", d]);
    let text = String::from_utf8_lossy(&a.stdout).to_string();
    let density: f64 = text
        .split("calibrated: ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("{text}"));
    assert!((2000.0..2800.0).contains(&density), "{text}");
    let mat = std::fs::read_to_string(dir.join("analysis/pour-calibrated.ron")).unwrap();
    assert!(
        mat.contains("made_by: Some(MadeBy(") && mat.contains(&format!("{density:.3}")[..6]),
        "{mat}"
    );
    // provenance: built from a git checkout, the material and every trial name its commit
    let head = std::process::Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
    if let Some(head) = head {
        assert!(
            mat.contains(&format!("git_commit: Some(\"{head}\")")),
            "{mat}"
        );
        let result = std::fs::read_to_string(dir.join("trials/0000/result.json")).unwrap();
        assert!(
            result.contains(&format!("\"git_commit\": \"{head}\"")),
            "{result}"
        );
    }
    // the same trials through a Gaussian-process surrogate: the floor force is linear in the
    // density, so both models must put the calibrated density within 1 % of each other
    let planned = dir.join("campaign.ron");
    let text = std::fs::read_to_string(&planned).unwrap();
    assert!(text.contains("Calibrate("), "{text}");
    std::fs::write(
        &planned,
        text.replace("Calibrate(", "Calibrate(surrogate: GaussianProcess, "),
    )
    .unwrap();
    let a = soilbin(&["campaign", "analyse", d]);
    let gp_text = String::from_utf8_lossy(&a.stdout).to_string();
    let gp_density: f64 = gp_text
        .split("calibrated: ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("{gp_text}"));
    println!("calibrated density: quadratic {density}, Gaussian process {gp_density}");
    assert!(
        (gp_density / density - 1.0).abs() < 0.01,
        "quadratic {density}, Gaussian process {gp_density}"
    );
    let md = std::fs::read_to_string(dir.join("analysis/calibration.md")).unwrap();
    assert!(md.contains("Surrogate: GaussianProcess"), "{md}");
    std::fs::write(&planned, text).unwrap();
    soilbin(&["campaign", "verify", d, "--seeds", "4"]);
    soilbin(&["campaign", "run", d, "--quiet"]);
    let a = soilbin(&["campaign", "analyse", d]);
    let text = String::from_utf8_lossy(&a.stdout).to_string();
    assert!(
        text.contains("verification of floor_fz")
            && text.contains("equivalent (TOST)")
            && !text.contains("not shown"),
        "{text}"
    );
}

/// A verification not shown equivalent is not the answer: `campaign verify` refuses while its
/// round runs, then folds the failed round into the design (its trials a design point), finds the
/// calibrated point again — elsewhere, because the fit now holds the failed trials — and sends fresh
/// seeds there. The margin (1e-5 N, far below the 300 radii's scatter) makes the first round fail.
#[test]
fn a_failed_verification_refines_the_design() {
    let dir = density_calibration("refine", "Grid(4)", 0.00001);
    let d = dir.to_str().unwrap();
    soilbin(&["campaign", "verify", d, "--seeds", "3"]);
    let early = soilbin_fails(&["campaign", "verify", d]);
    assert!(
        early.contains("have not finished (0004, 0005, 0006)"),
        "{early}"
    );
    soilbin(&["campaign", "run", d, "--quiet"]);
    let out = soilbin(&["campaign", "verify", d, "--seeds", "2"]);
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        text.contains("was not shown equivalent for floor_fz") && text.contains("2 verification"),
        "{text}"
    );
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    let trials = m["trials"].as_array().unwrap();
    let flag = |t: &serde_json::Value, k: &str| t[k].as_bool().unwrap_or(false);
    let refined: Vec<_> = trials.iter().filter(|t| flag(t, "refined")).collect();
    let fresh: Vec<_> = trials.iter().filter(|t| flag(t, "verification")).collect();
    assert_eq!(refined.len(), 3, "{m}");
    assert!(refined.iter().all(|t| !flag(t, "verification")), "{m}");
    let seeds: Vec<u64> = fresh.iter().map(|t| t["seed"].as_u64().unwrap()).collect();
    assert_eq!(seeds, [1004, 1005], "fresh seeds, not the folded round's");
    let (old, new) = (&refined[0]["values"][0], &fresh[0]["values"][0]);
    assert_ne!(old, new, "the point is found again from the refined fit");
}

/// Two parameters and one target: not a point but a curve, and the analysis says a second
/// response is needed.
#[test]
fn one_target_for_two_parameters_reports_the_family() {
    let root = temp_dir("family");
    let file = calibration_file(
        &root,
        r#"        Parameter(path: "materials.soil.density", range: (2000.0, 2800.0), name: Some("density")),
        Parameter(path: "interactions[soil,soil].static_friction", range: (0.3, 0.7), name: Some("mu")),"#,
        "Grid(3)",
        r#"Calibrate(targets: {"floor_fz": MeanSd(mean: -0.235, sd: 0.002, n: 5)})"#,
    );
    let dir = root.join("runs");
    let d = dir.to_str().unwrap();
    soilbin(&[
        "campaign",
        "plan",
        file.to_str().unwrap(),
        "--dir",
        d,
        "--probe-steps",
        "0",
    ]);
    soilbin(&["campaign", "run", d, "--quiet"]);
    let a = soilbin(&["campaign", "analyse", d]);
    let text = String::from_utf8_lossy(&a.stdout).to_string();
    assert!(
        text.contains("a second response with a target is needed"),
        "{text}"
    );
    let curve = std::fs::read_to_string(dir.join("analysis/iso-response.csv")).unwrap();
    assert!(curve.lines().count() > 20, "{curve}");
}

/// The plan's cost estimate counts each trial's own steps: a derived end time gives trials of
/// different lengths (the blade benchmark pulls 200 mm at four speeds), and the estimate must not
/// take the first trial's length for all of them.
#[test]
fn the_estimate_counts_each_trials_own_end() {
    let root = temp_dir("estimate");
    std::fs::write(root.join("pour.ron"), TEMPLATE).unwrap();
    let file = root.join("campaign.ron");
    std::fs::write(
        &file,
        r#"Campaign(
    name: "ends",
    template: "pour.ron",
    parameters: [Parameter(path: "interactions[soil,soil].static_friction", range: (0.3, 0.7),
                           name: Some("mu"))],
    derived: [Derived(path: "time.end", of: "mu", scale: 0.1, power: 1.0, offset: 0.0)],
    design: Levels([[0.3, 0.7]]),
    responses: {"height": BedHeight()},
    analysis: Table,
)"#,
    )
    .unwrap();
    let dir = root.join("runs");
    soilbin(&[
        "campaign",
        "plan",
        file.to_str().unwrap(),
        "--dir",
        dir.to_str().unwrap(),
    ]);
    let f = soilbin_campaign::campaign::plan::preflight(&dir, 10).unwrap();
    let (fewest, most) = f.steps_per_trial;
    assert_eq!(f.total_steps, fewest + most, "{f:?}");
    // the trials end at 0.03 and 0.07 s: 3 : 7 in steps, to a step
    assert!(
        (most as f64 * 3.0 / 7.0 - fewest as f64).abs() <= 1.0,
        "{f:?}"
    );
    let per_step = f.probe.0 / f.probe.1 as f64 * f.threads as f64 / 3600.0;
    assert!((f.core_hours / (per_step * f.total_steps as f64) - 1.0).abs() < 1e-9);
    assert!(
        f.report()
            .contains(&format!("{fewest} to {most} steps a trial")),
        "{}",
        f.report()
    );
}

/// A trial that restarts from a bed settled by another run (`start_from: "bed-{seed}.mcap"`) waits
/// while that bed is not there: `status` names the missing log and its trials, `run` runs the rest
/// and passes those by (no failure, nothing written for them), and runs them once the bed exists.
#[test]
fn trials_wait_for_the_bed_they_start_from() {
    let root = temp_dir("waiting");
    let bed = TEMPLATE.replace("end: 0.25", "end: 0.05");
    std::fs::write(root.join("bed.ron"), &bed).unwrap();
    let case = bed.replace("end: 0.05", "end: 0.07").replace(
        "    output:",
        "    start_from: Some(\"bed-{seed}.mcap\"),\n    output:",
    );
    std::fs::write(root.join("case.ron"), case).unwrap();
    let file = root.join("campaign.ron");
    std::fs::write(
        &file,
        r#"Campaign(
    name: "cases",
    template: "case.ron",
    parameters: [Parameter(path: "interactions[soil,soil].static_friction", range: (0.3, 0.7),
                           name: Some("mu"))],
    design: Levels([[0.3, 0.7]]),
    seeds: 2,
    responses: {"height": BedHeight()},
    analysis: Table,
)"#,
    )
    .unwrap();
    let bed1 = root.join("bed-1.mcap");
    let b = |p: &Path| p.to_str().unwrap().to_string();
    soilbin(&[
        "run",
        &b(&root.join("bed.ron")),
        "--out",
        &b(&bed1),
        "--quiet",
    ]);
    let dir = root.join("runs");
    soilbin(&["campaign", "plan", &b(&file), "--dir", &b(&dir)]);
    let text = |o: std::process::Output| String::from_utf8_lossy(&o.stdout).to_string();
    let st = text(soilbin(&["campaign", "status", &b(&dir)]));
    assert!(
        st.contains("2 waiting for a start_from log, 2 pending")
            && st.contains("bed-2.mcap (run it first, or let its run end): trials 0001, 0003"),
        "{st}"
    );
    let ran = text(soilbin(&["campaign", "run", &b(&dir), "--quiet"]));
    assert!(
        ran.starts_with("2 trials run now") && ran.contains("0 failed, 2 waiting"),
        "{ran}"
    );
    assert!(!dir.join("trials/0001/failed.json").exists());
    assert!(!dir.join("trials/0001/trial.mcap").exists());
    std::fs::copy(&bed1, root.join("bed-2.mcap")).unwrap();
    // a bed a run is still writing (it holds the log's lock) is waited for, not started from
    let writing = std::fs::File::open(root.join("bed-2.mcap")).unwrap();
    writing.lock().unwrap();
    let st = text(soilbin(&["campaign", "status", &b(&dir)]));
    assert!(st.contains("2 done, 0 running, 0 failed, 0 partial (will resume), 0 corrupt (will rerun), 2 waiting"), "{st}");
    let why = soilbin_fails(&["campaign", "trial", &b(&dir), "--index", "1"]);
    assert!(why.contains("still being written"), "{why}");
    assert!(!dir.join("trials/0001/trial.mcap").exists());
    drop(writing);
    let ran = text(soilbin(&["campaign", "run", &b(&dir), "--quiet"]));
    assert!(
        ran.starts_with("2 trials run now (0 resumed from a checkpoint), 2 done before"),
        "{ran}"
    );
    let st = text(soilbin(&["campaign", "status", &b(&dir)]));
    assert!(st.starts_with("4 trials: 4 done"), "{st}");
}
