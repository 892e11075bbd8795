//! The session journal: append-only JSONL, a header then one line per event and per record,
//! each written and flushed as it happens (SPEC §8), and its replay.

use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{Engine, Event, Params, Record};
use crate::error::InputError;

pub const FORMAT: &str = "apprentice-journal";
pub const VERSION: u32 = 1;

/// The first line of a journal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub journal: String,
    pub version: u32,
    pub program: String,
    pub seed: u64,
    pub params: Params,
}

impl Header {
    pub fn new(seed: u64, params: Params) -> Header {
        Header {
            journal: FORMAT.to_string(),
            version: VERSION,
            program: format!("apprentice {}", env!("CARGO_PKG_VERSION")),
            seed,
            params,
        }
    }
}

/// The last line of a journal whose session was closed normally.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct End {
    pub episodes: u32,
    pub q_hash: String,
}

/// One line after the header.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Line {
    Event(Event),
    Record(Record),
    End(End),
}

/// Writes a journal line by line, flushing each.
pub struct JournalWriter {
    path: PathBuf,
    out: BufWriter<File>,
}

impl JournalWriter {
    /// Creates (or truncates) the journal at `path` and writes its header.
    pub fn create(path: &Path, header: &Header) -> std::io::Result<JournalWriter> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        let mut w = JournalWriter {
            path: path.to_path_buf(),
            out: BufWriter::new(File::create(path)?),
        };
        w.write_json(header)?;
        Ok(w)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn write(&mut self, line: &Line) -> std::io::Result<()> {
        self.write_json(line)
    }

    fn write_json<T: Serialize>(&mut self, value: &T) -> std::io::Result<()> {
        serde_json::to_writer(&mut self.out, value)?;
        self.out.write_all(b"\n")?;
        self.out.flush()
    }
}

/// A journal read back: its header, its whole lines, and where it was cut off, if it was.
#[derive(Debug)]
pub struct Journal {
    pub header: Header,
    /// Each line with its 1-based line number.
    pub lines: Vec<(usize, Line)>,
    /// The line number of a last line cut off by a crash.
    pub truncated_at: Option<usize>,
}

impl Journal {
    /// Reads a journal. A malformed last line is taken as cut off by a crash (see
    /// `truncated_at`); a malformed line anywhere else is an error naming it.
    pub fn read(path: &Path) -> Result<Journal, InputError> {
        let file = File::open(path).map_err(|e| InputError::io(path, &e))?;
        let mut raw = Vec::new();
        for (i, line) in BufReader::new(file).lines().enumerate() {
            let line =
                line.map_err(|e| InputError::at_line(path, i + 1, format!("cannot read: {e}")))?;
            raw.push(line);
        }
        while raw.last().is_some_and(|l| l.trim().is_empty()) {
            raw.pop();
        }
        let Some(first) = raw.first() else {
            return Err(InputError::new(
                path,
                "empty file: expected a journal header",
            ));
        };
        let header: Header = serde_json::from_str(first)
            .map_err(|e| InputError::at_line(path, 1, format!("not a journal header ({e})")))?;
        if header.journal != FORMAT {
            return Err(InputError::at_line(
                path,
                1,
                format!(
                    "journal format is {:?}, expected {FORMAT:?}",
                    header.journal
                ),
            ));
        }
        if header.version != VERSION {
            return Err(InputError::at_line(
                path,
                1,
                format!(
                    "journal version {} is not supported (expected {VERSION})",
                    header.version
                ),
            ));
        }
        let mut lines = Vec::new();
        let mut truncated_at = None;
        let last = raw.len();
        for (i, text) in raw.iter().enumerate().skip(1) {
            let n = i + 1;
            if text.trim().is_empty() {
                continue;
            }
            match serde_json::from_str::<Line>(text) {
                Ok(line) => lines.push((n, line)),
                Err(_) if n == last => truncated_at = Some(n),
                Err(e) => {
                    return Err(InputError::at_line(
                        path,
                        n,
                        format!("not a journal line ({e}); expected {{\"event\":…}}, {{\"record\":…}} or {{\"end\":…}}"),
                    ))
                }
            }
        }
        Ok(Journal {
            header,
            lines,
            truncated_at,
        })
    }
}

/// The first difference between a journal and its replay.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mismatch {
    pub line: usize,
    pub expected: Option<Record>,
    pub replayed: Option<Record>,
}

/// What replaying a journal showed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayReport {
    pub events: usize,
    pub records: usize,
    pub steps: usize,
    pub episodes: u32,
    pub q_hash: String,
    /// The hash the journal ends with, if it was closed normally.
    pub journal_q_hash: Option<String>,
    pub mismatch: Option<Mismatch>,
    pub truncated_at: Option<usize>,
}

impl ReplayReport {
    /// Same records throughout, and the same final Q-table where the journal gives one.
    pub fn reproduced(&self) -> bool {
        self.mismatch.is_none()
            && self
                .journal_q_hash
                .as_ref()
                .is_none_or(|h| *h == self.q_hash)
    }
}

/// Re-executes a journal's events on a fresh engine and compares every record. Saves are not
/// written again; their records carry the hash the replayed table has.
pub fn replay(path: &Path) -> Result<ReplayReport, InputError> {
    let journal = Journal::read(path)?;
    let mut engine = Engine::new(journal.header.seed, journal.header.params)
        .map_err(|e| InputError::at_line(path, 1, format!("field params: {e}")))?;
    let mut report = ReplayReport {
        events: 0,
        records: 0,
        steps: 0,
        episodes: 0,
        q_hash: String::new(),
        journal_q_hash: None,
        mismatch: None,
        truncated_at: journal.truncated_at,
    };
    let mut produced: std::collections::VecDeque<Record> = Default::default();
    let mut last_line = 1;
    for (n, line) in journal.lines {
        last_line = n;
        match line {
            Line::Event(event) => {
                if let Some(r) = produced.pop_front() {
                    report.mismatch.get_or_insert(Mismatch {
                        line: n,
                        expected: None,
                        replayed: Some(r),
                    });
                }
                produced.clear();
                report.events += 1;
                match event {
                    Event::Save { path } => produced.push_back(Record::Saved {
                        path,
                        q_hash: engine.learner().q.hash(),
                    }),
                    event => engine.handle(event, &mut |r| produced.push_back(r)),
                }
            }
            Line::Record(expected) => {
                report.records += 1;
                if matches!(expected, Record::Step { .. }) {
                    report.steps += 1;
                }
                let got = produced.pop_front();
                if got.as_ref() != Some(&expected) && report.mismatch.is_none() {
                    report.mismatch = Some(Mismatch {
                        line: n,
                        expected: Some(expected),
                        replayed: got,
                    });
                }
            }
            Line::End(end) => report.journal_q_hash = Some(end.q_hash),
        }
    }
    // Records the last event produced that a crash kept out of the journal are not a mismatch.
    if journal.truncated_at.is_none() && report.journal_q_hash.is_some() {
        if let Some(r) = produced.pop_front() {
            report.mismatch.get_or_insert(Mismatch {
                line: last_line,
                expected: None,
                replayed: Some(r),
            });
        }
    }
    report.episodes = engine.episodes();
    report.q_hash = engine.learner().q.hash();
    Ok(report)
}
