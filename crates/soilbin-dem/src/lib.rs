//! # soilbin-dem — the particle engine
//!
//! A discrete element method engine for soil: spheres with Hertz–Mindlin (no slip) contact, EDEM
//! restitution damping, JKR cohesion and rolling friction, integrated by velocity Verlet in f64.
//! It does no file I/O and prints nothing; scene files, logging and the CLI sit on top.
//!
//! ```
//! use soilbin_dem::*;
//! use glam::DVec3;
//! let mut mats = MaterialSet::new();
//! let soil = mats.add("soil", Material::from_shear(2650.0, 1.0e7, 0.3)?)?;
//! mats.set_interaction(soil, soil, Interaction { restitution: 0.5, static_friction: 0.5,
//!     rolling_friction: 0.1, surface_energy: 0.0 })?;
//! let mut sim = SimulationBuilder::new(mats)
//!     .gravity(DVec3::new(0.0, 0.0, -9.81))
//!     .wall(Wall::fixed("floor", Plane::new(DVec3::ZERO, DVec3::Z), soil))
//!     .particle(ParticleSpec::at_rest(soil, 2.5e-3, DVec3::new(0.0, 0.0, 2.6e-3)))
//!     .build()?;
//! sim.run(100)?;
//! assert!(sim.particles().position[0].z < 2.6e-3);
//! # Ok::<(), DemError>(())
//! ```
//!
//! ## Glossary of symbols
//! | symbol | meaning | unit |
//! |---|---|---|
//! | δ | overlap R_i + R_j − ‖x_i − x_j‖ (negative across a gap) | m |
//! | n | contact normal from j (or the wall) to i | – |
//! | R*, m* | effective radius and mass | m, kg |
//! | E*, G* | effective Young's and shear modulus | Pa |
//! | a | contact radius (Hertz √(R*δ), or JKR) | m |
//! | ξ | tangential spring displacement (history) | m |
//! | γ | surface energy per surface (EDEM / LAMMPS) | J/m² |
//! | L | JKR length (R*γ²/E*²)^{1/3} | m |
//! | μ_s, μ_r | sliding and rolling friction | – |
//! | β | ln e / √(ln² e + π²) | – |
//! | T_R | Rayleigh time | s |

#![warn(missing_docs)]

/// The physics revision: a number that changes when, and only when, a change to the engine alters
/// the arithmetic of a law — the contact laws, the wall contacts, the integrator — and so what a
/// run computes beyond the order of its sums. A file calibrated under one revision holds for every
/// build of that revision, whatever its commit, in the sense its calibration was verified in: a
/// reordered sum changes a granular run's bits as another seed does, and the calibration is a
/// statement over seeds (docs/calibration.md). `tests/physics_revision.rs` fails when the laws'
/// results change and this number does not.
pub const PHYSICS_REVISION: u32 = 1;

pub mod contact;
pub mod error;
pub mod factory;
pub mod material;
pub mod neighbor;
pub mod particles;
pub mod sim;
mod step;
pub mod timestep;
pub mod wall;

pub use contact::{
    ContactHistory, ContactLaw, FrictionCap, JkrLifecycle, NormalModel, PairKernel, RollingModel,
    SlipSpring, TangentialModel,
};
pub use contact::{PairParams, PairTable};
pub use error::{DemError, DemResult, Instability, InstabilityCause, ParameterError};
pub use factory::{
    Amount, Factory, FactoryState, RadiusDistribution, Region, Rng, Schedule, MAX_INSERTED_FRACTION,
};
pub use material::{Interaction, Material, MaterialId, MaterialSet};
pub use particles::{ParticleSpec, Particles};
pub use sim::{
    BuildPlan, Diagnostics, LegacySimState, Model, SimState, SimStateV6, SimStateV7, Simulation,
    SimulationBuilder, StageTimes, WallState, PLANNED_BYTES_PER_PARTICLE,
};
pub use timestep::{TimeStep, TimeStepInfo};
pub use wall::{
    Block, BoxInner, Cylinder, Disc, Funnel, Location, MeshReport, Motion, Plane, Pose,
    PrescribedMotion, ServoMotion, SurfacePoint, TriangleMesh, Wall, WallId, WallShape, Wrench,
};
