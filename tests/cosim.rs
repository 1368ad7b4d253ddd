//! Co-simulation, kinematic coupling (issue 6, reduced CI version of the paper's two scenes): a small
//! bed settles and checkpoints; the transplanting arm then starts from it and passes through the soil.
//! Claims: the soil acts on the arm only inside the working window (entry near 216°, exit by 340°), and
//! with the sign pattern of a resistance — up while the claw descends, down while it rises after the
//! lowest point (Fy reverses near 310°), along +x (this model's axes) while the claw sweeps back.

use std::path::Path;
use std::process::Command;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_soilbin")
}

#[test]
fn arm_through_a_settled_bed() {
    let dir = std::env::temp_dir().join(format!("soilbin-cosim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let settle = std::fs::read_to_string(scenes.join("soil-bed-settle-small.ron"))
        .unwrap()
        .replace("../out/soil-bed-settle-small.mcap", "settle.mcap");
    let arm = std::fs::read_to_string(scenes.join("transplanting-kinematic-small.ron"))
        .unwrap()
        .replace("../out/soil-bed-settle-small.mcap", "settle.mcap")
        .replace("../out/transplanting-kinematic-small.mcap", "arm.mcap");
    std::fs::write(dir.join("settle.ron"), settle).unwrap();
    std::fs::write(dir.join("arm.ron"), arm).unwrap();
    for scene in ["settle.ron", "arm.ron"] {
        let out = Command::new(bin())
            .args(["run", dir.join(scene).to_str().unwrap(), "--quiet"])
            .output()
            .unwrap();
        assert_eq!(
            out.status.code(),
            Some(0),
            "{scene}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let read = soilbin_log::read_messages(&dir.join("arm.mcap"), &["/soil_resistance"]).unwrap();
    let rows: Vec<[f64; 4]> = read
        .messages
        .iter()
        .map(|m| {
            let v: serde_json_like::Value = serde_json_like::parse(&m.data);
            [
                v.get("carrier_angle_deg"),
                v.get("fx_n"),
                v.get("fy_n"),
                v.get("torque_nm"),
            ]
        })
        .collect();
    assert!(rows.len() > 150, "{} samples", rows.len());
    let touching: Vec<&[f64; 4]> = rows.iter().filter(|r| r[1].hypot(r[2]) > 1.0).collect();
    let first = touching.first().unwrap()[0];
    assert!((212.0..226.0).contains(&first), "soil entry at {first}°");
    // after the exit (339°) only the few particles the claw lifted still touch it
    let peak = rows.iter().map(|r| r[1].hypot(r[2])).fold(0.0, f64::max);
    let after = rows
        .iter()
        .filter(|r| r[0] > 342.0)
        .map(|r| r[1].hypot(r[2]))
        .fold(0.0, f64::max);
    assert!(
        after < 0.1 * peak,
        "load after the exit {after} N of a peak {peak} N"
    );
    assert!(
        rows.iter()
            .filter(|r| r[0] < 212.0)
            .all(|r| r[1].hypot(r[2]) < 1e-9),
        "no load before entry"
    );
    let mean = |lo: f64, hi: f64, k: usize| {
        let v: Vec<f64> = rows
            .iter()
            .filter(|r| r[0] >= lo && r[0] <= hi)
            .map(|r| r[k])
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    assert!(mean(250.0, 290.0, 2) > 0.0, "Fy resists the descent");
    assert!(
        mean(315.0, 335.0, 2) < 0.0,
        "Fy reverses after the lowest point"
    );
    assert!(mean(270.0, 300.0, 1) > 0.0, "Fx resists the backward sweep");
    let state = soilbin_log::read_messages(&dir.join("arm.mcap"), &["/mechanism/state"]).unwrap();
    assert_eq!(state.messages.len(), read.messages.len());
}

/// A tiny reader for the flat JSON objects of the log (numbers only), so this test needs no JSON crate.
mod serde_json_like {
    pub struct Value(Vec<(String, f64)>);
    impl Value {
        pub fn get(&self, k: &str) -> f64 {
            self.0
                .iter()
                .find(|e| e.0 == k)
                .map(|e| e.1)
                .unwrap_or(f64::NAN)
        }
    }
    pub fn parse(data: &[u8]) -> Value {
        let s = String::from_utf8_lossy(data);
        let body = s.trim().trim_start_matches('{').trim_end_matches('}');
        let mut out = Vec::new();
        let mut depth = 0;
        let mut start = 0;
        let bytes: Vec<char> = body.chars().collect();
        let mut parts = Vec::new();
        for (i, c) in bytes.iter().enumerate() {
            match c {
                '[' => depth += 1,
                ']' => depth -= 1,
                ',' if depth == 0 => {
                    parts.push(bytes[start..i].iter().collect::<String>());
                    start = i + 1;
                }
                _ => {}
            }
        }
        parts.push(bytes[start..].iter().collect::<String>());
        for p in parts {
            if let Some((k, v)) = p.split_once(':') {
                if let Ok(x) = v.trim().parse::<f64>() {
                    out.push((k.trim().trim_matches('"').to_string(), x));
                }
            }
        }
        Value(out)
    }
}
