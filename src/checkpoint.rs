//! The scene's names for the `/checkpoint` codec of `soilbin-log`.

use soilbin_dem::{SimState, Simulation};
use soilbin_log::checkpoint::{self, Names};
use soilbin_scene::Scene;

/// The names of `scene`.
pub fn names(scene: &Scene) -> Names {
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

/// Encodes the state of `sim`, built from `scene`.
pub fn encode(scene: &Scene, sim: &Simulation) -> Result<Vec<u8>, String> {
    checkpoint::encode(&names(scene), &sim.state()).map_err(|e| e.to_string())
}

/// Decodes a payload and checks it against `scene`.
pub fn decode(bytes: &[u8], scene: &Scene) -> Result<SimState, String> {
    checkpoint::decode(bytes, &names(scene)).map_err(|e| e.to_string())
}
