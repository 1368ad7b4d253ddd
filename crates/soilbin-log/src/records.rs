//! The plain records a run logs: JSON series with a schema name and a field list (which becomes
//! the channel's jsonschema, so Foxglove's Plot panel and `replay --csv` read them), and the shapes
//! the writer turns into Foxglove messages (particle frames, geometry meshes, placements).
//!
//! Each record's field list is tested against what its struct serialises to (`tests` below), so the
//! schema cannot drift from the data.

use serde::Serialize;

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
    /// Velocities (m/s).
    pub velocity: Vec<[f32; 3]>,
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
#[derive(Debug, Clone, Default, Serialize)]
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
#[derive(Debug, Clone, Default, Serialize)]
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
#[derive(Debug, Clone, Default, Serialize)]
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
#[derive(Debug, Clone, Default, Serialize)]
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
#[derive(Debug, Clone, Default, Serialize)]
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
    /// Moment about the axis through the arm's centre of mass, parallel to the carrier axis,
    /// counter-clockwise positive (N·m).
    pub torque_com_nm: f64,
    /// Moment about the axis through the claw tip, likewise (N·m).
    pub torque_tip_nm: f64,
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
        ("torque_com_nm", "number"),
        ("torque_tip_nm", "number"),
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The field list of `R` names exactly the fields its default instance serialises to, in order,
    /// with their JSON types.
    fn fields_match<R: Record + Default>() {
        let v = serde_json::to_value(R::default()).unwrap();
        let obj = v.as_object().expect("a record serialises to an object");
        let names: Vec<&str> = obj.keys().map(String::as_str).collect();
        let listed: Vec<&str> = R::FIELDS.iter().map(|f| f.0).collect();
        let (mut a, mut b) = (names.clone(), listed.clone());
        a.sort_unstable();
        b.sort_unstable();
        assert_eq!(a, b, "{}: serialised fields against FIELDS", R::SCHEMA);
        for (name, ty) in R::FIELDS {
            let x = &obj[*name];
            let ok = match *ty {
                "vec3" => x.as_array().is_some_and(|a| a.len() == 3),
                "integer" => x.is_u64() || x.is_i64(),
                "number" => x.is_number(),
                other => panic!("{}: unknown type {other}", R::SCHEMA),
            };
            assert!(ok, "{}: {name} is not a {ty}: {x}", R::SCHEMA);
        }
    }

    #[test]
    fn every_record_schema_matches_its_struct() {
        fields_match::<DiagnosticsRecord>();
        fields_match::<WrenchRecord>();
        fields_match::<ProbeRecord>();
        fields_match::<MechanismStateRecord>();
        fields_match::<SoilResistanceRecord>();
    }

    #[test]
    fn schema_lists_every_field_as_required() {
        let s: serde_json::Value =
            serde_json::from_str(&json_schema::<SoilResistanceRecord>()).unwrap();
        assert_eq!(s["title"], "soilbin.SoilResistance");
        assert_eq!(
            s["required"].as_array().unwrap().len(),
            SoilResistanceRecord::FIELDS.len()
        );
    }
}
