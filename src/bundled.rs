//! The project's committed files (models, recordings), found under the working directory if
//! there, else under the source folder, so the binary and the tests find them from anywhere.

use std::path::{Path, PathBuf};

/// A file of the project: under the working directory if there, else under the source folder.
pub fn project_path(rel: &str) -> PathBuf {
    let local = PathBuf::from(rel);
    if local.exists() {
        local
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
    }
}

/// The speech recordings' manifest.
pub fn speech_manifest() -> PathBuf {
    project_path(crate::speech::manifest::DEFAULT_MANIFEST)
}

/// The held-out gesture repetitions.
pub fn gesture_test_dir() -> PathBuf {
    project_path("recordings/gestures/test")
}

/// The continuous gesture sessions (several gestures a file).
pub fn gesture_continuous_dir() -> PathBuf {
    project_path("recordings/gestures/continuous")
}
