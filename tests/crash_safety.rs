//! Crash safety (issue 17): a run killed with SIGKILL part-way, and a run that meets a full disk (the
//! file-size limit, `ulimit -f`), each leave a log that `replay` reads and a checkpoint that
//! `start_from` continues; the full disk stops the run with an error that says what happened.
#![cfg(unix)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_soilbin")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("soilbin-crash-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The small settling bed (1,800 spheres, 0.35 s) logging to `bed.mcap`, a checkpoint every 10 ms.
fn bed_scene(dir: &Path) -> PathBuf {
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let text = std::fs::read_to_string(scenes.join("soil-bed-settle-small.ron"))
        .unwrap()
        .replace("\"../out/soil-bed-settle-small.mcap\"", "\"bed.mcap\"")
        .replace(
            "probe_every: 1.0e-3)",
            "probe_every: 1.0e-3, checkpoint_every: Some(0.01))",
        );
    assert!(text.contains("checkpoint_every: Some(0.01)"));
    let path = dir.join("bed.ron");
    std::fs::write(&path, text).unwrap();
    path
}

/// The last checkpoint's time in `log`, read as `start_from` reads it (up to any damage).
fn last_checkpoint(log: &Path) -> Option<f64> {
    let read = soilbin_log::read_messages(log, &["/checkpoint"]).ok()?;
    read.messages.last().map(|m| m.time_s)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The log replays, and a scene restarting from it runs 5 ms on from its last checkpoint.
fn log_is_usable(dir: &Path, bed: &Path) {
    let log = dir.join("bed.mcap");
    let replay = Command::new(bin())
        .args(["replay", log.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(replay.status.code(), Some(0), "replay: {}", stderr(&replay));
    let t = last_checkpoint(&log).expect("a checkpoint in the log");
    let text = std::fs::read_to_string(bed)
        .unwrap()
        .replace("end: 0.35", &format!("end: {}", t + 0.005))
        .replace("\"bed.mcap\"", "\"restart.mcap\"")
        .replace(
            "    output: Output(",
            "    start_from: Some(\"bed.mcap\"),\n    output: Output(",
        );
    let restart = dir.join("restart.ron");
    std::fs::write(&restart, text).unwrap();
    let run = Command::new(bin())
        .args(["run", restart.to_str().unwrap(), "--quiet"])
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(0), "restart: {}", stderr(&run));
    let read = soilbin_log::read_messages(&dir.join("restart.mcap"), &["/diagnostics"]).unwrap();
    let first = read.messages.first().expect("diagnostics").time_s;
    assert!(
        (first - t).abs() < 1e-4,
        "the restart begins at the checkpoint's {t} s, not at {first} s"
    );
}

#[test]
fn a_run_killed_part_way_leaves_a_usable_log() {
    let dir = temp_dir("kill");
    let bed = bed_scene(&dir);
    let mut child = Command::new(bin())
        .args(["run", bed.to_str().unwrap(), "--quiet"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let log = dir.join("bed.mcap");
    let t0 = Instant::now();
    // kill once two checkpoints are on disk, while the run goes on writing
    while last_checkpoint(&log).is_none_or(|t| t < 0.015) {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it was killed"
        );
        assert!(t0.elapsed() < Duration::from_secs(120), "no checkpoint");
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL
    let status = child.wait().unwrap();
    assert!(!status.success(), "killed: {status:?}");
    log_is_usable(&dir, &bed);
}

#[test]
fn a_full_disk_stops_the_run_with_a_clear_error() {
    let dir = temp_dir("fsize");
    let bed = bed_scene(&dir);
    // 400 KiB: past the first checkpoint (about 300 kB into the log), short of the run's 1.5 MB
    // bash counts `ulimit -f` in KiB (POSIX sh in 512-byte blocks)
    let out = Command::new("bash")
        .current_dir(&dir)
        .args([
            "-c",
            &format!("ulimit -f 400 && exec {} run bed.ron --quiet", bin()),
        ])
        .output()
        .unwrap();
    let err = stderr(&out);
    assert_eq!(
        out.status.code(),
        Some(1),
        "an error exit, not a signal: {:?} {err}",
        out.status
    );
    assert!(
        err.contains("bed.mcap") && err.contains("File too large") && err.contains("ulimit -f"),
        "{err}"
    );
    assert!(std::fs::metadata(dir.join("bed.mcap")).unwrap().len() <= 400 * 1024);
    log_is_usable(&dir, &bed);
}
