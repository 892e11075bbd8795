//! The project's committed files (models, recordings), found under the working directory if
//! there, else under the project's home ([`set_home`]: the command line takes it from
//! `APPRENTICE_HOME`), else under the source folder the binary was built from, so the binary
//! (also installed, `make install`) and the tests find them from anywhere.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

static HOME: OnceLock<PathBuf> = OnceLock::new();

/// Where the project's files are when they are not under the working directory (a copy of
/// the repository's `models/`, `recordings/`, `scripts/`, …). Set once, before first use; a
/// second call is ignored.
pub fn set_home(dir: PathBuf) {
    let _ = HOME.set(dir);
}

/// A file of the project: under the working directory if there, else under the home if it is
/// there, else under the source folder.
pub fn project_path(rel: &str) -> PathBuf {
    let local = PathBuf::from(rel);
    if local.exists() {
        return local;
    }
    match HOME.get().map(|h| h.join(rel)) {
        Some(p) if p.exists() => p,
        _ => Path::new(env!("CARGO_MANIFEST_DIR")).join(rel),
    }
}

/// A path the user gave (or a command's default, such as `recordings/gestures/test`): as it
/// is when it exists or is absolute, else the project's file of that name when there is one
/// (so the defaults work from any folder), else as it is (for the error to name).
pub fn resolve(path: &Path) -> PathBuf {
    if path.is_absolute() || path.exists() {
        return path.to_path_buf();
    }
    match path.to_str().map(project_path) {
        Some(p) if p.exists() => p,
        _ => path.to_path_buf(),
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
