//! Campaigns on a real Slurm cluster (issue 14): the reduced campaign submitted as a job array of
//! eight tasks (two at a time), one task cancelled with `scancel` once its trial has written its
//! first checkpoint, the array resubmitted. Claim: every trial's responses equal, bit for bit, those
//! of the same campaign run here with `campaign run`; the cancelled trial resumed from its log.
//!
//! Needs a Slurm cluster answering `sinfo` (`.ci/slurm-up.sh` starts one on this machine). Without
//! one the test says so and passes, unless `SOILBIN_REQUIRE_SLURM=1` (CI sets it) makes it fail.

#[path = "common/pour_campaign.rs"]
mod pour;

use pour::*;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

fn slurm_up() -> bool {
    Command::new("sinfo")
        .args(["-h", "-o", "%T"])
        .output()
        .map(|o| {
            let s = String::from_utf8_lossy(&o.stdout);
            o.status.success() && (s.contains("idle") || s.contains("mix") || s.contains("alloc"))
        })
        .unwrap_or(false)
}

/// Waits until no task of `job` is queued or running.
fn wait_for(job: &str) {
    let t0 = Instant::now();
    loop {
        let out = Command::new("squeue")
            .args(["-h", "-j", job])
            .output()
            .expect("squeue");
        if String::from_utf8_lossy(&out.stdout).trim().is_empty() {
            return;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(600),
            "job {job} did not end"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
}

fn submit(dir: &Path) -> String {
    let out = soilbin(&[
        "campaign",
        "submit",
        dir.to_str().unwrap(),
        "--slurm",
        "--max-running",
        "2",
    ]);
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    text.lines()
        .find_map(|l| l.strip_prefix("submitted job "))
        .unwrap_or_else(|| panic!("no job id in {text}"))
        .trim()
        .to_string()
}

/// The job records of `job` from the cluster's jobcomp/filetxt log.
fn job_records(job: &str) -> Vec<String> {
    let cfg = Command::new("scontrol")
        .args(["show", "config"])
        .output()
        .unwrap();
    let cfg = String::from_utf8_lossy(&cfg.stdout);
    let Some(path) = cfg
        .lines()
        .find(|l| l.starts_with("JobCompLoc"))
        .and_then(|l| l.split('=').nth(1))
        .map(str::trim)
    else {
        return vec![];
    };
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .lines()
        .filter(|l| l.contains(&format!("ArrayJobId={job} ")))
        .map(str::to_string)
        .collect()
}

/// True when a cluster answers; false (the test skipped, said so) when none does and none is
/// required.
fn cluster_or_skip() -> bool {
    if slurm_up() {
        return true;
    }
    let required = std::env::var("SOILBIN_REQUIRE_SLURM").is_ok_and(|v| v == "1");
    assert!(
        !required,
        "SOILBIN_REQUIRE_SLURM=1 but no Slurm cluster answers sinfo"
    );
    eprintln!("skipped: no Slurm cluster answers sinfo (start one with .ci/slurm-up.sh)");
    false
}

#[test]
fn a_job_array_with_a_cancelled_task_gives_the_local_answer() {
    if !cluster_or_skip() {
        return;
    }
    let (local, array) = planned_twice(&temp_dir("slurm"), "local", "array");
    soilbin(&[
        "campaign",
        "run",
        local.to_str().unwrap(),
        "--quiet",
        "--jobs",
        "2",
    ]);
    let job = submit(&array);
    // cancel the first trial seen with a checkpoint and no result yet
    let t0 = Instant::now();
    let cancelled = 'watch: loop {
        for k in 0..8 {
            let t = array.join(format!("trials/{k:04}"));
            let started = soilbin_log::read_messages(&t.join("trial.mcap"), &["/checkpoint"])
                .map(|r| !r.messages.is_empty())
                .unwrap_or(false);
            if started && !t.join("result.json").exists() {
                let ok = Command::new("scancel")
                    .arg(format!("{job}_{k}"))
                    .status()
                    .unwrap();
                assert!(ok.success());
                break 'watch k;
            }
        }
        assert!(
            t0.elapsed() < Duration::from_secs(600),
            "no trial ever checkpointed"
        );
        std::thread::sleep(Duration::from_millis(10));
    };
    wait_for(&job);
    let st = soilbin(&["campaign", "status", array.to_str().unwrap()]);
    let st = String::from_utf8_lossy(&st.stdout).to_string();
    assert!(
        !array
            .join(format!("trials/{cancelled:04}/result.json"))
            .exists(),
        "the cancelled trial {cancelled} finished anyway: {st}"
    );
    println!("after the cancel: {st}");
    let again = submit(&array);
    wait_for(&again);
    let st = soilbin(&["campaign", "status", array.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&st.stdout).starts_with("8 trials: 8 done"));
    for k in 0..8 {
        let (a, b) = (result(&local, k), result(&array, k));
        assert_eq!(a["responses"], b["responses"], "trial {k}");
    }
    let resumed = result(&array, cancelled);
    assert_eq!(
        resumed["segments"].as_array().unwrap().len(),
        2,
        "{resumed}"
    );
    for r in job_records(&job).iter().chain(&job_records(&again)) {
        println!("{r}");
    }
}

/// `soilbin calibrate --slurm`: the reduced calibration's rounds (three levels, then the
/// verification) each a job array waited for; its trials, fit and calibrated value equal those of
/// the same calibration run here, bit for bit (the wall-clock columns aside).
#[test]
fn a_calibration_on_slurm_gives_the_local_answer() {
    if !cluster_or_skip() {
        return;
    }
    let root = temp_dir("slurm-calibration");
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(repo.join("calibration/ci-reduced.ron"))
        .unwrap()
        .replace(
            "\"../scenes/materials/soil.ron\"",
            &format!("{:?}", repo.join("scenes/materials/soil.ron")),
        );
    let mut csv = Vec::new();
    for (name, extra) in [
        ("local", vec![]),
        ("array", vec!["--slurm", "--max-running", "2"]),
    ] {
        let file = root.join(format!("{name}.ron"));
        let out = root.join(name);
        std::fs::write(
            &file,
            text.replace("\"../out/calibration/ci-reduced\"", &format!("{out:?}")),
        )
        .unwrap();
        let mut args = vec!["calibrate", file.to_str().unwrap(), "--quiet"];
        args.extend(extra);
        let o = soilbin(&args);
        println!("{name}: {}", String::from_utf8_lossy(&o.stdout));
        let table = std::fs::read_to_string(out.join("trials.csv")).unwrap();
        // every column but the wall-clock ones (wall_s, particle_steps_per_s)
        let cols: Vec<String> = table
            .lines()
            .map(|l| {
                let c: Vec<&str> = l.split(',').collect();
                [&c[..13], &c[15..]].concat().join(",")
            })
            .collect();
        csv.push(cols);
    }
    assert!(csv[0].len() >= 4, "{:?}", csv[0]);
    assert_eq!(
        csv[0], csv[1],
        "the array's trials differ from the local ones"
    );
    let st = soilbin(&["campaign", "status", root.join("array").to_str().unwrap()]);
    let st = String::from_utf8_lossy(&st.stdout).to_string();
    assert!(
        st.contains(&format!("{0} trials: {0} done", csv[1].len() - 1)),
        "{st}"
    );
    let scripts = std::fs::read_to_string(root.join("array/slurm/campaign.sbatch")).unwrap();
    assert!(scripts.contains("#SBATCH --array="), "{scripts}");
}
