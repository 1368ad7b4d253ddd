//! Errors of the particle engine. Every variant says what was wrong and why, in words a user can act on.

use std::fmt;

/// An error from building or stepping a DEM model.
#[derive(Debug, Clone, PartialEq)]
pub enum DemError {
    /// A material or interaction value outside its physical range; the field is named as scene
    /// files name it, so a file reader can point at it.
    Parameter(ParameterError),
    /// A parameter of another object (factory, wall, law) is physically impossible.
    InvalidParameter {
        /// What the parameter is (e.g. `material 0 poisson`).
        what: String,
        /// The value given.
        value: f64,
        /// Why it is refused and what is expected.
        reason: String,
    },
    /// Two materials that can touch have no interaction defined.
    MissingInteraction {
        /// First material index.
        a: usize,
        /// Second material index.
        b: usize,
    },
    /// An index (material, particle, wall) does not exist.
    UnknownIndex {
        /// What kind of object.
        what: &'static str,
        /// The index given.
        index: usize,
        /// How many exist.
        len: usize,
    },
    /// The time step cannot be used.
    TimeStep {
        /// The step asked for (s).
        step: f64,
        /// Why it is refused.
        reason: String,
    },
    /// The run went unstable; the state is left as it was when detected.
    Unstable(Instability),
    /// The simulation would need more memory than the machine has.
    Resources {
        /// Particles it would hold.
        particles: u64,
        /// Engine memory they need (B).
        bytes_needed: f64,
        /// Memory available (B).
        bytes_available: u64,
        /// The planning figure per particle (B).
        bytes_per_particle: u64,
    },
    /// A factory that inserts at once asks for more solid than its region can hold.
    Overfull {
        /// The factory's name.
        factory: String,
        /// What was asked for, with its unit.
        requested: String,
        /// The solid volume asked for (m³).
        solid_volume: f64,
        /// The region's volume (m³).
        region_volume: f64,
        /// The most a region is let hold (a fraction of its volume).
        max_fraction: f64,
    },
    /// A particle factory could not place what it was asked for.
    Insertion {
        /// The factory's name.
        factory: String,
        /// What was asked for, with its unit (`2000 particles`, `1.5 kg`).
        requested: String,
        /// Particles placed before it gave up.
        fitted: u64,
        /// Mass placed before it gave up (kg).
        fitted_mass: f64,
        /// Why.
        reason: String,
    },
}

/// A material or interaction value outside its physical range. The rule lives once, here in the
/// engine; readers of files map `field` onto their own paths.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterError {
    /// Whose value it is: `material "soil"`, `interaction ("soil", "steel")`.
    pub owner: String,
    /// The field, as scene files name it (`poisson`, `restitution`).
    pub field: &'static str,
    /// The value given.
    pub value: f64,
    /// What is expected, with its unit (`a Poisson's ratio in (−1, 0.5)`).
    pub expected: &'static str,
}

impl ParameterError {
    /// "expected …, found …", without the owner (for a reader that points at the field itself).
    pub fn expectation(&self) -> String {
        format!("expected {}, found {}", self.expected, self.value)
    }
}

impl fmt::Display for ParameterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}: {}", self.owner, self.field, self.expectation())
    }
}

/// Diagnosis of an unstable run.
#[derive(Debug, Clone, PartialEq)]
pub struct Instability {
    /// Simulated time at detection (s).
    pub time: f64,
    /// Step number at detection.
    pub step: u64,
    /// Stable id of the particle concerned.
    pub particle_id: u32,
    /// Its position (m).
    pub position: [f64; 3],
    /// What happened.
    pub cause: InstabilityCause,
}

/// The reason a run was declared unstable.
#[derive(Debug, Clone, PartialEq)]
pub enum InstabilityCause {
    /// A position, velocity or force became NaN or infinite.
    NonFinite,
    /// A particle–particle overlap exceeded the allowed fraction of the smaller radius.
    Overlap {
        /// Stable id of the other particle.
        other_id: u32,
        /// Overlap divided by the smaller radius.
        relative_overlap: f64,
        /// The bound that was passed.
        bound: f64,
    },
    /// A particle moved more than the overlap bound × its radius in one step: the energy is blowing up.
    Runaway {
        /// Its speed (m/s).
        speed: f64,
        /// The speed that covers the bound in one step (m/s).
        limit: f64,
    },
    /// A particle–wall overlap exceeded the allowed fraction of the radius.
    WallOverlap {
        /// Index of the wall.
        wall: usize,
        /// Overlap divided by the radius.
        relative_overlap: f64,
        /// The bound that was passed.
        bound: f64,
    },
}

impl DemError {
    /// An invalid-parameter error.
    pub(crate) fn invalid(what: impl Into<String>, value: f64, reason: impl Into<String>) -> Self {
        DemError::InvalidParameter {
            what: what.into(),
            value,
            reason: reason.into(),
        }
    }

    /// The same error with its parameter named inside `owner` (`factory 'bed': mass`).
    pub fn within(self, owner: &str) -> Self {
        match self {
            DemError::Parameter(mut p) => {
                p.owner = format!("{owner}: {}", p.owner);
                DemError::Parameter(p)
            }
            DemError::InvalidParameter {
                what,
                value,
                reason,
            } => DemError::InvalidParameter {
                what: format!("{owner}: {what}"),
                value,
                reason,
            },
            other => other,
        }
    }
}

impl fmt::Display for DemError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DemError::Parameter(p) => write!(f, "{p}"),
            DemError::InvalidParameter {
                what,
                value,
                reason,
            } => {
                write!(f, "{what} = {value}: {reason}")
            }
            DemError::MissingInteraction { a, b } => write!(
                f,
                "no interaction defined between materials {a} and {b}, which can touch: \
                 every pair of materials in use needs restitution, friction and surface energy"
            ),
            DemError::UnknownIndex { what, index, len } => {
                write!(f, "{what} {index} does not exist (there are {len})")
            }
            DemError::TimeStep { step, reason } => {
                write!(f, "time step {step:e} s refused: {reason}")
            }
            DemError::Unstable(i) => write!(f, "{i}"),
            DemError::Resources {
                particles,
                bytes_needed,
                bytes_available,
                bytes_per_particle,
            } => write!(
                f,
                "the scene would hold {particles} particles, about {:.1} GB of engine memory \
                 ({} B a particle); this machine has {:.1} GB available: lower the count or the mass",
                bytes_needed / 1e9,
                bytes_per_particle,
                *bytes_available as f64 / 1e9
            ),
            DemError::Overfull {
                factory,
                requested,
                solid_volume,
                region_volume,
                max_fraction,
            } => write!(
                f,
                "factory '{factory}' asks for {requested} at once, {solid_volume:.4e} m³ of solid, \
                 {:.0}% of its region's {region_volume:.4e} m³; random insertion fills at most \
                 about 38% and no random packing passes {:.0}%: enlarge the region, insert at a \
                 rate, or ask for less",
                100.0 * solid_volume / region_volume,
                100.0 * max_fraction
            ),
            DemError::Insertion {
                factory,
                requested,
                fitted,
                fitted_mass,
                reason,
            } => write!(
                f,
                "factory '{factory}' could not insert {requested}: only {fitted} particles \
                 ({fitted_mass:.6e} kg) fitted; {reason}"
            ),
        }
    }
}

impl fmt::Display for Instability {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [x, y, z] = self.position;
        write!(
            f,
            "run unstable at t = {:.6e} s (step {}): particle id {} at ({x:.6e}, {y:.6e}, {z:.6e}) m: ",
            self.time, self.step, self.particle_id
        )?;
        match &self.cause {
            InstabilityCause::NonFinite => write!(
                f,
                "its position, velocity or force is not finite (NaN or infinity); \
                 the time step is probably too large for the stiffness or speed"
            ),
            InstabilityCause::Overlap { other_id, relative_overlap, bound } => write!(
                f,
                "overlap with particle id {other_id} is {relative_overlap:.3} of the smaller radius \
                 (bound {bound}); reduce the time step or the impact speed, or raise the stiffness"
            ),
            InstabilityCause::Runaway { speed, limit } => write!(
                f,
                "it moves at {speed:.4e} m/s, past {limit:.4e} m/s, the speed that covers the overlap \
                 bound in one step: the energy is blowing up; reduce the time step or find the source \
                 of energy (a wall moving too fast, overlapping particles at the start)"
            ),
            InstabilityCause::WallOverlap { wall, relative_overlap, bound } => write!(
                f,
                "overlap with wall {wall} is {relative_overlap:.3} of its radius (bound {bound}); \
                 reduce the time step or the wall speed"
            ),
        }
    }
}

impl std::error::Error for DemError {}

/// Shorthand for results of this crate.
pub type DemResult<T> = Result<T, DemError>;
