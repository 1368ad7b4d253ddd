//! Reading a run's `/checkpoint` payload of any layout this build knows: the current one, and the
//! older ones converted (docs/hardening.md, "Restarts").

use serde::de::DeserializeOwned;
use serde::Deserialize;
use soilbin_cosim::{DriveState, RestState, RunState};
use soilbin_dem::{LegacySimState, SimStateV6, SimStateV7};
use soilbin_log::checkpoint::{self, Names};
use soilbin_log::CheckpointError;

/// A [`RunState`] of checkpoint layout 4 (the engine's state in its older form).
#[derive(Debug, Deserialize)]
struct LegacyRunState {
    sim: LegacySimState,
    drive: Option<DriveState>,
}

/// A [`RunState`] of checkpoint layout 5 (before the rest rule's state).
#[derive(Debug, Deserialize)]
struct RunStateV5 {
    sim: SimStateV6,
    drive: Option<DriveState>,
}

/// A [`RunState`] of checkpoint layout 6 (before the grid's axis order).
#[derive(Debug, Deserialize)]
struct RunStateV6 {
    sim: SimStateV6,
    drive: Option<DriveState>,
    rest: Option<RestState>,
}

/// A [`RunState`] of checkpoint layout 7 (before the rebuild rule).
#[derive(Debug, Deserialize)]
struct RunStateV7 {
    sim: SimStateV7,
    drive: Option<DriveState>,
    rest: Option<RestState>,
}

/// Decodes a `/checkpoint` payload of any layout this build reads — 8 (today's), 7 (before the
/// rebuild rule), 6 (before the grid's axis order), 5 (before the rest rule's state), 4 (the
/// engine's lists before the EPSD spring left the pair history) and 3 (without the drive's state)
/// — and, with `names`, checks it against the scene's. Every older layout continues under the
/// rebuild rule it ran with (every particle within skin/2), and before layout 7 with the grid's
/// axes in world order, as its run began.
pub fn decode_run_state(bytes: &[u8], names: Option<&Names>) -> Result<RunState, CheckpointError> {
    fn any<T: DeserializeOwned>(
        bytes: &[u8],
        names: Option<&Names>,
        version: u32,
    ) -> Result<T, CheckpointError> {
        match names {
            Some(n) => checkpoint::decode_version(bytes, n, version),
            None => checkpoint::decode_unchecked_version(bytes, version).map(|c| c.state),
        }
    }
    match checkpoint::version_of(bytes)? {
        3 => any::<LegacySimState>(bytes, names, 3).map(|s| RunState {
            sim: s.into(),
            drive: None,
            rest: None,
        }),
        4 => any::<LegacyRunState>(bytes, names, 4).map(|s| RunState {
            sim: s.sim.into(),
            drive: s.drive,
            rest: None,
        }),
        5 => any::<RunStateV5>(bytes, names, 5).map(|s| RunState {
            sim: s.sim.into(),
            drive: s.drive,
            rest: None,
        }),
        6 => any::<RunStateV6>(bytes, names, 6).map(|s| RunState {
            sim: s.sim.into(),
            drive: s.drive,
            rest: s.rest,
        }),
        7 => any::<RunStateV7>(bytes, names, 7).map(|s| RunState {
            sim: s.sim.into(),
            drive: s.drive,
            rest: s.rest,
        }),
        v => any::<RunState>(bytes, names, v),
    }
}
