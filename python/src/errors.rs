//! The library's errors as the package's exceptions (`splashlab.errors`): bad input (exit status 2
//! on the command line) as `InputError`, a subclass of `ValueError`; an output that cannot be
//! written as `OSError`; any other failure as `SplashlabError`. The message is the library's.

use pyo3::exceptions::{PyOSError, PyRuntimeError};
use pyo3::prelude::*;
use pyo3::types::PyType;
use splashlab::Error;

/// The Python name of a command-line option the library names (`--fps` is `fps`).
fn python_name(option: &str) -> String {
    match option.strip_prefix("--") {
        Some(o) => o.replace('-', "_"),
        None => option.to_string(),
    }
}

/// A class of `splashlab.errors`.
fn class<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyType>> {
    Ok(py.import("splashlab.errors")?.getattr(name)?.cast_into::<PyType>()?)
}

/// Convert a library error into the exception that says the same.
pub fn to_py(py: Python<'_>, e: Error) -> PyErr {
    let (kind, message) = match &e {
        Error::Usage { option, message } => ("InputError", format!("{}: {message}", python_name(option))),
        Error::Write { .. } => return PyOSError::new_err(e.to_string()),
        _ if e.is_bad_input() => ("InputError", e.to_string()),
        _ => ("SplashlabError", e.to_string()),
    };
    match class(py, kind) {
        Ok(c) => PyErr::from_type(c, message),
        Err(_) => PyRuntimeError::new_err(message),
    }
}
