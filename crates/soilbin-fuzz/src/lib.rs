//! The fuzz targets: every reader of bytes from outside soilbin as a function of the bytes.
//!
//! Each target writes its input where the real reader finds it (a scratch folder beside the fixed
//! files the input may name: a material file, a mesh, a log to restart from), calls the same library
//! functions the CLI calls, and formats every error it gets (a message that panics is a crash too).
//! A target returns normally for any input; a panic, an abort or a hang is a find. The AFL++ harness
//! in `fuzz/` and the corpus replay in `tests/fuzz_corpus.rs` call these same functions, so every
//! input the fuzzers found is replayed by `cargo test`.
//!
//! ```
//! // a scene that names the fixed material file, cut short: an error, not a crash
//! let got = soilbin_fuzz::run("scene", b"Scene(name: \"x\", includes: [\"materials.ron\"]");
//! assert_eq!(got, "refused when read");
//! ```

mod fixtures;
mod targets;

pub use fixtures::{scratch, FIXTURES};

/// A fuzz target.
pub struct Target {
    /// Its name (the corpus folder and the harness binary).
    pub name: &'static str,
    /// What it reads, in words.
    pub reads: &'static str,
    /// The target: how far the input got, in words (for the corpus replay's report).
    pub run: fn(&[u8]) -> &'static str,
}

/// Every target.
pub const TARGETS: [Target; 5] = [
    Target {
        name: "scene",
        reads:
            "a scene file and the material file it includes (split at `//@@ next file`), checked, \
                planned, and built when small, with its `start_from` log restored",
        run: targets::scene,
    },
    Target {
        name: "campaign",
        reads:
            "a campaign file (either form) and its template scene, checked and, when small, planned",
        run: targets::campaign,
    },
    Target {
        name: "stl",
        reads: "an STL mesh, ASCII or binary",
        run: targets::stl,
    },
    Target {
        name: "log",
        reads: "an MCAP log as replay, repose and start_from read it: every topic exported, the \
                particle frames decoded, the heap measured, the checkpoint restored into its scene",
        run: targets::log,
    },
    Target {
        name: "csv",
        reads: "a CSV table as compare's measured series and as mechanism --soil-load",
        run: targets::csv,
    },
];

/// The separator between the files of one input (a scene and its include, a campaign and its
/// template).
pub const NEXT_FILE: &[u8] = b"\n//@@ next file\n";

/// Runs target `name` on `data` and says how far the input got; panics on an unknown name.
pub fn run(name: &str, data: &[u8]) -> &'static str {
    let t = TARGETS
        .iter()
        .find(|t| t.name == name)
        .unwrap_or_else(|| panic!("no fuzz target {name}"));
    (t.run)(data)
}

/// The input split into its files at [`NEXT_FILE`]: the first, and the second when there is one.
pub fn split(data: &[u8]) -> (&[u8], Option<&[u8]>) {
    match data.windows(NEXT_FILE.len()).position(|w| w == NEXT_FILE) {
        Some(at) => (&data[..at], Some(&data[at + NEXT_FILE.len()..])),
        None => (data, None),
    }
}
