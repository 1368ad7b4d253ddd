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

#[test]
fn a_job_array_with_a_cancelled_task_gives_the_local_answer() {
    if !slurm_up() {
        let required = std::env::var("SOILBIN_REQUIRE_SLURM").is_ok_and(|v| v == "1");
        assert!(
            !required,
            "SOILBIN_REQUIRE_SLURM=1 but no Slurm cluster answers sinfo"
        );
        eprintln!("skipped: no Slurm cluster answers sinfo (start one with .ci/slurm-up.sh)");
        return;
    }
    let root = temp_dir("slurm");
    let file = campaign_file(&root, "Grid(2)", "Table");
    let (local, array) = (root.join("local"), root.join("array"));
    for d in [&local, &array] {
        soilbin(&[
            "campaign",
            "plan",
            file.to_str().unwrap(),
            "--dir",
            d.to_str().unwrap(),
        ]);
    }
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
