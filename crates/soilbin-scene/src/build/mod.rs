//! From a loaded scene to engine objects: every value checked against what is physically possible
//! (the engine's rules, placed at the scene's fields), then the [`Simulation`] built with its walls,
//! factories and the mechanism's arm.
//!
//! The rooms: [`materials`] (materials and interactions), [`geometry`] (walls), [`factories`],
//! [`mechanism`] (the arm and what drives it).

pub(crate) mod factories;
pub(crate) mod geometry;
pub(crate) mod materials;
pub(crate) mod mechanism;

pub use mechanism::{SceneMechanism, TwoWaySetup};

use crate::error::{key, SceneError, Seg};
use crate::lammps::{read_particle_file, ParticleFileFormat};
use crate::load::LoadedScene;
use crate::schema::{
    ContactModelDef, FrictionCapDef, JkrLifecycleDef, ParticleFileFormatDef, RollingDef,
    SlipSpringDef, StepDef, UntilDef, V3,
};
use glam::DVec3;
use materials::Materials;
use soilbin_dem::{
    BuildPlan, ContactLaw, DemError, FrictionCap, JkrLifecycle, MaterialId, MaterialSet,
    ParticleSpec, RollingModel, Simulation, SimulationBuilder, SlipSpring, TangentialModel,
    TimeStep, WallId,
};

pub(crate) fn v3(v: V3) -> DVec3 {
    DVec3::new(v.0, v.1, v.2)
}

/// 2π/60: r/min to rad/s.
pub const RPM: f64 = std::f64::consts::PI / 30.0;

/// What `soilbin check` prints, and what a run needs beside the simulation.
#[derive(Debug)]
pub struct Built {
    /// The engine, with the particles present at t = 0.
    pub sim: Simulation,
    /// Geometry names, in wall order (the mechanism's arm last: `arm`, then a duckbill's `claw_a`, `claw_b`).
    pub geometry_names: Vec<String>,
    /// Material names, by material id.
    pub material_names: Vec<String>,
    /// Warnings (dropped degenerate triangles, …).
    pub warnings: Vec<String>,
    /// The mechanism moving its arm through the particles, when the scene has one.
    pub mechanism: Option<SceneMechanism>,
}

/// An error at `path` unless `v` is positive and finite.
fn positive(ls: &LoadedScene, path: &[Seg], v: f64, what: &str) -> Result<(), SceneError> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(ls.err(path, format!("expected a positive {what}, found {v}")))
    }
}

fn finite3(v: V3) -> bool {
    v.0.is_finite() && v.1.is_finite() && v.2.is_finite()
}

/// A scene checked and turned into the engine's builder, nothing allocated or inserted yet.
pub struct Prepared {
    /// The engine's builder, with the memory this machine has as its limit.
    pub builder: SimulationBuilder,
    /// Geometry names, in wall order (the mechanism's arm last: `arm`, then a duckbill's `claw_a`, `claw_b`).
    pub geometry_names: Vec<String>,
    /// Material names, by material id.
    pub material_names: Vec<String>,
    /// Warnings (dropped degenerate triangles, …).
    pub warnings: Vec<String>,
    /// The mechanism, when the scene has one.
    pub mechanism: Option<SceneMechanism>,
    materials: MaterialSet,
}

impl Prepared {
    /// What the simulation will hold (particles, memory, time step): no factory runs.
    pub fn plan(&self, ls: &LoadedScene) -> Result<BuildPlan, SceneError> {
        self.builder
            .plan()
            .map_err(|e| engine_error(ls, &self.materials, e))
    }

    /// Builds the simulation: the factories due at t = 0 insert, the initial forces are evaluated.
    pub fn build(self, ls: &LoadedScene) -> Result<Built, SceneError> {
        let Prepared {
            builder,
            geometry_names,
            material_names,
            warnings,
            mut mechanism,
            materials,
        } = self;
        let sim = builder
            .build()
            .map_err(|e| engine_error(ls, &materials, e))?;
        if let Some(tw) = mechanism.as_mut().and_then(|m| m.two_way.as_mut()) {
            tw.options.dt = sim.dt() * tw.every as f64;
        }
        if ls.scene.start_from.is_none() {
            // a restart's particles are the checkpoint's: its probes are checked once restored
            check_probes(ls, &sim)?;
        }
        Ok(Built {
            sim,
            geometry_names,
            material_names,
            warnings,
            mechanism,
        })
    }
}

/// Checks a scene and turns it into the engine's builder.
pub fn prepare(ls: &LoadedScene) -> Result<Prepared, SceneError> {
    let s = &ls.scene;
    let mut warnings = Vec::new();
    if s.name.trim().is_empty() {
        return Err(ls.err(&[key("name")], "expected a non-empty name"));
    }
    if !finite3(s.gravity) {
        return Err(ls.err(&[key("gravity")], "expected a finite vector (m/s²)"));
    }
    let materials = Materials::of(ls)?;
    let mut b = SimulationBuilder::new(materials.set.clone())
        .gravity(v3(s.gravity))
        .time_step(time_step(ls)?)
        .law(contact_law(&s.contact_model))
        .particles(particles(ls, &materials)?);
    if let Some(m) = crate::machine::available_memory() {
        b = b.memory_limit(m);
    }
    if s.start_from.is_some() {
        b = b.restoring();
    }
    let walls = geometry::walls(ls, &materials, &mut warnings)?;
    let mut names: Vec<String> = walls.iter().map(|w| w.name.clone()).collect();
    for w in walls {
        b = b.wall(w);
    }
    for f in factories::factories(ls, &materials)? {
        b = b.factory(f);
    }
    check_output(ls)?;
    let mut mechanism = None;
    if let Some(def) = &s.mechanism {
        let (m, arm) = mechanism::mechanism(ls, def, &materials, WallId(names.len() as u16))?;
        for w in arm {
            if names.contains(&w.name) {
                return Err(ls.err(
                    &[key("mechanism")],
                    format!(
                        "a geometry is already named \"{}\", a part of the mechanism's arm",
                        w.name
                    ),
                ));
            }
            names.push(w.name.clone());
            b = b.wall(w);
        }
        mechanism = Some(m);
    }
    Ok(Prepared {
        builder: b,
        geometry_names: names,
        material_names: materials.names(),
        warnings,
        mechanism,
        materials: materials.set,
    })
}

/// Checks a scene and builds its simulation.
pub fn build(ls: &LoadedScene) -> Result<Built, SceneError> {
    prepare(ls)?.build(ls)
}

/// The time-step rule, and a positive end time.
fn time_step(ls: &LoadedScene) -> Result<TimeStep, SceneError> {
    let s = &ls.scene;
    let step = match s.time.step {
        StepDef::Fixed(dt) => {
            positive(ls, &[key("time"), key("step")], dt, "time step (s)")?;
            TimeStep::Fixed(dt)
        }
        StepDef::Rayleigh { fraction } => {
            if !(fraction > 0.0 && fraction <= 0.4) {
                return Err(ls.err(
                    &[key("time"), key("step"), key("fraction")],
                    format!(
                        "expected a fraction of the Rayleigh time in (0, 0.4], found {fraction}"
                    ),
                ));
            }
            TimeStep::Rayleigh { fraction }
        }
    };
    positive(ls, &[key("time"), key("end")], s.time.end, "end time (s)")?;
    if let Some(UntilDef::HeapAtRest {
        after,
        speed,
        angle_change_deg,
        window,
        check_every,
        plate_z,
        plate_radius,
        bin_diameters,
        min_bins,
        min_r2,
        sectors,
    }) = s.time.until
    {
        let at = |f: &str| vec![key("time"), key("until"), key(f)];
        if !(after >= 0.0 && after.is_finite()) {
            return Err(ls.err(
                &at("after"),
                format!("expected a time (s) at or after 0, found {after}"),
            ));
        }
        positive(ls, &at("speed"), speed, "speed (m/s)")?;
        positive(ls, &at("angle_change_deg"), angle_change_deg, "angle (deg)")?;
        positive(ls, &at("check_every"), check_every, "interval (s)")?;
        if !(window >= check_every && window.is_finite()) {
            return Err(ls.err(
                &at("window"),
                format!(
                    "expected a window (s) of at least one check ({check_every} s), found {window}"
                ),
            ));
        }
        if !plate_z.is_finite() {
            return Err(ls.err(
                &at("plate_z"),
                format!("expected a height (m), found {plate_z}"),
            ));
        }
        if let Some(r) = plate_radius {
            positive(ls, &at("plate_radius"), r, "radius (m)")?;
        }
        positive(
            ls,
            &at("bin_diameters"),
            bin_diameters,
            "bin width (mean diameters)",
        )?;
        if min_bins < 2 {
            return Err(ls.err(
                &at("min_bins"),
                format!("expected at least 2 bins for a slope, found {min_bins}"),
            ));
        }
        if !(0.0..=1.0).contains(&min_r2) {
            return Err(ls.err(
                &at("min_r2"),
                format!("expected an R² between 0 and 1, found {min_r2}"),
            ));
        }
        if sectors < 4 {
            return Err(ls.err(
                &at("sectors"),
                format!("expected at least 4 sectors (the four views), found {sectors}"),
            ));
        }
    }
    Ok(step)
}

/// The scene's explicit particles.
fn particles(ls: &LoadedScene, materials: &Materials) -> Result<Vec<ParticleSpec>, SceneError> {
    let mut out = Vec::with_capacity(ls.scene.particles.len());
    for (k, pd) in ls.scene.particles.iter().enumerate() {
        let p = |f: &str| vec![key("particles"), Seg::Index(k), key(f)];
        let m = materials.id(ls, p("material"), &pd.material)?;
        positive(ls, &p("radius"), pd.radius, "radius (m)")?;
        for (f, v) in [
            ("position", pd.position),
            ("velocity", pd.velocity),
            ("angular_velocity", pd.angular_velocity),
        ] {
            if !finite3(v) {
                return Err(ls.err(&p(f), "expected a finite vector"));
            }
        }
        out.push(ParticleSpec {
            material: m,
            radius: pd.radius,
            position: v3(pd.position),
            velocity: v3(pd.velocity),
            angular_velocity: v3(pd.angular_velocity),
        });
    }
    for (k, fd) in ls.scene.particle_files.iter().enumerate() {
        let p = |f: &str| vec![key("particle_files"), Seg::Index(k), key(f)];
        let m = materials.id(ls, p("material"), &fd.material)?;
        let format = match fd.format {
            ParticleFileFormatDef::LammpsData => ParticleFileFormat::LammpsData,
            ParticleFileFormatDef::LammpsDump => ParticleFileFormat::LammpsDump,
        };
        let rows = read_particle_file(&ls.resolve(&fd.file), format)
            .map_err(|e| ls.err(&p("file"), e.to_string()))?;
        let density = ls
            .scene
            .materials
            .get(&fd.material)
            .map_or(0.0, |d| d.density);
        if let Some(d) = rows
            .iter()
            .filter_map(|r| r.density)
            .find(|d| (d - density).abs() > 1e-6 * density)
        {
            return Err(ls.err(
                &p("material"),
                format!(
                    "the file gives density {d} kg/m³, the material {:?} {density} kg/m³; give the \
                     particles a material of the file's density",
                    fd.material
                ),
            ));
        }
        out.extend(rows.iter().map(|r| ParticleSpec {
            material: m,
            radius: r.radius,
            position: r.position,
            velocity: r.velocity,
            angular_velocity: r.angular_velocity,
        }));
    }
    Ok(out)
}

/// The output block's intervals and file name.
fn check_output(ls: &LoadedScene) -> Result<(), SceneError> {
    let o = &ls.scene.output;
    let out = |f: &str| [key("output"), key(f)];
    positive(ls, &out("frame_every"), o.frame_every, "interval (s)")?;
    if let Some(pe) = o.probe_every {
        positive(ls, &out("probe_every"), pe, "interval (s)")?;
    }
    if let Some(ce) = o.checkpoint_every {
        positive(ls, &out("checkpoint_every"), ce, "interval (s)")?;
    }
    if o.mcap.trim().is_empty() {
        return Err(ls.err(&out("mcap"), "expected a file name"));
    }
    Ok(())
}

/// Probed ids must be particles of the scene: present now, or to come from a factory by count.
pub fn check_probes(ls: &LoadedScene, sim: &Simulation) -> Result<(), SceneError> {
    let s = &ls.scene;
    let present = sim.particles().len() as u64;
    let to_come = s
        .factories
        .iter()
        .map(|f| f.count.unwrap_or(0))
        .sum::<u64>();
    let total = present + to_come;
    let state = if s.start_from.is_some() {
        "restored from start_from"
    } else {
        "listed"
    };
    for (k, id) in s.output.probes.iter().enumerate() {
        if sim.index_of(*id).is_none() && (*id as u64) >= total {
            return Err(ls.err(
                &[key("output"), key("probes"), Seg::Index(k)],
                format!(
                    "expected a particle id below {total} (the scene's particle count: \
                     {present} {state}, {to_come} from factories), found {id}"
                ),
            ));
        }
    }
    Ok(())
}

/// An engine error while building, placed where the scene says the culprit is.
fn engine_error(ls: &LoadedScene, mats: &MaterialSet, e: DemError) -> SceneError {
    match &e {
        DemError::MissingInteraction { a, b } => {
            let name = |i: usize| mats.name(MaterialId(i as u16)).unwrap_or("?").to_string();
            ls.err(
                &[key("interactions")],
                format!(
                    "expected an Interaction(between: (\"{}\", \"{}\"), …): these materials can \
                     touch and no interaction is given for them",
                    name(*a),
                    name(*b)
                ),
            )
        }
        DemError::TimeStep { .. } => ls.err(&[key("time"), key("step")], e.to_string()),
        DemError::Resources { .. } => {
            // at the factory that asks for the most
            let k = ls
                .scene
                .factories
                .iter()
                .enumerate()
                .max_by_key(|(_, f)| f.count.unwrap_or(0))
                .map(|(k, _)| k);
            match k {
                Some(k) => ls.err(&[key("factories"), Seg::Index(k)], e.to_string()),
                None => ls.err(&[key("particles")], e.to_string()),
            }
        }
        DemError::Insertion { factory, .. } | DemError::Overfull { factory, .. } => {
            let k = ls
                .scene
                .factories
                .iter()
                .position(|f| &f.name == factory)
                .unwrap_or(0);
            ls.err(&[key("factories"), Seg::Index(k)], e.to_string())
        }
        _ => ls.err(&[], e.to_string()),
    }
}

/// The engine's contact law of a scene's `contact_model`.
pub fn contact_law(c: &ContactModelDef) -> ContactLaw {
    ContactLaw {
        rolling: match c.rolling {
            RollingDef::Standard => RollingModel::Standard,
            RollingDef::StandardNoLimiter => RollingModel::StandardNoLimiter,
            RollingDef::RelativeSpin => RollingModel::RelativeSpin,
            RollingDef::Epsd { damping_ratio } => RollingModel::Epsd { damping_ratio },
        },
        jkr_lifecycle: match c.jkr_lifecycle {
            JkrLifecycleDef::EdemV1 => JkrLifecycle::EdemV1,
            JkrLifecycleDef::Lammps => JkrLifecycle::Lammps,
            JkrLifecycleDef::Displacement => JkrLifecycle::Displacement,
        },
        friction_cap: match c.friction_cap {
            FrictionCapDef::Repulsive => FrictionCap::Repulsive,
            FrictionCapDef::PullOffShifted => FrictionCap::PullOffShifted,
        },
        tangential: TangentialModel {
            slip_spring: match c.tangential.slip_spring {
                SlipSpringDef::Elastic => SlipSpring::Elastic,
                SlipSpringDef::WithDamping => SlipSpring::WithDamping,
            },
            rescale_on_unloading: c.tangential.rescale_on_unloading,
        },
        tensile_clamp: c.tensile_clamp,
    }
}
