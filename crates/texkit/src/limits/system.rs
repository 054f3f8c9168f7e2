//! What this process may really use, for the default memory budget: the
//! least of [`DEFAULT_MEMORY_BUDGET`](super::DEFAULT_MEMORY_BUDGET) (8 GiB),
//! the address-space limit (`RLIMIT_AS`, `ulimit -v`), the cgroup's memory
//! limit (`memory.max`, v2, or `memory.limit_in_bytes`, v1: a container's)
//! and the memory the machine has available (`MemAvailable` in
//! `/proc/meminfo`), each read once, when the budget is first asked for.
//!
//! Each limit keeps a headroom for what the budget does not count (code,
//! thread stacks, allocator arenas, the decoders' own buffers): three
//! quarters of it is the budget, and of an address-space limit, which
//! counts reserved but untouched memory too, at most the limit minus 1 GiB.

/// One bound on the budget and where it came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Bound {
    /// Bytes the budget may be, after the headroom.
    pub bytes: u64,
    /// What set it, as `--version` prints it.
    pub source: &'static str,
}

/// The bounds this process has, before the 8 GiB cap.
pub(crate) fn bounds() -> Vec<Bound> {
    let mut out = Vec::new();
    if let Some(limit) = address_space() {
        out.push(Bound {
            bytes: (limit / 4 * 3).min(limit.saturating_sub(1 << 30)),
            source: "the address-space limit (RLIMIT_AS)",
        });
    }
    if let Some(limit) = cgroup() {
        out.push(Bound {
            bytes: limit / 4 * 3,
            source: "the cgroup's memory limit",
        });
    }
    if let Some(free) = available() {
        out.push(Bound {
            bytes: free / 4 * 3,
            source: "the machine's available memory",
        });
    }
    out
}

/// `RLIMIT_AS`'s soft limit, unless unlimited.
fn address_space() -> Option<u64> {
    #[cfg(unix)]
    {
        let mut r = libc::rlimit {
            rlim_cur: 0,
            rlim_max: 0,
        };
        // SAFETY: getrlimit writes one rlimit into the struct it is given.
        let ok = unsafe { libc::getrlimit(libc::RLIMIT_AS, &mut r) } == 0;
        // rlim_t is u64 on Linux, other widths elsewhere.
        #[allow(clippy::unnecessary_cast)]
        let cur = r.rlim_cur as u64;
        (ok && r.rlim_cur != libc::RLIM_INFINITY).then_some(cur)
    }
    #[cfg(not(unix))]
    None
}

/// The cgroup's memory limit, unless unlimited (v2's `max`, v1's huge value).
fn cgroup() -> Option<u64> {
    let read = |p: &str| std::fs::read_to_string(p).ok();
    let v2 = read("/proc/self/cgroup").and_then(|c| {
        let rel = c
            .lines()
            .find_map(|l| l.strip_prefix("0::"))?
            .trim()
            .to_string();
        read(&format!("/sys/fs/cgroup{rel}/memory.max"))
            .or_else(|| read("/sys/fs/cgroup/memory.max"))
    });
    let text = v2.or_else(|| read("/sys/fs/cgroup/memory/memory.limit_in_bytes"))?;
    parse_limit(&text)
}

/// A cgroup limit file's value: `max`, or above 2^60 (v1's "unlimited"),
/// is no limit.
fn parse_limit(text: &str) -> Option<u64> {
    text.trim().parse::<u64>().ok().filter(|&n| n < 1 << 60)
}

/// `MemAvailable` of `/proc/meminfo`, in bytes.
fn available() -> Option<u64> {
    parse_available(&std::fs::read_to_string("/proc/meminfo").ok()?)
}

fn parse_available(meminfo: &str) -> Option<u64> {
    let line = meminfo.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_limit_files_parse_as_the_kernel_writes_them() {
        assert_eq!(parse_limit("max\n"), None);
        assert_eq!(parse_limit("9223372036854771712\n"), None);
        assert_eq!(parse_limit("6442450944\n"), Some(6 << 30));
        assert_eq!(parse_limit("garbage"), None);
        let meminfo =
            "MemTotal:       24576000 kB\nMemFree:  100 kB\nMemAvailable:   20000000 kB\n";
        assert_eq!(parse_available(meminfo), Some(20_000_000 * 1024));
        assert_eq!(parse_available("MemTotal: 1 kB\n"), None);
    }

    #[test]
    fn every_bound_keeps_a_headroom() {
        for b in bounds() {
            assert!(b.bytes > 0, "{b:?}");
        }
        // This machine's memory is a bound, below what it has.
        if let Some(free) = available() {
            assert!(bounds().iter().any(|b| b.bytes == free / 4 * 3));
        }
    }
}
