//! Virtual soil tests (issue 15, docs/validation.md): the reduced direct shear boxes of
//! `scenes/validation/ci/`, run as campaigns through the binary and analysed by the library.
//!
//! - The soil–steel interface: every load on the plate passes through sphere–plate contacts, each
//!   with |F_t| ≤ μ_w F_n (no soil–steel cohesion), so at every sample |F_x| ≤ μ_w F_z on the plate:
//!   a bound that holds exactly, checked on the log. Once the plate slides under the soil nearly all
//!   contacts slip, so the ultimate interface angle approaches atan μ_w = 26.6° from below, with no
//!   adhesion.
//! - The soil: the servo holds the platen's load; the shear strength rises with the normal stress;
//!   the soil is stronger than its interface with steel (φ > δ).
//! - The blade: its steady draft in the reduced bed lies between the plane-strain wedge on its width
//!   (no side resistance: below what a narrow tine meets) and McKyes & Ali's crescents on planar
//!   wedges (which overestimate at this soil's φ and δ, docs/validation.md), both fed the reduced
//!   shear boxes' strength and the bed's density; the soil slides up the face (lift > 0); and it
//!   lies below Godwin & O'Dogherty's tine fed the peak envelopes (an upper-bound mechanism with
//!   associated flow on the soil's strongest state; 43.7 N against 46.8 N here, 2026-12-24).
//!
//! Each campaign runs once per test binary (the blade needs both shear boxes).

#[path = "common/pour_campaign.rs"]
#[allow(dead_code)] // the pour template and campaign file are the campaign tests'
mod pour_campaign;

use pour_campaign::{result, soilbin, temp_dir};
use soilbin_campaign::campaign::analysis::analyse;
use soilbin_campaign::campaign::mohr::Envelope;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/validation/ci")
}

/// Plans, runs and analyses a campaign; returns its directory and its envelopes.
fn run_campaign(file: &str, name: &str) -> (PathBuf, Vec<Envelope>) {
    let dir = temp_dir(name);
    let d = dir.to_str().unwrap();
    let f = root().join(file);
    soilbin(&["campaign", "plan", f.to_str().unwrap(), "--dir", d]);
    soilbin(&["campaign", "run", d, "--jobs", "2"]);
    let a = analyse(&dir).unwrap();
    assert_eq!(a.finished.0, a.finished.1, "every trial of {file} finished");
    (dir, a.envelopes)
}

static STEEL: OnceLock<(PathBuf, Vec<Envelope>)> = OnceLock::new();
static SOIL: OnceLock<(PathBuf, Vec<Envelope>)> = OnceLock::new();

fn steel() -> &'static (PathBuf, Vec<Envelope>) {
    STEEL.get_or_init(|| run_campaign("shear-box-steel-interface.ron", "shear-steel"))
}

fn soil() -> &'static (PathBuf, Vec<Envelope>) {
    SOIL.get_or_init(|| run_campaign("shear-box-soil.ron", "shear-soil"))
}

fn envelope<'a>(e: &'a [Envelope], name: &str) -> &'a Envelope {
    e.iter().find(|e| e.name == name).unwrap()
}

/// The platen's mean force over the shear within 3 % of its load, for every trial.
fn servo_held(dir: &Path, loads: &[f64]) {
    for (k, load) in loads.iter().enumerate() {
        let r = result(dir, k);
        let fz = r["responses"]["platen_fz"]["Ok"].as_f64().unwrap();
        assert!(
            (fz - load).abs() < 0.03 * load,
            "trial {k}: the platen held {fz} N of its {load} N"
        );
    }
}

#[test]
fn the_steel_interface_slides_at_its_contact_friction() {
    let (dir, env) = steel();
    let (dir, env) = (dir.clone(), env.clone());
    servo_held(&dir, &[2.0, 16.0, 30.0]);
    // the exact bound on the plate's own wrench, every sample of every trial
    let mu_w = 0.5;
    for k in 0..3 {
        let log = dir.join(format!("trials/{k:04}/trial.mcap"));
        let read = soilbin_log::read_messages(&log, &["/geometry/plate/wrench"]).unwrap();
        let mut sliding = 0;
        for m in &read.messages {
            let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            let (fx, fz) = (
                v["force_n"][0].as_f64().unwrap(),
                v["force_n"][2].as_f64().unwrap(),
            );
            // the soil only pushes on the plate (down): no soil–steel cohesion
            assert!(
                fz <= 1e-12,
                "trial {k} t = {}: the plate pulled up, Fz {fz} N",
                m.time_s
            );
            assert!(
                fx.abs() <= mu_w * fz.abs() * (1.0 + 1e-9) + 1e-12,
                "trial {k} t = {}: |Fx| {fx} N above μ_w |Fz| = {} N",
                m.time_s,
                mu_w * fz.abs()
            );
            if fz < 0.0 && fx.abs() > 0.8 * mu_w * fz.abs() {
                sliding += 1;
            }
        }
        assert!(sliding > 100, "trial {k}: the plate never slid ({sliding})");
    }
    let ult = envelope(&env, "ultimate");
    let delta_max = mu_w.atan().to_degrees();
    assert!(
        ult.angle_deg.0 > 0.8 * delta_max && ult.angle_deg.1 <= delta_max,
        "interface angle {:?} against atan μ_w = {delta_max:.2}°",
        ult.angle_deg
    );
    assert!(
        ult.cohesion.0.abs() < ult.cohesion.1.max(100.0),
        "no soil–steel adhesion expected: {:?} Pa",
        ult.cohesion
    );
}

#[test]
fn the_soil_is_stronger_than_its_interface_with_steel() {
    let (dir, env) = soil();
    let (dir, env) = (dir.clone(), env.clone());
    servo_held(&dir, &[2.0, 16.0, 30.0]);
    let tau: Vec<f64> = (0..3)
        .map(|k| {
            result(&dir, k)["responses"]["tau_peak"]["Ok"]
                .as_f64()
                .unwrap()
        })
        .collect();
    assert!(
        tau[0] < tau[1] && tau[1] < tau[2],
        "peak shear stress rises with the load: {tau:?} Pa"
    );
    let peak = envelope(&env, "peak");
    let delta_max = 0.5f64.atan().to_degrees();
    assert!(
        peak.angle_deg.0 > delta_max && peak.angle_deg.0 < 65.0,
        "soil friction angle {:?}",
        peak.angle_deg
    );
    assert!(peak.r2 > 0.9, "{peak:?}");
}

#[test]
fn the_reduced_blade_lies_between_the_plane_and_the_crescent_wedges() {
    // the bed first, where the blade scene's start_from finds it (seed 1)
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let bed = repo.join("out/validation/ci/blade-bed-1.mcap");
    let scene = root().join("blade-bed.ron");
    soilbin(&[
        "run",
        scene.to_str().unwrap(),
        "--quiet",
        "--out",
        bed.to_str().unwrap(),
    ]);
    let (blade, _) = run_campaign("blade-60-cases.ron", "blade");
    let rho = soilbin_campaign::validation::campaign_mean(&blade, "rho").unwrap();
    assert!(
        (900.0..1800.0).contains(&rho),
        "bed bulk density {rho} kg/m³"
    );
    let s = soilbin_campaign::validation::strength(&soil().0, &steel().0, rho).unwrap();
    let cases =
        soilbin_campaign::validation::blade_cases(&blade, 0.06, &s.soil, s.critical.as_ref())
            .unwrap();
    assert_eq!(cases.len(), 1);
    let c = &cases[0];
    assert!(
        (0.04..0.06).contains(&c.depth_m),
        "depth {} m below the measured surface",
        c.depth_m
    );
    let tine = soilbin_soil::Tine {
        width_m: 0.06,
        depth_m: c.depth_m,
        rake_deg: 90.0,
    };
    let plane = soilbin_soil::tine::wedge_2d(&tine, &s.soil, c.speed_m_s, 9.81).unwrap();
    assert!(
        c.draft.mean > plane.draft_n && c.draft.mean < c.model.draft_n,
        "steady draft {} N outside the bracket of the plane-strain wedge {} N and the crescents {} N \
         (soil {:?})",
        c.draft.mean,
        plane.draft_n,
        c.model.draft_n,
        s.soil
    );
    assert!(
        c.lift.mean > 0.0,
        "the soil slides up the face: lift {:?}",
        c.lift
    );
    // Godwin & O'Dogherty fed the peak envelopes, an upper-bound mechanism with associated flow
    // on the soil's strongest state, lies above the DEM (0.36–0.69 of it in the full-size cases, beds 2 and 3)
    assert!(
        c.draft.mean < c.godwin.draft_n,
        "steady draft {} N above Godwin & O'Dogherty's {:?}",
        c.draft.mean,
        c.godwin
    );
    // the curved failure carries less than the plane, with and without the sides
    let spiral = soilbin_soil::log_spiral::passive_2d(&tine, &s.soil, 9.81).unwrap();
    assert!(
        spiral.draft_n < plane.static_draft_n,
        "{spiral:?} {plane:?}"
    );
    assert!(
        c.log_spiral.draft_n > spiral.draft_n && c.log_spiral.draft_n < c.model.static_draft_n,
        "the log-spiral tine {:?} against the plane's {:?}",
        c.log_spiral,
        c.model
    );
    // the critical state (the ultimate envelopes, flow at constant volume) is weaker than the peak
    let cs = s.critical.expect("both boxes have an ultimate envelope");
    assert!(cs.friction_angle_deg < s.soil.friction_angle_deg, "{cs:?}");
    let cs_tine = c.critical.expect("and so a critical-state tine");
    assert!(cs_tine.draft_n < c.log_spiral.draft_n, "{cs_tine:?}");
    // and the DEM's draft within the issue's ±25 % of the curved-failure tine (its static part:
    // the soil's acceleration at 0.5 m/s is in the DEM's figure, not in the model's)
    let ratio = c.draft.mean / c.log_spiral.draft_n;
    assert!(
        (0.75..1.25).contains(&ratio),
        "steady draft {} N is {ratio:.3} of the log-spiral tine's {} N",
        c.draft.mean,
        c.log_spiral.draft_n
    );
    eprintln!(
        "reduced blade {:.1} mm deep at {} m/s, soil {:?}: DEM draft {:.2} N lift {:.2} N; Godwin–O'Dogherty \
         {:.2} N (critical state {:?}); plane {:.2} N (static {:.2}); McKyes–Ali {:.2} N (static {:.2}, lift {:.2}, r {:.0} mm); log spiral centre \
         {:.2} N, tine {:.2} N (lift {:.2}, r {:.0} mm)",
        c.depth_m * 1e3,
        c.speed_m_s,
        s.soil,
        c.draft.mean,
        c.lift.mean,
        c.godwin.draft_n,
        c.godwin_critical.map(|f| f.draft_n),
        plane.draft_n,
        plane.static_draft_n,
        c.model.draft_n,
        c.model.static_draft_n,
        c.model.lift_n,
        c.model.rupture_distance_m * 1e3,
        spiral.draft_n,
        c.log_spiral.draft_n,
        c.log_spiral.lift_n,
        c.log_spiral.rupture_distance_m * 1e3
    );
}
