//! A live stream's frames kept next to the journal as they come: one native CSV file per
//! segment (`<journal>-stream-<n>.csv`, each line written and flushed when its frame
//! arrives), so that nothing the tracker sent is lost if the program ends abruptly, and a
//! live session replays like a file session. A gesture advice's evidence names its segment's
//! file, the frames up to the advice and their digest ([`StreamEvidence`]); `replay` checks
//! the digest against the file.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use crate::evidence::StreamEvidence;
use crate::gesture::skeleton::{native_header, native_row, Frame};

/// Where a live stream's frames are written.
pub struct Capture {
    stem: PathBuf,
    addr: String,
    current: Option<Segment>,
}

struct Segment {
    path: PathBuf,
    file: File,
    frames: usize,
    hasher: Sha256,
}

impl Capture {
    /// Segments are written at `<stem>-stream-<n>.csv`, the first free `n`.
    pub fn new(stem: PathBuf, addr: String) -> Self {
        Capture {
            stem,
            addr,
            current: None,
        }
    }

    /// Begins a segment's file; returns its path.
    pub fn begin(&mut self) -> std::io::Result<PathBuf> {
        self.current = None;
        if let Some(dir) = self.stem.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        let stem = self.stem.display().to_string();
        let (path, mut file) =
            crate::io::create_fresh(|n| PathBuf::from(format!("{stem}-stream-{n}.csv")))?;
        writeln!(file, "{}", native_header(false))?;
        self.current = Some(Segment {
            path: path.clone(),
            file,
            frames: 0,
            hasher: Sha256::new(),
        });
        Ok(path)
    }

    /// Writes one frame of the current segment (none begun: nothing is written).
    pub fn write(&mut self, frame: &Frame) -> std::io::Result<()> {
        let Some(s) = self.current.as_mut() else {
            return Ok(());
        };
        let mut row = String::with_capacity(96);
        native_row(frame, false, &mut row);
        if let Err(e) = s.file.write_all(row.as_bytes()) {
            self.current = None;
            return Err(e);
        }
        s.hasher.update(row.as_bytes());
        s.frames += 1;
        Ok(())
    }

    /// The current segment's file and the evidence of its frames so far.
    pub fn evidence(&self) -> Option<(PathBuf, StreamEvidence)> {
        let s = self.current.as_ref()?;
        Some((
            s.path.clone(),
            StreamEvidence {
                addr: self.addr.clone(),
                frames: s.frames,
                digest: hex(s.hasher.clone()),
            },
        ))
    }
}

fn hex(h: Sha256) -> String {
    h.finalize()[..8]
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Checks that `file` holds the frames `e` recorded: its first `e.frames` lines after the
/// header have `e.digest`. The error says what differs.
pub fn verify(file: &Path, e: &StreamEvidence) -> Result<(), String> {
    let text = std::fs::read_to_string(file).map_err(|err| format!("{}: {err}", file.display()))?;
    let mut h = Sha256::new();
    let mut rows = text.split_inclusive('\n').skip(1);
    for k in 0..e.frames {
        match rows.next() {
            Some(r) if r.ends_with('\n') => h.update(r.as_bytes()),
            _ => {
                return Err(format!(
                    "{}: {k} frames, the journal's advice was given after {}",
                    file.display(),
                    e.frames
                ))
            }
        }
    }
    let got = hex(h);
    if got != e.digest {
        return Err(format!(
            "{}: its first {} frames have digest {got}, the journal recorded {}",
            file.display(),
            e.frames,
            e.digest
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_capture_keeps_the_frames_and_its_evidence_verifies_until_the_file_is_changed() {
        let dir = tempfile::tempdir().unwrap();
        let mut c = Capture::new(dir.path().join("session-0-1"), "tcp://127.0.0.1:1".into());
        let path = c.begin().unwrap();
        assert!(path.ends_with("session-0-1-stream-1.csv"));
        let mut f = Frame::new(0.0, [0.0, 1.6, 2.0], [-0.2, 0.9, 2.0], [0.2, 0.9, 2.0]);
        for k in 0..5 {
            f.t = f64::from(k) / 30.0;
            c.write(&f).unwrap();
        }
        let (file, e) = c.evidence().unwrap();
        assert_eq!((file.as_path(), e.frames), (path.as_path(), 5));
        for k in 5..8 {
            f.t = f64::from(k) / 30.0;
            c.write(&f).unwrap();
        }
        // Frames after the advice do not matter; the file reads as a recording.
        verify(&file, &e).unwrap();
        let rec = crate::gesture::import::read_skeleton(&file).unwrap();
        assert_eq!(rec.frames.len(), 8);
        let text = std::fs::read_to_string(&file)
            .unwrap()
            .replacen("0.9000", "0.9001", 1);
        std::fs::write(&file, text).unwrap();
        let err = verify(&file, &e).unwrap_err();
        assert!(err.contains("the journal recorded"), "{err}");
        // A second segment takes the next name.
        assert!(c.begin().unwrap().ends_with("session-0-1-stream-2.csv"));
    }
}
