//! The resource policy: what texkit refuses before it reads or allocates,
//! each refusal naming the limit. Image sizes are [`crate::Limits`]; this
//! module holds the rest that every loader and front end shares.
//!
//! - Inputs are regular files: a FIFO, a device, a socket or a directory
//!   given as an image, scene, model or table is refused by name (reading
//!   `/dev/zero` would never end), and a file larger than
//!   [`MAX_INPUT_BYTES`] is refused before it is read.
//! - Worker threads: at most [`MAX_THREADS_PER_CORE`] per core, and never
//!   more than [`MAX_THREADS`].
//! - Memory: every large structure (an image, a pyramid, a render's
//!   frame, a table of lookups, a model's instanced triangles) is checked
//!   against the memory budget before it is allocated, and commands that
//!   hold several at once check their sum ([`check_memory`]). The budget is
//!   `TEXKIT_MAX_MEMORY` or the CLI's `--max-memory` when given
//!   ([`set_memory_budget`]), else the least of [`DEFAULT_MEMORY_BUDGET`]
//!   (8 GiB) and what the process may really use (its address-space limit,
//!   its cgroup's limit, the machine's available memory, each with a
//!   headroom: [`system`]). [`budget_in_force`] says which.
//! - glTF node graphs: at most [`MAX_NODE_VISITS`] node visits and
//!   [`MAX_TRIANGLES`] instanced triangles a model.
//! - A panic inside a third-party parser (`gltf`, `tobj`) on malformed
//!   input becomes an error naming the file (`guard`).

use std::io::Read;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

use crate::error::{bytes_in_words, Error, Result};

pub mod system;
pub use system::Bound;

/// The largest input file read whole: 4 GiB.
pub const MAX_INPUT_BYTES: u64 = 4 << 30;
/// Worker threads allowed per core.
pub const MAX_THREADS_PER_CORE: usize = 4;
/// Worker threads allowed in all.
pub const MAX_THREADS: usize = 256;
/// The memory budget when neither `TEXKIT_MAX_MEMORY` nor
/// [`set_memory_budget`] says otherwise: 8 GiB.
pub const DEFAULT_MEMORY_BUDGET: u64 = 8 << 30;
/// The environment variable that sets the memory budget.
pub const MEMORY_ENV: &str = "TEXKIT_MAX_MEMORY";
/// The smallest memory budget accepted: 16 MiB.
pub const MIN_MEMORY_BUDGET: u64 = 16 << 20;
/// Node visits allowed while a glTF scene graph is flattened (a node
/// instanced under many parents is visited once per instance).
pub const MAX_NODE_VISITS: usize = 100_000;
/// Triangles allowed in one model after instancing.
pub const MAX_TRIANGLES: u64 = 50_000_000;

/// 0 until set: then `TEXKIT_MAX_MEMORY` or the default applies.
static BUDGET: AtomicU64 = AtomicU64::new(0);

/// Parses a byte count: a whole number with an optional unit, `K`, `M`,
/// `G`, `T` (powers of 1024; `KiB`, `MB`, `GB` are read the same), e.g.
/// `512M`, `8GiB`, `1073741824`.
pub fn parse_bytes(text: &str) -> Result<u64> {
    let t = text.trim();
    let bad = || {
        Error::invalid(
            "memory size",
            format!(
                "'{}'; expected a whole number of bytes with an optional unit K, M, G or T (e.g. 512M, 8GiB)",
                crate::error::printable(t)
            ),
        )
    };
    let split = t.find(|c: char| !c.is_ascii_digit()).unwrap_or(t.len());
    let (digits, unit) = t.split_at(split);
    let shift = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 0,
        "k" | "kb" | "kib" => 10,
        "m" | "mb" | "mib" => 20,
        "g" | "gb" | "gib" => 30,
        "t" | "tb" | "tib" => 40,
        _ => return Err(bad()),
    };
    let n: u64 = digits.parse().map_err(|_| bad())?;
    n.checked_mul(1 << shift).ok_or_else(bad)
}

/// Sets the memory budget for this process (the CLI's `--max-memory`).
pub fn set_memory_budget(bytes: u64) -> Result<()> {
    if bytes < MIN_MEMORY_BUDGET {
        return Err(Error::invalid(
            "memory budget",
            format!(
                "{}; expected at least {}",
                bytes_in_words(bytes),
                bytes_in_words(MIN_MEMORY_BUDGET)
            ),
        ));
    }
    BUDGET.store(bytes, Ordering::Relaxed);
    Ok(())
}

/// The memory budget: as set, else `TEXKIT_MAX_MEMORY` (read once), else
/// the least of 8 GiB and the process's real limits (read once). An
/// unreadable `TEXKIT_MAX_MEMORY` is an error, not silently the default.
pub fn memory_budget() -> Result<u64> {
    budget_in_force().map(|b| b.bytes)
}

/// The memory budget and what set it: `--max-memory`, `TEXKIT_MAX_MEMORY`,
/// the 8 GiB default, or the process limit that is below it.
pub fn budget_in_force() -> Result<Bound> {
    static FROM_ENV: OnceLock<std::result::Result<Bound, String>> = OnceLock::new();
    let set = BUDGET.load(Ordering::Relaxed);
    if set != 0 {
        return Ok(Bound {
            bytes: set,
            source: "set: --max-memory or set_memory_budget",
        });
    }
    FROM_ENV
        .get_or_init(|| match std::env::var(MEMORY_ENV) {
            Ok(v) if !v.trim().is_empty() => match parse_bytes(&v) {
                Ok(n) if n >= MIN_MEMORY_BUDGET => Ok(Bound {
                    bytes: n,
                    source: "TEXKIT_MAX_MEMORY",
                }),
                Ok(_) => Err(format!(
                    "{MEMORY_ENV}={}; expected at least {}",
                    crate::error::printable(&v),
                    bytes_in_words(MIN_MEMORY_BUDGET)
                )),
                Err(e) => Err(format!("{MEMORY_ENV}: {e}")),
            },
            _ => Ok(default_budget(&system::bounds())),
        })
        .clone()
        .map_err(|m| Error::invalid("setting", m))
}

/// The least of 8 GiB and `bounds` (never below [`MIN_MEMORY_BUDGET`]).
fn default_budget(bounds: &[Bound]) -> Bound {
    let cap = Bound {
        bytes: DEFAULT_MEMORY_BUDGET,
        source: "the default",
    };
    let least = bounds
        .iter()
        .copied()
        .fold(cap, |a, b| if b.bytes < a.bytes { b } else { a });
    Bound {
        bytes: least.bytes.max(MIN_MEMORY_BUDGET),
        ..least
    }
}

impl std::fmt::Display for Bound {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({})", bytes_in_words(self.bytes), self.source)
    }
}

/// `n` copies of `fill`, or an error naming `what` when the system refuses
/// the memory (`try_reserve`): a size from a file that the budget's
/// estimate let through never aborts the process.
pub fn filled<T: Clone>(n: usize, fill: T, what: impl std::fmt::Display) -> Result<Vec<T>> {
    let mut v = with_capacity(n, what)?;
    v.resize(n, fill);
    Ok(v)
}

/// An empty vector with room for `n` values, or an error naming `what`
/// when the system refuses the memory (see [`filled`]).
pub fn with_capacity<T>(n: usize, what: impl std::fmt::Display) -> Result<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| {
        Error::invalid(
            "memory",
            format!(
                "{what}: the system refused {} (out of memory for this process); lower the work, or the budget with --max-memory or TEXKIT_MAX_MEMORY",
                bytes_in_words(bytes_of::<T>(n as u64))
            ),
        )
    })?;
    Ok(v)
}

/// Refuses work that needs about `bytes` of memory when that is over the
/// budget, before anything is allocated; `what` names the work.
/// `what` is formatted only when the work is refused.
pub fn check_memory(what: impl std::fmt::Display, bytes: u64) -> Result<()> {
    let budget = memory_budget()?;
    if bytes > budget {
        return Err(Error::OverBudget {
            what: what.to_string(),
            bytes,
            budget,
        });
    }
    Ok(())
}

/// `count` items of `T`, in bytes, saturating.
#[must_use]
pub fn bytes_of<T>(count: u64) -> u64 {
    count.saturating_mul(std::mem::size_of::<T>() as u64)
}

fn refused(path: &Path, why: String) -> Error {
    Error::io(
        path,
        std::io::Error::new(std::io::ErrorKind::InvalidInput, why),
    )
}

/// Checks that `path` is a regular file of at most [`MAX_INPUT_BYTES`],
/// following symbolic links, and returns its size.
pub fn check_input(path: &Path) -> Result<u64> {
    let len = check_regular_file(path)?;
    if len > MAX_INPUT_BYTES {
        return Err(refused(
            path,
            format!(
                "is {len} bytes, larger than the input limit of {MAX_INPUT_BYTES} bytes (4 GiB)"
            ),
        ));
    }
    Ok(len)
}

/// Checks that `path` is a regular file (of any size: for inputs read a
/// band at a time, never whole), following symbolic links, and returns its
/// size.
pub fn check_regular_file(path: &Path) -> Result<u64> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    let kind = meta.file_type();
    if !kind.is_file() {
        let what = if kind.is_dir() {
            "a directory"
        } else {
            special_kind(&kind)
        };
        return Err(refused(
            path,
            format!("is {what}, not a regular file; texkit reads its inputs from regular files"),
        ));
    }
    Ok(meta.len())
}

#[cfg(unix)]
fn special_kind(kind: &std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if kind.is_fifo() {
        "a FIFO"
    } else if kind.is_char_device() {
        "a character device"
    } else if kind.is_block_device() {
        "a block device"
    } else if kind.is_socket() {
        "a socket"
    } else {
        "not a file"
    }
}

#[cfg(not(unix))]
fn special_kind(_: &std::fs::FileType) -> &'static str {
    "not a file"
}

/// The bytes of the regular file `path` ([`check_input`] first). A file
/// that grows while it is read stops at the limit and is refused.
pub fn read_input(path: &Path) -> Result<Vec<u8>> {
    let size = check_input(path)?;
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut bytes = Vec::with_capacity(size as usize);
    file.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(refused(
            path,
            "grew past the input limit of 4 GiB while it was read".into(),
        ));
    }
    Ok(bytes)
}

/// [`read_input`] as UTF-8 text.
pub fn read_input_text(path: &Path) -> Result<String> {
    String::from_utf8(read_input(path)?).map_err(|e| {
        refused(
            path,
            format!("is not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        )
    })
}

/// `path` (named `as_written` in errors) resolved through symbolic links,
/// if it lies inside the canonical folder `root`: untrusted scenes read
/// nothing outside their folder, and the error names no absolute path.
pub fn within(root: &Path, path: &Path, as_written: &str) -> Result<std::path::PathBuf> {
    let shown = crate::error::printable(as_written);
    let real = path.canonicalize().map_err(|e| {
        Error::invalid(
            "file",
            format!(
                "'{shown}' cannot be opened in the scenes folder ({})",
                e.kind()
            ),
        )
    })?;
    if real.starts_with(root) {
        Ok(real)
    } else {
        Err(Error::invalid(
            "file",
            format!("'{shown}' is outside the scenes folder; scenes may read files inside it only"),
        ))
    }
}

/// The largest worker-thread count accepted on this machine.
#[must_use]
pub fn max_threads() -> usize {
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    (cores * MAX_THREADS_PER_CORE).min(MAX_THREADS)
}

/// `n` worker threads, or an error naming the range.
pub fn check_threads(n: usize) -> Result<usize> {
    let max = max_threads();
    if (1..=max).contains(&n) {
        Ok(n)
    } else {
        Err(Error::invalid(
            "thread count",
            format!(
                "{n} threads; expected 1 to {max} ({MAX_THREADS_PER_CORE} a core on this machine, at most {MAX_THREADS})"
            ),
        ))
    }
}

/// Runs a third-party parser on the input of `path`, turning a panic inside
/// it into an error naming the file (the parsers are meant to return errors
/// on malformed input; where one panics instead, this keeps texkit's
/// promise that input never crashes it).
pub(crate) fn guard<T>(
    path: &Path,
    what: &'static str,
    parse: impl FnOnce() -> Result<T>,
) -> Result<T> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(parse)).unwrap_or_else(|panic| {
        let detail = panic
            .downcast_ref::<&str>()
            .map(|s| (*s).to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_default();
        Err(Error::Parse {
            path: path.to_path_buf(),
            format: what,
            message: format!(
                "its parser failed ({}); please report this file",
                crate::error::printable(&detail)
            ),
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_allocation_the_system_refuses_is_an_error() {
        let e = with_capacity::<[u8; 1 << 20]>(1 << 40, "a huge thing").unwrap_err();
        assert!(
            e.to_string().contains("a huge thing: the system refused"),
            "{e}"
        );
        assert_eq!(filled(3, 7u8, "three").unwrap(), [7, 7, 7]);
    }

    #[test]
    fn the_default_budget_is_the_least_bound_and_names_it() {
        let b = |bytes, source| Bound { bytes, source };
        assert_eq!(default_budget(&[]), b(8 << 30, "the default"));
        let got = default_budget(&[
            b(20 << 30, "free"),
            b(3 << 30, "rlimit"),
            b(5 << 30, "cgroup"),
        ]);
        assert_eq!(got, b(3 << 30, "rlimit"));
        assert_eq!(
            default_budget(&[b(1 << 20, "tiny")]).bytes,
            MIN_MEMORY_BUDGET
        );
        assert_eq!(b(3 << 30, "rlimit").to_string(), "3.0 GiB (rlimit)");
    }

    #[test]
    fn special_files_and_directories_are_refused_by_name() {
        let dir = std::env::temp_dir().join(format!("texkit-limits-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let e = read_input(&dir).unwrap_err().to_string();
        assert!(e.contains("is a directory, not a regular file"), "{e}");
        #[cfg(unix)]
        {
            let e = read_input(Path::new("/dev/zero")).unwrap_err().to_string();
            assert!(e.contains("/dev/zero: is a character device"), "{e}");
            let fifo = dir.join("fifo");
            let _ = std::fs::remove_file(&fifo);
            let made = std::process::Command::new("mkfifo").arg(&fifo).status();
            if made.is_ok_and(|s| s.success()) {
                let e = read_input(&fifo).unwrap_err().to_string();
                assert!(e.contains("is a FIFO"), "{e}");
            }
        }
        let file = dir.join("a.txt");
        std::fs::write(&file, "text").unwrap();
        assert_eq!(read_input_text(&file).unwrap(), "text");
        std::fs::write(&file, [0xff, 0xfe]).unwrap();
        assert!(read_input_text(&file)
            .unwrap_err()
            .to_string()
            .contains("not UTF-8"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn byte_counts_parse_with_units_and_errors_list_them() {
        assert_eq!(parse_bytes("1024").unwrap(), 1024);
        assert_eq!(parse_bytes("512M").unwrap(), 512 << 20);
        assert_eq!(parse_bytes(" 8GiB ").unwrap(), 8 << 30);
        assert_eq!(parse_bytes("2 gb").unwrap(), 2 << 30);
        assert_eq!(parse_bytes("1T").unwrap(), 1 << 40);
        for bad in [
            "",
            "G",
            "-1G",
            "1.5G",
            "8 parsecs",
            "99999999999999999999",
            "16777216T",
        ] {
            let e = parse_bytes(bad).unwrap_err().to_string();
            assert!(e.contains("expected a whole number of bytes"), "{bad}: {e}");
        }
        assert_eq!(bytes_in_words(1000), "1000 bytes");
        assert_eq!(bytes_in_words(3 << 29), "1.5 GiB");
    }

    #[test]
    fn work_over_the_budget_is_refused_naming_the_budget() {
        // The default (this test must not set the process-wide budget,
        // which the other tests share).
        if std::env::var(MEMORY_ENV).is_err() {
            assert_eq!(memory_budget().unwrap(), DEFAULT_MEMORY_BUDGET);
            assert!(check_memory("a frame", 1 << 30).is_ok());
            let e = check_memory("a frame", 9 << 30).unwrap_err().to_string();
            assert!(
                e.contains("a frame needs about 9.0 GiB")
                    && e.contains("memory budget of 8.0 GiB")
                    && e.contains("--max-memory"),
                "{e}"
            );
        }
        assert!(set_memory_budget(1).is_err());
        assert_eq!(bytes_of::<[f32; 4]>(u64::MAX), u64::MAX);
    }

    #[test]
    fn thread_counts_are_bounded() {
        assert_eq!(check_threads(1).unwrap(), 1);
        assert!(check_threads(0).is_err());
        let e = check_threads(65535).unwrap_err().to_string();
        assert!(e.contains("expected 1 to"), "{e}");
        assert!(check_threads(usize::MAX).is_err());
    }

    #[test]
    fn a_panicking_parser_is_an_error_naming_the_file() {
        let e = guard(Path::new("m.gltf"), "glTF", || -> Result<()> {
            panic!("internal error: entered unreachable code\u{0}")
        })
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("m.gltf: not a valid glTF file"), "{e}");
        assert!(
            e.contains("unreachable code\\0") && !e.contains('\0'),
            "{e}"
        );
    }
}
