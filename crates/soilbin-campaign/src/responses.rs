//! Responses read from a finished trial's log: the angle of repose of a particle frame.

use soilbin_cosim::repose::{measure, Repose, ReposeError, ReposeOptions, Sphere};
use soilbin_log::{FrameError, LogError};
use std::path::Path;

/// Why a log's heap cannot be measured.
#[derive(Debug, thiserror::Error)]
pub enum ResponseError {
    /// The log cannot be read.
    #[error(transparent)]
    Log(#[from] LogError),
    /// The log holds no particle frame.
    #[error("{} has no /particles frame", .0.display())]
    NoFrame(std::path::PathBuf),
    /// The frame cannot be decoded.
    #[error(transparent)]
    Frame(#[from] FrameError),
    /// The heap cannot be measured.
    #[error(transparent)]
    Repose(#[from] ReposeError),
}

/// A heap measured in a log's particle frame.
#[derive(Debug, Clone)]
pub struct LogRepose {
    /// Simulated time of the frame (s).
    pub time: f64,
    /// The measurement.
    pub repose: Repose,
    /// Where the log is damaged, if it is (the frames before were read).
    pub damage: Option<String>,
}

/// The angle of repose in the frame of `log` nearest `time` (the last frame by default), with the
/// plate at `options.plate_z`; `plate_radius` bounds the plate about the heap's axis, found first
/// without a bound.
pub fn repose_of_log(
    log: &Path,
    time: Option<f64>,
    options: &ReposeOptions,
    plate_radius: Option<f64>,
) -> Result<LogRepose, ResponseError> {
    let read = soilbin_log::read_messages(log, &["/particles"])?;
    let frame = match time {
        None => read.messages.last(),
        Some(t) => read
            .messages
            .iter()
            .min_by(|a, b| (a.time_s - t).abs().total_cmp(&(b.time_s - t).abs())),
    };
    let frame = frame.ok_or_else(|| ResponseError::NoFrame(log.to_path_buf()))?;
    let spheres: Vec<Sphere> = soilbin_log::decode_particles(&frame.data)?
        .iter()
        .map(|p| Sphere {
            position: glam::DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64),
            radius: p[3] as f64,
            speed: p[4] as f64,
        })
        .collect();
    let mut o = *options;
    if let Some(r) = plate_radius {
        // centred on the heap's top, found without a plate bound first
        if let Ok(first) = measure(&spheres, &o) {
            o.plate = Some((first.axis.0, first.axis.1, r));
        }
    }
    Ok(LogRepose {
        time: frame.time_s,
        repose: measure(&spheres, &o)?,
        damage: read.damage.clone(),
    })
}
