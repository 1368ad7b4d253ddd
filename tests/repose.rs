//! `soilbin repose` on a log holding a synthetic 40° heap with an off-centre apex: the JSON answer gives
//! the angle within 0.5° for the mean and every view, and the human report lists the sectors.

use soilbin_cosim::repose::synthetic_heap;
use soilbin_log::{LogWriter, ParticleFrame, RunInfo};
use std::process::Command;

fn write_log(path: &std::path::Path, angle: f64) {
    let heap = synthetic_heap(angle, 0.07, 1.25e-3, 0.011, -0.004, 5);
    let mut w = LogWriter::create(path, &RunInfo::default()).unwrap();
    let f = ParticleFrame {
        positions: heap
            .iter()
            .map(|s| s.position.to_array().map(|x| x as f32))
            .collect(),
        radius: heap.iter().map(|s| s.radius as f32).collect(),
        speed: vec![0.0; heap.len()],
        material: vec![0.0; heap.len()],
        velocity: vec![],
    };
    w.particles(1.0, &f).unwrap();
    w.finish().unwrap();
}

#[test]
fn repose_command_on_a_synthetic_heap() {
    let dir = std::env::temp_dir().join(format!("soilbin-repose-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("heap.mcap");
    write_log(&log, 40.0);
    let out = Command::new(env!("CARGO_BIN_EXE_soilbin"))
        .args(["repose", log.to_str().unwrap(), "--json", "--plate-z", "0"])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let num = |key: &str| -> f64 {
        let at = text
            .find(&format!("\"{key}\":"))
            .unwrap_or_else(|| panic!("{key} in {text}"));
        let rest = &text[at + key.len() + 3..];
        let end = rest.find([',', '}']).unwrap();
        rest[..end].parse().unwrap()
    };
    assert!((num("mean_deg") - 40.0).abs() < 0.5, "{text}");
    for v in ["+x", "-x", "+y", "-y"] {
        assert!((num(v) - 40.0).abs() < 0.5, "{v}: {text}");
    }
    let human = Command::new(env!("CARGO_BIN_EXE_soilbin"))
        .args(["repose", log.to_str().unwrap(), "--plate-z", "0"])
        .output()
        .unwrap();
    let h = String::from_utf8_lossy(&human.stdout);
    assert!(
        h.contains("angle of repose") && h.contains("sector 23"),
        "{h}"
    );
}
