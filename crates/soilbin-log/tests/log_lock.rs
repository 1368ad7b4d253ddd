//! A log is locked while its run writes it: a second writer is refused (and does not empty it), and
//! a reader can tell a log in progress (`being_written`) from a finished one.

use soilbin_log::{being_written, read_messages, LogWriter, ParticleFrame, RunInfo};

type Res = Result<(), Box<dyn std::error::Error>>;

#[test]
fn a_log_in_progress_is_neither_overwritten_nor_taken_for_finished() -> Res {
    let path = std::env::temp_dir().join(format!("soilbin-lock-{}.mcap", std::process::id()));
    let _ = std::fs::remove_file(&path);
    assert!(!being_written(&path), "a missing log is not being written");
    let mut w = LogWriter::create(&path, &RunInfo::default())?;
    let f = ParticleFrame {
        positions: vec![[1.0, 2.0, 3.0]],
        radius: vec![0.5],
        speed: vec![0.0],
        material: vec![0.0],
        velocity: vec![[0.0, 0.0, 0.0]],
    };
    w.particles(0.5, &f)?;
    assert!(being_written(&path), "the writer holds the log");
    let second = LogWriter::create(&path, &RunInfo::default());
    let why = second
        .err()
        .ok_or("a second writer was let in")?
        .to_string();
    assert!(why.contains("another run is writing this log"), "{why}");
    w.finish()?;
    assert!(!being_written(&path), "a finished log is free");
    let m = read_messages(&path, &["/particles"])?.messages;
    assert_eq!(m.len(), 1, "the refused writer left the log whole");
    // a finished log may be written again
    LogWriter::create(&path, &RunInfo::default())?.finish()?;
    assert!(read_messages(&path, &["/particles"])?.messages.is_empty());
    let _ = std::fs::remove_file(&path);
    Ok(())
}
