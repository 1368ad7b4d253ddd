//! The fuzz corpus and every input the fuzzers found, replayed (issue 17): each file of
//! `fuzz/corpus/<target>/` (the shipped scenes, meshes, logs, tables) and of
//! `fuzz/regressions/<target>/` (the crashes, hangs and wrong messages found, each fixed) through the
//! same target function the AFL++ harness runs (`soilbin_fuzz`). Each must return, without a panic,
//! within a bound: a hang is a find too. Gates the build; the fuzzers themselves run in `.ci/fuzz.sh`.

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// The most one input may take: the slowest seed (building a two-way mechanism and restoring a log)
/// takes tens of milliseconds in release; a debug build is about 20 times slower.
const LIMIT: Duration = Duration::from_secs(20);

fn inputs(target: &str) -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    let mut files = Vec::new();
    for kind in ["corpus", "regressions"] {
        let Ok(dir) = std::fs::read_dir(root.join(kind).join(target)) else {
            continue;
        };
        files.extend(
            dir.filter_map(Result::ok)
                .map(|e| e.path())
                .filter(|p| p.is_file() && p.file_name().is_none_or(|n| n != "README.md")),
        );
    }
    files.sort();
    files
}

/// Runs one input on its own thread: Err with the panic's message, or with the time waited when it
/// did not return.
fn replay(target: &'static str, file: &Path) -> Result<(Duration, &'static str), String> {
    let data = std::fs::read(file).unwrap();
    let (tx, rx) = mpsc::channel();
    let t0 = Instant::now();
    std::thread::spawn(move || {
        let r = std::panic::catch_unwind(|| soilbin_fuzz::run(target, &data));
        let _ = tx.send(r.map_err(|p| {
            p.downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "a panic".into())
        }));
    });
    match rx.recv_timeout(LIMIT) {
        Ok(Ok(got)) => Ok((t0.elapsed(), got)),
        Ok(Err(msg)) => Err(format!("panicked: {msg}")),
        Err(_) => Err(format!("did not return within {LIMIT:?} (a hang)")),
    }
}

#[test]
fn every_corpus_and_regression_input_is_handled() {
    let mut failures = Vec::new();
    let mut seen = 0;
    for t in &soilbin_fuzz::TARGETS {
        let files = inputs(t.name);
        assert!(
            !files.is_empty(),
            "fuzz target {} has no corpus in fuzz/corpus/{}",
            t.name,
            t.name
        );
        let mut slowest = (Duration::ZERO, PathBuf::new());
        for f in &files {
            match replay(t.name, f) {
                Ok((took, got)) => {
                    println!("  {}: {got} ({took:?})", f.display());
                    if took > slowest.0 {
                        slowest = (took, f.clone());
                    }
                }
                Err(why) => failures.push(format!("{}: {why}", f.display())),
            }
            seen += 1;
        }
        println!(
            "{}: {} inputs, slowest {:?} ({})",
            t.name,
            files.len(),
            slowest.0,
            slowest.1.display()
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(seen >= 25, "{seen} inputs");
}
