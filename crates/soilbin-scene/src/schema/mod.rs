//! The RON scene schema (`spec/scene-format.md`): field names are a contract, extended never renamed.
//! Every struct denies unknown fields; every field the spec's examples do not show is optional with the
//! default documented here and in `docs/scenes.md`.

mod mechanism;
mod time;

pub use mechanism::*;
pub use time::*;

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A vector `(x, y, z)`.
pub type V3 = (f64, f64, f64);

fn gravity_default() -> V3 {
    (0.0, 0.0, -9.81)
}
fn zero() -> V3 {
    (0.0, 0.0, 0.0)
}
fn one() -> f64 {
    1.0
}
fn yes() -> bool {
    true
}

/// A whole scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Used in logs and plots.
    pub name: String,
    /// Same scene and seed give the same bits, any thread count.
    pub seed: u64,
    /// Gravity vector (m/s²); default (0, 0, −9.81).
    #[serde(default = "gravity_default")]
    pub gravity: V3,
    /// Time step and end.
    pub time: Time,
    /// Materials by name.
    pub materials: BTreeMap<String, MaterialDef>,
    /// One per unordered pair of materials that can touch.
    #[serde(default)]
    pub interactions: Vec<InteractionDef>,
    /// Explicit particles (ids 0, 1, … in file order).
    #[serde(default)]
    pub particles: Vec<ParticleDef>,
    /// Particles read from another code's files (ids after the explicit particles, file by file).
    #[serde(default)]
    pub particle_files: Vec<ParticleFileDef>,
    /// Particle factories (ids after the explicit particles, factory by factory).
    #[serde(default)]
    pub factories: Vec<FactoryDef>,
    /// Walls and bodies.
    #[serde(default)]
    pub geometries: Vec<GeometryDef>,
    /// The transplanting mechanism: its arm moves through the particles, kinematically or two-way.
    #[serde(default)]
    pub mechanism: Option<MechanismDef>,
    /// A log to restart from (its last checkpoint), relative to the scene file's folder.
    #[serde(default)]
    pub start_from: Option<String>,
    /// Material files to include (relative to the scene file's folder), each a `Materials(...)` with
    /// materials and interactions that join the scene's own (a name given twice is an error).
    #[serde(default)]
    pub includes: Vec<String>,
    /// Contact-law options (extension; default: the spec's defaults).
    #[serde(default)]
    pub contact_model: ContactModelDef,
    /// What to write.
    pub output: Output,
}

impl Scene {
    /// The log a restart reads: `start_from` with `{seed}` replaced by the scene's seed, so one
    /// settled bed per seed serves a campaign's cases.
    pub fn start_from_log(&self) -> Option<String> {
        self.start_from
            .as_ref()
            .map(|f| f.replace("{seed}", &self.seed.to_string()))
    }
}

/// A material. Exactly one of `youngs_modulus` and `shear_modulus`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "Material")]
pub struct MaterialDef {
    /// Density (kg/m³).
    pub density: f64,
    /// Young's modulus E (Pa).
    #[serde(default)]
    pub youngs_modulus: Option<f64>,
    /// Shear modulus G (Pa).
    #[serde(default)]
    pub shear_modulus: Option<f64>,
    /// Poisson's ratio ν.
    pub poisson: f64,
}

/// The interaction of an unordered pair of materials.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "Interaction")]
pub struct InteractionDef {
    /// The two material names.
    pub between: (String, String),
    /// Coefficient of restitution e, in (0, 1].
    pub restitution: f64,
    /// Sliding friction μ_s ≥ 0.
    pub static_friction: f64,
    /// Rolling friction μ_r ≥ 0.
    pub rolling_friction: f64,
    /// Surface energy γ (J/m², per surface); 0 = plain Hertz–Mindlin.
    #[serde(default)]
    pub surface_energy: f64,
}

/// An explicit particle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "Particle")]
pub struct ParticleDef {
    /// Material name.
    pub material: String,
    /// Radius (m).
    pub radius: f64,
    /// Centre (m).
    pub position: V3,
    /// Velocity (m/s), default 0.
    #[serde(default = "zero")]
    pub velocity: V3,
    /// Angular velocity (rad/s), default 0.
    #[serde(default = "zero")]
    pub angular_velocity: V3,
}

/// Particles from a file another DEM code wrote (`soilbin_scene::lammps`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "ParticleFile")]
pub struct ParticleFileDef {
    /// The file, relative to the scene file's folder.
    pub file: String,
    /// What kind of file.
    pub format: ParticleFileFormatDef,
    /// Material name of every particle in it.
    pub material: String,
}

/// The kinds of particle file read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ParticleFileFormatDef {
    /// LAMMPS data file, `atom_style sphere` (id type diameter density x y z).
    LammpsData,
    /// LAMMPS text dump (its last snapshot), columns by header name.
    LammpsDump,
}

/// A particle factory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "Factory")]
pub struct FactoryDef {
    /// Name, for messages.
    pub name: String,
    /// Material name.
    pub material: String,
    /// Where particles go.
    pub region: RegionDef,
    /// Radius distribution.
    pub radius: RadiusDef,
    /// Number of particles (exactly one of `count` and `mass`).
    #[serde(default)]
    pub count: Option<u64>,
    /// Total mass (kg).
    #[serde(default)]
    pub mass: Option<f64>,
    /// Simulated time insertion begins (s), default 0.
    #[serde(default)]
    pub start: f64,
    /// Particles per second; `None` = all at once.
    #[serde(default)]
    pub rate: Option<f64>,
    /// Kilograms per second, for a factory given by `mass` (extension).
    #[serde(default)]
    pub mass_rate: Option<f64>,
    /// Initial velocity (m/s), default 0.
    #[serde(default = "zero")]
    pub velocity: V3,
    /// Random centres tried per particle before giving up (extension), default 2000.
    #[serde(default)]
    pub attempts: Option<u32>,
}

/// A factory region.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum RegionDef {
    /// An axis-aligned box.
    Box {
        /// Lower corner (m).
        min: V3,
        /// Upper corner (m).
        max: V3,
    },
    /// A solid cylinder.
    Cylinder {
        /// Centre of the base (m).
        base: V3,
        /// Axis direction.
        axis: V3,
        /// Radius (m).
        radius: f64,
        /// Height (m).
        height: f64,
    },
}

/// A radius distribution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum RadiusDef {
    /// One radius (m).
    Fixed(f64),
    /// Uniform in [min, max] (m).
    Uniform {
        /// Smallest (m).
        min: f64,
        /// Largest (m).
        max: f64,
    },
    /// Truncated normal (m).
    Normal {
        /// Mean (m).
        mean: f64,
        /// Standard deviation (m).
        std: f64,
        /// Smallest (m).
        min: f64,
        /// Largest (m).
        max: f64,
    },
    /// Classes (radius m, mass fraction).
    Table(Vec<(f64, f64)>),
}

/// A wall or body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "Geometry")]
pub struct GeometryDef {
    /// Name (logs: `/geometry/<name>/…`).
    pub name: String,
    /// Material name.
    pub material: String,
    /// Shape.
    pub shape: ShapeDef,
    /// Motion, default `Fixed`.
    #[serde(default)]
    pub motion: MotionDef,
    /// Point the torque is reported about (m, world frame at t = 0); default the shape's own point.
    #[serde(default)]
    pub torque_point: Option<V3>,
    /// Keep per-triangle force totals (extension), default false.
    #[serde(default)]
    pub per_triangle_forces: bool,
}

/// A box face, for `Box(open: [...])`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum BoxFace {
    /// x min.
    XMin,
    /// x max.
    XMax,
    /// y min.
    YMin,
    /// y max.
    YMax,
    /// z min (floor).
    Bottom,
    /// z max (lid).
    Top,
}

/// Geometry shapes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ShapeDef {
    /// Infinite plane (half-space on the normal side).
    Plane {
        /// A point of the plane (m).
        point: V3,
        /// Normal towards the particles.
        normal: V3,
    },
    /// Inner faces of an axis-aligned box.
    Box {
        /// Lower corner (m).
        min: V3,
        /// Upper corner (m).
        max: V3,
        /// Faces left open, default none.
        #[serde(default)]
        open: Vec<BoxFace>,
    },
    /// The outer surface of a solid axis-aligned block (a flat blade, a tine).
    Block {
        /// Lower corner (m).
        min: V3,
        /// Upper corner (m).
        max: V3,
    },
    /// Lateral surface of a cylinder (two-sided).
    Cylinder {
        /// Centre of the base circle (m).
        base: V3,
        /// Axis direction.
        axis: V3,
        /// Radius (m).
        radius: f64,
        /// Height (m).
        height: f64,
        /// Particles inside (a drum) or outside (a shaft); documentation only, the sheet is
        /// two-sided. Default true.
        #[serde(default = "yes")]
        inside: bool,
    },
    /// A cone frustum with an outlet: a funnel.
    Cone {
        /// Centre of the outlet circle (m).
        outlet_center: V3,
        /// Axis from the outlet towards the wide end.
        axis: V3,
        /// Outlet radius (m).
        outlet_radius: f64,
        /// Radius of the wide end (m).
        top_radius: f64,
        /// Height from the outlet to the wide end (m).
        height: f64,
    },
    /// A flat disc or annulus (a plate, a gate).
    Disc {
        /// Centre (m).
        center: V3,
        /// Normal.
        normal: V3,
        /// Radius (m).
        radius: f64,
        /// Radius of the central hole (m), default 0.
        #[serde(default)]
        inner_radius: f64,
    },
    /// A triangle mesh from an STL file (binary or ASCII), relative to the scene file's folder.
    Mesh {
        /// The file.
        stl: String,
        /// File units to metres, default 1.
        #[serde(default = "one")]
        scale: f64,
        /// Placement offset (m), default 0.
        #[serde(default = "zero")]
        offset: V3,
    },
}

/// Geometry motion.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub enum MotionDef {
    /// Never moves.
    #[default]
    Fixed,
    /// Rotation and translation at constant speeds.
    Prescribed {
        /// Rotation axis direction, default (0, 0, 1).
        #[serde(default)]
        rotation_axis: Option<V3>,
        /// A point of the axis (m), default the origin.
        #[serde(default = "zero")]
        rotation_center: V3,
        /// Rotation speed (r/min), default 0.
        #[serde(default)]
        speed_rpm: f64,
        /// Translation velocity (m/s), default 0.
        #[serde(default = "zero")]
        translation_velocity: V3,
        /// Start time (s), default 0.
        #[serde(default)]
        start: f64,
        /// Stop time (s), default never.
        #[serde(default)]
        stop: Option<f64>,
    },
    /// A translation along `direction` whose speed holds the particles' push-back at `force_n`
    /// (a loading platen; docs/geometry.md): v = clamp(k (F_target − F), ±v_max).
    Servo {
        /// Direction the wall advances in, towards the particles (e.g. (0, 0, −1) for a lid).
        direction: V3,
        /// Force the particles are to push back with (N).
        force_n: f64,
        /// Speed per newton of force error k (m/s per N); default `max_speed_m_s / force_n`
        /// (full speed at a 100 % error).
        #[serde(default)]
        gain_m_s_per_n: Option<f64>,
        /// Largest speed (m/s).
        max_speed_m_s: f64,
        /// Start time (s), default 0.
        #[serde(default)]
        start: f64,
        /// Stop time (s), default never.
        #[serde(default)]
        stop: Option<f64>,
    },
    /// Pose and velocity from the multibody model.
    Mechanism {
        /// The body.
        body: String,
    },
}

/// Contact-law options (extension; docs/physics.md). Every field defaults to the engine's default,
/// EDEM's choices; `jkr_lifecycle: Lammps, friction_cap: PullOffShifted, tangential:
/// Tangential(slip_spring: WithDamping, rescale_on_unloading: true)` is LAMMPS `pair granular` with
/// `jkr`, `mindlin_rescale` and its damping-inclusive history.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "ContactModel")]
pub struct ContactModelDef {
    /// `Standard` (EDEM, default), `RelativeSpin` or `Epsd(damping_ratio: η)`.
    #[serde(default)]
    pub rolling: RollingDef,
    /// When a JKR contact exists: `EdemV1` (default), `Lammps` or `Displacement`.
    #[serde(default)]
    pub jkr_lifecycle: JkrLifecycleDef,
    /// The normal load that bounds friction and rolling in a cohesive contact: `Repulsive`
    /// (EDEM, default) or `PullOffShifted` (LAMMPS, Thornton).
    #[serde(default)]
    pub friction_cap: FrictionCapDef,
    /// Tangential spring options.
    #[serde(default)]
    pub tangential: TangentialDef,
    /// Clamp the total normal force so damping never pulls (LIGGGHTS `limitForce`), default false.
    #[serde(default)]
    pub tensile_clamp: bool,
}

/// When a JKR contact exists (docs/physics.md, contact-model.md §2.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum JkrLifecycleDef {
    /// EDEM V1: no hysteresis, attraction before contact down to −2.5449 L.
    #[default]
    EdemV1,
    /// LAMMPS `jkr`: forms on touching, breaks at the force minimum, −1.2277 L.
    Lammps,
    /// Displacement-controlled: forms on touching, breaks at −2.5538 L.
    Displacement,
}

/// The friction load of a cohesive contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum FrictionCapDef {
    /// EDEM: the repulsive part of the JKR force, 4E*a³/(3R*).
    #[default]
    Repulsive,
    /// LAMMPS / Thornton: |F_JKR + 6πγR*|.
    PullOffShifted,
}

/// How the tangential spring is stored while sliding.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum SlipSpringDef {
    /// ξ = −F_t/S_t (LIGGGHTS).
    #[default]
    Elastic,
    /// ξ = −(F_t + η_t v_t)/S_t (LAMMPS `mindlin`).
    WithDamping,
}

/// Tangential spring options.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "Tangential")]
pub struct TangentialDef {
    /// Storage while sliding, default `Elastic`.
    #[serde(default)]
    pub slip_spring: SlipSpringDef,
    /// Scale the spring by a/a_prev when the contact shrinks (LAMMPS `mindlin_rescale`), default
    /// false.
    #[serde(default)]
    pub rescale_on_unloading: bool,
}

/// Rolling resistance model.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum RollingDef {
    /// EDEM Standard.
    #[default]
    Standard,
    /// EDEM Standard without the at-rest limiter (full torque along −ω̂ every step).
    StandardNoLimiter,
    /// EDEM RVD / LIGGGHTS CDT.
    RelativeSpin,
    /// Elastic–plastic spring–dashpot.
    Epsd {
        /// Viscous damping ratio.
        damping_ratio: f64,
    },
}

/// What to write.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// The MCAP log, relative to the scene file's folder.
    pub mcap: String,
    /// Particle frames every this many simulated seconds.
    pub frame_every: f64,
    /// Probes, wrenches, diagnostics every this many seconds; default every step.
    #[serde(default)]
    pub probe_every: Option<f64>,
    /// Particle ids whose full state is logged.
    #[serde(default)]
    pub probes: Vec<u32>,
    /// Checkpoints every this many seconds.
    #[serde(default)]
    pub checkpoint_every: Option<f64>,
}

/// An included material file: materials and interactions, e.g. a calibrated soil.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "Materials")]
pub struct MaterialsFile {
    /// Materials by name.
    #[serde(default)]
    pub materials: BTreeMap<String, MaterialDef>,
    /// Interactions.
    #[serde(default)]
    pub interactions: Vec<InteractionDef>,
    /// Who made the file, when a calibration did: a scene that includes it with another engine
    /// version or other contact-law options gets a warning.
    #[serde(default)]
    pub made_by: Option<MadeBy>,
}

/// The engine and options a calibrated material file was made with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "MadeBy")]
pub struct MadeBy {
    /// soilbin version.
    pub version: String,
    /// git commit, when known.
    #[serde(default)]
    pub git_commit: Option<String>,
    /// The engine's physics revision (`soilbin_dem::PHYSICS_REVISION`), when recorded: a build of
    /// the same revision computes the same laws, whatever its commit.
    #[serde(default)]
    pub physics_revision: Option<u32>,
    /// The contact-law options the trials ran with.
    #[serde(default)]
    pub contact_model: ContactModelDef,
    /// What made it (the command and campaign).
    #[serde(default)]
    pub by: String,
}
