//! The `/checkpoint` payload: a versioned header, the names a restarted scene must match, and the
//! engine's [`SimState`], encoded with bincode (f64 bit patterns kept exactly).

use serde::{Deserialize, Serialize};
use soilbin_dem::{SimState, Simulation};
use soilbin_scene::Scene;

/// Leading bytes of every checkpoint payload.
pub const MAGIC: &[u8; 8] = b"SBCKPT\0\0";
/// Layout version; bumped when the layout changes.
pub const VERSION: u32 = 3;

/// The names a restarted scene must match.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
pub struct Names {
    /// Material names, by id.
    pub materials: Vec<String>,
    /// Interaction pairs (each sorted, then the list sorted).
    pub interactions: Vec<(String, String)>,
    /// Geometry names, in order.
    pub geometries: Vec<String>,
    /// Factory names, in order.
    pub factories: Vec<String>,
}

impl Names {
    /// The names of `scene`.
    pub fn of(scene: &Scene) -> Self {
        let mut interactions: Vec<(String, String)> = scene
            .interactions
            .iter()
            .map(|i| {
                let (a, b) = (i.between.0.clone(), i.between.1.clone());
                if a <= b {
                    (a, b)
                } else {
                    (b, a)
                }
            })
            .collect();
        interactions.sort();
        Names {
            materials: scene.materials.keys().cloned().collect(),
            interactions,
            geometries: scene.geometries.iter().map(|g| g.name.clone()).collect(),
            factories: scene.factories.iter().map(|f| f.name.clone()).collect(),
        }
    }
}

/// What a checkpoint holds.
#[derive(Debug, Serialize, Deserialize)]
pub struct Checkpoint {
    /// The scene's names.
    pub names: Names,
    /// The engine state.
    pub state: SimState,
}

/// Encodes the state of `sim`, built from `scene`.
pub fn encode(scene: &Scene, sim: &Simulation) -> Result<Vec<u8>, String> {
    let c = Checkpoint {
        names: Names::of(scene),
        state: sim.state(),
    };
    let mut out = MAGIC.to_vec();
    out.extend_from_slice(&VERSION.to_le_bytes());
    bincode::serialize_into(&mut out, &c).map_err(|e| e.to_string())?;
    Ok(out)
}

/// Decodes a payload and checks it against `scene`: the same materials, interaction pairs,
/// geometries and factories by name, or the differences in words.
pub fn decode(bytes: &[u8], scene: &Scene) -> Result<SimState, String> {
    if bytes.len() < 12 || &bytes[..8] != MAGIC {
        return Err("the /checkpoint message is not a soilbin checkpoint".into());
    }
    let v = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
    if v != VERSION {
        return Err(format!(
            "checkpoint layout version {v}; this soilbin reads version {VERSION}"
        ));
    }
    let c: Checkpoint = bincode::deserialize(&bytes[12..])
        .map_err(|e| format!("the checkpoint cannot be decoded: {e}"))?;
    let now = Names::of(scene);
    let was = &c.names;
    let mut diffs = Vec::new();
    if was.materials != now.materials {
        diffs.push(format!(
            "materials: checkpoint {:?}, scene {:?}",
            was.materials, now.materials
        ));
    }
    if was.interactions != now.interactions {
        diffs.push(format!(
            "interaction pairs: checkpoint {:?}, scene {:?}",
            was.interactions, now.interactions
        ));
    }
    if was.geometries != now.geometries {
        diffs.push(format!(
            "geometries: checkpoint {:?}, scene {:?}",
            was.geometries, now.geometries
        ));
    }
    if was.factories != now.factories {
        diffs.push(format!(
            "factories: checkpoint {:?}, scene {:?}",
            was.factories, now.factories
        ));
    }
    if diffs.is_empty() {
        Ok(c.state)
    } else {
        Err(format!(
            "the scene does not match the checkpoint it starts from: {}",
            diffs.join("; ")
        ))
    }
}
