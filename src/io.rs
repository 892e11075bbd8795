//! Small file helpers shared by every stage. Nothing here replaces a file the caller did not
//! name: temporary files and fresh names are taken with `create_new`, so two writers never race
//! for the same file.

use std::fs::{File, OpenOptions};
use std::io::{ErrorKind, Write};
use std::path::{Path, PathBuf};

fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// A new temporary file next to `path`, opened exclusively (`.NAME.tmpPID-N`).
fn temporary(path: &Path) -> std::io::Result<(PathBuf, File)> {
    let dir = folder_of(path);
    std::fs::create_dir_all(dir)?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".to_string());
    let pid = std::process::id();
    create_fresh(|n| dir.join(format!(".{name}.tmp{pid}-{n}")))
}

/// Writes `bytes` to a new temporary file next to `path`, synced.
fn write_temporary(path: &Path, bytes: &[u8]) -> std::io::Result<PathBuf> {
    let (tmp, mut f) = temporary(path)?;
    f.write_all(bytes)
        .and_then(|()| f.sync_all())
        .inspect_err(|_| {
            let _ = std::fs::remove_file(&tmp);
        })?;
    Ok(tmp)
}

/// Reads a text file the user gave (a script, a manifest, a CSV, a profile), without the
/// UTF-8 byte-order mark that spreadsheet programs and some editors put at its start.
pub fn read_text(path: &Path) -> std::io::Result<String> {
    let mut text = std::fs::read_to_string(path)?;
    if text.starts_with('\u{feff}') {
        text.drain(..'\u{feff}'.len_utf8());
    }
    Ok(text)
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, flushed and
/// synced, then renamed over the target, so a crash never leaves a half-written file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = write_temporary(path, bytes)?;
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

/// Writes a new file atomically; an existing `path` is an `AlreadyExists` error and is kept.
pub fn write_new(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = write_temporary(path, bytes)?;
    // A hard link, unlike a rename, fails when the target exists.
    let linked = std::fs::hard_link(&tmp, path);
    let _ = std::fs::remove_file(&tmp);
    linked
}

/// Creates the first of `name(1)`, `name(2)`, … that does not exist yet, exclusively.
pub fn create_fresh(name: impl Fn(u32) -> PathBuf) -> std::io::Result<(PathBuf, File)> {
    for n in 1..=100_000 {
        let path = name(n);
        match OpenOptions::new().write(true).create_new(true).open(&path) {
            Ok(f) => return Ok((path, f)),
            Err(e) if e.kind() == ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
    Err(std::io::Error::new(
        ErrorKind::AlreadyExists,
        format!("{}: no free name left", name(1).display()),
    ))
}

/// Creates the first folder of `name(1)`, `name(2)`, … that does not exist yet.
pub fn create_dir_fresh(name: impl Fn(u32) -> PathBuf) -> std::io::Result<PathBuf> {
    for n in 1..=100_000 {
        let path = name(n);
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent)?;
        }
        match std::fs::create_dir(&path) {
            Ok(()) => return Ok(path),
            Err(e) if e.kind() == ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
    Err(std::io::Error::new(
        ErrorKind::AlreadyExists,
        format!("{}: no free name left", name(1).display()),
    ))
}

/// `path` itself for `n` = 1, else `path` with `-n` before its first dot:
/// `out/run.journal.jsonl`, `out/run-2.journal.jsonl`, …
pub fn numbered(path: &Path, n: u32) -> PathBuf {
    if n == 1 {
        return path.to_path_buf();
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let (stem, rest) = match name.find('.') {
        Some(i) if i > 0 => name.split_at(i),
        _ => (name.as_str(), ""),
    };
    path.with_file_name(format!("{stem}-{n}{rest}"))
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    #[test]
    fn write_atomic_replaces_the_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("sub/q.json");
        super::write_atomic(&p, b"one").unwrap();
        super::write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let names: Vec<_> = std::fs::read_dir(p.parent().unwrap()).unwrap().collect();
        assert_eq!(names.len(), 1);
    }

    #[test]
    fn a_stale_temporary_is_neither_reused_nor_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("q.json");
        let stale = dir
            .path()
            .join(format!(".q.json.tmp{}-1", std::process::id()));
        std::fs::write(&stale, b"someone else's").unwrap();
        super::write_atomic(&p, b"mine").unwrap();
        assert_eq!(std::fs::read(&stale).unwrap(), b"someone else's");
        assert_eq!(std::fs::read(&p).unwrap(), b"mine");
    }

    #[test]
    fn write_new_keeps_an_existing_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.json");
        super::write_new(&p, b"first").unwrap();
        let e = super::write_new(&p, b"second").unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::AlreadyExists);
        assert_eq!(std::fs::read(&p).unwrap(), b"first");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn fresh_names_skip_taken_ones() {
        let dir = tempfile::tempdir().unwrap();
        let base = dir.path().join("run.journal.jsonl");
        std::fs::write(&base, b"taken").unwrap();
        let (p, _) = super::create_fresh(|n| super::numbered(&base, n)).unwrap();
        assert_eq!(p, dir.path().join("run-2.journal.jsonl"));
        assert_eq!(std::fs::read(&base).unwrap(), b"taken");
        assert_eq!(
            super::numbered(Path::new("a/b"), 3),
            Path::new("a/b-3").to_path_buf()
        );
        let d1 = super::create_dir_fresh(|n| dir.path().join(format!("e-{n}"))).unwrap();
        let d2 = super::create_dir_fresh(|n| dir.path().join(format!("e-{n}"))).unwrap();
        assert_ne!(d1, d2);
    }
}
