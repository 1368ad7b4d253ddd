//! Responses: named numbers read from a finished trial's log — a statistic of a JSON series over a
//! time or carrier-angle window (the soil resistance, a geometry's wrench, the drive torque), the
//! angle of repose of the last frame, bulk density, solid fraction and bed height of the last frame,
//! the fraction of the particles above a height.
//!
//! A trial resumed after it was killed has its log in segments; the series are read across them as
//! one (each segment up to the time the next one starts from), so a resumed trial's responses are
//! those of the same trial run straight through.

use super::shear::{ShearArea, ShearBox, ShearRead};
use super::surface::bed_height;
use serde::{Deserialize, Serialize};
use soilbin_cosim::repose::{measure, ReposeError, ReposeOptions, Sphere};
use soilbin_log::{FrameError, LogError, Message};
use std::path::PathBuf;

/// A point (m).
pub type V3 = (f64, f64, f64);

/// A response, as the campaign file names it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ResponseDef {
    /// A statistic of a field of a JSON topic (`/soil_resistance` `fx_n`, `/geometry/blade/wrench`
    /// `force_n_x`, `/mechanism/state` `drive_torque_nm`) over a window.
    Series {
        /// The topic.
        topic: String,
        /// The field; `name_x`, `name_y`, `name_z` for a component of a vector field.
        field: String,
        /// The statistic.
        stat: Stat,
        /// The window, default the whole run.
        #[serde(default)]
        window: Window,
    },
    /// The angle of repose of the last particle frame (deg).
    AngleOfRepose {
        /// Plate height (m); default the lowest sphere bottom.
        #[serde(default)]
        plate_z: Option<f64>,
        /// Plate radius about the heap's axis (m); default unbounded.
        #[serde(default)]
        plate_radius: Option<f64>,
        /// Width of the profile's radial bins in mean diameters, default 1.5 (a small heap needs
        /// narrower bins to have `min_bins` in its band).
        #[serde(default)]
        bin_diameters: Option<f64>,
        /// Fewest bins in the 20–80 % height band for a view to count, default 5.
        #[serde(default)]
        min_bins: Option<usize>,
        /// Least R² of a view's straight line for it to count, default 0.95.
        #[serde(default)]
        min_r2: Option<f64>,
        /// Azimuthal sectors of the measurement, default 24.
        #[serde(default)]
        sectors: Option<usize>,
    },
    /// Mass of the spheres whose centres lie in the box, over its volume (kg/m³), last frame (or first).
    BulkDensity {
        /// Lower corner (m).
        min: V3,
        /// Upper corner (m).
        max: V3,
        /// Measure the first frame instead of the last, default false.
        #[serde(default)]
        first: bool,
    },
    /// Volume of the spheres whose centres lie in the box, over its volume, last frame (or first).
    SolidFraction {
        /// Lower corner (m).
        min: V3,
        /// Upper corner (m).
        max: V3,
        /// Measure the first frame instead of the last, default false.
        #[serde(default)]
        first: bool,
    },
    /// The bed's surface height (m): over square columns of about two mean diameters that tile the
    /// rectangle in whole cells ([`super::surface`]), the mean of the highest sphere top in each
    /// occupied one; last frame (the first with `first: true`: a restarted bed before the tool
    /// disturbs it), within an optional xy rectangle (where a side is not given, the spheres'
    /// centres bound it).
    BedHeight {
        /// Lower xy corner (m), default unbounded.
        #[serde(default)]
        min: Option<(f64, f64)>,
        /// Upper xy corner (m), default unbounded.
        #[serde(default)]
        max: Option<(f64, f64)>,
        /// Measure the first frame instead of the last, default false.
        #[serde(default)]
        first: bool,
    },
    /// The fraction of the particles whose centres lie above a height (m), last frame: the soil
    /// a funnel still holds above its outlet.
    FractionAbove {
        /// The height (m).
        z: f64,
    },
    /// A direct shear box's shear or normal stress on its split plane (Pa), or the displacement
    /// of the peak (m): [`super::shear`].
    DirectShear {
        /// Geometries of the fixed upper half (ring, platen).
        upper: Vec<String>,
        /// A geometry of the moving lower half.
        lower: String,
        /// Height of the split plane (m).
        split_z: f64,
        /// The ring's axis (x, y) (m), default (0, 0).
        #[serde(default)]
        centre: (f64, f64),
        /// `Rings(r)` or `RingOnPlate(r)`.
        area: ShearArea,
        /// Which number.
        read: ShearRead,
        /// Width of the displacement bins (m), default 0.5 mm.
        #[serde(default)]
        bin_m: Option<f64>,
    },
}

/// A statistic of a series over its window.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Stat {
    /// Time average (trapezoidal, over the samples' span).
    Mean,
    /// Smallest value.
    Min,
    /// Largest value.
    Max,
    /// Value of largest magnitude, with its sign (a peak).
    AbsMax,
    /// Time integral (trapezoidal), e.g. N·s for a force.
    Impulse,
    /// Last value.
    Final,
}

/// Which samples of a series count.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum Window {
    /// Every sample.
    #[default]
    All,
    /// Samples with t0 ≤ time ≤ t1 (s).
    Time(f64, f64),
    /// Samples with a0 ≤ carrier angle ≤ a1 (deg, the record's `carrier_angle_deg`).
    Angle(f64, f64),
    /// Samples where a geometry's wrench record has travelled d0 ≤ d ≤ d1 (m) from its first
    /// sample: the distance of its `about_m` point, which moves with the geometry (a blade's steady
    /// part, whatever its speed).
    Travel(f64, f64),
}

impl ResponseDef {
    /// Checks the definition; the message says what is expected.
    pub fn check(&self) -> Result<(), String> {
        let bad_box = |min: &V3, max: &V3| !(max.0 > min.0 && max.1 > min.1 && max.2 > min.2);
        match self {
            ResponseDef::Series { topic, window, .. } => {
                if !topic.starts_with('/') {
                    return Err(format!("expected a topic starting with /, found `{topic}`"));
                }
                match window {
                    Window::Time(a, b) | Window::Angle(a, b) | Window::Travel(a, b)
                        if a.is_nan() || b.is_nan() || b <= a =>
                    {
                        Err(format!(
                            "expected a window with its end after its start, found ({a}, {b})"
                        ))
                    }
                    _ => Ok(()),
                }
            }
            ResponseDef::AngleOfRepose {
                bin_diameters: Some(b),
                ..
            } if !(*b > 0.0 && b.is_finite()) => Err(format!(
                "expected a positive bin width in mean diameters, found {b}"
            )),
            ResponseDef::AngleOfRepose {
                sectors: Some(n), ..
            } if *n < 4 => Err(format!(
                "expected at least 4 sectors (the four views), found {n}"
            )),
            ResponseDef::AngleOfRepose {
                min_bins: Some(n), ..
            } if *n < 2 => Err(format!("expected at least 2 bins for a slope, found {n}")),
            ResponseDef::AngleOfRepose {
                min_r2: Some(r), ..
            } if !(0.0..=1.0).contains(r) => {
                Err(format!("expected an R² between 0 and 1, found {r}"))
            }
            ResponseDef::FractionAbove { z } if !z.is_finite() => {
                Err(format!("expected a height (m), found {z}"))
            }
            ResponseDef::BulkDensity { min, max, .. }
            | ResponseDef::SolidFraction { min, max, .. }
                if bad_box(min, max) =>
            {
                Err("expected max above min on every axis (m)".into())
            }
            ResponseDef::DirectShear {
                upper, area, bin_m, ..
            } => {
                if upper.is_empty() {
                    return Err(
                        "expected the upper half's geometries, e.g. [\"upper\", \"platen\"]".into(),
                    );
                }
                if !(area.radius() > 0.0 && area.radius().is_finite()) {
                    return Err(format!(
                        "expected a positive ring radius (m), found {}",
                        area.radius()
                    ));
                }
                match bin_m {
                    Some(b) if !(*b > 0.0 && b.is_finite()) => {
                        Err(format!("expected a positive bin width (m), found {b}"))
                    }
                    _ => Ok(()),
                }
            }
            _ => Ok(()),
        }
    }
}

/// Why a response cannot be read from a trial's log.
#[derive(Debug, thiserror::Error)]
pub enum ResponseError {
    /// A log cannot be read.
    #[error(transparent)]
    Log(#[from] LogError),
    /// The log holds no particle frame.
    #[error("{} has no /particles frame", .0.display())]
    NoFrame(PathBuf),
    /// The frame cannot be decoded.
    #[error(transparent)]
    Frame(#[from] FrameError),
    /// The heap cannot be measured.
    #[error(transparent)]
    Repose(#[from] ReposeError),
    /// The series has no sample in the window, or no such field.
    #[error("{topic} `{field}`: {why}")]
    Series {
        /// The topic.
        topic: String,
        /// The field.
        field: String,
        /// What is missing.
        why: String,
    },
    /// Nothing of the frame lies in the region.
    #[error("no particle in the region")]
    EmptyRegion,
    /// A shear box's curve cannot be read.
    #[error("direct shear: {0}")]
    Shear(String),
}

/// A trial's log, in the segments a resumed trial leaves, read once.
#[derive(Debug, Clone, Default)]
pub struct TrialLogs {
    /// Every message, segments merged: each segment up to the time the next one starts from.
    pub messages: Vec<Message>,
    /// Densities by material id (kg/m³), for bulk densities.
    pub densities: Vec<f64>,
    /// The scene's gravity along z (m/s²), for weights.
    pub gravity_z: f64,
}

impl TrialLogs {
    /// Reads the segments in order; `densities` by material id, `gravity_z` the scene's gravity
    /// along z (m/s²).
    pub fn read(
        segments: &[PathBuf],
        densities: Vec<f64>,
        gravity_z: f64,
    ) -> Result<TrialLogs, LogError> {
        let mut parts = Vec::with_capacity(segments.len());
        for s in segments {
            parts.push(soilbin_log::read_messages(s, &[])?.messages);
        }
        // a later segment starts from a checkpoint at its first message's time t_c: the earlier one
        // holds every record up to t_c, the later one every record after it
        let starts: Vec<f64> = parts.iter().map(|p| first_time(p)).collect();
        let mut messages = Vec::new();
        for (k, part) in parts.iter().enumerate() {
            let from = if k == 0 { f64::NEG_INFINITY } else { starts[k] };
            let until = starts.get(k + 1).copied().unwrap_or(f64::INFINITY);
            messages.extend(
                part.iter()
                    .filter(|m| m.time_s > from && m.time_s <= until)
                    .cloned(),
            );
        }
        Ok(TrialLogs {
            messages,
            densities,
            gravity_z,
        })
    }

    /// (time, JSON value) of every message on `topic`, in time order.
    pub(crate) fn series(&self, topic: &str) -> Vec<(f64, serde_json::Value)> {
        self.messages
            .iter()
            .filter(|m| m.topic == topic)
            .filter_map(|m| Some((m.time_s, serde_json::from_slice(&m.data).ok()?)))
            .collect()
    }

    /// The first particle frame.
    fn first_frame(&self) -> Option<&Message> {
        self.messages.iter().find(|m| m.topic == "/particles")
    }

    /// The last particle frame.
    fn last_frame(&self) -> Option<&Message> {
        self.messages.iter().rev().find(|m| m.topic == "/particles")
    }
}

/// The time of a segment's first message.
fn first_time(part: &[Message]) -> f64 {
    part.first().map(|m| m.time_s).unwrap_or(f64::INFINITY)
}

/// The spheres of a particle frame.
pub(crate) fn frame_spheres(frame: &Message) -> Result<Vec<Sphere>, FrameError> {
    Ok(soilbin_log::decode_particles(&frame.data)?
        .iter()
        .map(|p| Sphere {
            position: glam::DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64),
            radius: p[3] as f64,
            speed: p[4] as f64,
        })
        .collect())
}

/// The statistic `stat` of (t, y) samples.
pub fn statistic(samples: &[(f64, f64)], stat: Stat) -> Option<f64> {
    let (first, last) = (samples.first()?, samples.last()?);
    let trapezoid = || {
        samples
            .windows(2)
            .map(|w| 0.5 * (w[0].1 + w[1].1) * (w[1].0 - w[0].0))
            .sum::<f64>()
    };
    let ys = samples.iter().map(|s| s.1);
    Some(match stat {
        Stat::Mean if samples.len() == 1 => first.1,
        Stat::Mean => trapezoid() / (last.0 - first.0),
        Stat::Impulse => trapezoid(),
        Stat::Min => ys.fold(f64::INFINITY, f64::min),
        Stat::Max => ys.fold(f64::NEG_INFINITY, f64::max),
        Stat::AbsMax => ys.fold(0.0, |a, b| if b.abs() > a.abs() { b } else { a }),
        Stat::Final => last.1,
    })
}

/// The value of response `def` in a trial's logs.
pub fn evaluate(def: &ResponseDef, logs: &TrialLogs) -> Result<f64, ResponseError> {
    match def {
        ResponseDef::Series {
            topic,
            field,
            stat,
            window,
        } => series_statistic(logs, topic, field, *stat, *window),
        ResponseDef::AngleOfRepose {
            plate_z,
            plate_radius,
            bin_diameters,
            min_bins,
            min_r2,
            sectors,
        } => {
            let spheres = last_spheres(logs)?;
            let d = ReposeOptions::default();
            let mut o = ReposeOptions {
                plate_z: *plate_z,
                bin_diameters: bin_diameters.unwrap_or(d.bin_diameters),
                min_bins: min_bins.unwrap_or(d.min_bins),
                min_r2: min_r2.unwrap_or(d.min_r2),
                sectors: sectors.unwrap_or(d.sectors),
                ..d
            };
            if let Some(r) = plate_radius {
                if let Ok(first) = measure(&spheres, &o) {
                    o.plate = Some((first.axis.0, first.axis.1, *r));
                }
            }
            Ok(measure(&spheres, &o)?.mean_deg)
        }
        ResponseDef::BulkDensity { min, max, first }
        | ResponseDef::SolidFraction { min, max, first } => {
            let frame = if *first {
                logs.first_frame()
            } else {
                logs.last_frame()
            }
            .ok_or(ResponseError::NoFrame(PathBuf::new()))?;
            let points = soilbin_log::decode_particles(&frame.data)?;
            let inside = |p: &[f32; 6]| {
                let (x, y, z) = (p[0] as f64, p[1] as f64, p[2] as f64);
                (min.0..=max.0).contains(&x)
                    && (min.1..=max.1).contains(&y)
                    && (min.2..=max.2).contains(&z)
            };
            let volume = (max.0 - min.0) * (max.1 - min.1) * (max.2 - min.2);
            let sphere = |r: f64| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
            let density = matches!(def, ResponseDef::BulkDensity { .. });
            let total: f64 = points
                .iter()
                .filter(|p| inside(p))
                .map(|p| {
                    let rho = logs
                        .densities
                        .get(p[5] as usize)
                        .copied()
                        .unwrap_or(f64::NAN);
                    sphere(p[3] as f64) * if density { rho } else { 1.0 }
                })
                .sum();
            Ok(total / volume)
        }
        ResponseDef::BedHeight { min, max, first } => {
            let frame = if *first {
                logs.first_frame()
            } else {
                logs.last_frame()
            };
            let spheres = frame_spheres(frame.ok_or(ResponseError::NoFrame(PathBuf::new()))?)?;
            bed_height(&spheres, *min, *max).ok_or(ResponseError::EmptyRegion)
        }
        ResponseDef::FractionAbove { z } => {
            let spheres = last_spheres(logs)?;
            if spheres.is_empty() {
                return Err(ResponseError::EmptyRegion);
            }
            let above = spheres.iter().filter(|p| p.position.z > *z).count();
            Ok(above as f64 / spheres.len() as f64)
        }
        ResponseDef::DirectShear {
            upper,
            lower,
            split_z,
            centre,
            area,
            read,
            bin_m,
        } => {
            let b = ShearBox {
                upper,
                lower,
                split_z: *split_z,
                centre: *centre,
                area: *area,
                bin: bin_m.unwrap_or(5e-4),
            };
            let series = |topic: &str| logs.series(topic);
            let shear_logs = super::shear::ShearLogs {
                series: &series,
                frames: logs
                    .messages
                    .iter()
                    .filter(|m| m.topic == "/particles")
                    .collect(),
                densities: &logs.densities,
                gravity_z: logs.gravity_z,
            };
            let points = super::shear::curve(&shear_logs, &b)
                .map_err(|e| ResponseError::Shear(e.to_string()))?;
            super::shear::read(&points, *read)
                .ok_or_else(|| ResponseError::Shear("no point on the curve".into()))
        }
    }
}

/// A statistic of a field of a JSON topic over a window.
fn series_statistic(
    logs: &TrialLogs,
    topic: &str,
    field: &str,
    stat: Stat,
    window: Window,
) -> Result<f64, ResponseError> {
    let err = |why: String| ResponseError::Series {
        topic: topic.to_string(),
        field: field.to_string(),
        why,
    };
    let series = logs.series(topic);
    if series.is_empty() {
        return Err(err("the log has no message on this topic".into()));
    }
    let mut samples = Vec::with_capacity(series.len());
    let about = |v: &serde_json::Value| {
        soilbin_log::plot::vector(v, "about_m").ok_or_else(|| {
            err(
                "a travel window needs a geometry's wrench (about_m), which this topic lacks"
                    .into(),
            )
        })
    };
    let start = match window {
        Window::Travel(..) => Some(about(&series[0].1)?),
        _ => None,
    };
    for (t, v) in &series {
        let inside = match window {
            Window::Travel(a, b) => {
                let (p, o) = (about(v)?, start.unwrap_or_default());
                let d =
                    ((p[0] - o[0]).powi(2) + (p[1] - o[1]).powi(2) + (p[2] - o[2]).powi(2)).sqrt();
                (a..=b).contains(&d)
            }
            Window::All => true,
            Window::Time(a, b) => (a..=b).contains(t),
            Window::Angle(a, b) => {
                let angle = v["carrier_angle_deg"].as_f64().ok_or_else(|| {
                    err("an angle window needs carrier_angle_deg, which this topic lacks".into())
                })?;
                (a..=b).contains(&angle)
            }
        };
        if inside {
            let y = soilbin_log::plot::field(v, field)
                .ok_or_else(|| err(format!("no such field (the record has: {})", keys(v))))?;
            samples.push((*t, y));
        }
    }
    statistic(&samples, stat).ok_or_else(|| err("no sample in the window".into()))
}

fn keys(v: &serde_json::Value) -> String {
    v.as_object()
        .map(|o| o.keys().cloned().collect::<Vec<_>>().join(", "))
        .unwrap_or_default()
}

fn last_spheres(logs: &TrialLogs) -> Result<Vec<Sphere>, ResponseError> {
    let frame = logs
        .last_frame()
        .ok_or(ResponseError::NoFrame(PathBuf::new()))?;
    Ok(frame_spheres(frame)?)
}
