//! Time stepping: the step rule, the end time and what may end a run earlier.

use serde::{Deserialize, Serialize};

/// Time stepping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Time {
    /// `Fixed(seconds)` or `Rayleigh(fraction: f)`.
    pub step: StepDef,
    /// Absolute simulated end time (s).
    pub end: f64,
    /// End earlier when a condition is met: `HeapAtRest(...)`, the spec's stopping rule of an
    /// angle-of-repose trial.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub until: Option<UntilDef>,
}

/// A condition that ends a run before its end time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum UntilDef {
    /// The spec's stopping rule (`soil-and-repose.md` §3): checked every `check_every` s after
    /// `after`; while every particle is slower than `speed` the heap on the plate is measured, and the
    /// run ends once its angle has moved less than `angle_change_deg` over `window` s.
    HeapAtRest {
        /// No check before this time (s): the heap is forming.
        after: f64,
        /// Every particle slower than this (m/s), default 1e-3.
        #[serde(default = "rest_speed")]
        speed: f64,
        /// Largest change of the angle over the window (deg), default 0.2.
        #[serde(default = "rest_angle")]
        angle_change_deg: f64,
        /// The window (s), default 0.5.
        #[serde(default = "rest_window")]
        window: f64,
        /// Interval of the checks (s), default 0.05.
        #[serde(default = "rest_check")]
        check_every: f64,
        /// The plate's top (m), default 0.
        #[serde(default)]
        plate_z: f64,
        /// The plate's radius about the z axis (m); default unbounded.
        #[serde(default)]
        plate_radius: Option<f64>,
        /// Radial bins of the profile in mean diameters, default 1.5.
        #[serde(default = "rest_bins")]
        bin_diameters: f64,
        /// Fewest bins in a view's band, default 5.
        #[serde(default = "rest_min_bins")]
        min_bins: usize,
        /// Least R² of a view's line, default 0.95.
        #[serde(default = "rest_r2")]
        min_r2: f64,
        /// Azimuthal sectors of the measurement, default 24.
        #[serde(default = "rest_sectors")]
        sectors: usize,
    },
}

fn rest_speed() -> f64 {
    1e-3
}
fn rest_angle() -> f64 {
    0.2
}
fn rest_window() -> f64 {
    0.5
}
fn rest_check() -> f64 {
    0.05
}
fn rest_bins() -> f64 {
    1.5
}
fn rest_min_bins() -> usize {
    5
}
fn rest_r2() -> f64 {
    0.95
}
fn rest_sectors() -> usize {
    24
}

/// The time-step rule.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum StepDef {
    /// A fixed step (s).
    Fixed(f64),
    /// A fraction of the Rayleigh time of the smallest particle.
    Rayleigh {
        /// Fraction of T_R (0.2 is usual).
        fraction: f64,
    },
}
