//! From a scene file to engine objects: read, parse (with spans and field paths), check every value
//! that is physically impossible, and build the [`Simulation`].

use crate::error::{key, SceneError, Seg};
use crate::schema::*;
use crate::stl::{degenerate_warning, load_stl, StlPlacement};
use glam::{DQuat, DVec3};
use soilbin_dem::{
    Amount, BoxInner, ContactLaw, Cylinder, DemError, Disc, Factory, Funnel, Interaction, Material,
    MaterialId, MaterialSet, Motion, ParticleSpec, Plane, Pose, PrescribedMotion,
    RadiusDistribution, Region, RollingModel, Schedule, Simulation, SimulationBuilder, TimeStep,
    Wall, WallShape,
};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A scene as read from its file.
#[derive(Debug, Clone)]
pub struct LoadedScene {
    /// The file.
    pub path: PathBuf,
    /// Its text, as read.
    pub text: String,
    /// The parsed scene, with its includes merged in.
    pub scene: Scene,
    /// The scene text followed by every included file (what the log's metadata records).
    pub expanded: String,
}

impl LoadedScene {
    /// The folder relative paths in the scene are taken from.
    pub fn dir(&self) -> PathBuf {
        self.path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default()
    }
    /// A path written in the scene, resolved against the scene's folder.
    pub fn resolve(&self, p: &str) -> PathBuf {
        let p = Path::new(p);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.dir().join(p)
        }
    }
    fn err(&self, path: &[Seg], msg: impl Into<String>) -> SceneError {
        SceneError::at(&self.path, &self.text, path, msg)
    }
}

/// Reads and parses a scene file.
pub fn load(path: &Path) -> Result<LoadedScene, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| SceneError {
        file: path.to_path_buf(),
        line: 0,
        column: 0,
        path: String::new(),
        message: format!("cannot read the scene file: {e}"),
        source_line: None,
    })?;
    let mut scene = parse(path, &text)?;
    let mut expanded = text.clone();
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    for (k, inc) in scene.includes.clone().iter().enumerate() {
        let here = [key("includes"), Seg::Index(k)];
        let file = if Path::new(inc).is_absolute() {
            PathBuf::from(inc)
        } else {
            dir.join(inc)
        };
        let inc_text = std::fs::read_to_string(&file).map_err(|e| {
            SceneError::at(
                path,
                &text,
                &here,
                format!("cannot read the included file {}: {e}", file.display()),
            )
        })?;
        let mf: MaterialsFile = parse_as(&file, &inc_text)?;
        for (name, m) in &mf.materials {
            if let Err((field, msg)) = check_material(m) {
                let mut p = vec![key("materials"), key(name)];
                if !field.is_empty() {
                    p.push(key(field));
                }
                return Err(SceneError::at(&file, &inc_text, &p, msg));
            }
            if scene.materials.contains_key(name) {
                return Err(SceneError::at(
                    path,
                    &text,
                    &here,
                    format!(
                        "material \"{name}\" is defined both here and in {}",
                        file.display()
                    ),
                ));
            }
            scene.materials.insert(name.clone(), m.clone());
        }
        for (j, it) in mf.interactions.iter().enumerate() {
            if let Err((field, msg)) = check_interaction(it) {
                let p = [key("interactions"), Seg::Index(j), key(field)];
                return Err(SceneError::at(&file, &inc_text, &p, msg));
            }
            scene.interactions.push(it.clone());
        }
        expanded.push_str(&format!(
            "\n// ---- included from {} ----\n",
            file.display()
        ));
        expanded.push_str(&inc_text);
    }
    Ok(LoadedScene {
        path: path.to_path_buf(),
        text,
        scene,
        expanded,
    })
}

/// Checks one material's values; the error names the field ("" for the whole entry).
fn check_material(m: &MaterialDef) -> Result<Material, (&'static str, String)> {
    let positive = |field: &'static str, v: f64, what: &str| {
        if v > 0.0 && v.is_finite() {
            Ok(())
        } else {
            Err((field, format!("expected a positive {what}, found {v}")))
        }
    };
    positive("density", m.density, "density (kg/m³)")?;
    if !(m.poisson > -1.0 && m.poisson < 0.5) {
        return Err((
            "poisson",
            format!(
                "expected a Poisson's ratio in (−1, 0.5), found {}",
                m.poisson
            ),
        ));
    }
    match (m.youngs_modulus, m.shear_modulus) {
        (Some(e), None) => {
            positive("youngs_modulus", e, "Young's modulus (Pa)")?;
            Material::new(m.density, e, m.poisson)
        }
        (None, Some(g)) => {
            positive("shear_modulus", g, "shear modulus (Pa)")?;
            Material::from_shear(m.density, g, m.poisson)
        }
        _ => {
            return Err((
                "",
                "expected exactly one of youngs_modulus and shear_modulus".into(),
            ))
        }
    }
    .map_err(|e| ("", e.to_string()))
}

/// Checks one interaction's values; the error names the field.
fn check_interaction(it: &InteractionDef) -> Result<(), (&'static str, String)> {
    if !(it.restitution > 0.0 && it.restitution <= 1.0) {
        return Err((
            "restitution",
            format!(
                "expected a coefficient of restitution in (0, 1], found {}",
                it.restitution
            ),
        ));
    }
    for (f, v) in [
        ("static_friction", it.static_friction),
        ("rolling_friction", it.rolling_friction),
        ("surface_energy", it.surface_energy),
    ] {
        if !(v >= 0.0 && v.is_finite()) {
            return Err((f, format!("expected a finite value ≥ 0, found {v}")));
        }
    }
    Ok(())
}

/// Parses scene text; `path` names it in errors.
pub fn parse(path: &Path, text: &str) -> Result<Scene, SceneError> {
    parse_as(path, text)
}

/// Parses RON text into any schema type, with spans and field paths in errors.
pub fn parse_as<T: serde::de::DeserializeOwned>(path: &Path, text: &str) -> Result<T, SceneError> {
    let options = ron::Options::default().with_default_extension(
        // implicit_some only: unwrap_variant_newtypes would read the spec's `Some(Mechanism(...))`
        // as a struct with a field named Mechanism
        ron::extensions::Extensions::IMPLICIT_SOME,
    );
    let spanned = |e: ron::error::SpannedError, field: String| SceneError {
        file: path.to_path_buf(),
        line: e.span.start.line,
        column: e.span.start.col,
        path: field,
        message: e.code.to_string(),
        source_line: text
            .lines()
            .nth(e.span.start.line.saturating_sub(1))
            .map(str::to_string),
    };
    let mut de = ron::Deserializer::from_str_with_options(text, &options)
        .map_err(|e| spanned(e, "".into()))?;
    let scene: T = match serde_path_to_error::deserialize(&mut de) {
        Ok(s) => s,
        Err(e) => {
            let field = e.path().to_string();
            let field = if field == "." { String::new() } else { field };
            let inner = e.into_inner();
            return Err(spanned(de.span_error(inner), field));
        }
    };
    de.end().map_err(|e| spanned(de.span_error(e), "".into()))?;
    Ok(scene)
}

fn v3(v: V3) -> DVec3 {
    DVec3::new(v.0, v.1, v.2)
}

/// What `soilbin check` prints, and what a run needs beside the simulation.
#[derive(Debug)]
pub struct Built {
    /// The engine, with the particles present at t = 0.
    pub sim: Simulation,
    /// Geometry names, in wall order.
    pub geometry_names: Vec<String>,
    /// Material names, by material id.
    pub material_names: Vec<String>,
    /// Warnings (dropped degenerate triangles, …).
    pub warnings: Vec<String>,
    /// The mechanism moving its arm through the particles, when the scene has one.
    pub mechanism: Option<SceneMechanism>,
}

/// A scene's mechanism: the kinematic arm, its wall and the kineto-static solver.
#[derive(Debug, Clone)]
pub struct SceneMechanism {
    /// The arm moved by the analytic kinematics.
    pub arm: soilbin_cosim::KinematicArm,
    /// Index of the arm's wall.
    pub wall: usize,
    /// The kineto-static solver (loads under the recorded soil wrench).
    pub solver: soilbin_mech::KinetoStatics,
    /// Carrier speed (r/min).
    pub speed_rpm: f64,
    /// The multibody model and exchange interval under `coupling: TwoWay` (None: kinematic).
    pub two_way: Option<TwoWaySetup>,
}

/// How a two-way coupled mechanism is set up: its multibody options (time step = `every` DEM steps)
/// and the exchange interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoWaySetup {
    /// The multibody's options (drive, start angle, step).
    pub options: soilbin_mech::MultibodyOptions,
    /// DEM steps between two exchanges.
    pub every: u32,
}

/// 2π/60: r/min to rad/s.
pub const RPM: f64 = std::f64::consts::PI / 30.0;

/// Checks a scene and builds its simulation.
pub fn build(ls: &LoadedScene) -> Result<Built, SceneError> {
    let s = &ls.scene;
    let mut warnings = Vec::new();
    let finite3 = |v: V3| v.0.is_finite() && v.1.is_finite() && v.2.is_finite();
    let positive = |path: &[Seg], v: f64, what: &str| -> Result<(), SceneError> {
        if v > 0.0 && v.is_finite() {
            Ok(())
        } else {
            Err(ls.err(path, format!("expected a positive {what}, found {v}")))
        }
    };
    if s.name.trim().is_empty() {
        return Err(ls.err(&[key("name")], "expected a non-empty name"));
    }
    if !finite3(s.gravity) {
        return Err(ls.err(&[key("gravity")], "expected a finite vector (m/s²)"));
    }

    // Materials, by name (ids in name order).
    let mut mats = MaterialSet::new();
    let mut ids: BTreeMap<&str, MaterialId> = BTreeMap::new();
    for (name, m) in &s.materials {
        let material = check_material(m).map_err(|(field, msg)| {
            let mut p = vec![key("materials"), key(name)];
            if !field.is_empty() {
                p.push(key(field));
            }
            ls.err(&p, msg)
        })?;
        let id = mats
            .add(name, material)
            .map_err(|e| ls.err(&[key("materials"), key(name)], e.to_string()))?;
        ids.insert(name.as_str(), id);
    }
    if ids.is_empty() {
        return Err(ls.err(&[key("materials")], "expected at least one material"));
    }
    let material = |path: Vec<Seg>, name: &str| -> Result<MaterialId, SceneError> {
        ids.get(name).copied().ok_or_else(|| {
            let known: Vec<&str> = ids.keys().copied().collect();
            ls.err(
                &path,
                format!("expected one of the materials {known:?}, found \"{name}\""),
            )
        })
    };

    // Interactions.
    let mut seen = BTreeMap::new();
    for (k, it) in s.interactions.iter().enumerate() {
        let p = |f: &str| vec![key("interactions"), Seg::Index(k), key(f)];
        let a = material(p("between"), &it.between.0)?;
        let b = material(p("between"), &it.between.1)?;
        let pair = (a.0.min(b.0), a.0.max(b.0));
        if let Some(first) = seen.insert(pair, k) {
            return Err(ls.err(
                &[key("interactions"), Seg::Index(k)],
                format!(
                    "the pair (\"{}\", \"{}\") is already given by interactions[{first}]",
                    it.between.0, it.between.1
                ),
            ));
        }
        check_interaction(it).map_err(|(field, msg)| ls.err(&p(field), msg))?;
        mats.set_interaction(
            a,
            b,
            Interaction {
                restitution: it.restitution,
                static_friction: it.static_friction,
                rolling_friction: it.rolling_friction,
                surface_energy: it.surface_energy,
            },
        )
        .map_err(|e| ls.err(&[key("interactions"), Seg::Index(k)], e.to_string()))?;
    }

    // Time.
    let step = match s.time.step {
        StepDef::Fixed(dt) => {
            positive(&[key("time"), key("step")], dt, "time step (s)")?;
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
    positive(&[key("time"), key("end")], s.time.end, "end time (s)")?;

    let rolling = match s.contact_model.rolling {
        RollingDef::Standard => RollingModel::Standard,
        RollingDef::RelativeSpin => RollingModel::RelativeSpin,
        RollingDef::Epsd { damping_ratio } => RollingModel::Epsd { damping_ratio },
    };
    let mut b = SimulationBuilder::new(mats.clone())
        .gravity(v3(s.gravity))
        .time_step(step)
        .law(ContactLaw {
            rolling,
            ..ContactLaw::default()
        });

    // Explicit particles.
    for (k, pd) in s.particles.iter().enumerate() {
        let p = |f: &str| vec![key("particles"), Seg::Index(k), key(f)];
        let m = material(p("material"), &pd.material)?;
        positive(&p("radius"), pd.radius, "radius (m)")?;
        for (f, v) in [
            ("position", pd.position),
            ("velocity", pd.velocity),
            ("angular_velocity", pd.angular_velocity),
        ] {
            if !finite3(v) {
                return Err(ls.err(&p(f), "expected a finite vector"));
            }
        }
        b = b.particle(ParticleSpec {
            material: m,
            radius: pd.radius,
            position: v3(pd.position),
            velocity: v3(pd.velocity),
            angular_velocity: v3(pd.angular_velocity),
        });
    }

    // Geometries.
    let mut names = Vec::new();
    for (k, g) in s.geometries.iter().enumerate() {
        let p = |f: &str| vec![key("geometries"), Seg::Index(k), key(f)];
        if names.contains(&g.name) {
            return Err(ls.err(
                &p("name"),
                format!("the geometry name \"{}\" is used twice", g.name),
            ));
        }
        let m = material(p("material"), &g.material)?;
        let (shape, pose) = shape(ls, k, &g.shape, &mut warnings)?;
        let mut wall = Wall {
            name: g.name.clone(),
            torque_point: shape.default_torque_point(),
            shape,
            material: m,
            pose,
            velocity: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
            motion: Motion::Fixed,
            reference_pose: pose,
            feature_totals: g.per_triangle_forces,
        };
        if let Some(tp) = g.torque_point {
            if !finite3(tp) {
                return Err(ls.err(&p("torque_point"), "expected a finite point (m)"));
            }
            wall.torque_point = pose.inverse_transform_point(v3(tp));
        }
        wall.motion = match &g.motion {
            MotionDef::Fixed => Motion::Fixed,
            MotionDef::Prescribed {
                rotation_axis,
                rotation_center,
                speed_rpm,
                translation_velocity,
                start,
                stop,
            } => {
                let axis = rotation_axis.map(v3).unwrap_or(DVec3::Z);
                if !(axis.is_finite() && axis.length() > 0.0) {
                    return Err(ls.err(&p("motion"), "expected a non-zero rotation_axis"));
                }
                let m = PrescribedMotion {
                    axis_point: v3(*rotation_center),
                    axis: axis.normalize(),
                    angular_speed: speed_rpm * RPM,
                    velocity: v3(*translation_velocity),
                    start: *start,
                    stop: stop.unwrap_or(f64::INFINITY),
                };
                m.validate()
                    .map_err(|e| ls.err(&p("motion"), e.to_string()))?;
                Motion::Prescribed(m)
            }
            MotionDef::Mechanism { body } => {
                return Err(ls.err(
                    &p("motion"),
                    format!(
                        "Mechanism(body: \"{body}\") is not supported for a geometry: the \
                         mechanism's arm is a wall of its own, built from the scene's `mechanism` \
                         block (two-way or kinematic); give this geometry Fixed or Prescribed motion"
                    ),
                ))
            }
        };
        names.push(g.name.clone());
        b = b.wall(wall);
    }

    // Factories.
    for (k, f) in s.factories.iter().enumerate() {
        let p = |field: &str| vec![key("factories"), Seg::Index(k), key(field)];
        let here = vec![key("factories"), Seg::Index(k)];
        let m = material(p("material"), &f.material)?;
        let region = match f.region {
            RegionDef::Box { min, max } => Region::Box {
                min: v3(min),
                max: v3(max),
            },
            RegionDef::Cylinder {
                base,
                axis,
                radius,
                height,
            } => Region::Cylinder {
                base: v3(base),
                axis: v3(axis),
                radius,
                height,
            },
        };
        let radius = match &f.radius {
            RadiusDef::Fixed(r) => RadiusDistribution::Fixed(*r),
            RadiusDef::Uniform { min, max } => RadiusDistribution::Uniform {
                min: *min,
                max: *max,
            },
            RadiusDef::Normal {
                mean,
                std,
                min,
                max,
            } => RadiusDistribution::TruncatedNormal {
                mean: *mean,
                std_dev: *std,
                min: *min,
                max: *max,
            },
            RadiusDef::Table(t) => RadiusDistribution::MassFractions(t.clone()),
        };
        let amount = match (f.count, f.mass) {
            (Some(n), None) => Amount::Count(n),
            (None, Some(kg)) => Amount::Mass(kg),
            _ => {
                return Err(ls.err(&here, "expected exactly one of count and mass"));
            }
        };
        let schedule =
            match (amount, f.rate, f.mass_rate) {
                (_, None, None) => Schedule::AtOnce { time: f.start },
                (Amount::Count(_), Some(r), None) => Schedule::Rate {
                    start: f.start,
                    per_second: r,
                },
                (Amount::Mass(_), None, Some(r)) => Schedule::Rate {
                    start: f.start,
                    per_second: r,
                },
                (Amount::Count(_), _, Some(_)) => {
                    return Err(ls.err(
                        &p("mass_rate"),
                        "mass_rate (kg/s) goes with mass; a factory given by count takes rate \
                     (particles per second)",
                    ))
                }
                (Amount::Mass(_), Some(_), _) => return Err(ls.err(
                    &p("rate"),
                    "rate (particles per second) goes with count; a factory given by mass takes \
                     mass_rate (kg/s)",
                )),
            };
        let seed = s
            .seed
            .wrapping_mul(0x9e37_79b9_7f4a_7c15)
            .wrapping_add(k as u64 + 1);
        let mut fac = Factory::new(&f.name, m, region, radius, amount)
            .with_schedule(schedule)
            .with_velocity(v3(f.velocity))
            .with_seed(seed);
        if let Some(a) = f.attempts {
            fac.attempts = a;
        }
        fac.validate().map_err(|e| ls.err(&here, e.to_string()))?;
        b = b.factory(fac);
    }

    // Output.
    let o = &s.output;
    positive(
        &[key("output"), key("frame_every")],
        o.frame_every,
        "interval (s)",
    )?;
    if let Some(pe) = o.probe_every {
        positive(&[key("output"), key("probe_every")], pe, "interval (s)")?;
    }
    if let Some(ce) = o.checkpoint_every {
        positive(
            &[key("output"), key("checkpoint_every")],
            ce,
            "interval (s)",
        )?;
    }
    if o.mcap.trim().is_empty() {
        return Err(ls.err(&[key("output"), key("mcap")], "expected a file name"));
    }

    // The mechanism: its arm is one more wall, driven by the kinematics.
    let mut mechanism = None;
    if let Some(def) = &s.mechanism {
        let here = [key("mechanism")];
        let lm = crate::mechanism::LoadedMechanism {
            path: ls.path.clone(),
            text: ls.text.clone(),
            def: def.clone(),
            prefix: here.to_vec(),
        };
        let model = crate::mechanism::mechanism_model(&lm)?;
        let arm_mat = match &def.arm_material {
            Some(name) => material(vec![key("mechanism"), key("arm_material")], name)?,
            None => match s.geometries.first() {
                Some(g) => material(
                    vec![key("geometries"), Seg::Index(0), key("material")],
                    &g.material,
                )?,
                None => {
                    return Err(ls.err(
                        &here,
                        "expected arm_material: the arm needs a material for particle contact \
                         (or a geometry whose material it takes)",
                    ))
                }
            },
        };
        let up = {
            let g = v3(s.gravity);
            if g.length() > 0.0 {
                -g.normalize()
            } else {
                DVec3::Z
            }
        };
        let frame = soilbin_cosim::MechanismFrame::new(v3(def.center), v3(def.axis), up)
            .map_err(|e| ls.err(&[key("mechanism"), key("axis")], e))?;
        let arm = soilbin_cosim::KinematicArm {
            train: model.solver.train().clone(),
            frame,
            omega: def.speed_rpm * RPM,
            start_angle: model.start_angle,
            start_time: 0.0,
        };
        let (mesh, _) = soilbin_dem::TriangleMesh::from_triangles(&model.arm_mesh)
            .map_err(|e| ls.err(&[key("mechanism"), key("arm")], e.to_string()))?;
        let st = arm.state(0.0);
        let wall = Wall {
            velocity: st.velocity,
            angular_velocity: st.angular_velocity,
            motion: Motion::Driven,
            ..Wall::fixed("arm", mesh, arm_mat).with_pose(st.pose)
        };
        if names.iter().any(|n| n == "arm") {
            return Err(ls.err(
                &here,
                "a geometry is already named \"arm\", the mechanism's arm",
            ));
        }
        names.push("arm".into());
        let every = def.exchange_every.unwrap_or(1);
        if every == 0 {
            return Err(ls.err(
                &[key("mechanism"), key("exchange_every")],
                "expected at least 1 DEM step between exchanges",
            ));
        }
        let two_way = (def.coupling == CouplingDef::TwoWay).then(|| TwoWaySetup {
            // the step is set once the DEM's is known, below
            options: model.multibody_options(1.0, def.speed_rpm),
            every,
        });
        mechanism = Some(SceneMechanism {
            arm,
            wall: names.len() - 1,
            solver: model.solver,
            speed_rpm: def.speed_rpm,
            two_way,
        });
        b = b.wall(wall);
    }

    let sim = b.build().map_err(|e| engine_error(ls, &mats, e))?;
    if let Some(tw) = mechanism.as_mut().and_then(|m| m.two_way.as_mut()) {
        tw.options.dt = sim.dt() * tw.every as f64;
    }
    let total = sim.particles().len() as u64
        + s.factories
            .iter()
            .map(|f| f.count.unwrap_or(0))
            .sum::<u64>();
    for (k, id) in o.probes.iter().enumerate() {
        if sim.index_of(*id).is_none() && (*id as u64) >= total {
            return Err(ls.err(
                &[key("output"), key("probes"), Seg::Index(k)],
                format!(
                    "expected a particle id below {total} (the scene's particle count), found {id}"
                ),
            ));
        }
    }
    let material_names = (0..mats.len())
        .map(|i| mats.name(MaterialId(i as u16)).unwrap_or("?").to_string())
        .collect();
    Ok(Built {
        sim,
        geometry_names: names,
        material_names,
        warnings,
        mechanism,
    })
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
        DemError::Insertion { factory, .. } => {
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

/// Rotation taking body z to `axis`.
fn z_to(axis: DVec3) -> DQuat {
    DQuat::from_rotation_arc(DVec3::Z, axis.normalize())
}

fn shape(
    ls: &LoadedScene,
    k: usize,
    def: &ShapeDef,
    warnings: &mut Vec<String>,
) -> Result<(Box<dyn WallShape>, Pose), SceneError> {
    let p = |f: &str| vec![key("geometries"), Seg::Index(k), key("shape"), key(f)];
    let here = vec![key("geometries"), Seg::Index(k), key("shape")];
    let dir = |path: Vec<Seg>, v: V3| -> Result<DVec3, SceneError> {
        let d = v3(v);
        if d.is_finite() && d.length() > 0.0 {
            Ok(d.normalize())
        } else {
            Err(ls.err(&path, "expected a finite non-zero direction"))
        }
    };
    let engine = |e: DemError| ls.err(&here, e.to_string());
    Ok(match def {
        ShapeDef::Plane { point, normal } => (
            Box::new(Plane::new(v3(*point), dir(p("normal"), *normal)?)),
            Pose::IDENTITY,
        ),
        ShapeDef::Box { min, max, open } => {
            let (lo, hi) = (v3(*min), v3(*max));
            if !(lo.is_finite() && hi.is_finite() && hi.cmpgt(lo).all()) {
                return Err(ls.err(&p("max"), "expected max above min on every axis (m)"));
            }
            let mut b = BoxInner {
                min: lo,
                max: hi,
                open: [false; 6],
            };
            for f in open {
                let i = match f {
                    BoxFace::XMin => 0,
                    BoxFace::XMax => 1,
                    BoxFace::YMin => 2,
                    BoxFace::YMax => 3,
                    BoxFace::Bottom => 4,
                    BoxFace::Top => 5,
                };
                b.open[i] = true;
            }
            (Box::new(b), Pose::IDENTITY)
        }
        ShapeDef::Cylinder {
            base,
            axis,
            radius,
            height,
            ..
        } => {
            let a = dir(p("axis"), *axis)?;
            let c = Cylinder::new(*radius, 0.0, *height).map_err(engine)?;
            (Box::new(c), Pose::new(z_to(a), v3(*base)))
        }
        ShapeDef::Cone {
            outlet_center,
            axis,
            outlet_radius,
            top_radius,
            height,
        } => {
            let a = dir(p("axis"), *axis)?;
            let f = Funnel::new(*outlet_radius, 0.0, *top_radius, *height).map_err(engine)?;
            (Box::new(f), Pose::new(z_to(a), v3(*outlet_center)))
        }
        ShapeDef::Disc {
            center,
            normal,
            radius,
            inner_radius,
        } => {
            let n = dir(p("normal"), *normal)?;
            let d = Disc::new(*radius, *inner_radius).map_err(engine)?;
            (Box::new(d), Pose::new(z_to(n), v3(*center)))
        }
        ShapeDef::Mesh { stl, scale, offset } => {
            let file = ls.resolve(stl);
            let placement = StlPlacement {
                scale: *scale,
                rotation: DQuat::IDENTITY,
                offset: v3(*offset),
            };
            let (mesh, report) =
                load_stl(&file, placement).map_err(|e| ls.err(&p("stl"), e.to_string()))?;
            if let Some(w) = degenerate_warning(&file, &report) {
                warnings.push(w);
            }
            (Box::new(mesh), Pose::IDENTITY)
        }
    })
}
