//! Reading logs back: the summary section of a finished log, and every message of chosen topics by
//! streaming, so a truncated or damaged log is read as far as it is intact.

use crate::error::{FrameError, LogError};
use foxglove::messages::PointCloud;
use std::collections::BTreeMap;
use std::path::Path;

/// What `soilbin replay` prints first: topics and their message counts, the simulated span.
#[derive(Debug, Clone, Default)]
pub struct LogSummary {
    /// (topic, schema, messages).
    pub topics: Vec<(String, String, u64)>,
    /// First and last log time (s).
    pub span_s: (f64, f64),
    /// Metadata records by name.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
}

/// Reads the summary section of a finished log.
pub fn read_summary(path: &Path) -> Result<LogSummary, LogError> {
    let err = |reason: String| LogError {
        path: path.to_path_buf(),
        reason,
    };
    let bytes =
        crate::stream::read_regular(path).map_err(|e| err(format!("cannot read it: {e}")))?;
    let summary = mcap::Summary::read(&bytes)
        .map_err(|e| err(format!("not a readable MCAP file: {e}")))?
        .ok_or_else(|| err("it has no summary section (the run did not finish it)".into()))?;
    let mut out = LogSummary::default();
    if let Some(stats) = &summary.stats {
        out.span_s = (
            stats.message_start_time as f64 * 1e-9,
            stats.message_end_time as f64 * 1e-9,
        );
        let mut topics: Vec<(String, String, u64)> = summary
            .channels
            .iter()
            .map(|(id, ch)| {
                (
                    ch.topic.clone(),
                    ch.schema
                        .as_ref()
                        .map(|s| s.name.clone())
                        .unwrap_or_default(),
                    stats.channel_message_counts.get(id).copied().unwrap_or(0),
                )
            })
            .collect();
        topics.sort();
        out.topics = topics;
    }
    for idx in &summary.metadata_indexes {
        if let Ok(m) = mcap::read::metadata(&bytes, idx) {
            out.metadata.insert(m.name.clone(), m.metadata.clone());
        }
    }
    Ok(out)
}

/// One message read back.
#[derive(Debug, Clone)]
pub struct Message {
    /// Topic.
    pub topic: String,
    /// Schema name (empty when none).
    pub schema: String,
    /// Log time (s).
    pub time_s: f64,
    /// Payload.
    pub data: Vec<u8>,
}

/// Messages read from a log, and where reading stopped if the file is damaged or truncated.
#[derive(Debug, Clone, Default)]
pub struct Messages {
    /// The messages of the asked topics, in file order.
    pub messages: Vec<Message>,
    /// Messages of every topic read before the end or the damage.
    pub read: u64,
    /// `Some(why)` when the file ends early or is damaged: everything before it was read.
    pub damage: Option<String>,
}

/// Reads every message of `topics` (all when empty) by streaming through the file, so a truncated or
/// damaged log is read as far as it is intact.
pub fn read_messages(path: &Path, topics: &[&str]) -> Result<Messages, LogError> {
    let bytes = crate::stream::read_regular(path).map_err(|e| LogError {
        path: path.to_path_buf(),
        reason: format!("cannot read it: {e}"),
    })?;
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(LogError {
            path: path.to_path_buf(),
            reason: "not an MCAP file: it does not begin with the MCAP magic bytes".into(),
        });
    }
    let mut out = Messages::default();
    let mut last_time = 0.0;
    let stopped = crate::stream::for_each_message(&bytes, |m| {
        out.read += 1;
        last_time = m.log_time as f64 * 1e-9;
        if topics.is_empty() || topics.contains(&m.topic) {
            out.messages.push(Message {
                topic: m.topic.to_string(),
                schema: m.schema.to_string(),
                time_s: last_time,
                data: m.data.to_vec(),
            });
        }
    });
    out.damage = stopped.map(|why| {
        format!(
            "the log is damaged or truncated after {} messages (last at t = {last_time:.6} s): {why}",
            out.read
        )
    });
    Ok(out)
}

/// A `/particles` point cloud as it lies in the log: the packed points and where each field sits.
#[derive(Debug, Clone, PartialEq)]
pub struct Cloud {
    /// Bytes from one point to the next.
    pub stride: usize,
    /// (name, byte offset in a point, foxglove `NumericType`: 7 float32, 5 uint32, …).
    pub fields: Vec<(String, usize, i32)>,
    /// The points, `stride` bytes each, little-endian.
    pub data: Vec<u8>,
}

impl Cloud {
    /// Points in the cloud.
    pub fn len(&self) -> usize {
        self.data.len() / self.stride.max(1)
    }
    /// True when it holds no point.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The 4 little-endian bytes at `offset` of point `i` (zeros outside the data).
    pub fn word(&self, i: usize, offset: usize) -> [u8; 4] {
        let at = i * self.stride + offset;
        match self.data.get(at..at + 4) {
            Some(b) => [b[0], b[1], b[2], b[3]],
            None => [0; 4],
        }
    }
    /// The byte offset of a field.
    pub fn offset(&self, name: &str) -> Option<usize> {
        self.fields.iter().find(|f| f.0 == name).map(|f| f.1)
    }
}

/// Decodes a `/particles` point cloud, checked: a stride, x, y and z, every field inside the stride.
pub fn decode_cloud(data: &[u8]) -> Result<Cloud, FrameError> {
    use foxglove::Decode;
    let cloud = PointCloud::decode(data).map_err(|e| FrameError(e.to_string()))?;
    let stride = cloud.point_stride as usize;
    let fields: Vec<(String, usize, i32)> = cloud
        .fields
        .iter()
        .map(|f| (f.name.clone(), f.offset as usize, f.r#type))
        .collect();
    let has = |n: &str| fields.iter().any(|f| f.0 == n);
    if stride == 0 || !(has("x") && has("y") && has("z")) {
        return Err(FrameError("the point cloud has no x, y, z fields".into()));
    }
    if let Some(f) = fields.iter().find(|f| f.1 + 4 > stride) {
        return Err(FrameError(format!(
            "field `{}` at byte {} lies outside the point stride {stride}",
            f.0, f.1
        )));
    }
    if cloud.data.len() % stride != 0 {
        return Err(FrameError(format!(
            "{} bytes of points are not a whole number of {stride}-byte points",
            cloud.data.len()
        )));
    }
    Ok(Cloud {
        stride,
        fields,
        data: cloud.data.to_vec(),
    })
}

/// Decodes a `/particles` point cloud into (x, y, z, radius, speed, material) per point.
pub fn decode_particles(data: &[u8]) -> Result<Vec<[f32; 6]>, FrameError> {
    let cloud = decode_cloud(data)?;
    let names = ["x", "y", "z", "radius", "speed", "material"];
    let offs: Vec<Option<usize>> = names.iter().map(|n| cloud.offset(n)).collect();
    let n = cloud.len();
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut p = [0f32; 6];
        for (k, o) in offs.iter().enumerate() {
            if let Some(o) = o {
                p[k] = f32::from_le_bytes(cloud.word(i, *o));
            }
        }
        out.push(p);
    }
    Ok(out)
}
