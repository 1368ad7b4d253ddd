//! The MCAP writer: one run's log, lz4 chunks small enough that a killed run loses at most one,
//! summary and message index written by [`LogWriter::finish`]. Log time = publish time = simulated
//! time in nanoseconds.

use crate::error::LogError;
use crate::records::{json_schema, GeometryMesh, ParticleFrame, Placement, Record};
use foxglove::messages::{
    packed_element_field::NumericType, Color, FrameTransform, FrameTransforms, PackedElementField,
    Point3, PointCloud, Pose, Quaternion, SceneEntity, SceneUpdate, Timestamp,
    TriangleListPrimitive, Vector3,
};
use foxglove::Encode;
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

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

/// Bytes a particle in a `/particles` point cloud.
pub const POINT_STRIDE: u32 = 40;

/// Uncompressed bytes per chunk.
pub const CHUNK_BYTES: u64 = 32 * 1024;

fn nanos(time_s: f64) -> u64 {
    (time_s.max(0.0) * 1e9).round() as u64
}

fn stamp(time_s: f64) -> Timestamp {
    let ns = nanos(time_s);
    Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

/// Whether a run is writing the log at `path` now (it holds the log's lock: [`LogWriter::create`]).
/// False for a missing file, a finished or killed run's log, and where the filesystem has no locks.
pub fn being_written(path: &Path) -> bool {
    File::open(path)
        .is_ok_and(|f| matches!(f.try_lock_shared(), Err(std::fs::TryLockError::WouldBlock)))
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
        let file = File::options()
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .map_err(|e| err(format!("cannot create it: {e}")))?;
        // held while the run writes (released when the file closes, or by the system when the
        // process dies): a second run cannot write over this log, and a run that restarts from it
        // can tell a log in progress from a finished one (`being_written`)
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(err(
                    "another run is writing this log now: let it end, or write elsewhere (--out)"
                        .into(),
                ))
            }
            // a filesystem without locks: write unguarded, as before
            Err(std::fs::TryLockError::Error(_)) => {}
        }
        file.set_len(0)
            .map_err(|e| err(format!("cannot empty it: {e}")))?;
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

    fn err(&self, e: impl std::error::Error + 'static) -> LogError {
        LogError {
            path: self.path.clone(),
            reason: write_failure(&e),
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
        let schema = M::get_schema().ok_or_else(|| LogError {
            path: self.path.clone(),
            reason: "message has no schema".into(),
        })?;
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

    /// A particle frame on `/particles` (point stride [`POINT_STRIDE`] bytes: float32 x, y, z,
    /// radius, speed, material, vx, vy, vz, then the stable id as uint32). A frame without
    /// velocities (an older caller) logs zeros.
    pub fn particles(&mut self, time_s: f64, f: &ParticleFrame) -> Result<(), LogError> {
        let n = f.positions.len();
        let mut data = Vec::with_capacity(n * POINT_STRIDE as usize);
        for i in 0..n {
            for v in f.positions[i] {
                data.extend_from_slice(&v.to_le_bytes());
            }
            data.extend_from_slice(&f.radius[i].to_le_bytes());
            data.extend_from_slice(&f.speed[i].to_le_bytes());
            data.extend_from_slice(&f.material[i].to_le_bytes());
            for v in f.velocity.get(i).copied().unwrap_or_default() {
                data.extend_from_slice(&v.to_le_bytes());
            }
            data.extend_from_slice(&(i as u32).to_le_bytes());
        }
        let field = |name: &str, offset: u32| PackedElementField {
            name: name.into(),
            offset,
            r#type: if name == "id" {
                NumericType::Uint32 as i32
            } else {
                NumericType::Float32 as i32
            },
        };
        let cloud = PointCloud {
            timestamp: Some(stamp(time_s)),
            frame_id: "world".into(),
            pose: Some(identity()),
            point_stride: POINT_STRIDE,
            fields: vec![
                field("x", 0),
                field("y", 4),
                field("z", 8),
                field("radius", 12),
                field("speed", 16),
                field("material", 20),
                field("vx", 24),
                field("vy", 28),
                field("vz", 32),
                field("id", 36),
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

    /// A checkpoint (opaque, versioned bytes from the caller) on `/checkpoint`. The chunk is closed
    /// and the file flushed after it, so a run killed any time later leaves a log that holds it.
    pub fn checkpoint(&mut self, time_s: f64, bytes: &[u8]) -> Result<(), LogError> {
        let c = self.channel(
            "/checkpoint",
            "soilbin.Checkpoint",
            "",
            Vec::new,
            crate::checkpoint::ENCODING,
        )?;
        self.write(c, time_s, bytes)?;
        self.w.flush().map_err(|e| self.err(e))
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

/// A write error in words: the error and its causes (the operating system's reason is the last),
/// and what to do when the disk is full or the file-size limit is reached.
fn write_failure(e: &(dyn std::error::Error + 'static)) -> String {
    let mut words = e.to_string();
    let mut io_kind = None;
    let mut cause: Option<&(dyn std::error::Error + 'static)> = Some(e);
    while let Some(c) = cause {
        if let Some(io) = c.downcast_ref::<std::io::Error>() {
            io_kind = Some(io.kind());
        }
        if !std::ptr::addr_eq(c, e) {
            words.push_str(&format!(": {c}"));
        }
        cause = c.source();
    }
    let hint = match io_kind {
        Some(std::io::ErrorKind::FileTooLarge) => {
            "; the file-size limit of this process (ulimit -f, or the job's) is reached"
        }
        Some(std::io::ErrorKind::StorageFull) => "; the disk is full",
        Some(std::io::ErrorKind::QuotaExceeded) => "; the disk quota is exceeded",
        _ => return words,
    };
    format!(
        "{words}{hint}: the log holds every record written before (replay reads it, and start_from \
         its last checkpoint); free space or raise the limit and restart from it"
    )
}
