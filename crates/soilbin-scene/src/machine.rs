//! What this machine can hold: the memory available to this process — the cgroup's limit less its
//! use where there is one (containers, Slurm jobs), else the kernel's `MemAvailable`.

use std::path::Path;

fn read_u64(path: &str) -> Option<u64> {
    std::fs::read_to_string(Path::new(path))
        .ok()?
        .trim()
        .parse()
        .ok()
}

/// `MemAvailable` of /proc/meminfo (B).
fn mem_available() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// The cgroup's room (B): limit − use (cgroup v2, else v1); None without a limit.
fn cgroup_room() -> Option<u64> {
    if let Some(limit) = read_u64("/sys/fs/cgroup/memory.max") {
        let used = read_u64("/sys/fs/cgroup/memory.current").unwrap_or(0);
        return Some(limit.saturating_sub(used));
    }
    let limit = read_u64("/sys/fs/cgroup/memory/memory.limit_in_bytes")?;
    if limit > (1u64 << 60) {
        return None; // v1 reports "no limit" as a huge number
    }
    let used = read_u64("/sys/fs/cgroup/memory/memory.usage_in_bytes").unwrap_or(0);
    Some(limit.saturating_sub(used))
}

/// The memory available to this process (B): the smaller of the cgroup's room and `MemAvailable`;
/// None where neither can be read (then nothing is refused for memory).
pub fn available_memory() -> Option<u64> {
    match (cgroup_room(), mem_available()) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn this_machine_reports_some_memory() {
        if std::path::Path::new("/proc/meminfo").exists() {
            let m = super::available_memory().unwrap();
            assert!(m > 1 << 20, "{m} B");
        }
    }
}
