//! Scripted headless mode: a TOML script of advice, steps and episodes, with expectations.
//!
//! ```toml
//! seed = 7
//! [params.world]
//! start_cup = "left"
//!
//! [[do]]
//! advise = "get"                      # a keystroke: confidence 1
//! expect = { passed = true }
//!
//! [[do]]
//! step = 1
//! expect = { action = "get", advised = true, reward = -0.01 }
//!
//! [[do]]
//! advise = { label = "clean", confidence = 0.2, modality = "speech" }
//! [[do]]
//! advise = { wav = "utterance.wav" }          # through the speech channel
//! [[do]]
//! advise = { gesture = "wave.csv" }           # through the gesture channel
//! [[do]]
//! advise = { wav = "get.wav", gesture = "get.csv", method = "model" }   # both, fused
//! [[do]]
//! episodes = 10
//! expect = { episodes = 10 }
//! ```

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

mod expect;

pub use expect::{Check, Expect};

use super::journal::Existing;
use super::{Event, JournalOptions, ParamChange, Params, Record, Session};
use crate::advice::{Advice, Confidence, Label, Modality};
use crate::error::InputError;
use crate::evidence::Evidence;
use crate::fusion::Method;
use crate::speech::Backend;

/// A script file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScriptFile {
    #[serde(default)]
    seed: u64,
    #[serde(default)]
    params: Params,
    #[serde(default, rename = "do")]
    commands: Vec<toml::Spanned<Do>>,
}

/// One `[[do]]` entry: at most one action, then expectations on what it did.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Do {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub advise: Option<AdviseSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step: Option<u32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub episodes: Option<u32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub set: Option<SetSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub save: Option<PathBuf>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pause: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resume: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expect: Option<Expect>,
}

/// Where advice in a script comes from: a label (a keystroke), or a table whose fields say
/// which channel. Names of recognisers and fusion methods are parsed here, at load, so a bad
/// one is an error with the script's line.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum AdviseSpec {
    /// A keystroke label, confidence 1.
    Key(Label),
    /// A label with a given confidence and modality.
    Given {
        label: Label,
        confidence: Confidence,
        modality: Modality,
    },
    /// A recording and a gesture at the same moment, fused (`method`: model, neuron, iop or reliability).
    Multimodal {
        wav: PathBuf,
        gesture: PathBuf,
        asr: Option<Backend>,
        method: Option<Method>,
    },
    /// A recording through the speech channel; `asr` names the recogniser backend.
    Speech { wav: PathBuf, asr: Option<Backend> },
    /// A skeleton recording through the gesture channel.
    Gesture { gesture: PathBuf },
}

/// Every field an `advise = { … }` table may have; which ones are given picks the channel.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AdviseTable {
    label: Option<Label>,
    confidence: Option<Confidence>,
    modality: Option<Modality>,
    wav: Option<PathBuf>,
    gesture: Option<PathBuf>,
    asr: Option<Backend>,
    method: Option<Method>,
}

impl AdviseTable {
    fn into_spec(self) -> Result<AdviseSpec, &'static str> {
        let t = self;
        match (t.label, t.wav, t.gesture) {
            (Some(label), None, None) if t.asr.is_none() && t.method.is_none() => {
                Ok(AdviseSpec::Given {
                    label,
                    confidence: t
                        .confidence
                        .ok_or("a label in a table needs a confidence")?,
                    modality: t.modality.unwrap_or(Modality::Keystroke),
                })
            }
            (None, Some(wav), Some(gesture)) if t.confidence.is_none() && t.modality.is_none() => {
                Ok(AdviseSpec::Multimodal {
                    wav,
                    gesture,
                    asr: t.asr,
                    method: t.method,
                })
            }
            (None, Some(wav), None)
                if t.method.is_none() && t.confidence.is_none() && t.modality.is_none() =>
            {
                Ok(AdviseSpec::Speech { wav, asr: t.asr })
            }
            (None, None, Some(gesture))
                if t.asr.is_none()
                    && t.method.is_none()
                    && t.confidence.is_none()
                    && t.modality.is_none() =>
            {
                Ok(AdviseSpec::Gesture { gesture })
            }
            _ => Err(
                "expected { label, confidence[, modality] }, { wav[, asr] }, { gesture } \
                      or { wav, gesture[, asr][, method] }",
            ),
        }
    }
}

impl<'de> Deserialize<'de> for AdviseSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = AdviseSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a label or a table of advice")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<AdviseSpec, E> {
                Label::deserialize(serde::de::value::StrDeserializer::<E>::new(v))
                    .map(AdviseSpec::Key)
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<AdviseSpec, A::Error> {
                AdviseTable::deserialize(serde::de::value::MapAccessDeserializer::new(map))?
                    .into_spec()
                    .map_err(serde::de::Error::custom)
            }
        }
        d.deserialize_any(Visitor)
    }
}

/// Parameter changes: `set = { theta_min = 0.5, epsilon = 0 }`.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SetSpec {
    pub alpha: Option<f64>,
    pub gamma: Option<f64>,
    pub epsilon: Option<f64>,
    pub theta_min: Option<f64>,
    pub max_steps: Option<u32>,
    pub strict: Option<bool>,
}

impl SetSpec {
    fn changes(&self) -> Vec<ParamChange> {
        let mut v = Vec::new();
        v.extend(self.alpha.map(ParamChange::Alpha));
        v.extend(self.gamma.map(ParamChange::Gamma));
        v.extend(self.epsilon.map(ParamChange::Epsilon));
        v.extend(self.theta_min.map(ParamChange::ThetaMin));
        v.extend(self.max_steps.map(ParamChange::MaxSteps));
        v.extend(self.strict.map(ParamChange::Strict));
        v
    }
}

/// Turns recordings named in a script into advice. The speech and gesture channels implement
/// it; `evidence` is what the journal keeps as the advice's input. `None` for a backend or a
/// method means the channels' own default.
pub trait Advisor {
    fn speech(&mut self, wav: &Path, asr: Option<Backend>) -> anyhow::Result<(Advice, Evidence)>;
    fn gesture(&mut self, file: &Path) -> anyhow::Result<(Advice, Evidence)>;
    /// An utterance and a gesture of the same moment, fused into one advice.
    fn fused(
        &mut self,
        wav: &Path,
        asr: Option<Backend>,
        gesture: &Path,
        method: Option<Method>,
    ) -> anyhow::Result<(Advice, Evidence)>;
}

/// Channels for scripts that use keystrokes only.
pub struct KeysOnly;

impl Advisor for KeysOnly {
    fn speech(&mut self, wav: &Path, _: Option<Backend>) -> anyhow::Result<(Advice, Evidence)> {
        anyhow::bail!(
            "{}: speech input is not available in this build",
            wav.display()
        )
    }
    fn gesture(&mut self, file: &Path) -> anyhow::Result<(Advice, Evidence)> {
        anyhow::bail!(
            "{}: gesture input is not available in this build",
            file.display()
        )
    }
    fn fused(
        &mut self,
        wav: &Path,
        _: Option<Backend>,
        _: &Path,
        _: Option<Method>,
    ) -> anyhow::Result<(Advice, Evidence)> {
        anyhow::bail!(
            "{}: multimodal input is not available in this build",
            wav.display()
        )
    }
}

/// Records an entry keeps in the transcript at most (its last ones)…
pub const ENTRY_RECORDS: usize = 4;
/// …and the whole transcript: past this, entries keep only their count, so a long script's
/// transcript grows with its entries, not with the steps they ran.
pub const TRANSCRIPT_RECORDS: usize = 1_000;

/// One command of the script as it ran.
#[derive(Debug, Clone, Serialize)]
pub struct Entry {
    pub index: usize,
    pub line: usize,
    pub command: Do,
    /// How many records the command produced…
    pub record_count: u64,
    /// …and the last of them (see [`ENTRY_RECORDS`]).
    pub records: Vec<Record>,
    pub checks: Vec<Check>,
}

/// What a command's records leave behind as they stream past: the last few, the last of each
/// kind the expectations read, and how many there were.
struct Kept {
    tail: std::collections::VecDeque<Record>,
    room: usize,
    last_step: Option<Record>,
    last_end: Option<Record>,
    last_advice: Option<Record>,
    count: u64,
}

impl Kept {
    fn new(room: usize) -> Kept {
        Kept {
            tail: Default::default(),
            room: room.min(ENTRY_RECORDS),
            last_step: None,
            last_end: None,
            last_advice: None,
            count: 0,
        }
    }

    fn push(&mut self, r: &Record) {
        self.count += 1;
        let slot = match r {
            Record::Step { .. } => Some(&mut self.last_step),
            Record::EpisodeEnd { .. } => Some(&mut self.last_end),
            Record::Advice { .. } => Some(&mut self.last_advice),
            _ => None,
        };
        if let Some(slot) = slot {
            *slot = Some(r.clone());
        }
        if self.room > 0 {
            if self.tail.len() == self.room {
                self.tail.pop_front();
            }
            self.tail.push_back(r.clone());
        }
    }

    /// The records expectations are checked against (the last of each kind).
    fn for_check(&self) -> Vec<Record> {
        [&self.last_advice, &self.last_step, &self.last_end]
            .into_iter()
            .flatten()
            .cloned()
            .collect()
    }
}

/// The JSON transcript of a scripted run.
#[derive(Debug, Clone, Serialize)]
pub struct Transcript {
    pub script: PathBuf,
    pub journal: PathBuf,
    pub seed: u64,
    pub params: Params,
    pub entries: Vec<Entry>,
    pub failures: Vec<String>,
    pub episodes: u32,
    pub q_hash: String,
}

impl Transcript {
    pub fn passed(&self) -> bool {
        self.failures.is_empty()
    }
}

/// A parsed script.
pub struct Script {
    path: PathBuf,
    seed: u64,
    params: Params,
    commands: Vec<(usize, Do)>,
}

/// Whether two paths name the same existing file (or, when either is missing, the same path).
fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}

impl Script {
    pub fn load(path: &Path) -> Result<Script, InputError> {
        let text = crate::io::read_text(path).map_err(|e| InputError::io(path, &e))?;
        Script::parse(path, &text)
    }

    pub fn parse(path: &Path, text: &str) -> Result<Script, InputError> {
        // Where each line starts, found once: an entry's line is a binary search, so parsing
        // stays linear in the script's length however many entries it has.
        let starts: Vec<usize> = std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        let line_of = |offset: usize| starts.partition_point(|&s| s <= offset).max(1);
        let file: ScriptFile = toml::from_str(text).map_err(|e| {
            let line = e.span().map(|s| line_of(s.start)).unwrap_or(1);
            InputError::at_line(path, line, e.message().replace('\n', " "))
        })?;
        file.params
            .validate()
            .map_err(|e| InputError::new(path, format!("[params]: {e}")))?;
        let mut commands = Vec::new();
        for spanned in file.commands {
            let line = line_of(spanned.span().start);
            let c = spanned.into_inner();
            let actions = [
                c.advise.is_some(),
                c.step.is_some(),
                c.episodes.is_some(),
                c.set.is_some(),
                c.save.is_some(),
                c.pause.is_some(),
                c.resume.is_some(),
            ];
            if actions.iter().filter(|&&a| a).count() > 1 {
                return Err(InputError::at_line(
                    path,
                    line,
                    "a [[do]] entry takes at most one of advise, step, episodes, set, save, pause, resume",
                ));
            }
            if let Some(save) = &c.save {
                let target = path.parent().unwrap_or(Path::new(".")).join(save);
                if same_file(&target, path) {
                    return Err(InputError::at_line(
                        path,
                        line,
                        format!("save = {save:?} names the script itself"),
                    ));
                }
            }
            commands.push((line, c));
        }
        if commands.is_empty() {
            return Err(InputError::new(
                path,
                "no [[do]] entries: a script needs at least one [[do]] table (advise, step, episodes, set, save, pause or resume)",
            ));
        }
        Ok(Script {
            path: path.to_path_buf(),
            seed: file.seed,
            params: file.params,
            commands,
        })
    }

    /// Runs the script, journalling to `journal` (a new file). Expectation failures are
    /// collected in the transcript; an input that cannot be used (a missing recording) is an
    /// error.
    pub fn run(&self, journal: &Path, channels: &mut dyn Advisor) -> anyhow::Result<Transcript> {
        self.run_with(journal, JournalOptions::default(), channels)
    }

    /// [`Script::run`] with journal options. Steps run one at a time and records stream to
    /// the journal, so `step = 4000000000` takes time but no memory.
    pub fn run_with(
        &self,
        journal: &Path,
        options: JournalOptions,
        channels: &mut dyn Advisor,
    ) -> anyhow::Result<Transcript> {
        if options.existing != Existing::Overwrite {
            let base = self.path.parent().unwrap_or(Path::new("."));
            for (line, c) in &self.commands {
                if let Some(save) = &c.save {
                    let target = base.join(save);
                    if target.exists() {
                        return Err(InputError::at_line(
                            &self.path,
                            *line,
                            format!(
                                "save = {save:?}: {} exists already; pass --force to replace it",
                                target.display()
                            ),
                        )
                        .into());
                    }
                }
            }
        }
        let mut session = Session::with_options(self.seed, self.params, Some(journal), options)?;
        let journal = session
            .journal_path()
            .expect("the session has a journal")
            .to_path_buf();
        let base = self.path.parent().unwrap_or(Path::new("."));
        let mut entries = Vec::new();
        let mut failures = Vec::new();
        let mut room = TRANSCRIPT_RECORDS;
        for (index, (line, command)) in self.commands.iter().enumerate() {
            let mut kept = Kept::new(room);
            let mut sink = |r: &Record| kept.push(r);
            if let Some(n) = command.step {
                for _ in 0..n {
                    session.handle_with(Event::Step, &mut sink)?;
                }
            }
            let mut unsaved = None;
            for event in self.events(command, base, channels, *line)? {
                let save = matches!(event, Event::Save { .. });
                session.handle_with(event, &mut |r: &Record| {
                    if let (true, Record::Rejected { reason }) = (save, r) {
                        unsaved = Some(reason.clone());
                    }
                    sink(r)
                })?;
            }
            let checks = command
                .expect
                .as_ref()
                .map(|e| e.check(&kept.for_check(), session.engine()))
                .unwrap_or_default();
            for c in checks.iter().filter(|c| !c.ok) {
                failures.push(format!(
                    "{}:{}: do #{}: expected {} {}, got {}",
                    self.path.display(),
                    line,
                    index + 1,
                    c.what,
                    c.expected,
                    c.actual
                ));
            }
            if let Some(reason) = unsaved {
                failures.push(format!(
                    "{}:{}: do #{}: the Q-table was not saved: {reason}",
                    self.path.display(),
                    line,
                    index + 1
                ));
            }
            room -= kept.tail.len();
            entries.push(Entry {
                index: index + 1,
                line: *line,
                command: command.clone(),
                record_count: kept.count,
                records: kept.tail.into(),
                checks,
            });
        }
        let engine = session.finish()?;
        Ok(Transcript {
            script: self.path.clone(),
            journal,
            seed: self.seed,
            params: self.params,
            entries,
            failures,
            episodes: engine.episodes(),
            q_hash: engine.learner().q.hash(),
        })
    }

    fn events(
        &self,
        c: &Do,
        base: &Path,
        channels: &mut dyn Advisor,
        line: usize,
    ) -> anyhow::Result<Vec<Event>> {
        let at = |e: anyhow::Error| e.context(format!("{}:{}", self.path.display(), line));
        Ok(if let Some(spec) = &c.advise {
            let (advice, evidence) = match spec {
                AdviseSpec::Key(label) => (Advice::keystroke(*label), None),
                AdviseSpec::Given {
                    label,
                    confidence,
                    modality,
                } => (Advice::new(*label, *confidence, *modality), None),
                AdviseSpec::Speech { wav, asr } => {
                    let (a, ev) = channels.speech(&base.join(wav), *asr).map_err(at)?;
                    (a, Some(ev))
                }
                AdviseSpec::Multimodal {
                    wav,
                    gesture,
                    asr,
                    method,
                } => {
                    let (a, ev) = channels
                        .fused(&base.join(wav), *asr, &base.join(gesture), *method)
                        .map_err(at)?;
                    (a, Some(ev))
                }
                AdviseSpec::Gesture { gesture } => {
                    let (a, ev) = channels.gesture(&base.join(gesture)).map_err(at)?;
                    (a, Some(ev))
                }
            };
            vec![Event::Advise { advice, evidence }]
        } else if let Some(count) = c.episodes {
            vec![Event::RunEpisodes { count }]
        } else if let Some(set) = &c.set {
            set.changes()
                .into_iter()
                .map(|change| Event::Set { change })
                .collect()
        } else if let Some(p) = &c.save {
            vec![Event::Save { path: base.join(p) }]
        } else if c.pause == Some(true) {
            vec![Event::Pause]
        } else if c.resume == Some(true) {
            vec![Event::Resume]
        } else {
            Vec::new()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCRIPT: &str = r#"
seed = 3
[params.world]
start_cup = "left"

[[do]]
advise = "get"
expect = { passed = true, label = "get", confidence = 1.0 }

[[do]]
step = 1
expect = { action = "get", advised = true, reward = -0.01, state = "hand=sponge@home cup=left left=dirty right=dirty" }

[[do]]
advise = { label = "clean", confidence = 0.2, modality = "speech" }
expect = { passed = false }

[[do]]
advise = "abort"
[[do]]
step = 1
expect = { action = "abort", outcome = "failure", episodes = 1 }
"#;

    #[test]
    fn a_script_runs_and_its_expectations_hold() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.toml");
        let script = Script::parse(&path, SCRIPT).unwrap();
        let journal = dir.path().join("s.jsonl");
        let t = script.run(&journal, &mut KeysOnly).unwrap();
        assert!(t.passed(), "{:?}", t.failures);
        assert_eq!(t.entries.len(), 5);
        assert_eq!(t.entries[1].line, 10);
        let report = crate::engine::journal::replay(&journal).unwrap();
        assert!(report.reproduced());
        assert_eq!(report.q_hash, t.q_hash);
    }

    #[test]
    fn a_failed_expectation_names_the_line_and_the_difference() {
        let text = SCRIPT.replace("action = \"get\", advised", "action = \"drop\", advised");
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.toml");
        let t = Script::parse(&path, &text)
            .unwrap()
            .run(&dir.path().join("j.jsonl"), &mut KeysOnly)
            .unwrap();
        assert_eq!(t.failures.len(), 1);
        assert!(
            t.failures[0].ends_with("s.toml:10: do #2: expected action drop, got get"),
            "{}",
            t.failures[0]
        );
    }

    #[test]
    fn malformed_scripts_give_the_file_and_line() {
        let p = Path::new("bad.toml");
        let cases = [
            ("seed = 1\n[[do]]\nadvise = \"fly\"\n", "bad.toml:3:"),
            (
                "seed = 1\n[[do]]\nstep = 1\nadvise = \"get\"\n",
                "bad.toml:2:",
            ),
            ("seed = 1\n[[do]]\nstpe = 1\n", "bad.toml:3:"),
            ("seed = \"x\"\n", "bad.toml:1:"),
            ("[params.learn]\nalpha = 3\n", "alpha = 3"),
            ("[params.world]\nmax_steps = 0\n", "max_steps = 0"),
            (
                "[[do]]\nstep = 1\n[[do]]\nadvise = { wav = \"a.wav\", asr = \"sphinx\" }\n",
                "bad.toml:4:",
            ),
            (
                "[[do]]\nadvise = { wav = \"a.wav\", gesture = \"g.csv\", method = \"vote\" }\n",
                "bad.toml:2:",
            ),
        ];
        for (text, want) in cases {
            let err = Script::parse(p, text).err().expect(text).to_string();
            assert!(err.contains(want), "{text:?} gave {err}");
        }
    }

    #[test]
    fn every_table_rejects_unknown_keys_with_the_line_and_the_expected_keys() {
        let p = Path::new("typo.toml");
        let cases = [
            ("sede = 1\n[[do]]\nstep = 1\n", "typo.toml:1:", "`seed`"),
            (
                "[[do]]\nstep = 1\nexpekt = {}\n",
                "typo.toml:3:",
                "`expect`",
            ),
            (
                "[[do]]\nadvise = { gestur = \"g.csv\" }\n",
                "typo.toml:2:",
                "`gesture`",
            ),
            (
                "[[do]]\nadvise = { label = \"get\", confidence = 0.5, modalty = \"speech\" }\n",
                "typo.toml:2:",
                "`modality`",
            ),
            (
                "[[do]]\nset = { thetamin = 0.5 }\n",
                "typo.toml:2:",
                "`theta_min`",
            ),
            (
                "[[do]]\nstep = 1\nexpect = { acton = \"get\" }\n",
                "typo.toml:3:",
                "`action`",
            ),
            (
                "[params]\nlern = {}\n[[do]]\nstep = 1\n",
                "typo.toml:2:",
                "`learn`",
            ),
            (
                "[params.learn]\nalfa = 0.1\n[[do]]\nstep = 1\n",
                "typo.toml:2:",
                "`alpha`",
            ),
            (
                "[params.world]\nmax_step = 3\n[[do]]\nstep = 1\n",
                "typo.toml:2:",
                "`max_steps`",
            ),
        ];
        for (text, at, expected) in cases {
            let err = Script::parse(p, text).err().expect(text).to_string();
            assert!(err.contains(at), "{text:?} gave {err}");
            assert!(err.contains(expected), "{text:?} gave {err}");
        }
    }

    #[test]
    fn a_script_without_entries_is_an_error() {
        for text in [
            "",
            "seed = 4\n",
            "seed = 4\n[params.world]\nstrict = true\n",
        ] {
            let err = Script::parse(Path::new("e.toml"), text)
                .err()
                .expect(text)
                .to_string();
            assert!(err.starts_with("e.toml: no [[do]] entries"), "{err}");
        }
    }

    #[test]
    fn a_long_step_count_runs_as_a_loop_and_the_transcript_keeps_a_few_records() {
        let dir = tempfile::tempdir().unwrap();
        let text = "seed = 1\n[[do]]\nstep = 300000\nexpect = { outcome = \"success\" }\n";
        let script = Script::parse(&dir.path().join("s.toml"), text).unwrap();
        let journal = dir.path().join("s.jsonl");
        let t = script.run(&journal, &mut KeysOnly).unwrap();
        let e = &t.entries[0];
        assert!(e.record_count > 300_000, "{}", e.record_count);
        assert!(e.records.len() <= ENTRY_RECORDS);
        // The expectation reads the last episode end, which the kept records may not hold.
        assert_eq!(e.checks.len(), 1);
        assert!(
            ["success", "failure", "truncated"].contains(&e.checks[0].actual.as_str()),
            "{:?}",
            e.checks[0]
        );
        // Was one line a step (about 90 MB); now a few check lines.
        assert!(std::fs::metadata(&journal).unwrap().len() < 100_000);
        assert!(crate::engine::journal::replay(&journal)
            .unwrap()
            .reproduced());
    }

    #[test]
    fn a_2000_episode_script_keeps_its_journal_and_transcript_under_a_megabyte() {
        let mut text = String::from("seed = 5\n");
        // 100 times: advice, a step, 10 episodes; then 1,000 episodes at once.
        for _ in 0..100 {
            text.push_str(
                "[[do]]\nadvise = \"get\"\n[[do]]\nstep = 1\nexpect = { advised = true }\n",
            );
            text.push_str("[[do]]\nepisodes = 10\n");
        }
        text.push_str("[[do]]\nepisodes = 1000\nexpect = { episodes = 2000 }\n");
        let dir = tempfile::tempdir().unwrap();
        let script = Script::parse(&dir.path().join("long.toml"), &text).unwrap();
        let journal = dir.path().join("long.jsonl");
        let t = script.run(&journal, &mut KeysOnly).unwrap();
        assert!(t.passed(), "{:?}", t.failures);
        assert_eq!(t.episodes, 2000);
        let journal_bytes = std::fs::metadata(&journal).unwrap().len();
        let transcript_bytes = serde_json::to_string_pretty(&t).unwrap().len();
        assert!(journal_bytes <= 1_000_000, "journal {journal_bytes} bytes");
        assert!(
            transcript_bytes <= 1_000_000,
            "transcript {transcript_bytes} bytes"
        );
        let report = crate::engine::journal::replay(&journal).unwrap();
        assert!(report.reproduced(), "{report:?}");
        assert_eq!(report.digests, 2000, "one digest per episode");
    }
}
