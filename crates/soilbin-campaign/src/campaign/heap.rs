//! A heap measured in a finished log: the frame nearest a time (the last by default), its angle of
//! repose as `docs/cosim.md` measures it (`soilbin repose`, the calibration's trial table).

use super::responses::{frame_spheres, ResponseError};
use soilbin_cosim::repose::{measure, Repose, ReposeOptions};
use std::path::Path;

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
    let spheres = frame_spheres(frame)?;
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
