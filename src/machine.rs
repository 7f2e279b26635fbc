//! What the machine offers a run: its cores and its memory, read before a
//! run asks for more than there is. Figures only: what they mean to a run
//! is worded by the caller ([`MailleError::TooLarge`](crate::MailleError::TooLarge)).

/// Bytes a sheet holds per node (node state, accumulators; see
/// ARCHITECTURE.md › Memory).
pub const BYTES_PER_NODE: u64 = 137;

/// Bytes a sheet holds per link (link state and constants).
pub const BYTES_PER_LINK: u64 = 65;

/// The threads this process may run at once (`available_parallelism`,
/// which follows CPU affinity and cgroup quotas); 1 if unknown.
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The memory available to a new allocation, bytes: `MemAvailable` of
/// `/proc/meminfo` (Linux), or `None` where it cannot be read.
pub fn available_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kb.checked_mul(1024)
}

/// The bytes a sheet of `nodes` nodes and `links` links holds (its arrays;
/// a run adds its history and the rigid bodies, which are small).
pub fn sheet_bytes(nodes: u64, links: u64) -> u64 {
    nodes
        .saturating_mul(BYTES_PER_NODE)
        .saturating_add(links.saturating_mul(BYTES_PER_LINK))
}

/// What a sheet of `nodes` and `links` would need beyond the memory
/// available now, before anything is allocated: `Some((needed,
/// available))` in bytes when it would not fit, `None` when it fits or the
/// memory cannot be read.
pub fn sheet_memory_shortfall(nodes: u64, links: u64) -> Option<(u64, u64)> {
    let needed = sheet_bytes(nodes, links);
    match available_memory() {
        Some(available) if needed > available => Some((needed, available)),
        _ => None,
    }
}

/// Bytes in the units a person reads: `3.2 GB`, `420 MB`.
pub fn human_bytes(bytes: u64) -> String {
    let b = bytes as f64;
    if b >= 1e9 {
        format!("{:.1} GB", b / 1e9)
    } else if b >= 1e6 {
        format!("{:.0} MB", b / 1e6)
    } else {
        format!("{:.0} kB", b / 1e3)
    }
}
