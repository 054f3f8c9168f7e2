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
    let message = texkit::error::one_line(&e.to_string());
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

pub(crate) fn value_error(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

pub(crate) fn parse<T: std::str::FromStr<Err = texkit::Error>>(s: &str) -> PyResult<T> {
    s.parse().map_err(err)
}
