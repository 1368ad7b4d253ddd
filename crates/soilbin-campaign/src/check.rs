//! What `soilbin check` derives from a scene without running it: everything checked, the time step,
//! the particles and their memory, a restart's state, the steps and the log — as text a person reads.

use crate::scene_run::open_scene;
use soilbin_scene::SceneError;
use std::fmt::Write as _;
use std::path::Path;

/// A checked scene: its warnings and the report.
#[derive(Debug, Clone)]
pub struct Checked {
    /// Warnings (dropped triangles, an include made by another engine, …).
    pub warnings: Vec<String>,
    /// What was derived, a line a fact.
    pub report: String,
    /// The same facts as numbers and names, for a program.
    pub facts: Facts,
}

/// What a check derives, as values (SI units).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Facts {
    /// The scene's name.
    pub name: String,
    /// The time step (s).
    pub time_step_s: f64,
    /// The Rayleigh time of the smallest particle (s; infinite without particles).
    pub rayleigh_time_s: f64,
    /// Hertz contact time at the reference speed (s).
    pub contact_time_s: f64,
    /// Particles in all.
    pub particles: u64,
    /// Particles made by factories.
    pub from_factories: u64,
    /// Planned engine memory (bytes).
    pub engine_bytes: f64,
    /// Simulated start time (s; a restart's checkpoint time, else 0).
    pub start_s: f64,
    /// End time (s).
    pub end_s: f64,
    /// Steps to the end.
    pub steps: u64,
    /// Material names.
    pub materials: Vec<String>,
    /// Geometry names.
    pub geometries: Vec<String>,
    /// The log the run writes.
    pub log: std::path::PathBuf,
}

/// Checks `scene` and derives what a run of it needs, without running a factory (a restart's
/// checkpoint is read and matched against the scene).
pub fn check_scene(scene: &Path) -> Result<Checked, SceneError> {
    let ls = soilbin_scene::load(scene)?;
    let prepared = soilbin_scene::prepare(&ls)?;
    let plan = prepared.plan(&ls)?;
    let mut warnings = prepared.warnings.clone();
    warnings.extend(soilbin_scene::include_warnings(&ls));
    let ts = &plan.time_step;
    let s = &ls.scene;
    let mut r = String::new();
    let _ = writeln!(r, "scene \"{}\" ({}): ok", s.name, ls.path.display());
    if ts.rayleigh_time.is_finite() {
        let _ = writeln!(
            r,
            "time step {:.4e} s = {:.3} of the Rayleigh time {:.4e} s; Hertz contact time at {} m/s {:.4e} s ({:.0} steps)",
            ts.dt,
            ts.dt / ts.rayleigh_time,
            ts.rayleigh_time,
            ts.reference_speed,
            ts.contact_time,
            ts.contact_time / ts.dt
        );
    } else {
        let _ = writeln!(
            r,
            "time step {:.4e} s (no particles to derive it from)",
            ts.dt
        );
    }
    let memory = soilbin_scene::machine::available_memory()
        .map(|m| format!(" of the {:.1} GB available", m as f64 / 1e9))
        .unwrap_or_default();
    let _ = writeln!(
        r,
        "particles: {} ({} given, {} from factories), about {:.1} MB of engine memory{memory}",
        plan.particles,
        plan.particles - plan.from_factories,
        plan.from_factories,
        plan.bytes / 1e6
    );
    let mut t0 = 0.0;
    if let Some(from) = s.start_from_log() {
        let setup = open_scene(scene)?;
        t0 = setup.built.sim.time();
        let _ = writeln!(
            r,
            "restarts from {} at t = {t0} s with {} particles",
            ls.resolve(&from).display(),
            setup.built.sim.particles().len()
        );
    }
    let steps = ((s.time.end - t0) / ts.dt).ceil().max(0.0) as u64;
    let _ = writeln!(r, "{steps} steps to t = {} s", s.time.end);
    let _ = writeln!(
        r,
        "materials {:?}; geometries {:?}",
        prepared.material_names, prepared.geometry_names
    );
    let _ = writeln!(r, "log: {}", ls.resolve(&s.output.mcap).display());
    let facts = Facts {
        name: s.name.clone(),
        time_step_s: ts.dt,
        rayleigh_time_s: ts.rayleigh_time,
        contact_time_s: ts.contact_time,
        particles: plan.particles as u64,
        from_factories: plan.from_factories as u64,
        engine_bytes: plan.bytes as f64,
        start_s: t0,
        end_s: s.time.end,
        steps,
        materials: prepared.material_names.clone(),
        geometries: prepared.geometry_names.clone(),
        log: ls.resolve(&s.output.mcap),
    };
    Ok(Checked {
        warnings,
        report: r,
        facts,
    })
}
