//! Bad input from outside: a file (or argument) and what was wrong with it.
//!
//! Every stage reports malformed files with this type (directly or as the `source` of its own
//! error), so the command line can tell bad input (exit status 2) from other failures.

use std::fmt;
use std::path::{Path, PathBuf};

/// A clear, one-line complaint about an input: `FILE[:LINE]: what was expected`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct InputError {
    pub path: PathBuf,
    pub line: Option<usize>,
    pub message: String,
}

impl InputError {
    pub fn new(path: impl AsRef<Path>, message: impl Into<String>) -> Self {
        InputError {
            path: path.as_ref().to_path_buf(),
            line: None,
            message: message.into(),
        }
    }

    pub fn at_line(path: impl AsRef<Path>, line: usize, message: impl Into<String>) -> Self {
        InputError {
            line: Some(line),
            ..InputError::new(path, message)
        }
    }

    /// An input that could not be read at all.
    pub fn io(path: impl AsRef<Path>, err: &std::io::Error) -> Self {
        InputError::new(path, format!("cannot read: {err}"))
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}:{}: {}", self.path.display(), line, self.message),
            None => write!(f, "{}: {}", self.path.display(), self.message),
        }
    }
}

/// Whether an error (or anything in its chain of causes) is bad input.
pub fn is_input_error(err: &anyhow::Error) -> bool {
    err.chain()
        .any(|e| e.downcast_ref::<InputError>().is_some())
}
