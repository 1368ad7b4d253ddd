//! The reduced campaign of the campaign tests: 300 spheres poured into a 50 mm bin, three
//! parameters, three responses.

use std::path::{Path, PathBuf};
use std::process::Command;

pub fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_soilbin")
}

pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("soilbin-campaign-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// 300 spheres poured into a 50 mm bin and settled for 0.25 s.
pub const TEMPLATE: &str = r#"Scene(
    name: "pour",
    seed: 1,
    time: Time(step: Rayleigh(fraction: 0.2), end: 0.25),
    materials: {
        "soil": Material(density: 2650.0, shear_modulus: 1.0e7, poisson: 0.3),
        "steel": Material(density: 7800.0, youngs_modulus: 2.0e11, poisson: 0.3),
    },
    interactions: [
        Interaction(between: ("soil", "soil"), restitution: 0.5, static_friction: 0.5,
                    rolling_friction: 0.1, surface_energy: 0.0),
        Interaction(between: ("soil", "steel"), restitution: 0.5, static_friction: 0.4,
                    rolling_friction: 0.05, surface_energy: 0.0),
    ],
    factories: [Factory(name: "fill", material: "soil",
        region: Box(min: (-0.022, -0.022, 0.005), max: (0.022, 0.022, 0.06)),
        radius: Uniform(min: 0.0018, max: 0.0022), count: Some(300))],
    geometries: [Geometry(name: "bin", material: "steel",
        shape: Box(min: (-0.025, -0.025, 0.0), max: (0.025, 0.025, 0.08), open: [Top]))],
    output: Output(mcap: "pour.mcap", frame_every: 0.05, probe_every: Some(0.002)),
)"#;

pub fn campaign_file(dir: &Path, design: &str, analysis: &str) -> PathBuf {
    std::fs::write(dir.join("pour.ron"), TEMPLATE).unwrap();
    let text = format!(
        r#"Campaign(
    name: "pour",
    template: "pour.ron",
    parameters: [
        Parameter(path: "interactions[soil,soil].static_friction", range: (0.3, 0.7), name: Some("mu")),
        Parameter(path: "interactions[soil,steel].static_friction", range: (0.2, 0.6), name: Some("mu_wall")),
        Parameter(path: "materials.soil.density", range: (2000.0, 2800.0), name: Some("density")),
    ],
    design: {design},
    checkpoint_every: Some(0.05),
    responses: {{
        "floor_fz": Series(topic: "/geometry/bin/wrench", field: "force_n_z", stat: Mean,
                           window: Time(0.2, 0.25)),
        "height": BedHeight(),
        "phi": SolidFraction(min: (-0.02, -0.02, 0.0), max: (0.02, 0.02, 0.01)),
    }},
    analysis: {analysis},
)"#
    );
    let p = dir.join("campaign.ron");
    std::fs::write(&p, text).unwrap();
    p
}

/// The `Grid(2)` campaign planned twice, into `root/a` and `root/b` (a run to compare with another).
pub fn planned_twice(root: &Path, a: &str, b: &str) -> (PathBuf, PathBuf) {
    let file = campaign_file(root, "Grid(2)", "Table");
    let (a, b) = (root.join(a), root.join(b));
    for d in [&a, &b] {
        soilbin(&[
            "campaign",
            "plan",
            file.to_str().unwrap(),
            "--dir",
            d.to_str().unwrap(),
        ]);
    }
    (a, b)
}

pub fn soilbin(args: &[&str]) -> std::process::Output {
    let out = Command::new(bin()).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "soilbin {args:?}: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

pub fn result(dir: &Path, k: usize) -> serde_json::Value {
    let p = dir.join(format!("trials/{k:04}/result.json"));
    let text = std::fs::read_to_string(&p).unwrap_or_else(|_| panic!("{}", p.display()));
    serde_json::from_str(&text).unwrap()
}

/// Runs soilbin expecting it to fail; its stderr.
#[allow(dead_code)]
pub fn soilbin_fails(args: &[&str]) -> String {
    let out = Command::new(bin()).args(args).output().unwrap();
    assert!(!out.status.success(), "soilbin {args:?} should have failed");
    String::from_utf8_lossy(&out.stderr).to_string()
}

/// The number of trials a campaign directory's manifest plans.
#[allow(dead_code)]
pub fn trial_count(dir: &Path) -> usize {
    let text = std::fs::read_to_string(dir.join("manifest.json")).unwrap();
    let m: serde_json::Value = serde_json::from_str(&text).unwrap();
    m["trials"].as_array().unwrap().len()
}
