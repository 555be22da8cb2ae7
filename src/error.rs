//! The library's typed errors.
//!
//! Two kinds matter to a user: bad input (a file, field or byte offset that is not what was
//! expected; exit status 2) and everything else (exit status 1). Every message names the file and
//! the place in it, and says what was expected, so that a user can fix the input without reading
//! the code.

use std::path::{Path, PathBuf};

/// Result with the library's error.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// An error from the library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The input is wrong. `location` is a field path (`particle.radius_m`), a byte offset
    /// (`byte 44`), a frame (`frame 12`), a line or a column: whatever lets the user find it.
    #[error("{}: {location}: {message}", file.display())]
    Input { file: PathBuf, location: String, message: String },
    /// A setting's value is wrong (no file involved). `option` names the setting as its caller
    /// knows it: the library names its own settings (`fps`), a command its flags (`--fps`, see
    /// [`Error::naming_flags`]).
    #[error("{option}: {message}")]
    Usage { option: String, message: String },
    /// An input file could not be opened or read. The reason is in the message and not a
    /// `source`: `main` prints the whole chain, which would say it twice.
    #[error("{}: {reason}", path.display())]
    Read { path: PathBuf, reason: std::io::Error },
    /// An output could not be written (the reason in the message, as for `Read`).
    #[error("{}: cannot write: {reason}", path.display())]
    Write { path: PathBuf, reason: std::io::Error },
    /// A computation failed for a reason that is not the input's fault.
    #[error("{0}")]
    Failed(String),
    /// The caller stopped a run through its progress callback (`sim::run::ProgressFn`); the run
    /// wrote nothing.
    #[error("interrupted at step {step} of {steps}; nothing written")]
    Interrupted { step: u64, steps: u64 },
}

impl Error {
    /// Bad input at a place in a file.
    pub fn input(file: impl AsRef<Path>, location: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Input { file: file.as_ref().to_path_buf(), location: location.into(), message: message.into() }
    }

    /// A bad setting or command-line value.
    pub fn usage(option: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Usage { option: option.into(), message: message.into() }
    }

    /// The same error with the library's setting names given as the command's flags:
    /// `flags` pairs a setting (`fps`) with its flag (`--fps`).
    pub fn naming_flags(self, flags: &[(&str, &str)]) -> Self {
        match self {
            Error::Usage { option, message } => {
                let option = flags.iter().find(|(s, _)| *s == option).map_or(option, |(_, f)| f.to_string());
                Error::Usage { option, message }
            }
            other => other,
        }
    }

    /// A read failure on an input file.
    pub fn read(path: impl AsRef<Path>, source: std::io::Error) -> Self {
        Error::Read { path: path.as_ref().to_path_buf(), reason: source }
    }

    /// A write failure on an output file.
    pub fn write(path: impl AsRef<Path>, source: std::io::Error) -> Self {
        Error::Write { path: path.as_ref().to_path_buf(), reason: source }
    }

    /// Whether this is the user's input at fault (exit status 2) rather than a failure (1).
    /// An input file that cannot be read (missing, a folder, no permission) counts as bad input.
    pub fn is_bad_input(&self) -> bool {
        matches!(self, Error::Input { .. } | Error::Usage { .. } | Error::Read { .. })
    }
}
