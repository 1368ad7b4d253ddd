//! The `/checkpoint` payload: a versioned header, the names a restarted scene must match, and the
//! engine's state, encoded with bincode (f64 bit patterns kept exactly).
//!
//! The codec is generic over the state, so this crate knows nothing of the engine: the caller passes
//! `soilbin_dem::SimState` (or anything serde can carry) and the scene's [`Names`].
//!
//! ```
//! use soilbin_log::checkpoint::{decode, encode, Names};
//! let names = Names { geometries: vec!["bin".into()], ..Names::default() };
//! let bytes = encode(&names, &(1.5_f64, vec![1u32, 2, 3]))?;
//! let state: (f64, Vec<u32>) = decode(&bytes, &names)?;
//! assert_eq!(state, (1.5, vec![1, 2, 3]));
//! let other = Names { geometries: vec!["plate".into()], ..Names::default() };
//! assert!(decode::<(f64, Vec<u32>)>(&bytes, &other).unwrap_err().to_string().contains("plate"));
//! # Ok::<(), soilbin_log::CheckpointError>(())
//! ```

use crate::error::CheckpointError;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// Leading bytes of every checkpoint payload.
pub const MAGIC: &[u8; 8] = b"SBCKPT\0\0";
/// Layout version; bumped when the layout changes. Version 8 adds the rebuild rule and the wall
/// list's summed particle travel to the neighbour lists (a run keeps the rule it began with; older
/// layouts continue under the skin/2 rule). 7 adds the cell grid's axis order to the
/// neighbour lists (a run keeps the order it began with; older layouts continue in world order). 6 adds the rest rule's state after the
/// drive's (an angle-of-repose trial resumed stops where the uninterrupted one stops); 5 keeps EPSD's rolling springs beside
/// the pair histories rather than in them; 4 carries the run's state (the engine's and the drive's),
/// 3 the engine's alone. The older ones are read by [`decode_version`] into the caller's older
/// types (`soilbin_campaign::checkpoints::decode_run_state` reads all six).
pub const VERSION: u32 = 8;
/// Message encoding of `/checkpoint` (the payload's own header carries its version).
pub const ENCODING: &str = "soilbin.checkpoint";

/// The names a restarted scene must match.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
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
    /// What differs between the checkpoint's names (`self`) and the scene's, in words.
    pub fn differences(&self, scene: &Names) -> Vec<String> {
        let mut diffs = Vec::new();
        let mut cmp = |what: &str, was: String, now: String, same: bool| {
            if !same {
                diffs.push(format!("{what}: checkpoint {was}, scene {now}"));
            }
        };
        cmp(
            "materials",
            format!("{:?}", self.materials),
            format!("{:?}", scene.materials),
            self.materials == scene.materials,
        );
        cmp(
            "interaction pairs",
            format!("{:?}", self.interactions),
            format!("{:?}", scene.interactions),
            self.interactions == scene.interactions,
        );
        cmp(
            "geometries",
            format!("{:?}", self.geometries),
            format!("{:?}", scene.geometries),
            // the scene may add geometries after the checkpoint's (a tool entering a settled bed)
            scene.geometries.starts_with(&self.geometries),
        );
        cmp(
            "factories",
            format!("{:?}", self.factories),
            format!("{:?}", scene.factories),
            self.factories == scene.factories,
        );
        diffs
    }
}

/// What a checkpoint holds, borrowed for encoding (bincode writes a struct as its fields in order,
/// so this encodes exactly as [`Checkpoint`]).
#[derive(Serialize)]
struct CheckpointRef<'a, T> {
    names: &'a Names,
    state: &'a T,
}

/// What a checkpoint holds.
#[derive(Debug, Serialize, Deserialize)]
pub struct Checkpoint<T> {
    /// The scene's names.
    pub names: Names,
    /// The state.
    pub state: T,
}

/// Encodes `state` of a scene with `names`.
pub fn encode<T: Serialize>(names: &Names, state: &T) -> Result<Vec<u8>, CheckpointError> {
    let mut out = MAGIC.to_vec();
    out.extend_from_slice(&VERSION.to_le_bytes());
    bincode::serialize_into(&mut out, &CheckpointRef { names, state })
        .map_err(|e| CheckpointError::Encode(e.to_string()))?;
    Ok(out)
}

/// The layout version of a payload.
pub fn version_of(bytes: &[u8]) -> Result<u32, CheckpointError> {
    if bytes.len() < 12 || &bytes[..8] != MAGIC {
        return Err(CheckpointError::NotACheckpoint);
    }
    Ok(u32::from_le_bytes([
        bytes[8], bytes[9], bytes[10], bytes[11],
    ]))
}

/// Decodes a payload without checking its names.
pub fn decode_unchecked<T: DeserializeOwned>(
    bytes: &[u8],
) -> Result<Checkpoint<T>, CheckpointError> {
    decode_unchecked_version(bytes, VERSION)
}

/// Decodes a payload of layout `version` without checking its names.
pub fn decode_unchecked_version<T: DeserializeOwned>(
    bytes: &[u8],
    version: u32,
) -> Result<Checkpoint<T>, CheckpointError> {
    let found = version_of(bytes)?;
    if found != version {
        return Err(CheckpointError::Version {
            found,
            expected: version,
        });
    }
    bincode::deserialize(&bytes[12..]).map_err(|e| CheckpointError::Decode(e.to_string()))
}

/// Decodes a payload of an earlier layout `version` (its state type `T` is the caller's to know)
/// and checks its names.
pub fn decode_version<T: DeserializeOwned>(
    bytes: &[u8],
    names: &Names,
    version: u32,
) -> Result<T, CheckpointError> {
    let c = decode_unchecked_version::<T>(bytes, version)?;
    let diffs = c.names.differences(names);
    if diffs.is_empty() {
        Ok(c.state)
    } else {
        Err(CheckpointError::Mismatch(diffs))
    }
}

/// Decodes a payload and checks it against the scene's `names`: the same materials, interaction
/// pairs, geometries and factories, or the differences in words.
pub fn decode<T: DeserializeOwned>(bytes: &[u8], names: &Names) -> Result<T, CheckpointError> {
    decode_version(bytes, names, VERSION)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn foreign_and_old_payloads_are_refused() {
        let names = Names::default();
        let mut bytes = encode(&names, &7u64).unwrap();
        assert_eq!(decode::<u64>(&bytes, &names).unwrap(), 7);
        assert!(matches!(
            decode::<u64>(b"not a checkpoint", &names),
            Err(CheckpointError::NotACheckpoint)
        ));
        bytes[8] = 2;
        assert!(decode::<u64>(&bytes, &names)
            .unwrap_err()
            .to_string()
            .contains("layout version 2"));
        assert_eq!(version_of(&bytes).unwrap(), 2);
        assert_eq!(decode_version::<u64>(&bytes, &names, 2).unwrap(), 7);
        let short = encode(&names, &7u64).unwrap();
        assert!(matches!(
            decode::<(u64, u64)>(&short, &names),
            Err(CheckpointError::Decode(_))
        ));
    }
}
