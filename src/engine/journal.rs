//! The session journal: append-only JSONL (SPEC §8) and its replay.
//!
//! A journal keeps what re-executes the session and what verifies it, not every step: a header,
//! every event but steps (advice with its evidence, runs, pauses, parameter changes, saves) with
//! the records of all but advice, steps as counts (`{"steps":N}`), and `check` lines holding one
//! digest per episode of every record the engine produced. Step, episode and advice records are
//! written too while step records are on (`--journal-steps`, or the screen while it steps
//! slowly). A last line
//! holds the final Q-table hash. Lines are flushed as written; the file is synced at an episode
//! end at most once a second, and at the end, so its size and its syncs follow what the trainer
//! did, not how fast the learner runs.

use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use super::{Engine, Event, Params, Record};
use crate::error::InputError;

pub const FORMAT: &str = "apprentice-journal";
/// 3: advice evidence is typed ([`crate::evidence::Evidence`], key `evidence`).
pub const VERSION: u32 = 3;
/// Format 2 kept advice evidence as free JSON (key `input`); it is read into the typed one
/// (`Evidence::from_format_2`) and replays as before.
pub const FORMAT_2: u32 = 2;

/// Digests per check line at most: a longer stretch of episodes (more than a second's worth at
/// full speed) gives each digest to a group of episodes (2, 4, 8, …), so that a line stays
/// under 17 kB however fast the learner runs.
pub const DIGESTS_PER_CHECK: usize = 2048;

/// The file is synced at episode ends no more often than this.
pub const SYNC_EVERY: Duration = Duration::from_secs(1);

/// A journal line longer than this is malformed (no line the writer makes comes close).
const MAX_LINE: u64 = 16 << 20;

/// The first line of a journal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub journal: String,
    pub version: u32,
    pub program: String,
    pub seed: u64,
    pub params: Params,
    /// Whether step and episode records are written from the start (see [`Line::StepRecords`]).
    #[serde(default)]
    pub step_records: bool,
}

impl Header {
    pub fn new(seed: u64, params: Params) -> Header {
        Header {
            journal: FORMAT.to_string(),
            version: VERSION,
            program: format!("apprentice {}", env!("CARGO_PKG_VERSION")),
            seed,
            params,
            step_records: false,
        }
    }
}

/// Digests of the records of consecutive episodes, `first` to `first + count - 1`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Check {
    pub first: u32,
    pub count: u32,
    /// Episodes per digest: 1, unless more than [`DIGESTS_PER_CHECK`] episodes ended since the
    /// last check line.
    pub group: u32,
    /// 8 hex digits a digest (32 bits: enough to find the first differing episode; the final
    /// Q-table hash verifies the whole), one after the other.
    pub digests: String,
}

impl Check {
    fn last(&self) -> u32 {
        self.first.saturating_add(self.count.saturating_sub(1))
    }

    /// The `i`th digest.
    fn digest(&self, i: usize) -> Option<&str> {
        self.digests.get(i * 8..i * 8 + 8)
    }

    fn len(&self) -> usize {
        self.digests.len() / 8
    }
}

/// The last line of a journal whose session was closed normally.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct End {
    pub episodes: u32,
    pub q_hash: String,
    /// The digest of the records after the last episode end.
    #[serde(default)]
    pub tail: String,
}

/// One line after the header.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Line {
    Event(Event),
    /// This many step events in a row.
    Steps(u64),
    Record(Record),
    /// Whether step and episode-end records are written from here on (other records always are).
    StepRecords(bool),
    Check(Check),
    End(End),
}

/// A 64-bit digest that is the same on every machine: FNV-1a's prime over 64-bit words, with a
/// final avalanche so that nearby inputs give unrelated digests.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Fold(u64);

impl Fold {
    const START: Fold = Fold(0xcbf2_9ce4_8422_2325);

    fn word(&mut self, w: u64) {
        self.0 = (self.0 ^ w).wrapping_mul(0x0000_0100_0000_01b3);
        self.0 ^= self.0 >> 29;
    }

    fn bytes(&mut self, b: &[u8]) {
        self.word(b.len() as u64);
        for c in b.chunks(8) {
            let mut w = [0u8; 8];
            w[..c.len()].copy_from_slice(c);
            self.word(u64::from_le_bytes(w));
        }
    }

    /// Steps and episode ends word by word (they are most of what a session does); the rare
    /// other records as their JSON.
    fn record(&mut self, r: &Record) {
        match r {
            Record::Step {
                episode,
                step,
                state,
                proposed,
                action,
                advised,
                refused,
                reward,
                next_state,
                next_action,
            } => {
                self.word(1);
                self.word(u64::from(*episode) << 32 | u64::from(*step));
                self.word(
                    u64::from(state.id().0)
                        | (u64::from(next_state.id().0) << 16)
                        | (proposed.index() as u64) << 32
                        | (action.index() as u64) << 40
                        | (next_action.index() as u64) << 48
                        | u64::from(*advised) << 56
                        | u64::from(*refused) << 57,
                );
                self.word(reward.to_bits());
            }
            Record::EpisodeEnd {
                episode,
                reward,
                steps,
                outcome,
            } => {
                self.word(2);
                self.word(u64::from(*episode) << 32 | u64::from(*steps));
                self.word(reward.to_bits());
                self.word(*outcome as u64);
            }
            other => {
                self.word(3);
                let json = serde_json::to_vec(other).expect("a record always serialises");
                self.bytes(&json);
            }
        }
    }

    fn finish(self) -> u64 {
        let mut h = self.0;
        h ^= h >> 33;
        h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
        h ^= h >> 33;
        h = h.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
        h ^ (h >> 33)
    }

    fn pair(a: u64, b: u64) -> u64 {
        let mut f = Fold::START;
        f.word(a);
        f.word(b);
        f.finish()
    }
}

fn hex(d: u64) -> String {
    format!("{d:016x}")
}

fn hex32(d: u64) -> String {
    format!("{:08x}", (d ^ (d >> 32)) as u32)
}

/// The digests of the records the engine produced, per episode, since the last check line. The
/// writer and the replay share it, so they group episodes the same way.
#[derive(Clone, Debug)]
struct Digests {
    episode: Fold,
    first: Option<u32>,
    count: u32,
    group: u32,
    digests: Vec<u64>,
    /// The group being filled and how many episodes it holds.
    open: Option<(u64, u32)>,
}

impl Default for Digests {
    fn default() -> Self {
        Digests {
            episode: Fold::START,
            first: None,
            count: 0,
            group: 1,
            digests: Vec::new(),
            open: None,
        }
    }
}

impl Digests {
    /// Feeds one record; returns the episode it ended, if it did.
    fn record(&mut self, r: &Record) -> Option<u32> {
        self.record_as(r, None)
    }

    /// [`Digests::record`], with `json` folded in place of the record's own JSON (a format-2
    /// advice, whose digest was of its free JSON evidence).
    fn record_as(&mut self, r: &Record, json: Option<&[u8]>) -> Option<u32> {
        match json {
            Some(bytes) => {
                self.episode.word(3);
                self.episode.bytes(bytes);
            }
            None => self.episode.record(r),
        }
        let Record::EpisodeEnd { episode, .. } = r else {
            return None;
        };
        let d = std::mem::replace(&mut self.episode, Fold::START).finish();
        self.first.get_or_insert(*episode);
        self.count += 1;
        let (acc, n) = match self.open.take() {
            None => (d, 1),
            Some((acc, n)) => (Fold::pair(acc, d), n + 1),
        };
        if n == self.group {
            self.digests.push(acc);
            if self.digests.len() == DIGESTS_PER_CHECK {
                self.digests = self
                    .digests
                    .chunks(2)
                    .map(|p| Fold::pair(p[0], p[1]))
                    .collect();
                self.group *= 2;
            }
        } else {
            self.open = Some((acc, n));
        }
        Some(*episode)
    }

    /// The check line for the episodes since the last one, if any ended; starts a new stretch.
    fn take_check(&mut self) -> Option<Check> {
        let first = self.first?;
        let digests: String = self
            .digests
            .iter()
            .chain(self.open.as_ref().map(|(d, _)| d))
            .map(|&d| hex32(d))
            .collect();
        let check = Check {
            first,
            count: self.count,
            group: self.group,
            digests,
        };
        *self = Digests {
            episode: self.episode,
            ..Digests::default()
        };
        Some(check)
    }

    fn tail(&self) -> String {
        hex(self.episode.finish())
    }
}

/// Records written only while step records are on: steps, episode ends, and advice (its event,
/// just before, already holds the advice and its evidence).
fn is_step_record(r: &Record) -> bool {
    matches!(
        r,
        Record::Step { .. } | Record::EpisodeEnd { .. } | Record::Advice { .. }
    )
}

/// What to do when the journal's file exists already.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Existing {
    /// Refuse (the default: nothing is overwritten silently).
    #[default]
    Refuse,
    /// Replace it (`--force`).
    Overwrite,
    /// Take the next free name: `demo-7.journal.jsonl`, `demo-7-2.journal.jsonl`, … (for
    /// default names).
    NextFree,
    /// Write into the empty file the caller has just taken with `create_new` (a fresh name
    /// from [`crate::io::create_fresh`]); a missing or non-empty file is an error.
    Reserved,
}

/// Writes a journal as the session goes.
pub struct JournalWriter {
    path: PathBuf,
    out: BufWriter<File>,
    step_records: bool,
    /// Step events not written yet (they go out as one `steps` line).
    pending_steps: u64,
    digests: Digests,
    last_sync: Instant,
    /// Steps since the clock was last read (it is read every 4096 steps and at episode ends).
    since_clock: u32,
}

impl JournalWriter {
    /// Creates the journal at `path` (or, with [`Existing::NextFree`], the first free name
    /// `path`, `name-2…`) and writes its header. An existing file is an `AlreadyExists` error
    /// unless `existing` says otherwise.
    pub fn create(
        path: &Path,
        header: &Header,
        existing: Existing,
    ) -> std::io::Result<JournalWriter> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        let (path, file) = match existing {
            Existing::Refuse => (
                path.to_path_buf(),
                std::fs::OpenOptions::new()
                    .write(true)
                    .create_new(true)
                    .open(path)?,
            ),
            Existing::Overwrite => (path.to_path_buf(), File::create(path)?),
            Existing::NextFree => crate::io::create_fresh(|n| crate::io::numbered(path, n))?,
            Existing::Reserved => {
                let file = std::fs::OpenOptions::new().write(true).open(path)?;
                if file.metadata()?.len() > 0 {
                    return Err(std::io::Error::new(
                        std::io::ErrorKind::AlreadyExists,
                        "the reserved journal is not empty",
                    ));
                }
                (path.to_path_buf(), file)
            }
        };
        let mut w = JournalWriter {
            path,
            out: BufWriter::new(file),
            step_records: header.step_records,
            pending_steps: 0,
            digests: Digests::default(),
            last_sync: Instant::now(),
            since_clock: 0,
        };
        serde_json::to_writer(&mut w.out, header)?;
        w.out.write_all(b"\n")?;
        w.out.flush()?;
        Ok(w)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn step_records(&self) -> bool {
        self.step_records
    }

    /// Turns step records on or off from the next event on.
    pub fn set_step_records(&mut self, on: bool) -> std::io::Result<()> {
        if on == self.step_records {
            return Ok(());
        }
        self.flush_steps()?;
        self.step_records = on;
        self.tagged("step_records", &on)
    }

    /// Journals an event before the engine carries it out.
    pub fn event(&mut self, event: &Event) -> std::io::Result<()> {
        if matches!(event, Event::Step) && !self.step_records {
            self.pending_steps += 1;
            return Ok(());
        }
        self.flush_steps()?;
        self.tagged("event", event)
    }

    /// Journals a record the engine produced for the last event.
    pub fn record(&mut self, r: &Record) -> std::io::Result<()> {
        let ended = self.digests.record(r);
        if self.step_records || !is_step_record(r) {
            self.tagged("record", r)?;
        }
        self.since_clock += 1;
        if ended.is_none() && self.since_clock < 4096 {
            return Ok(());
        }
        self.since_clock = 0;
        if self.last_sync.elapsed() < SYNC_EVERY {
            return Ok(());
        }
        self.flush_steps()?;
        if ended.is_some() {
            if let Some(check) = self.digests.take_check() {
                self.tagged("check", &check)?;
            }
        }
        self.sync()
    }

    /// Writes what is pending, the end line, and syncs.
    pub fn finish(&mut self, episodes: u32, q_hash: String) -> std::io::Result<()> {
        self.flush_steps()?;
        if let Some(check) = self.digests.take_check() {
            self.tagged("check", &check)?;
        }
        let end = End {
            episodes,
            q_hash,
            tail: self.digests.tail(),
        };
        self.tagged("end", &end)?;
        self.sync()
    }

    fn sync(&mut self) -> std::io::Result<()> {
        self.out.flush()?;
        self.out.get_ref().sync_data()?;
        self.last_sync = Instant::now();
        Ok(())
    }

    fn flush_steps(&mut self) -> std::io::Result<()> {
        if self.pending_steps == 0 {
            return Ok(());
        }
        let n = std::mem::take(&mut self.pending_steps);
        self.tagged("steps", &n)
    }

    /// `{"tag":value}` and a newline, flushed.
    fn tagged<T: Serialize + ?Sized>(&mut self, tag: &str, value: &T) -> std::io::Result<()> {
        write!(self.out, "{{\"{tag}\":")?;
        serde_json::to_writer(&mut self.out, value)?;
        self.out.write_all(b"}\n")?;
        self.out.flush()
    }
}

/// Reads a journal line by line, never holding more than one line and the one after it.
pub struct JournalReader {
    path: PathBuf,
    input: BufReader<File>,
    /// The number of the last line read from the file.
    line_no: usize,
    peeked: Option<(usize, Line)>,
    /// A format-2 advice event's free JSON evidence: of the peeked line, and of the line
    /// `next_line` returned last.
    peeked_format_2: Option<serde_json::Value>,
    format_2: Option<serde_json::Value>,
    /// The line number of a last line cut off by a crash.
    pub truncated_at: Option<usize>,
    pub header: Header,
}

impl JournalReader {
    /// Opens a journal and reads its header.
    pub fn open(path: &Path) -> Result<JournalReader, InputError> {
        let file = File::open(path).map_err(|e| InputError::io(path, &e))?;
        let mut r = JournalReader {
            path: path.to_path_buf(),
            input: BufReader::new(file),
            line_no: 0,
            peeked: None,
            peeked_format_2: None,
            format_2: None,
            truncated_at: None,
            header: Header::new(0, Params::default()),
        };
        let first = loop {
            match r.raw_line()? {
                None => {
                    return Err(InputError::new(
                        path,
                        "empty file: expected a journal header",
                    ))
                }
                Some(bytes) if bytes.iter().all(u8::is_ascii_whitespace) => continue,
                Some(bytes) => break bytes,
            }
        };
        let n = r.line_no;
        let header: Header = serde_json::from_slice(&first)
            .map_err(|e| InputError::at_line(path, n, format!("not a journal header ({e})")))?;
        if header.journal != FORMAT {
            return Err(InputError::at_line(
                path,
                n,
                format!(
                    "journal format is {:?}, expected {FORMAT:?}",
                    header.journal
                ),
            ));
        }
        if header.version != VERSION && header.version != FORMAT_2 {
            return Err(InputError::at_line(
                path,
                n,
                format!(
                    "journal version {} is not supported (expected {FORMAT_2} or {VERSION})",
                    header.version
                ),
            ));
        }
        r.header = header;
        Ok(r)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The next line's bytes without its newline, or `None` at the end of the file.
    fn raw_line(&mut self) -> Result<Option<Vec<u8>>, InputError> {
        let mut buf = Vec::new();
        let n = (&mut self.input)
            .take(MAX_LINE + 1)
            .read_until(b'\n', &mut buf)
            .map_err(|e| {
                InputError::at_line(&self.path, self.line_no + 1, format!("cannot read: {e}"))
            })?;
        if n == 0 {
            return Ok(None);
        }
        self.line_no += 1;
        if buf.len() as u64 > MAX_LINE {
            return Err(InputError::at_line(
                &self.path,
                self.line_no,
                format!("line longer than {MAX_LINE} bytes: not a journal line"),
            ));
        }
        if buf.last() == Some(&b'\n') {
            buf.pop();
        }
        Ok(Some(buf))
    }

    /// Whether nothing but blank lines follows.
    fn at_end(&mut self) -> Result<bool, InputError> {
        loop {
            match self.raw_line()? {
                None => return Ok(true),
                Some(b) if b.iter().all(u8::is_ascii_whitespace) => continue,
                Some(_) => return Ok(false),
            }
        }
    }

    /// The next line, and for a format-2 advice event its free JSON evidence.
    #[allow(clippy::type_complexity)]
    fn read_line(
        &mut self,
    ) -> Result<Option<(usize, Line, Option<serde_json::Value>)>, InputError> {
        let format_2 = self.header.version == FORMAT_2;
        loop {
            let Some(bytes) = self.raw_line()? else {
                return Ok(None);
            };
            if bytes.iter().all(u8::is_ascii_whitespace) {
                continue;
            }
            let n = self.line_no;
            // A line cut inside a multi-byte character is not UTF-8: the same as any cut line.
            let parsed = std::str::from_utf8(&bytes)
                .map_err(|e| e.to_string())
                .and_then(|text| match format_2 {
                    true => format_2_line(text),
                    false => serde_json::from_str::<Line>(text)
                        .map(|l| (l, None))
                        .map_err(|e| e.to_string()),
                });
            match parsed {
                Ok((line, input)) => return Ok(Some((n, line, input))),
                Err(e) => {
                    if self.at_end()? {
                        self.truncated_at = Some(n);
                        return Ok(None);
                    }
                    return Err(InputError::at_line(
                        &self.path,
                        n,
                        format!("not a journal line ({e}); expected {{\"event\":…}}, {{\"steps\":…}}, {{\"record\":…}}, {{\"check\":…}} or {{\"end\":…}}"),
                    ));
                }
            }
        }
    }

    /// The next line with its 1-based number.
    pub fn next_line(&mut self) -> Result<Option<(usize, Line)>, InputError> {
        match self.peeked.take() {
            Some(l) => {
                self.format_2 = self.peeked_format_2.take();
                Ok(Some(l))
            }
            None => Ok(self.read_line()?.map(|(n, line, input)| {
                self.format_2 = input;
                (n, line)
            })),
        }
    }

    /// The next line, left to be read again.
    pub fn peek(&mut self) -> Result<Option<&(usize, Line)>, InputError> {
        if self.peeked.is_none() {
            if let Some((n, line, input)) = self.read_line()? {
                self.peeked = Some((n, line));
                self.peeked_format_2 = input;
            }
        }
        Ok(self.peeked.as_ref())
    }

    /// The free JSON evidence of the advice event `next_line` returned last, in a format-2
    /// journal (its digests were of that JSON).
    pub fn format_2_evidence(&self) -> Option<&serde_json::Value> {
        self.format_2.as_ref()
    }
}

/// A format-2 line: an advice's free JSON `input` is read into the typed `evidence`; for an
/// event, the JSON is returned too.
fn format_2_line(text: &str) -> Result<(Line, Option<serde_json::Value>), String> {
    let mut v: serde_json::Value = serde_json::from_str(text).map_err(|e| e.to_string())?;
    let mut event_input = None;
    for (key, is_event) in [("event", true), ("record", false)] {
        if let Some(serde_json::Value::Object(m)) = v.get_mut(key) {
            if let Some(input) = m.remove("input") {
                let evidence = crate::evidence::Evidence::from_format_2(&input);
                let typed = serde_json::to_value(evidence).map_err(|e| e.to_string())?;
                m.insert("evidence".into(), typed);
                if is_event {
                    event_input = Some(input);
                }
            }
        }
    }
    let line = serde_json::from_value::<Line>(v).map_err(|e| e.to_string())?;
    Ok((line, event_input))
}

/// An advice record as a format-2 journal digested it: with its free JSON `input`, in the
/// order of the fields then.
fn format_2_advice(r: &Record, input: &serde_json::Value) -> Option<Vec<u8>> {
    #[derive(Serialize)]
    struct Advice<'a> {
        kind: &'static str,
        episode: u32,
        step: u32,
        advice: &'a crate::advice::Advice,
        input: &'a serde_json::Value,
        passed: bool,
    }
    let Record::Advice {
        episode,
        step,
        advice,
        passed,
        ..
    } = r
    else {
        return None;
    };
    let json = serde_json::to_vec(&Advice {
        kind: "advice",
        episode: *episode,
        step: *step,
        advice,
        input,
        passed: *passed,
    });
    Some(json.expect("an advice always serialises"))
}

/// A journal read back whole (for small journals and tests; replay streams instead).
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
        let mut r = JournalReader::open(path)?;
        let mut lines = Vec::new();
        while let Some(l) = r.next_line()? {
            lines.push(l);
        }
        Ok(Journal {
            header: r.header.clone(),
            lines,
            truncated_at: r.truncated_at,
        })
    }
}

/// The first difference between a journal and its replay.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mismatch {
    pub line: usize,
    /// The first episode that may differ (numbered from 0, as in the records)…
    pub episode: u32,
    /// …and the last, when the journal's digest covers a group of episodes.
    pub last_episode: u32,
    /// What the journal has and what the replay gives, in words.
    pub expected: String,
    pub replayed: String,
}

/// What replaying a journal showed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayReport {
    pub events: usize,
    /// Record lines compared.
    pub records: usize,
    /// Episode digests compared.
    pub digests: usize,
    /// Steps re-executed.
    pub steps: u64,
    pub episodes: u32,
    pub q_hash: String,
    /// The hash the journal ends with, if it was closed normally.
    pub journal_q_hash: Option<String>,
    pub mismatch: Option<Mismatch>,
    pub truncated_at: Option<usize>,
    /// `load` events whose Q-table was not read (outside the allowed folder, missing, or not
    /// the table the journal recorded), each in words.
    pub skipped: Vec<String>,
    /// Gesture advice from a live stream whose captured frames were found as the journal
    /// recorded them (`gesture::live::capture::verify`)…
    pub captures_verified: usize,
    /// …and those that were not, each in words (the learning replays all the same).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub captures_differ: Vec<String>,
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

    /// What a reproduced replay compared, in words: which records or digests matched, and
    /// whether the final Q-table did or the journal, cut off before its end, was verified
    /// only up to its last episode.
    pub fn compared(&self) -> String {
        let what = match (self.records, self.digests) {
            (0, 0) => "nothing to compare (no records, no episode digests)".to_string(),
            (r, 0) => format!("the {r} records match"),
            (0, _) => format!("the digests of {} episodes match", self.episodes),
            (r, d) => format!("the {r} records and {d} episode digests match"),
        };
        let end = match &self.journal_q_hash {
            Some(h) => format!(", and the final Q-table {h}"),
            None => format!(
                "; the journal ends without its final Q-table (cut off): verified up to episode \
                 {} only",
                self.episodes
            ),
        };
        format!("{what}{end}")
    }
}

fn describe(r: Option<&Record>) -> String {
    r.map_or("nothing".into(), |r| {
        serde_json::to_string(r).unwrap_or_else(|_| format!("{r:?}"))
    })
}

impl Replayer {
    /// A live stream's gesture advice: are its frames in the capture as the journal says?
    fn check_capture(&mut self, line: usize, evidence: &crate::evidence::Evidence) {
        let Some(g) = evidence.channels().1 else {
            return;
        };
        let Some(stream) = &g.stream else { return };
        match crate::gesture::live::capture::verify(&g.file, stream) {
            Ok(()) => self.report.captures_verified += 1,
            Err(why) => self
                .report
                .captures_differ
                .push(format!("line {line}: {why}")),
        }
    }
}

/// The replay's side: the journal being read and what has been compared so far.
struct Replayer {
    reader: JournalReader,
    digests: Digests,
    step_records: bool,
    report: ReplayReport,
    /// The episode the engine is in (for naming where a record differs).
    episode: u32,
    error: Option<InputError>,
    /// The free JSON evidence of the format-2 advice event being replayed.
    format_2: Option<serde_json::Value>,
}

impl Replayer {
    fn differ(&mut self, line: usize, first: u32, last: u32, expected: String, replayed: String) {
        self.report.mismatch.get_or_insert(Mismatch {
            line,
            episode: first,
            last_episode: last,
            expected,
            replayed,
        });
    }

    fn peek(&mut self) -> Option<(usize, Line)> {
        match self.reader.peek() {
            Ok(l) => l.cloned(),
            Err(e) => {
                self.error.get_or_insert(e);
                None
            }
        }
    }

    fn skip(&mut self) {
        let _ = self.reader.next_line();
    }

    /// One record the replayed engine produced, compared with the journal's.
    fn on_record(&mut self, r: Record) {
        if matches!(r, Record::Step { .. }) {
            self.report.steps += 1;
        }
        if self.report.mismatch.is_some() || self.error.is_some() {
            return;
        }
        let episode = self.episode;
        if self.step_records || !is_step_record(&r) {
            match self.peek() {
                Some((n, Line::Record(expected))) => {
                    self.skip();
                    self.report.records += 1;
                    if expected != r {
                        self.differ(
                            n,
                            episode,
                            episode,
                            describe(Some(&expected)),
                            describe(Some(&r)),
                        );
                    }
                }
                Some((n, other)) => {
                    let had = match other {
                        Line::Event(_) | Line::Steps(_) => "the next event".to_string(),
                        other => format!("{other:?}"),
                    };
                    self.differ(n, episode, episode, had, describe(Some(&r)));
                }
                None => {} // the journal ends here (cut off): nothing more to compare
            }
        }
        let format_2 = self
            .format_2
            .as_ref()
            .and_then(|input| format_2_advice(&r, input));
        if let Some(ended) = self.digests.record_as(&r, format_2.as_deref()) {
            self.episode = ended + 1;
            if let Some((n, Line::Check(c))) = self.peek() {
                if c.last() == ended {
                    self.skip();
                    self.compare(n, &c);
                }
            }
        }
    }

    /// Compares a check line with the digests of the replayed episodes since the last one.
    fn compare(&mut self, line: usize, expected: &Check) {
        let got = self.digests.take_check();
        if self.report.mismatch.is_some() {
            return;
        }
        self.report.digests += expected.len();
        let Some(got) = got else {
            self.differ(
                line,
                expected.first,
                expected.last(),
                format!("episodes {} to {} ended", expected.first, expected.last()),
                "no episode ended".into(),
            );
            return;
        };
        if got == *expected {
            return;
        }
        let differing =
            (0..expected.len().max(got.len())).find(|&i| expected.digest(i) != got.digest(i));
        let (first, last) = match differing {
            Some(i) if expected.group == got.group && expected.first == got.first => {
                // Saturating: a damaged check line may hold any numbers.
                let first = expected
                    .first
                    .saturating_add((i as u32).saturating_mul(expected.group));
                let last = first.saturating_add(expected.group.saturating_sub(1));
                (first, last.min(expected.last()))
            }
            _ => (
                expected.first.min(got.first),
                expected.last().max(got.last()),
            ),
        };
        let what = |c: &Check| match first == last {
            true => format!("episode {first} with digest {}", c_digest(c, first)),
            false => format!(
                "episodes {}–{} ({} digests of {} episodes)",
                c.first,
                c.last(),
                c.len(),
                c.group
            ),
        };
        self.differ(line, first, last, what(expected), what(&got));
    }
}

fn c_digest(c: &Check, episode: u32) -> String {
    episode
        .checked_sub(c.first)
        .and_then(|i| c.digest((i / c.group.max(1)) as usize))
        .unwrap_or("none")
        .to_string()
}

/// Episodes a journal without an end line (cut off by a crash) may replay past the last one its
/// check lines record: what a second at full speed ends, and more.
pub const UNENDED_EPISODES: u32 = 1_000_000;

/// What a journal says of its own length, read before any of its events is executed: the
/// episodes its check lines and end line record.
#[derive(Debug, Default)]
pub(crate) struct Claims {
    /// Episodes recorded as ended (by the last check line or the end line).
    episodes: u32,
    ended: bool,
}

impl Claims {
    fn read(path: &Path) -> Result<Claims, InputError> {
        let mut r = JournalReader::open(path)?;
        let mut c = Claims::default();
        while let Some((_, line)) = r.next_line()? {
            c.add(&line);
        }
        Ok(c)
    }

    /// The claims of a journal already read.
    pub(crate) fn of<'a>(lines: impl IntoIterator<Item = &'a Line>) -> Claims {
        let mut c = Claims::default();
        for line in lines {
            c.add(line);
        }
        c
    }

    fn add(&mut self, line: &Line) {
        match line {
            Line::Check(k) if k.count > 0 => {
                self.episodes = self.episodes.max(k.last().saturating_add(1))
            }
            Line::End(e) => {
                self.episodes = self.episodes.max(e.episodes);
                self.ended = true;
            }
            _ => {}
        }
    }

    /// The most episodes the replay may reach.
    fn limit(&self) -> u32 {
        match self.ended {
            true => self.episodes,
            false => self.episodes.saturating_add(UNENDED_EPISODES),
        }
    }

    /// Refuses a run or a steps line that would go past [`Claims::limit`] (a step count at
    /// most `max_steps` an episode, as the world truncates it), before it is executed.
    pub(crate) fn check(
        &self,
        path: &Path,
        line: usize,
        engine: &Engine,
        what: &Line,
    ) -> Result<(), InputError> {
        let (now, limit) = (engine.episodes(), self.limit());
        let left = u64::from(limit.saturating_sub(now));
        let (claim, most) = match what {
            Line::Event(Event::RunEpisodes { count }) => (
                format!("run_episodes {count}"),
                (u64::from(*count) > left).then_some(left),
            ),
            Line::Steps(n) => {
                let most =
                    (left + 1).saturating_mul(u64::from(engine.params().world.max_steps.max(1)));
                (format!("steps {n}"), (*n > most).then_some(most))
            }
            _ => return Ok(()),
        };
        match most {
            None => Ok(()),
            Some(most) => Err(InputError::at_line(
                path,
                line,
                format!(
                    "{claim} after episode {now}: the journal records {} episodes{}, which leaves room for at most {most}",
                    self.episodes,
                    if self.ended { "" } else { " (and no end line)" },
                ),
            )),
        }
    }
}

/// Where replay may read the Q-tables a journal's `load` events name.
#[derive(Clone, Debug, Default)]
pub struct ReplayOptions {
    /// The folder Q-tables are looked up in (default: the journal's own folder).
    pub q_dir: Option<PathBuf>,
}

/// The file replay reads for a `load` event of `named`: inside `dir` only, by its relative
/// path if it has one that stays inside, else by its file name.
pub fn load_path(dir: &Path, named: &Path) -> Option<PathBuf> {
    use std::path::Component;
    let inside = named
        .components()
        .all(|c| matches!(c, Component::Normal(_) | Component::CurDir));
    match inside {
        true => Some(dir.join(named)),
        false => named.file_name().map(|n| dir.join(n)),
    }
}

/// The file a replayed `load` of `named` reads: inside `q_dir` ([`load_path`]) and holding the
/// Q-table whose hash the journal `recorded` as loaded; else why it is not read.
pub(crate) fn verified_load(
    q_dir: &Path,
    named: &Path,
    recorded: Option<&Record>,
) -> Result<PathBuf, String> {
    let Some(Record::Loaded { q_hash, .. }) = recorded else {
        return Err("the journal records no table loaded".to_string());
    };
    let file = load_path(q_dir, named).ok_or("no file name")?;
    match crate::learn::QTable::load(&file) {
        Ok(q) if q.hash() == *q_hash => Ok(file),
        Ok(q) => Err(format!(
            "{} has Q-table {}, the journal loaded {q_hash}",
            file.display(),
            q.hash()
        )),
        Err(e) => Err(e.to_string()),
    }
}

/// Re-executes a journal's events on a fresh engine, reading it line by line, and compares
/// every record it keeps and every episode digest. Saves are not written again: a save
/// replays the outcome the journal recorded (its hash is the replayed table's).
pub fn replay(path: &Path) -> Result<ReplayReport, InputError> {
    replay_with(path, &ReplayOptions::default())
}

/// [`replay`], reading `load` events' Q-tables only from the journal's folder (or
/// `options.q_dir`) and only when their hash is the one the journal recorded; the loads
/// skipped are listed in the report. Runs and step counts the journal cannot hold
/// ([`Claims`]) are refused before they are executed.
pub fn replay_with(path: &Path, options: &ReplayOptions) -> Result<ReplayReport, InputError> {
    replay_showing(path, options, &mut |_, _| {})
}

/// [`replay_with`], calling `progress(episodes replayed, episodes the journal records)` after
/// every line (a long replay shows how far it is).
pub fn replay_showing(
    path: &Path,
    options: &ReplayOptions,
    progress: &mut dyn FnMut(u32, u32),
) -> Result<ReplayReport, InputError> {
    let claims = Claims::read(path)?;
    let q_dir = options.q_dir.clone().unwrap_or_else(|| {
        path.parent()
            .filter(|p| !p.as_os_str().is_empty())
            .map_or(PathBuf::from("."), Path::to_path_buf)
    });
    let reader = JournalReader::open(path)?;
    let mut engine = Engine::new(reader.header.seed, reader.header.params)
        .map_err(|e| InputError::at_line(path, 1, format!("field params: {e}")))?;
    let mut rep = Replayer {
        step_records: reader.header.step_records,
        reader,
        digests: Digests::default(),
        report: ReplayReport {
            events: 0,
            records: 0,
            digests: 0,
            steps: 0,
            episodes: 0,
            q_hash: String::new(),
            journal_q_hash: None,
            mismatch: None,
            truncated_at: None,
            skipped: Vec::new(),
            captures_verified: 0,
            captures_differ: Vec::new(),
        },
        episode: 0,
        error: None,
        format_2: None,
    };
    while let Some((n, line)) = rep.reader.next_line()? {
        claims.check(path, n, &engine, &line)?;
        progress(engine.episodes(), claims.episodes);
        match line {
            Line::Event(Event::Load { path: named }) => {
                rep.report.events += 1;
                let recorded = match rep.peek() {
                    Some((
                        _,
                        Line::Record(r @ (Record::Loaded { .. } | Record::Rejected { .. })),
                    )) => Some(r),
                    _ => None,
                };
                let verdict = verified_load(&q_dir, &named, recorded.as_ref());
                match (verdict, recorded) {
                    (Ok(file), _) => engine.handle(Event::Load { path: file }, &mut |r| {
                        rep.on_record(match r {
                            Record::Loaded { q_hash, .. } => Record::Loaded {
                                path: named.clone(),
                                q_hash,
                            },
                            other => other,
                        })
                    }),
                    (Err(why), recorded) => {
                        if matches!(recorded, Some(Record::Loaded { .. })) {
                            rep.report.skipped.push(format!(
                                "line {n}: load of {} not replayed: {why}",
                                named.display()
                            ));
                        }
                        if let Some(r) = recorded {
                            rep.on_record(r);
                        }
                    }
                }
            }
            Line::Event(Event::Save { path }) => {
                rep.report.events += 1;
                let recorded = match rep.peek() {
                    Some((_, Line::Record(r @ Record::Rejected { .. }))) => r,
                    _ => Record::Saved {
                        path,
                        q_hash: engine.learner().q.hash(),
                    },
                };
                rep.on_record(recorded);
            }
            Line::Event(event) => {
                rep.report.events += 1;
                if let Event::Advise {
                    evidence: Some(e), ..
                } = &event
                {
                    rep.check_capture(n, e);
                }
                rep.format_2 = rep.reader.format_2_evidence().cloned();
                let mut ended = engine.episodes();
                engine.handle(event, &mut |r| {
                    // A long `run_episodes` line moves the progress an episode at a time.
                    if matches!(r, Record::EpisodeEnd { .. }) {
                        ended += 1;
                        progress(ended, claims.episodes);
                    }
                    rep.on_record(r)
                });
                rep.format_2 = None;
            }
            Line::Steps(count) => {
                rep.report.events += 1;
                for _ in 0..count {
                    let before = engine.episodes();
                    engine.handle(Event::Step, &mut |r| rep.on_record(r));
                    if engine.episodes() != before {
                        progress(engine.episodes(), claims.episodes);
                    }
                }
            }
            Line::StepRecords(on) => rep.step_records = on,
            Line::Record(expected) => {
                rep.report.records += 1;
                let e = engine.episodes();
                rep.differ(n, e, e, describe(Some(&expected)), "nothing".into());
            }
            Line::Check(c) => rep.compare(n, &c),
            Line::End(end) => {
                let tail = rep.digests.tail();
                if rep.report.mismatch.is_none() && !end.tail.is_empty() && end.tail != tail {
                    let e = engine.episodes();
                    rep.differ(
                        n,
                        e,
                        e,
                        format!("records after the last episode with digest {}", end.tail),
                        format!("digest {tail}"),
                    );
                }
                rep.report.journal_q_hash = Some(end.q_hash);
            }
        }
        if let Some(e) = rep.error.take() {
            return Err(e);
        }
    }
    rep.report.truncated_at = rep.reader.truncated_at;
    rep.report.episodes = engine.episodes();
    rep.report.q_hash = engine.learner().q.hash();
    Ok(rep.report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replay_loads_resolve_inside_the_journals_folder_only() {
        let dir = Path::new("/sessions/today");
        let at = |named: &str| load_path(dir, Path::new(named));
        assert_eq!(at("q.json"), Some(dir.join("q.json")));
        assert_eq!(at("saved/q.json"), Some(dir.join("saved/q.json")));
        assert_eq!(at("/etc/shadow"), Some(dir.join("shadow")));
        assert_eq!(at("../../etc/q.json"), Some(dir.join("q.json")));
        assert_eq!(at(".."), None);
    }

    fn end(episode: u32) -> Record {
        Record::EpisodeEnd {
            episode,
            reward: -1.0,
            steps: 3,
            outcome: crate::world::Outcome::Failure,
        }
    }

    #[test]
    fn digests_group_episodes_so_a_check_line_stays_small() {
        let mut d = Digests::default();
        for e in 0..(DIGESTS_PER_CHECK as u32 * 4 + 3) {
            d.record(&Record::Paused);
            d.record(&end(e));
        }
        let c = d.take_check().unwrap();
        // 8,192 episodes fill 2,048 digests of 4: they become 1,024 of 8.
        assert_eq!((c.first, c.count, c.group), (0, 8195, 8));
        assert_eq!(c.len(), 1025, "1,024 full groups and the open one");
        let mut again = Digests::default();
        for e in 0..8195 {
            again.record(&Record::Paused);
            again.record(&end(e));
        }
        assert_eq!(
            again.take_check().unwrap(),
            c,
            "the same records, the same digests"
        );
        assert!(d.take_check().is_none());
    }

    #[test]
    fn one_changed_record_changes_that_episodes_digest_only() {
        let run = |changed: u32| {
            let mut d = Digests::default();
            for e in 0..10 {
                d.record(if e == changed {
                    &Record::Resumed
                } else {
                    &Record::Paused
                });
                d.record(&end(e));
            }
            d.take_check().unwrap()
        };
        let (a, b) = (run(99), run(6));
        let differing: Vec<usize> = (0..10).filter(|&i| a.digest(i) != b.digest(i)).collect();
        assert_eq!(differing, vec![6]);
    }

    #[test]
    fn a_replay_says_what_it_compared_and_how_far_a_cut_journal_was_verified() {
        let report = |records, digests, hash: Option<&str>| ReplayReport {
            events: 3,
            records,
            digests,
            steps: 100,
            episodes: 40,
            q_hash: "abc".into(),
            journal_q_hash: hash.map(String::from),
            mismatch: None,
            truncated_at: None,
            skipped: vec![],
            captures_verified: 0,
            captures_differ: vec![],
        };
        assert_eq!(
            report(0, 4, Some("abc")).compared(),
            "the digests of 40 episodes match, and the final Q-table abc"
        );
        assert_eq!(
            report(7, 0, None).compared(),
            "the 7 records match; the journal ends without its final Q-table (cut off): \
             verified up to episode 40 only"
        );
        assert!(report(7, 2, Some("abc"))
            .compared()
            .starts_with("the 7 records and 2 episode digests match"));
    }
}
