//! Calibration campaign files (`calibration/*.ron`, spec `soil-and-repose.md` §2–3): the lab angles,
//! the funnel trial and the surface-energy levels, read and checked with the file, line, column and
//! field of every mistake.

use super::radii::{heap_size, mean_radius};
use serde::{Deserialize, Serialize};
use soilbin_scene::error::{key, Seg};
use soilbin_scene::parse_as;
use soilbin_scene::schema::{
    ContactModelDef, InteractionDef, MaterialDef, MaterialsFile, RadiusDef, StepDef,
};
use soilbin_scene::SceneError;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A calibration campaign file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "Campaign")]
pub struct CampaignDef {
    /// Name, for the outputs.
    pub name: String,
    /// The lab's angles of repose (deg).
    pub lab_angles_deg: Vec<f64>,
    /// The funnel trial.
    pub trial: TrialDef,
    /// Surface-energy levels to start from (J/m²), default 0, 1.5, 3.
    #[serde(default = "default_levels")]
    pub surface_energy_levels: Vec<f64>,
    /// Trials (seeds) per level, default 3; the verification runs as many fresh seeds.
    #[serde(default = "three")]
    pub seeds_per_level: u32,
    /// Trials run at once; default the number of cores.
    #[serde(default)]
    pub jobs: Option<usize>,
    /// Most levels the bracket search may add, default 4.
    #[serde(default = "four")]
    pub max_added_levels: u32,
    /// Levels the fit's range must hold once it brackets the lab mean, default none beyond the
    /// bracket (files before this field); at least 4 lets the fit show curvature.
    #[serde(default)]
    pub levels_inside: Option<u32>,
    /// Margin of the verification's equivalence test against the lab angles (deg), default 1.
    #[serde(default)]
    pub margin_deg: Option<f64>,
    /// Level of the equivalence test, default 0.05.
    #[serde(default)]
    pub alpha: Option<f64>,
    /// Power the verification's seeds are sized for, default 0.8.
    #[serde(default)]
    pub power: Option<f64>,
    /// Most verification seeds a round, default 12.
    #[serde(default)]
    pub max_verification_seeds: Option<u32>,
    /// Output folder, relative to the campaign file.
    pub output: String,
}

fn default_levels() -> Vec<f64> {
    vec![0.0, 1.5, 3.0]
}
fn three() -> u32 {
    3
}
fn four() -> u32 {
    4
}

/// The funnel trial of a campaign.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "Trial")]
pub struct TrialDef {
    /// Material files (relative to the campaign file) holding the soil and the wall material.
    pub includes: Vec<String>,
    /// The particles' material; the surface energy of its self-interaction is calibrated.
    pub soil: String,
    /// Material of funnel, gate, plate and tray.
    pub wall_material: String,
    /// Particle radii.
    pub radius: RadiusDef,
    /// Number of particles.
    pub count: u64,
    /// Funnel and plate, default the spec's geometry.
    #[serde(default)]
    pub funnel: FunnelDef,
    /// Time step, default `Rayleigh(fraction: 0.2)`.
    #[serde(default = "rayleigh")]
    pub step: StepDef,
    /// Time the fill settles in the closed funnel before the gate opens (s), default 0.3.
    #[serde(default = "settle")]
    pub settle_time: f64,
    /// Longest a trial may run (s), default 8: a trial still moving then is reported as such.
    #[serde(default = "max_time")]
    pub max_time: f64,
    /// The stopping rule, default the spec's.
    #[serde(default)]
    pub stop: StopDef,
    /// Contact-law options.
    #[serde(default)]
    pub contact_model: ContactModelDef,
    /// Particle frames in each trial's log every this many seconds, default 0.25 (the final one is
    /// always written).
    #[serde(default = "quarter")]
    pub frame_every: f64,
    /// Measurement settings, default the spec's.
    #[serde(default)]
    pub measure: MeasureDef,
}

/// Angle measurement settings (spec §2; the defaults are the spec's).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "Measure")]
pub struct MeasureDef {
    /// Radial bin width in mean particle diameters, default 1.5.
    pub bin_diameters: f64,
    /// Fewest bins a profile may have, default 5.
    pub min_bins: usize,
    /// Azimuthal sectors, default 24.
    pub sectors: usize,
    /// Smallest R² of a profile's line, default 0.95.
    #[serde(default = "r2")]
    pub min_r2: f64,
}

fn r2() -> f64 {
    0.95
}

impl Default for MeasureDef {
    fn default() -> Self {
        MeasureDef {
            bin_diameters: 1.5,
            min_bins: 5,
            sectors: 24,
            min_r2: 0.95,
        }
    }
}

fn rayleigh() -> StepDef {
    StepDef::Rayleigh { fraction: 0.2 }
}
fn settle() -> f64 {
    0.3
}
fn max_time() -> f64 {
    8.0
}
fn quarter() -> f64 {
    0.25
}

/// Funnel geometry (m, deg).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "Funnel")]
pub struct FunnelDef {
    /// Diameter of the wide end (m), default 0.1.
    pub top_diameter: f64,
    /// Outlet diameter (m), default 0.02; at least 4 particle diameters.
    pub outlet_diameter: f64,
    /// Wall half-angle from the axis (deg), default 30.
    pub half_angle_deg: f64,
    /// Outlet height above the plate (m), default 0.1.
    pub outlet_height: f64,
    /// Cylindrical collar above the wide end holding the fill (m); default tall enough to insert the
    /// fill at a solid fraction of 0.25 (random insertion jams near 0.3).
    #[serde(default)]
    pub collar_height: Option<f64>,
    /// Plate diameter (m), default 0.2.
    pub plate_diameter: f64,
}

impl Default for FunnelDef {
    fn default() -> Self {
        FunnelDef {
            top_diameter: 0.1,
            outlet_diameter: 0.02,
            half_angle_deg: 30.0,
            outlet_height: 0.1,
            collar_height: None,
            plate_diameter: 0.2,
        }
    }
}

/// When a trial is over: every particle slower than `speed` and the measured angle moving less than
/// `angle_change_deg` over `window` seconds, checked every `check_every` seconds after the gate opens.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "Stop")]
pub struct StopDef {
    /// m/s, default 1e-3.
    pub speed: f64,
    /// deg, default 0.2.
    pub angle_change_deg: f64,
    /// s, default 0.5.
    pub window: f64,
    /// s, default 0.05.
    pub check_every: f64,
}

impl Default for StopDef {
    fn default() -> Self {
        StopDef {
            speed: 1e-3,
            angle_change_deg: 0.2,
            window: 0.5,
            check_every: 0.05,
        }
    }
}

/// A campaign read from its file, with the included materials.
#[derive(Debug, Clone)]
pub struct LoadedCampaign {
    /// The file.
    pub path: PathBuf,
    /// Its text.
    pub text: String,
    /// Parsed.
    pub def: CampaignDef,
    /// Materials of the includes.
    pub materials: BTreeMap<String, MaterialDef>,
    /// Interactions of the includes.
    pub interactions: Vec<InteractionDef>,
}

impl LoadedCampaign {
    /// The output folder.
    pub fn output_dir(&self) -> PathBuf {
        self.path
            .parent()
            .unwrap_or(Path::new(""))
            .join(&self.def.output)
    }
}

/// Reads and checks a campaign; errors carry the file, line, column and field.
pub fn load_campaign(path: &Path) -> Result<LoadedCampaign, SceneError> {
    let text = soilbin_scene::files::read_text(path).map_err(|e| SceneError {
        file: path.to_path_buf(),
        line: 0,
        column: 0,
        path: String::new(),
        message: format!("cannot read the campaign file: {e}"),
        source_line: None,
    })?;
    let def: CampaignDef = parse_as(path, &text)?;
    let at = |fields: &[Seg], msg: String| SceneError::at(path, &text, fields, msg);
    let k = |s: &str| key(s);
    if def.lab_angles_deg.len() < 2
        || def
            .lab_angles_deg
            .iter()
            .any(|a| !(a.is_finite() && *a > 0.0 && *a < 90.0))
    {
        return Err(at(
            &[k("lab_angles_deg")],
            "expected at least two lab angles, each in (0°, 90°)".into(),
        ));
    }
    let mut levels = def.surface_energy_levels.clone();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    if levels.len() < 2 || levels.iter().any(|g| !(g.is_finite() && *g >= 0.0)) {
        return Err(at(
            &[k("surface_energy_levels")],
            "expected at least two distinct surface energies ≥ 0 (J/m²)".into(),
        ));
    }
    if def.seeds_per_level == 0 {
        return Err(at(&[k("seeds_per_level")], "expected at least 1".into()));
    }
    if def.jobs == Some(0) {
        return Err(at(&[k("jobs")], "expected at least 1 job".into()));
    }
    check_statistics(&def, &at)?;
    check_trial(&def.trial, &at)?;
    let t = &def.trial;
    let tk = |s: &str| [k("trial"), k(s)];
    // the materials
    let mut materials = BTreeMap::new();
    let mut interactions = Vec::new();
    for (i, inc) in t.includes.iter().enumerate() {
        let p = path.parent().unwrap_or(Path::new("")).join(inc);
        let inc_text = soilbin_scene::files::read_text(&p).map_err(|e| {
            at(
                &[k("trial"), k("includes"), Seg::Index(i)],
                format!("cannot read {}: {e}", p.display()),
            )
        })?;
        let m: MaterialsFile = parse_as(&p, &inc_text)?;
        materials.extend(m.materials);
        interactions.extend(m.interactions);
    }
    for (name, what) in [(&t.soil, "soil"), (&t.wall_material, "wall_material")] {
        if !materials.contains_key(name) {
            return Err(at(
                &tk(what),
                format!(
                    "expected a material of the includes ({}), found \"{name}\"",
                    materials.keys().cloned().collect::<Vec<_>>().join(", ")
                ),
            ));
        }
    }
    let has = |a: &str, b: &str| {
        interactions.iter().any(|i| {
            (i.between.0 == a && i.between.1 == b) || (i.between.0 == b && i.between.1 == a)
        })
    };
    if !has(&t.soil, &t.soil) || !has(&t.soil, &t.wall_material) {
        return Err(at(
            &tk("includes"),
            format!(
                "expected interactions soil–soil and soil–wall (\"{}\", \"{}\") in the includes",
                t.soil, t.wall_material
            ),
        ));
    }
    Ok(LoadedCampaign {
        path: path.to_path_buf(),
        text,
        def,
        materials,
        interactions,
    })
}

/// Checks the trial's numbers: count, funnel, measurement, times, stopping rule.
fn check_trial(t: &TrialDef, at: &dyn Fn(&[Seg], String) -> SceneError) -> Result<(), SceneError> {
    let k = |s: &str| key(s);
    let tk = |s: &str| [k("trial"), k(s)];
    if t.count == 0 {
        return Err(at(&tk("count"), "expected at least one particle".into()));
    }
    let f = &t.funnel;
    for (name, v) in [
        ("top_diameter", f.top_diameter),
        ("outlet_diameter", f.outlet_diameter),
        ("outlet_height", f.outlet_height),
        ("collar_height", f.collar_height.unwrap_or(1.0)),
        ("plate_diameter", f.plate_diameter),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(at(
                &[k("trial"), k("funnel"), k(name)],
                format!("expected a positive length (m), found {v}"),
            ));
        }
    }
    if f.outlet_diameter >= f.top_diameter {
        return Err(at(
            &[k("trial"), k("funnel"), k("outlet_diameter")],
            format!(
                "expected an outlet narrower than the top ({} m), found {} m",
                f.top_diameter, f.outlet_diameter
            ),
        ));
    }
    if !(f.half_angle_deg > 5.0 && f.half_angle_deg < 85.0) {
        return Err(at(
            &[k("trial"), k("funnel"), k("half_angle_deg")],
            format!(
                "expected a half-angle in (5°, 85°), found {}",
                f.half_angle_deg
            ),
        ));
    }
    let r_mean = mean_radius(&t.radius);
    if f.outlet_diameter < 8.0 * r_mean * (1.0 - 1e-9) {
        return Err(at(
            &[k("trial"), k("funnel"), k("outlet_diameter")],
            format!(
                "expected at least 4 mean particle diameters ({:.4} m) so the outlet does not arch, \
                 found {} m",
                8.0 * r_mean,
                f.outlet_diameter
            ),
        ));
    }
    // the heap must not reach the outlet (its angle would be the funnel's) nor spill off the plate:
    // bounds at a steep 50° and a shallow 30°, both at a loose solid fraction of 0.5
    let (h_steep, _) = heap_size(t.count, &t.radius, 50.0, 0.5);
    if f.outlet_height < h_steep {
        return Err(at(
            &[k("trial"), k("funnel"), k("outlet_height")],
            format!(
                "expected the outlet above the heap: {} spheres make a heap up to {:.3} m high (a 50° \
                 cone at a solid fraction of 0.5), which would bury an outlet at {} m and make the \
                 angle the funnel's; found {} m",
                t.count, h_steep, f.outlet_height, f.outlet_height
            ),
        ));
    }
    let (_, r_shallow) = heap_size(t.count, &t.radius, 30.0, 0.5);
    if f.plate_diameter < 2.0 * r_shallow {
        return Err(at(
            &[k("trial"), k("funnel"), k("plate_diameter")],
            format!(
                "expected a plate wider than the heap's base: {} spheres spread up to {:.3} m across \
                 (a 30° cone at a solid fraction of 0.5); found {} m",
                t.count,
                2.0 * r_shallow,
                f.plate_diameter
            ),
        ));
    }
    let m = &t.measure;
    if !(m.bin_diameters > 0.0
        && m.min_bins >= 3
        && m.sectors >= 4
        && m.min_r2 > 0.0
        && m.min_r2 < 1.0)
    {
        return Err(at(
            &tk("measure"),
            "expected a positive bin width, at least 3 bins, 4 sectors and 0 < min_r2 < 1".into(),
        ));
    }
    for (name, v) in [("settle_time", t.settle_time), ("max_time", t.max_time)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(at(
                &tk(name),
                format!("expected a positive time (s), found {v}"),
            ));
        }
    }
    let s = &t.stop;
    if !(s.speed > 0.0 && s.angle_change_deg > 0.0 && s.window > 0.0 && s.check_every > 0.0) {
        return Err(at(
            &tk("stop"),
            "expected positive speed, angle change, window and check interval".into(),
        ));
    }
    Ok(())
}

/// Checks the verification's statistics: margin, level, power, seeds.
fn check_statistics(
    def: &CampaignDef,
    at: &dyn Fn(&[Seg], String) -> SceneError,
) -> Result<(), SceneError> {
    let k = |s: &str| key(s);
    for (field, v, ok, what) in [
        (
            "margin_deg",
            def.margin_deg,
            def.margin_deg.is_none_or(|m| m > 0.0 && m.is_finite()),
            "a positive margin (deg)",
        ),
        (
            "alpha",
            def.alpha,
            def.alpha.is_none_or(|a| a > 0.0 && a < 0.5),
            "a level in (0, 0.5)",
        ),
        (
            "power",
            def.power,
            def.power.is_none_or(|p| p > 0.5 && p < 1.0),
            "a power in (0.5, 1)",
        ),
    ] {
        if !ok {
            return Err(at(
                &[k(field)],
                format!("expected {what}, found {}", v.unwrap_or(f64::NAN)),
            ));
        }
    }
    if def.max_verification_seeds.is_some_and(|n| n < 2) {
        return Err(at(
            &[k("max_verification_seeds")],
            "expected at least 2".into(),
        ));
    }
    Ok(())
}
