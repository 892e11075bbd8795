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

/// An error and its causes on one line, `outer: cause: …`, each said once: an error that
/// shows its source's message (a wrapped [`InputError`]) is not followed by it again.
pub fn report(err: &anyhow::Error) -> String {
    let mut parts: Vec<String> = Vec::new();
    for e in err.chain() {
        let s = e.to_string();
        if parts.last() != Some(&s) {
            parts.push(s);
        }
    }
    parts.join(": ")
}

/// Whether an error (or anything in its chain of causes) is bad input.
pub fn is_input_error(err: &anyhow::Error) -> bool {
    err.chain()
        .any(|e| e.downcast_ref::<InputError>().is_some())
}

/// Whether an error comes from writing to a closed pipe (the reader, e.g. `head`, has exited).
pub fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|e| {
        e.downcast_ref::<std::io::Error>()
            .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_input_wrapped_in_a_stage_error_survives_the_question_mark() {
        fn load() -> anyhow::Result<()> {
            let e = crate::speech::SpeechError::from(InputError::at_line("a.txt", 3, "no colon"));
            Err(e)?
        }
        let err = load().unwrap_err().context("reading the commands");
        assert!(is_input_error(&err));
        assert_eq!(report(&err), "reading the commands: a.txt:3: no colon");
        let other = anyhow::Error::from(crate::speech::SpeechError::Setup("no model".into()));
        assert!(!is_input_error(&other));
    }
}
