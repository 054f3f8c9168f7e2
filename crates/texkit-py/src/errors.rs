//! Errors: texkit's error variants as the Python layer's exception
//! classes, matched by variant (never by message).

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyDict;

/// The exception classes of `texkit`, by kind, set once by the Python layer.
pub(crate) static ERRORS: PyOnceLock<Py<PyDict>> = PyOnceLock::new();

/// Registers the exception classes (a dict from kind to class).
#[pyfunction]
pub(crate) fn _set_errors(py: Python<'_>, classes: Bound<'_, PyDict>) -> PyResult<()> {
    let _ = ERRORS.set(py, classes.unbind());
    Ok(())
}

/// The Python exception of a texkit error.
pub(crate) fn err(e: texkit::Error) -> PyErr {
    use texkit::error::ArgKind;
    use texkit::Error as E;
    let kind = match &e {
        E::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => "not_found",
        E::Io { .. } => "io",
        E::Decode { .. } | E::Encode { .. } | E::Tile { .. } => "image",
        E::Parse { .. } | E::Scene { .. } => "scene",
        E::TooLarge { .. } | E::OverBudget { .. } => "size",
        E::UnknownValue { .. } => "unknown_value",
        E::InvalidArgument {
            kind: ArgKind::Filter,
            ..
        } => "filter",
        E::InvalidArgument {
            kind: ArgKind::Environment,
            ..
        } => "envmap",
        _ => "invalid",
    };
    class_error(kind, texkit::error::one_line(&e.to_string()))
}

/// The registered exception class of `kind` with `message` (ValueError
/// before the classes are registered).
fn class_error(kind: &str, message: String) -> PyErr {
    Python::attach(|py| {
        let class = ERRORS
            .get(py)
            .and_then(|d| d.bind(py).get_item(kind).ok().flatten());
        match class {
            Some(c) => PyErr::from_value(
                c.call1((message.clone(),))
                    .unwrap_or_else(|e| e.into_value(py).into_bound(py).into_any()),
            ),
            None => PyValueError::new_err(message),
        }
    })
}

/// A bad argument: `InvalidArgumentError` (a `TexkitError` and a
/// `ValueError`).
pub(crate) fn value_error(message: impl Into<String>) -> PyErr {
    class_error("invalid", message.into())
}

/// Runs a binding's body. A Rust panic inside it (a bug) becomes
/// `InternalError`, a `TexkitError`, with its message and a request to
/// report it, instead of pyo3's `PanicException`, which derives from
/// `BaseException` and escapes `except Exception`. Every `#[pyfunction]`
/// and method runs its body through this.
pub(crate) fn guard<T>(body: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(body)).unwrap_or_else(|payload| {
        let what = payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic".into());
        Err(class_error(
            "internal",
            format!(
                "internal error: {}; this is a bug in texkit: please report it with texkit.build_info()",
                texkit::error::one_line(&what)
            ),
        ))
    })
}

/// Panics inside a guarded binding (tests of `guard`).
#[pyfunction]
pub(crate) fn _panic(message: &str) -> PyResult<()> {
    guard(|| panic!("{message}"))
}

pub(crate) fn parse<T: std::str::FromStr<Err = texkit::Error>>(s: &str) -> PyResult<T> {
    s.parse().map_err(err)
}
