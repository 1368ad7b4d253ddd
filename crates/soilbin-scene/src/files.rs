//! Reading the text files a user names (scenes, included materials, mechanism and campaign files,
//! tables): only regular files, and only of a size a text file of that kind can have, so a path to
//! a device (`/dev/zero`, `/dev/stdin`), a folder or a fifo is refused at once instead of read
//! forever.

use std::io;
use std::path::Path;

/// The largest text file read (B): a scene with a million listed particles is about 100 MB; nothing
/// larger is a file soilbin should parse whole.
pub const MAX_TEXT_BYTES: u64 = 256 << 20;

/// Checks that `path` is a regular file of at most `max` bytes.
pub fn check_regular(path: &Path, max: u64) -> io::Result<()> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        let what = if meta.is_dir() {
            "a folder"
        } else {
            "a device, a fifo or a socket"
        };
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("it is {what}, not a regular file"),
        ));
    }
    if meta.len() > max {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "it holds {} bytes, more than the {max} a text file of this kind may",
                meta.len()
            ),
        ));
    }
    Ok(())
}

/// Reads a text file a user named: a regular file of at most [`MAX_TEXT_BYTES`].
pub fn read_text(path: &Path) -> io::Result<String> {
    check_regular(path, MAX_TEXT_BYTES)?;
    std::fs::read_to_string(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_and_folders_are_refused_at_once() {
        let dev = read_text(Path::new("/dev/zero")).unwrap_err().to_string();
        assert!(dev.contains("not a regular file"), "{dev}");
        let dir = read_text(Path::new("/")).unwrap_err().to_string();
        assert!(dir.contains("a folder"), "{dir}");
    }
}
