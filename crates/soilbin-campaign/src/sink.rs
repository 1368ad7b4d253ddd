//! The MCAP log as a run's [`Sink`]: every sample becomes its record of `spec/mcap-topics.md`, the
//! checkpoint is encoded with the scene's names, and the one conversion from a mechanism sample to a
//! `/mechanism/state` record lives here, shared by scene runs and the mechanism alone.

use soilbin_cosim::{
    DiagnosticsSample, DriveState, ProbeSample, RestState, RunStateRef, Sink, SinkError,
    SoilResistance,
};
use soilbin_dem::{Particles, Simulation, Wall, Wrench};
use soilbin_log::checkpoint::{self, Names};
use soilbin_log::{
    DiagnosticsRecord, GeometryMesh, LogError, LogWriter, MechanismStateRecord, ParticleFrame,
    Placement, ProbeRecord, RunInfo, SoilResistanceRecord, WrenchRecord,
};
use soilbin_mech::MechanismSample;
use std::collections::BTreeMap;
use std::path::Path;

/// A run's MCAP log.
pub struct McapSink {
    log: LogWriter,
    names: Names,
    meshes: Vec<GeometryMesh>,
}

impl McapSink {
    /// Creates the log at `path` with its metadata; `names` go into every checkpoint, `meshes` are
    /// drawn once at the start.
    pub fn create(
        path: &Path,
        info: &RunInfo,
        names: Names,
        meshes: Vec<GeometryMesh>,
    ) -> Result<Self, LogError> {
        Ok(McapSink {
            log: LogWriter::create(path, info)?,
            names,
            meshes,
        })
    }

    /// The writer, for records a sink does not know (a trial's metadata).
    pub fn log_mut(&mut self) -> &mut LogWriter {
        &mut self.log
    }

    /// Messages written so far.
    pub fn message_count(&self) -> u64 {
        self.log.message_count()
    }

    /// Finishes the file (last chunk, summary, index); returns the message count.
    pub fn finish(self) -> Result<u64, LogError> {
        self.log.finish()
    }
}

fn sink(e: LogError) -> SinkError {
    SinkError::new(e)
}

/// The `/mechanism/state` record of a sample (angles in degrees, the carrier's in [0, 360)).
pub fn mechanism_record(s: &MechanismSample) -> MechanismStateRecord {
    let v3 = |a: [f64; 2]| [a[0], a[1], 0.0];
    let l = &s.loads;
    MechanismStateRecord {
        time_s: s.time,
        carrier_angle_deg: s.carrier_angle.to_degrees().rem_euclid(360.0),
        carrier_speed_rpm: s.carrier_speed * 30.0 / std::f64::consts::PI,
        arm_angle_deg: s.arm_angle.to_degrees(),
        planet_rel_angle_deg: s.planet_rel.to_degrees(),
        intermediate_rel_angle_deg: s.intermediate_rel.to_degrees(),
        i13: s.i13,
        tip_position_m: s.tip.to_array(),
        drive_torque_nm: s.drive_torque,
        kinetostatic_drive_torque_nm: l.drive_torque,
        gear_residual_rad: s.gear_residual,
        bearing_o_n: v3(l.bearing_o),
        bearing_c_n: v3(l.bearing_c),
        bearing_b_n: v3(l.bearing_b),
        mesh_12_n: l.mesh_12.0,
        mesh_23_n: l.mesh_23.0,
        support_n: v3(l.support_force),
        soil_force_n: s.soil_force.to_array(),
        soil_torque_nm: s.soil_torque_about_b,
    }
}

/// The particles as a log frame, in stable-id order (f32, as the point cloud carries them).
pub fn particle_frame(p: &Particles) -> ParticleFrame {
    let n = p.len();
    let mut f = ParticleFrame {
        positions: vec![[0.0; 3]; n],
        radius: vec![0.0; n],
        speed: vec![0.0; n],
        material: vec![0.0; n],
        velocity: vec![[0.0; 3]; n],
    };
    for i in 0..n {
        let id = p.id[i] as usize;
        if id < n {
            let x = p.position[i];
            f.positions[id] = [x.x as f32, x.y as f32, x.z as f32];
            f.radius[id] = p.radius[i] as f32;
            let v = p.velocity[i];
            f.speed[id] = v.length() as f32;
            f.velocity[id] = [v.x as f32, v.y as f32, v.z as f32];
            f.material[id] = p.material[i] as f32;
        }
    }
    f
}

impl Sink for McapSink {
    fn start(&mut self, sim: &Simulation) -> Result<(), SinkError> {
        self.log
            .scene_geometry(sim.time(), &self.meshes)
            .map_err(sink)
    }

    fn diagnostics(&mut self, d: &DiagnosticsSample) -> Result<(), SinkError> {
        let r = DiagnosticsRecord {
            time_s: d.time,
            step: d.step,
            particles: d.particles,
            contacts: d.contacts,
            kinetic_energy_j: d.kinetic_energy,
            max_overlap_ratio: d.max_overlap_ratio,
            wall_s: d.wall_clock,
        };
        self.log.record("/diagnostics", d.time, &r).map_err(sink)
    }

    fn wall_wrench(&mut self, time: f64, wall: &Wall, w: &Wrench) -> Result<(), SinkError> {
        let r = WrenchRecord {
            time_s: time,
            force_n: w.force.to_array(),
            torque_nm: w.torque.to_array(),
            about_m: w.point.to_array(),
        };
        let topic = format!("/geometry/{}/wrench", wall.name);
        self.log.record(&topic, time, &r).map_err(sink)
    }

    fn soil_resistance(&mut self, time: f64, r: &SoilResistance) -> Result<(), SinkError> {
        let rec = SoilResistanceRecord {
            time_s: time,
            carrier_angle_deg: r.carrier_angle_deg,
            fx_n: r.force[0],
            fy_n: r.force[1],
            fz_n: r.force[2],
            torque_nm: r.torque_about_b,
            torque_com_nm: r.torque_about_com,
            torque_tip_nm: r.torque_about_tip,
        };
        self.log
            .record("/soil_resistance", time, &rec)
            .map_err(sink)
    }

    fn mechanism(&mut self, s: &MechanismSample) -> Result<(), SinkError> {
        self.log
            .record("/mechanism/state", s.time, &mechanism_record(s))
            .map_err(sink)
    }

    fn probe(&mut self, p: &ProbeSample) -> Result<(), SinkError> {
        let r = ProbeRecord {
            time_s: p.time,
            id: p.id,
            position_m: p.position.to_array(),
            velocity_mps: p.velocity.to_array(),
            angular_velocity_radps: p.angular_velocity.to_array(),
            force_n: p.force.to_array(),
            torque_nm: p.torque.to_array(),
        };
        self.log
            .record("/particles/probe", p.time, &r)
            .map_err(sink)
    }

    fn particles(&mut self, time: f64, p: &Particles) -> Result<(), SinkError> {
        self.log.particles(time, &particle_frame(p)).map_err(sink)
    }

    fn wall_pose(&mut self, time: f64, wall: &Wall) -> Result<(), SinkError> {
        let placement = Placement {
            translation: wall.pose.translation.to_array(),
            rotation: wall.pose.rotation.to_array(),
        };
        self.log.pose(time, &wall.name, placement).map_err(sink)
    }

    fn checkpoint(
        &mut self,
        sim: &Simulation,
        drive: Option<&DriveState>,
        rest: Option<&RestState>,
    ) -> Result<(), SinkError> {
        let state = RunStateRef {
            sim: &sim.state(),
            drive,
            rest,
        };
        let bytes = checkpoint::encode(&self.names, &state).map_err(SinkError::new)?;
        self.log.checkpoint(sim.time(), &bytes).map_err(sink)
    }

    fn summary(&mut self, name: &str, entries: &BTreeMap<String, String>) -> Result<(), SinkError> {
        self.log.metadata(name, entries.clone()).map_err(sink)
    }
}
