//! # soilbin-log — MCAP logs that open in Foxglove
//!
//! The topics of `spec/mcap-topics.md`: particle frames as `foxglove.PointCloud`, geometry as one
//! `foxglove.SceneUpdate` plus `foxglove.FrameTransforms`, numeric series as JSON with a jsonschema (so
//! Foxglove's Plot panel and `replay --csv` read them), metadata records with the scene text. lz4
//! chunks, summary and message index. Log time = publish time = simulated time in nanoseconds.
//!
//! This crate receives plain records; it knows nothing of the engine's internals.

#![warn(missing_docs)]

pub mod plot;

use foxglove::messages::{
    packed_element_field::NumericType, Color, FrameTransform, FrameTransforms, PackedElementField,
    Point3, PointCloud, Pose, Quaternion, SceneEntity, SceneUpdate, Timestamp,
    TriangleListPrimitive, Vector3,
};
use foxglove::Encode;
use serde::Serialize;
use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// A log that could not be written.
#[derive(Debug)]
pub struct LogError {
    /// The file.
    pub path: PathBuf,
    /// What failed.
    pub reason: String,
}

impl fmt::Display for LogError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "log {}: {}", self.path.display(), self.reason)
    }
}

impl std::error::Error for LogError {}

/// Who wrote the log and from what (the `soilbin` and `scene` metadata records).
#[derive(Debug, Clone, Default)]
pub struct RunInfo {
    /// soilbin version.
    pub version: String,
    /// git commit, if known.
    pub git_commit: Option<String>,
    /// rayon threads.
    pub threads: usize,
    /// Scene seed.
    pub seed: u64,
    /// Start time, UTC, RFC 3339.
    pub started_utc: String,
    /// Scene name.
    pub scene_name: String,
    /// The scene text as read.
    pub scene_ron: String,
    /// The scene file.
    pub scene_path: String,
}

/// One particle frame (already in stable-id order, f32 for the point cloud).
#[derive(Debug, Clone, Default)]
pub struct ParticleFrame {
    /// Centres (m).
    pub positions: Vec<[f32; 3]>,
    /// Radii (m).
    pub radius: Vec<f32>,
    /// Speeds (m/s).
    pub speed: Vec<f32>,
    /// Material index.
    pub material: Vec<f32>,
}

/// A geometry drawn in the scene: a triangle list in its own frame.
#[derive(Debug, Clone)]
pub struct GeometryMesh {
    /// Name (frame id `<name>`).
    pub name: String,
    /// Triangles, three points each, in the geometry's frame (m).
    pub triangles: Vec<[[f64; 3]; 3]>,
}

/// A rigid placement for `/geometry/<name>/pose`.
#[derive(Debug, Clone, Copy)]
pub struct Placement {
    /// Translation (m).
    pub translation: [f64; 3],
    /// Rotation quaternion (x, y, z, w).
    pub rotation: [f64; 4],
}

/// `/diagnostics`.
#[derive(Debug, Clone, Serialize)]
pub struct DiagnosticsRecord {
    /// Simulated time (s).
    pub time_s: f64,
    /// Step number.
    pub step: u64,
    /// Particles.
    pub particles: u64,
    /// Particle–particle contacts.
    pub contacts: u64,
    /// Kinetic energy (J).
    pub kinetic_energy_j: f64,
    /// Largest overlap / radius.
    pub max_overlap_ratio: f64,
    /// Wall-clock seconds since the run started.
    pub wall_s: f64,
}

/// `/geometry/<name>/wrench`.
#[derive(Debug, Clone, Serialize)]
pub struct WrenchRecord {
    /// Simulated time (s).
    pub time_s: f64,
    /// Force of the particles on the geometry (N).
    pub force_n: [f64; 3],
    /// Torque about `about_m` (N·m).
    pub torque_nm: [f64; 3],
    /// The point the torque is taken about (m).
    pub about_m: [f64; 3],
}

/// `/particles/probe`.
#[derive(Debug, Clone, Serialize)]
pub struct ProbeRecord {
    /// Simulated time (s).
    pub time_s: f64,
    /// Stable particle id.
    pub id: u32,
    /// Centre (m).
    pub position_m: [f64; 3],
    /// Velocity (m/s).
    pub velocity_mps: [f64; 3],
    /// Angular velocity (rad/s).
    pub angular_velocity_radps: [f64; 3],
    /// Total force (N).
    pub force_n: [f64; 3],
    /// Total torque (N·m).
    pub torque_nm: [f64; 3],
}

/// `/mechanism/state` (spec `mcap-topics.md`; the mechanism plane's x, y with y up, origin O).
#[derive(Debug, Clone, Serialize)]
pub struct MechanismStateRecord {
    /// Time (s).
    pub time_s: f64,
    /// Carrier angle φ (deg).
    pub carrier_angle_deg: f64,
    /// Carrier speed (r/min).
    pub carrier_speed_rpm: f64,
    /// Absolute arm angle Φ (deg).
    pub arm_angle_deg: f64,
    /// Planet angle relative to the carrier (deg).
    pub planet_rel_angle_deg: f64,
    /// Intermediate angle relative to the carrier (deg).
    pub intermediate_rel_angle_deg: f64,
    /// Planet speed relative to the carrier over the carrier speed, i13.
    pub i13: f64,
    /// Claw tip [x, y, 0] (m).
    pub tip_position_m: [f64; 3],
    /// Driving torque on the carrier (N·m): the multibody's drive where it runs.
    pub drive_torque_nm: f64,
    /// The kineto-static driving torque at the same carrier angle and speed (N·m).
    pub kinetostatic_drive_torque_nm: f64,
    /// The multibody's gear-law residual |q − g(q_c)| (rad; 0 for a kinematic mechanism).
    pub gear_residual_rad: f64,
    /// Carrier bearing at O (N).
    pub bearing_o_n: [f64; 3],
    /// Intermediate pin at C (N).
    pub bearing_c_n: [f64; 3],
    /// Planet pin at B (N).
    pub bearing_b_n: [f64; 3],
    /// Sun–intermediate mesh force magnitude (N).
    pub mesh_12_n: f64,
    /// Intermediate–planet mesh force magnitude (N).
    pub mesh_23_n: f64,
    /// Support reaction of the frame on the mechanism (N).
    pub support_n: [f64; 3],
    /// Soil force on the arm (N).
    pub soil_force_n: [f64; 3],
    /// Soil moment on the arm about the planet axis (N·m).
    pub soil_torque_nm: f64,
}

impl Record for MechanismStateRecord {
    const SCHEMA: &'static str = "soilbin.MechanismState";
    const FIELDS: &'static [(&'static str, &'static str)] = &[
        ("time_s", "number"),
        ("carrier_angle_deg", "number"),
        ("carrier_speed_rpm", "number"),
        ("arm_angle_deg", "number"),
        ("planet_rel_angle_deg", "number"),
        ("intermediate_rel_angle_deg", "number"),
        ("i13", "number"),
        ("tip_position_m", "vec3"),
        ("drive_torque_nm", "number"),
        ("kinetostatic_drive_torque_nm", "number"),
        ("gear_residual_rad", "number"),
        ("bearing_o_n", "vec3"),
        ("bearing_c_n", "vec3"),
        ("bearing_b_n", "vec3"),
        ("mesh_12_n", "number"),
        ("mesh_23_n", "number"),
        ("support_n", "vec3"),
        ("soil_force_n", "vec3"),
        ("soil_torque_nm", "number"),
    ];
}

/// `/soil_resistance`: the particles' action on the arm in the mechanism plane's axes.
#[derive(Debug, Clone, Serialize)]
pub struct SoilResistanceRecord {
    /// Time (s).
    pub time_s: f64,
    /// Carrier angle (deg).
    pub carrier_angle_deg: f64,
    /// Force along the mechanism's x (N).
    pub fx_n: f64,
    /// Force along the mechanism's y, up (N).
    pub fy_n: f64,
    /// Force along the carrier axis (N).
    pub fz_n: f64,
    /// Moment about the planet axis, counter-clockwise positive (N·m).
    pub torque_nm: f64,
}

impl Record for SoilResistanceRecord {
    const SCHEMA: &'static str = "soilbin.SoilResistance";
    const FIELDS: &'static [(&'static str, &'static str)] = &[
        ("time_s", "number"),
        ("carrier_angle_deg", "number"),
        ("fx_n", "number"),
        ("fy_n", "number"),
        ("fz_n", "number"),
        ("torque_nm", "number"),
    ];
}

/// A JSON record type with its schema name and field list (for the jsonschema).
pub trait Record: Serialize {
    /// Schema name (`soilbin.Diagnostics`).
    const SCHEMA: &'static str;
    /// (field, JSON type: "number" | "integer" | "vec3").
    const FIELDS: &'static [(&'static str, &'static str)];
}

impl Record for DiagnosticsRecord {
    const SCHEMA: &'static str = "soilbin.Diagnostics";
    const FIELDS: &'static [(&'static str, &'static str)] = &[
        ("time_s", "number"),
        ("step", "integer"),
        ("particles", "integer"),
        ("contacts", "integer"),
        ("kinetic_energy_j", "number"),
        ("max_overlap_ratio", "number"),
        ("wall_s", "number"),
    ];
}
impl Record for WrenchRecord {
    const SCHEMA: &'static str = "soilbin.Wrench";
    const FIELDS: &'static [(&'static str, &'static str)] = &[
        ("time_s", "number"),
        ("force_n", "vec3"),
        ("torque_nm", "vec3"),
        ("about_m", "vec3"),
    ];
}
impl Record for ProbeRecord {
    const SCHEMA: &'static str = "soilbin.ParticleProbe";
    const FIELDS: &'static [(&'static str, &'static str)] = &[
        ("time_s", "number"),
        ("id", "integer"),
        ("position_m", "vec3"),
        ("velocity_mps", "vec3"),
        ("angular_velocity_radps", "vec3"),
        ("force_n", "vec3"),
        ("torque_nm", "vec3"),
    ];
}

/// The jsonschema of a record type.
pub fn json_schema<R: Record>() -> String {
    let mut props = serde_json::Map::new();
    for (name, ty) in R::FIELDS {
        let v = match *ty {
            "vec3" => {
                serde_json::json!({"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3})
            }
            t => serde_json::json!({ "type": t }),
        };
        props.insert(name.to_string(), v);
    }
    let required: Vec<&str> = R::FIELDS.iter().map(|f| f.0).collect();
    serde_json::json!({
        "title": R::SCHEMA,
        "type": "object",
        "properties": props,
        "required": required,
    })
    .to_string()
}

/// Uncompressed bytes per chunk.
pub const CHUNK_BYTES: u64 = 32 * 1024;

fn nanos(time_s: f64) -> u64 {
    (time_s.max(0.0) * 1e9).round() as u64
}

fn stamp(time_s: f64) -> Timestamp {
    let ns = nanos(time_s);
    Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

/// Writes one run's MCAP log.
pub struct LogWriter {
    path: PathBuf,
    w: mcap::Writer<BufWriter<File>>,
    channels: HashMap<String, u16>,
    schemas: HashMap<&'static str, u16>,
    sequence: u32,
    buf: Vec<u8>,
    messages: u64,
}

impl LogWriter {
    /// Creates the file (and its folder) and writes the metadata records.
    pub fn create(path: &Path, info: &RunInfo) -> Result<Self, LogError> {
        let err = |reason: String| LogError {
            path: path.to_path_buf(),
            reason,
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .map_err(|e| err(format!("cannot create its folder: {e}")))?;
        }
        let file = File::create(path).map_err(|e| err(format!("cannot create it: {e}")))?;
        let w = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Lz4))
            // small chunks: a run killed mid-write loses at most one chunk of messages
            .chunk_size(Some(CHUNK_BYTES))
            .profile("")
            .create(BufWriter::with_capacity(1 << 20, file))
            .map_err(|e| err(e.to_string()))?;
        let mut log = LogWriter {
            path: path.to_path_buf(),
            w,
            channels: HashMap::new(),
            schemas: HashMap::new(),
            sequence: 0,
            buf: Vec::new(),
            messages: 0,
        };
        let mut soilbin = BTreeMap::new();
        soilbin.insert("version".into(), info.version.clone());
        if let Some(c) = &info.git_commit {
            soilbin.insert("git_commit".into(), c.clone());
        }
        soilbin.insert("threads".into(), info.threads.to_string());
        soilbin.insert("seed".into(), info.seed.to_string());
        soilbin.insert("started_utc".into(), info.started_utc.clone());
        log.metadata("soilbin", soilbin)?;
        let mut scene = BTreeMap::new();
        scene.insert("name".into(), info.scene_name.clone());
        scene.insert("ron".into(), info.scene_ron.clone());
        scene.insert("path".into(), info.scene_path.clone());
        log.metadata("scene", scene)?;
        Ok(log)
    }

    fn err(&self, e: impl fmt::Display) -> LogError {
        LogError {
            path: self.path.clone(),
            reason: e.to_string(),
        }
    }

    /// Writes a metadata record.
    pub fn metadata(&mut self, name: &str, map: BTreeMap<String, String>) -> Result<(), LogError> {
        self.w
            .write_metadata(&mcap::records::Metadata {
                name: name.into(),
                metadata: map,
            })
            .map_err(|e| self.err(e))
    }

    fn channel(
        &mut self,
        topic: &str,
        schema: &'static str,
        encoding: &str,
        schema_data: impl FnOnce() -> Vec<u8>,
        message_encoding: &str,
    ) -> Result<u16, LogError> {
        if let Some(&c) = self.channels.get(topic) {
            return Ok(c);
        }
        let sid = match self.schemas.get(schema) {
            Some(&s) => s,
            None => {
                let data = schema_data();
                let s = self
                    .w
                    .add_schema(schema, encoding, &data)
                    .map_err(|e| self.err(e))?;
                self.schemas.insert(schema, s);
                s
            }
        };
        let c = self
            .w
            .add_channel(sid, topic, message_encoding, &BTreeMap::new())
            .map_err(|e| self.err(e))?;
        self.channels.insert(topic.to_string(), c);
        Ok(c)
    }

    fn write(&mut self, channel: u16, time_s: f64, data: &[u8]) -> Result<(), LogError> {
        let t = nanos(time_s);
        self.sequence = self.sequence.wrapping_add(1);
        self.messages += 1;
        self.w
            .write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: channel,
                    sequence: self.sequence,
                    log_time: t,
                    publish_time: t,
                },
                data,
            )
            .map_err(|e| self.err(e))
    }

    /// A JSON record on `topic`.
    pub fn record<R: Record>(&mut self, topic: &str, time_s: f64, r: &R) -> Result<(), LogError> {
        let c = self.channel(
            topic,
            R::SCHEMA,
            "jsonschema",
            || json_schema::<R>().into_bytes(),
            "json",
        )?;
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, r).map_err(|e| LogError {
            path: self.path.clone(),
            reason: e.to_string(),
        })?;
        let data = std::mem::take(&mut self.buf);
        let res = self.write(c, time_s, &data);
        self.buf = data;
        res
    }

    fn foxglove<M: Encode>(
        &mut self,
        topic: &str,
        name: &'static str,
        time_s: f64,
        m: &M,
    ) -> Result<(), LogError> {
        let schema = M::get_schema().ok_or_else(|| self.err("message has no schema"))?;
        let c = self.channel(
            topic,
            name,
            &schema.encoding,
            || schema.data.to_vec(),
            &M::get_message_encoding(),
        )?;
        self.buf.clear();
        m.encode(&mut self.buf).map_err(|e| LogError {
            path: self.path.clone(),
            reason: e.to_string(),
        })?;
        let data = std::mem::take(&mut self.buf);
        let res = self.write(c, time_s, &data);
        self.buf = data;
        res
    }

    /// A particle frame on `/particles` (point stride 24 bytes: x, y, z, radius, speed, material).
    pub fn particles(&mut self, time_s: f64, f: &ParticleFrame) -> Result<(), LogError> {
        let n = f.positions.len();
        let mut data = Vec::with_capacity(n * 24);
        for i in 0..n {
            for v in f.positions[i] {
                data.extend_from_slice(&v.to_le_bytes());
            }
            data.extend_from_slice(&f.radius[i].to_le_bytes());
            data.extend_from_slice(&f.speed[i].to_le_bytes());
            data.extend_from_slice(&f.material[i].to_le_bytes());
        }
        let field = |name: &str, offset: u32| PackedElementField {
            name: name.into(),
            offset,
            r#type: NumericType::Float32 as i32,
        };
        let cloud = PointCloud {
            timestamp: Some(stamp(time_s)),
            frame_id: "world".into(),
            pose: Some(identity()),
            point_stride: 24,
            fields: vec![
                field("x", 0),
                field("y", 4),
                field("z", 8),
                field("radius", 12),
                field("speed", 16),
                field("material", 20),
            ],
            data: data.into(),
        };
        self.foxglove("/particles", "foxglove.PointCloud", time_s, &cloud)
    }

    /// Every geometry as a triangle list in its own frame, on `/scene/geometry`.
    pub fn scene_geometry(&mut self, time_s: f64, geoms: &[GeometryMesh]) -> Result<(), LogError> {
        let entities = geoms
            .iter()
            .map(|g| SceneEntity {
                timestamp: Some(stamp(time_s)),
                frame_id: g.name.clone(),
                id: g.name.clone(),
                frame_locked: true,
                triangles: vec![TriangleListPrimitive {
                    pose: Some(identity()),
                    points: g
                        .triangles
                        .iter()
                        .flatten()
                        .map(|p| Point3 {
                            x: p[0],
                            y: p[1],
                            z: p[2],
                        })
                        .collect(),
                    color: Some(Color {
                        r: 0.6,
                        g: 0.6,
                        b: 0.65,
                        a: 0.5,
                    }),
                    ..Default::default()
                }],
                ..Default::default()
            })
            .collect();
        let update = SceneUpdate {
            deletions: vec![],
            entities,
        };
        self.foxglove("/scene/geometry", "foxglove.SceneUpdate", time_s, &update)
    }

    /// The pose of geometry `name` on `/geometry/<name>/pose`.
    pub fn pose(&mut self, time_s: f64, name: &str, p: Placement) -> Result<(), LogError> {
        let msg = FrameTransforms {
            transforms: vec![FrameTransform {
                timestamp: Some(stamp(time_s)),
                parent_frame_id: "world".into(),
                child_frame_id: name.into(),
                translation: Some(Vector3 {
                    x: p.translation[0],
                    y: p.translation[1],
                    z: p.translation[2],
                }),
                rotation: Some(Quaternion {
                    x: p.rotation[0],
                    y: p.rotation[1],
                    z: p.rotation[2],
                    w: p.rotation[3],
                }),
            }],
        };
        let topic = format!("/geometry/{name}/pose");
        self.foxglove(&topic, "foxglove.FrameTransforms", time_s, &msg)
    }

    /// A checkpoint (opaque, versioned bytes from the caller) on `/checkpoint`.
    pub fn checkpoint(&mut self, time_s: f64, bytes: &[u8]) -> Result<(), LogError> {
        let c = self.channel(
            "/checkpoint",
            "soilbin.Checkpoint",
            "",
            Vec::new,
            CHECKPOINT_ENCODING,
        )?;
        self.write(c, time_s, bytes)
    }

    /// Messages written so far.
    pub fn message_count(&self) -> u64 {
        self.messages
    }

    /// Finishes the file: last chunk, summary, index. Always call it (dropping hides errors).
    pub fn finish(mut self) -> Result<u64, LogError> {
        self.w.finish().map_err(|e| self.err(e))?;
        Ok(self.messages)
    }
}

fn identity() -> Pose {
    Pose {
        position: Some(Vector3 {
            x: 0.0,
            y: 0.0,
            z: 0.0,
        }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }),
    }
}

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
    let bytes = std::fs::read(path).map_err(|e| err(format!("cannot read it: {e}")))?;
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

/// Message encoding of `/checkpoint` (the payload's own header carries its version).
pub const CHECKPOINT_ENCODING: &str = "soilbin.checkpoint";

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
    let bytes = std::fs::read(path).map_err(|e| LogError {
        path: path.to_path_buf(),
        reason: format!("cannot read it: {e}"),
    })?;
    let mut out = Messages::default();
    let stream = match mcap::MessageStream::new(&bytes) {
        Ok(s) => s,
        Err(e) => {
            return Err(LogError {
                path: path.to_path_buf(),
                reason: format!("not an MCAP file: {e}"),
            })
        }
    };
    let mut last_time = 0.0;
    for m in stream {
        match m {
            Ok(m) => {
                out.read += 1;
                last_time = m.log_time as f64 * 1e-9;
                if topics.is_empty() || topics.contains(&m.channel.topic.as_str()) {
                    out.messages.push(Message {
                        topic: m.channel.topic.clone(),
                        schema: m
                            .channel
                            .schema
                            .as_ref()
                            .map(|s| s.name.clone())
                            .unwrap_or_default(),
                        time_s: last_time,
                        data: m.data.into_owned(),
                    });
                }
            }
            Err(e) => {
                out.damage = Some(format!(
                    "the log is damaged or truncated after {} messages (last at t = {last_time:.6} s): {e}",
                    out.read
                ));
                break;
            }
        }
    }
    Ok(out)
}

/// A JSON topic flattened to CSV: one row a message, arrays of three as `name_x, name_y, name_z`,
/// `time_s` first, the other fields in name order. Errors name the message that is not a JSON object.
pub fn json_to_csv(messages: &[Message]) -> Result<String, String> {
    let mut header: Vec<String> = Vec::new();
    let mut rows = Vec::with_capacity(messages.len());
    for (k, m) in messages.iter().enumerate() {
        let v: serde_json::Value = serde_json::from_slice(&m.data)
            .map_err(|e| format!("message {k} of {} is not JSON: {e}", m.topic))?;
        let obj = v
            .as_object()
            .ok_or_else(|| format!("message {k} of {} is not a JSON object", m.topic))?;
        let mut cols: Vec<(String, String)> = Vec::new();
        for (name, val) in obj {
            match val {
                serde_json::Value::Array(a) if a.len() == 3 => {
                    for (axis, x) in ["x", "y", "z"].iter().zip(a) {
                        cols.push((format!("{name}_{axis}"), x.to_string()));
                    }
                }
                serde_json::Value::String(t) => cols.push((name.clone(), format!("\"{t}\""))),
                other => cols.push((name.clone(), other.to_string())),
            }
        }
        cols.sort_by(|a, b| (a.0 != "time_s", &a.0).cmp(&(b.0 != "time_s", &b.0)));
        if header.is_empty() {
            header = cols.iter().map(|c| c.0.clone()).collect();
        }
        let row: Vec<String> = header
            .iter()
            .map(|h| {
                cols.iter()
                    .find(|c| &c.0 == h)
                    .map(|c| c.1.clone())
                    .unwrap_or_default()
            })
            .collect();
        rows.push(row.join(","));
    }
    let mut out = header.join(",");
    out.push('\n');
    for r in rows {
        out.push_str(&r);
        out.push('\n');
    }
    Ok(out)
}

/// Decodes a `/particles` point cloud into (x, y, z, radius, speed, material) per point.
pub fn decode_particles(data: &[u8]) -> Result<Vec<[f32; 6]>, String> {
    use foxglove::Decode;
    let cloud = PointCloud::decode(data).map_err(|e| e.to_string())?;
    let stride = cloud.point_stride as usize;
    let offset = |name: &str| {
        cloud
            .fields
            .iter()
            .find(|f| f.name == name)
            .map(|f| f.offset as usize)
    };
    let names = ["x", "y", "z", "radius", "speed", "material"];
    let offs: Vec<Option<usize>> = names.iter().map(|n| offset(n)).collect();
    if stride == 0 || offs[..3].iter().any(|o| o.is_none()) {
        return Err("the point cloud has no x, y, z fields".into());
    }
    let n = cloud.data.len() / stride;
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut p = [0f32; 6];
        for (k, o) in offs.iter().enumerate() {
            if let Some(o) = o {
                let at = i * stride + o;
                if let Some(b) = cloud.data.get(at..at + 4) {
                    p[k] = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
                }
            }
        }
        out.push(p);
    }
    Ok(out)
}

/// Writes particle frames as VTK PolyData (`frame_NNNNN.vtp`, ASCII) plus `particles.pvd` (a
/// ParaView time series) into `dir`. Returns the number of frames.
pub fn write_vtk(dir: &Path, frames: &[Message]) -> Result<usize, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut pvd = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n",
    );
    for (k, m) in frames.iter().enumerate() {
        let pts = decode_particles(&m.data)?;
        let name = format!("frame_{k:05}.vtp");
        let mut s = String::with_capacity(pts.len() * 64);
        s.push_str(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\">\n<PolyData>\n",
        );
        s.push_str(&format!(
            "<Piece NumberOfPoints=\"{}\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n",
            pts.len()
        ));
        s.push_str("<PointData Scalars=\"radius\">\n");
        for (label, idx) in [("radius", 3), ("speed", 4), ("material", 5)] {
            s.push_str(&format!(
                "<DataArray type=\"Float32\" Name=\"{label}\" format=\"ascii\">\n"
            ));
            for p in &pts {
                s.push_str(&format!("{} ", p[idx]));
            }
            s.push_str("\n</DataArray>\n");
        }
        s.push_str("</PointData>\n<Points>\n<DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">\n");
        for p in &pts {
            s.push_str(&format!("{} {} {}\n", p[0], p[1], p[2]));
        }
        s.push_str("</DataArray>\n</Points>\n</Piece>\n</PolyData>\n</VTKFile>\n");
        std::fs::write(dir.join(&name), s).map_err(|e| format!("{name}: {e}"))?;
        pvd.push_str(&format!(
            "<DataSet timestep=\"{}\" file=\"{name}\"/>\n",
            m.time_s
        ));
    }
    pvd.push_str("</Collection>\n</VTKFile>\n");
    std::fs::write(dir.join("particles.pvd"), pvd).map_err(|e| format!("particles.pvd: {e}"))?;
    Ok(frames.len())
}
