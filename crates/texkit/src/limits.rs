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
//! - A panic inside a third-party parser (`gltf`, `tobj`) on malformed
//!   input becomes an error naming the file ([`guard`]).

use std::io::Read;
use std::path::Path;

use crate::error::{Error, Result};

/// The largest input file read whole: 4 GiB.
pub const MAX_INPUT_BYTES: u64 = 4 << 30;
/// Worker threads allowed per core.
pub const MAX_THREADS_PER_CORE: usize = 4;
/// Worker threads allowed in all.
pub const MAX_THREADS: usize = 256;

fn refused(path: &Path, why: String) -> Error {
    Error::io(
        path,
        std::io::Error::new(std::io::ErrorKind::InvalidInput, why),
    )
}

/// Checks that `path` is a regular file of at most [`MAX_INPUT_BYTES`],
/// following symbolic links, and returns its size.
pub fn check_input(path: &Path) -> Result<u64> {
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
    if meta.len() > MAX_INPUT_BYTES {
        return Err(refused(
            path,
            format!(
                "is {} bytes, larger than the input limit of {MAX_INPUT_BYTES} bytes (4 GiB)",
                meta.len()
            ),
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
