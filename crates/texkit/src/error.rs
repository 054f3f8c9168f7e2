//! The library's error type. Every fallible public function returns
//! [`Result<T>`]; user input never panics.

use std::path::PathBuf;

/// What went wrong, with enough context to fix it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be opened, read, written or renamed.
    #[error("{path}: {source}")]
    Io {
        /// The file involved.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// A file's contents could not be decoded as an image.
    #[error("{path}: cannot decode image: {message}")]
    Decode {
        /// The file involved.
        path: PathBuf,
        /// The decoder's explanation.
        message: String,
    },
    /// A model or other structured file is malformed.
    #[error("{path}: not a valid {format} file: {message}")]
    Parse {
        /// The file involved.
        path: PathBuf,
        /// Its format ("glTF", "OBJ").
        format: &'static str,
        /// What is wrong.
        message: String,
    },
    /// An image could not be encoded.
    #[error("{path}: cannot encode image: {message}")]
    Encode {
        /// The file involved.
        path: PathBuf,
        /// The encoder's explanation.
        message: String,
    },
    /// A size exceeds a limit that protects memory (decompression bombs,
    /// absurd dimensions).
    #[error("{what} is {width} x {height}, larger than the limit of {limit}")]
    TooLarge {
        /// What was too large.
        what: String,
        /// Width asked for.
        width: u64,
        /// Height asked for.
        height: u64,
        /// The limit, in words ("16384 x 16384", "4 GiB").
        limit: String,
    },
    /// Work whose estimated memory exceeds the budget
    /// ([`crate::limits::check_memory`]).
    #[error(
        "{what} needs about {}, over the memory budget of {}; raise it with --max-memory or TEXKIT_MAX_MEMORY",
        bytes_in_words(*bytes),
        bytes_in_words(*budget)
    )]
    OverBudget {
        /// The work refused.
        what: String,
        /// Its estimated memory, in bytes.
        bytes: u64,
        /// The budget, in bytes.
        budget: u64,
    },
    /// Work stopped at its deadline ([`crate::render::render_until`]).
    #[error("the render passed its time limit of {seconds:.1} s")]
    TimeLimit {
        /// The time it was given, in seconds.
        seconds: f64,
    },
    /// A name that is not one of the valid choices.
    #[error("unknown {kind} '{value}'; expected one of: {expected}")]
    UnknownValue {
        /// What kind of value ("filter", "wrap mode").
        kind: &'static str,
        /// What was given.
        value: String,
        /// The valid choices, comma separated.
        expected: String,
    },
    /// An argument outside its valid range or of the wrong shape.
    #[error("invalid {what}: {message}")]
    InvalidArgument {
        /// What the argument is for (Python picks its exception class by it).
        kind: ArgKind,
        /// The argument.
        what: &'static str,
        /// What is wrong and what is valid.
        message: String,
    },
    /// A scene (a scene file's contents, or a scene built in code) that does
    /// not describe something texkit can render.
    #[error("{}invalid scene: {message}", file.as_ref().map(|f| format!("{}: ", f.display())).unwrap_or_default())]
    Scene {
        /// The scene file, when the scene came from one.
        file: Option<PathBuf>,
        /// What is wrong, with where in the scene (the object, material,
        /// texture or TOML line).
        message: String,
    },
    /// A tile of a cached texture could not be read: the file is
    /// truncated or corrupt, or changed on disk while it was open.
    #[error("{message}")]
    Tile {
        /// The texture file.
        path: PathBuf,
        /// What went wrong, naming the file and the level.
        message: String,
    },
}

/// What an [`Error::InvalidArgument`] is an argument of.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ArgKind {
    /// A texture filter or a lookup's inputs.
    Filter,
    /// An environment map.
    Environment,
    /// Anything else: sizes, counts, numbers out of range.
    #[default]
    Value,
}

/// The most characters of user input an error message repeats.
pub const ECHO_LIMIT: usize = 200;

/// The most characters of a whole error message as a front end prints it.
pub const MESSAGE_LIMIT: usize = 1000;

/// `s` as an error message may repeat it: control characters escaped
/// (`\0`, `\n`), at most [`ECHO_LIMIT`] characters, then `...`.
#[must_use]
pub fn printable(s: &str) -> String {
    clipped(s, ECHO_LIMIT)
}

/// A whole error message as one printable line: control characters (line
/// breaks included) escaped, at most [`MESSAGE_LIMIT`] characters. The
/// CLI, the Python package and the server print every error through it.
#[must_use]
pub fn one_line(s: &str) -> String {
    clipped(s, MESSAGE_LIMIT)
}

fn clipped(s: &str, limit: usize) -> String {
    let mut out = String::new();
    for (n, c) in s.chars().enumerate() {
        if n == limit {
            out.push_str("...");
            break;
        }
        if c.is_control() {
            out.extend(c.escape_debug());
        } else {
            out.push(c);
        }
    }
    out
}

impl Error {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    pub(crate) fn invalid(what: &'static str, message: impl Into<String>) -> Self {
        Error::InvalidArgument {
            kind: ArgKind::Value,
            what,
            message: message.into(),
        }
    }

    /// An invalid filter setting or lookup input.
    pub(crate) fn invalid_filter(what: &'static str, message: impl Into<String>) -> Self {
        Error::InvalidArgument {
            kind: ArgKind::Filter,
            what,
            message: message.into(),
        }
    }

    /// An invalid environment map or environment setting.
    pub(crate) fn invalid_environment(what: &'static str, message: impl Into<String>) -> Self {
        Error::InvalidArgument {
            kind: ArgKind::Environment,
            what,
            message: message.into(),
        }
    }

    /// A scene that texkit cannot render.
    pub(crate) fn scene(message: impl Into<String>) -> Self {
        Error::Scene {
            file: None,
            message: message.into(),
        }
    }

    /// An argument error met inside part of a scene (`at`: "material 'm'")
    /// as a scene error that says where; other errors pass through.
    pub(crate) fn in_scene(self, at: &str) -> Self {
        match self {
            Error::InvalidArgument { what, message, .. } => {
                Error::scene(format!("{at}: {what}: {message}"))
            }
            other => other,
        }
    }

    pub(crate) fn unknown(kind: &'static str, value: &str, expected: &[&str]) -> Self {
        Error::UnknownValue {
            kind,
            value: printable(value),
            expected: expected.join(", "),
        }
    }
}

/// `std::result::Result` with the library's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

/// A byte count in words: `512 MiB`, `8.0 GiB`.
#[must_use]
pub fn bytes_in_words(n: u64) -> String {
    const UNITS: [&str; 5] = ["bytes", "KiB", "MiB", "GiB", "TiB"];
    let mut v = n as f64;
    let mut u = 0;
    while v >= 1024.0 && u < UNITS.len() - 1 {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 {
        format!("{n} bytes")
    } else {
        format!("{v:.1} {}", UNITS[u])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scene_errors_say_where_and_keep_other_errors() {
        let e = Error::invalid("size", "0").in_scene("texture 't'");
        assert!(matches!(e, Error::Scene { file: None, .. }));
        assert_eq!(e.to_string(), "invalid scene: texture 't': size: 0");
        let e = Error::Scene {
            file: Some("a/s.toml".into()),
            message: "line 1, column 2: x".into(),
        };
        assert_eq!(
            e.to_string(),
            "a/s.toml: invalid scene: line 1, column 2: x"
        );
        // Other kinds pass through, so Python still sees what they are.
        let e = Error::unknown("filter", "x", &["nearest"]).in_scene("material 'm'");
        assert!(matches!(e, Error::UnknownValue { .. }));
        let e = Error::invalid_filter("lookup", "lengths");
        assert!(matches!(
            e,
            Error::InvalidArgument {
                kind: ArgKind::Filter,
                ..
            }
        ));
    }
}
