//! stochray's errors as Python exceptions.
//!
//! - a scene error (a place in a scene file): `stochray.SceneError`, a
//!   `ValueError` whose message starts with `file:line:col` and whose
//!   attributes `file`, `line`, `column` and `message` hold the parts;
//! - a file that cannot be read or written: `OSError`;
//! - options that do not make sense: `ValueError`.

use pyo3::create_exception;
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use stochray::Error;

create_exception!(
    stochray,
    SceneError,
    PyValueError,
    "An error in a scene: the message starts with file:line:col, and the attributes \
     `file` (str), `line` and `column` (int, 1-based) and `message` (str) hold its parts."
);

/// The Python exception of a stochray error.
pub fn to_py_err(error: Error) -> PyErr {
    match error {
        Error::Scene {
            ref location,
            ref message,
        } => Python::attach(|py| {
            let err = SceneError::new_err(error.to_string());
            let value = err.value(py);
            let attributes = [
                (
                    "file",
                    location.file.to_string().into_pyobject(py)?.into_any(),
                ),
                ("line", location.line.into_pyobject(py)?.into_any()),
                ("column", location.column.into_pyobject(py)?.into_any()),
                ("message", message.as_str().into_pyobject(py)?.into_any()),
            ];
            for (name, attribute) in attributes {
                value.setattr(name, attribute)?;
            }
            Ok::<PyErr, PyErr>(err)
        })
        .unwrap_or_else(|e| e),
        Error::File { .. } | Error::Input { .. } => PyOSError::new_err(error.to_string()),
        Error::Usage(message) => PyValueError::new_err(message),
    }
}
