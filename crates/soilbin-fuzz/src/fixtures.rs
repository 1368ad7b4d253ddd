//! The scratch folder a target writes its input into, with the fixed files an input may name beside
//! it (`fuzz/fixtures/`, built into the crate so a harness needs nothing else on disk).

use std::cell::OnceCell;
use std::path::{Path, PathBuf};

/// The fixed files, by the name an input uses for them.
pub const FIXTURES: [(&str, &[u8]); 6] = [
    (
        "materials.ron",
        include_bytes!("../../../fuzz/fixtures/materials.ron"),
    ),
    (
        "mesh.stl",
        include_bytes!("../../../fuzz/fixtures/mesh.stl"),
    ),
    (
        "template.ron",
        include_bytes!("../../../fuzz/fixtures/template.ron"),
    ),
    (
        "bed.mcap",
        include_bytes!("../../../fuzz/fixtures/bed.mcap"),
    ),
    (
        "restart-bed.ron",
        include_bytes!("../../../fuzz/fixtures/restart-bed.ron"),
    ),
    (
        "restart-twoway.ron",
        include_bytes!("../../../fuzz/fixtures/restart-twoway.ron"),
    ),
];

thread_local! {
    static SCRATCH: OnceCell<PathBuf> = const { OnceCell::new() };
}

/// This thread's scratch folder (made, with the fixtures in it, on first use): tests replaying
/// inputs on several threads never share one.
pub fn scratch() -> PathBuf {
    SCRATCH.with(|cell| {
        cell.get_or_init(|| {
            let id = format!("{:?}", std::thread::current().id());
            let digits: String = id.chars().filter(char::is_ascii_digit).collect();
            let dir =
                std::env::temp_dir().join(format!("soilbin-fuzz-{}-{digits}", std::process::id()));
            std::fs::create_dir_all(&dir).expect("a scratch folder for the fuzz targets");
            for (name, bytes) in FIXTURES {
                std::fs::write(dir.join(name), bytes).expect("the fuzz fixtures written");
            }
            dir
        })
        .clone()
    })
}

/// Writes `bytes` to `name` in the scratch folder and returns its path.
pub(crate) fn place(name: &str, bytes: &[u8]) -> PathBuf {
    let path = scratch().join(name);
    std::fs::write(&path, bytes).expect("the input written to the scratch folder");
    path
}

/// Restores a fixture the previous input replaced.
pub(crate) fn reset(name: &str) -> PathBuf {
    let (_, bytes) = FIXTURES
        .iter()
        .find(|(n, _)| *n == name)
        .expect("a known fixture");
    place(name, bytes)
}

/// Removes a folder the previous input left (a campaign plan).
pub(crate) fn clear(dir: &Path) {
    if dir.exists() {
        std::fs::remove_dir_all(dir).expect("the scratch plan removed");
    }
}
