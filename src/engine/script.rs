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

use super::{Event, ParamChange, Params, Record, Session};
use crate::advice::{Advice, Confidence, Label, Modality};
use crate::error::InputError;
use crate::world::{Action, Outcome};

/// A script file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScriptFile {
    #[serde(default)]
    seed: u64,
    #[serde(default)]
    params: Params,
    #[serde(default, rename = "do")]
    commands: Vec<toml::Spanned<Command>>,
}

/// One `[[do]]` entry: at most one action, then expectations on what it did.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Command {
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

/// Where advice in a script comes from.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(untagged)]
pub enum AdviseSpec {
    /// A keystroke label, confidence 1.
    Key(Label),
    /// A label with a given confidence and modality.
    Given {
        label: Label,
        confidence: Confidence,
        #[serde(default = "default_modality")]
        modality: Modality,
    },
    /// A recording and a gesture at the same moment, fused (`method`: model, neuron or iop).
    Multimodal {
        wav: PathBuf,
        gesture: PathBuf,
        #[serde(default)]
        asr: Option<String>,
        #[serde(default)]
        method: Option<String>,
    },
    /// A recording through the speech channel; `asr` names the recogniser backend.
    Speech {
        wav: PathBuf,
        #[serde(default)]
        asr: Option<String>,
    },
    /// A skeleton recording through the gesture channel.
    Gesture { gesture: PathBuf },
}

fn default_modality() -> Modality {
    Modality::Keystroke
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

/// What a command should have done. Step fields refer to the command's last step, episode
/// fields to its last finished episode, advice fields to its advice.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Expect {
    /// The state after the command, as printed: `hand=sponge@home cup=left left=dirty right=dirty`.
    pub state: Option<String>,
    pub action: Option<Action>,
    pub advised: Option<bool>,
    pub refused: Option<bool>,
    pub reward: Option<f64>,
    pub next_action: Option<Action>,
    pub outcome: Option<Outcome>,
    pub episode_reward: Option<f64>,
    /// Episodes completed so far in the session.
    pub episodes: Option<u32>,
    /// Whether the advice passed θmin.
    pub passed: Option<bool>,
    /// The label the advice carried (after recognition).
    pub label: Option<Label>,
    /// The advice's confidence (±0.005).
    pub confidence: Option<f64>,
    /// The Q-table hash after the command.
    pub q_hash: Option<String>,
}

/// Turns recordings named in a script into advice. The speech and gesture channels implement
/// it; `evidence` is what the journal keeps as the advice's input.
pub trait Channels {
    fn speech(
        &mut self,
        wav: &Path,
        asr: Option<&str>,
    ) -> anyhow::Result<(Advice, serde_json::Value)>;
    fn gesture(&mut self, file: &Path) -> anyhow::Result<(Advice, serde_json::Value)>;
    /// An utterance and a gesture of the same moment, fused into one advice.
    fn fused(
        &mut self,
        wav: &Path,
        asr: Option<&str>,
        gesture: &Path,
        method: Option<&str>,
    ) -> anyhow::Result<(Advice, serde_json::Value)>;
}

/// Channels for scripts that use keystrokes only.
pub struct KeysOnly;

impl Channels for KeysOnly {
    fn speech(
        &mut self,
        wav: &Path,
        _: Option<&str>,
    ) -> anyhow::Result<(Advice, serde_json::Value)> {
        anyhow::bail!(
            "{}: speech input is not available in this build",
            wav.display()
        )
    }
    fn gesture(&mut self, file: &Path) -> anyhow::Result<(Advice, serde_json::Value)> {
        anyhow::bail!(
            "{}: gesture input is not available in this build",
            file.display()
        )
    }
    fn fused(
        &mut self,
        wav: &Path,
        _: Option<&str>,
        _: &Path,
        _: Option<&str>,
    ) -> anyhow::Result<(Advice, serde_json::Value)> {
        anyhow::bail!(
            "{}: multimodal input is not available in this build",
            wav.display()
        )
    }
}

/// One expectation checked.
#[derive(Debug, Clone, Serialize)]
pub struct Check {
    pub what: String,
    pub expected: String,
    pub actual: String,
    pub ok: bool,
}

/// One command of the script as it ran.
#[derive(Debug, Clone, Serialize)]
pub struct Entry {
    pub index: usize,
    pub line: usize,
    pub command: Command,
    pub records: Vec<Record>,
    pub checks: Vec<Check>,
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
    commands: Vec<(usize, Command)>,
}

impl Script {
    pub fn load(path: &Path) -> Result<Script, InputError> {
        let text = std::fs::read_to_string(path).map_err(|e| InputError::io(path, &e))?;
        Script::parse(path, &text)
    }

    pub fn parse(path: &Path, text: &str) -> Result<Script, InputError> {
        let line_of = |offset: usize| text[..offset.min(text.len())].matches('\n').count() + 1;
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
            commands.push((line, c));
        }
        Ok(Script {
            path: path.to_path_buf(),
            seed: file.seed,
            params: file.params,
            commands,
        })
    }

    /// Runs the script, journalling to `journal`. Expectation failures are collected in the
    /// transcript; an input that cannot be used (a missing recording) is an error.
    pub fn run(&self, journal: &Path, channels: &mut dyn Channels) -> anyhow::Result<Transcript> {
        let mut session = Session::new(self.seed, self.params, Some(journal))?;
        let base = self.path.parent().unwrap_or(Path::new("."));
        let mut entries = Vec::new();
        let mut failures = Vec::new();
        for (index, (line, command)) in self.commands.iter().enumerate() {
            let mut records = Vec::new();
            for event in self.events(command, base, channels, *line)? {
                records.extend(session.handle(event)?);
            }
            let checks = command
                .expect
                .as_ref()
                .map(|e| check(e, &records, &session))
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
            entries.push(Entry {
                index: index + 1,
                line: *line,
                command: command.clone(),
                records,
                checks,
            });
        }
        let engine = session.finish()?;
        Ok(Transcript {
            script: self.path.clone(),
            journal: journal.to_path_buf(),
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
        c: &Command,
        base: &Path,
        channels: &mut dyn Channels,
        line: usize,
    ) -> anyhow::Result<Vec<Event>> {
        let at = |e: anyhow::Error| e.context(format!("{}:{}", self.path.display(), line));
        Ok(if let Some(spec) = &c.advise {
            let (advice, input) = match spec {
                AdviseSpec::Key(label) => (Advice::keystroke(*label), None),
                AdviseSpec::Given {
                    label,
                    confidence,
                    modality,
                } => (Advice::new(*label, *confidence, *modality), None),
                AdviseSpec::Speech { wav, asr } => {
                    let (a, ev) = channels
                        .speech(&base.join(wav), asr.as_deref())
                        .map_err(at)?;
                    (a, Some(ev))
                }
                AdviseSpec::Multimodal {
                    wav,
                    gesture,
                    asr,
                    method,
                } => {
                    let (a, ev) = channels
                        .fused(
                            &base.join(wav),
                            asr.as_deref(),
                            &base.join(gesture),
                            method.as_deref(),
                        )
                        .map_err(at)?;
                    (a, Some(ev))
                }
                AdviseSpec::Gesture { gesture } => {
                    let (a, ev) = channels.gesture(&base.join(gesture)).map_err(at)?;
                    (a, Some(ev))
                }
            };
            vec![Event::Advise { advice, input }]
        } else if let Some(n) = c.step {
            vec![Event::Step; n as usize]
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

fn check(e: &Expect, records: &[Record], session: &Session) -> Vec<Check> {
    let engine = session.engine();
    let last_step = records.iter().rev().find_map(|r| match r {
        Record::Step {
            action,
            advised,
            refused,
            reward,
            ..
        } => Some((*action, *advised, *refused, *reward)),
        _ => None,
    });
    let last_end = records.iter().rev().find_map(|r| match r {
        Record::EpisodeEnd {
            reward, outcome, ..
        } => Some((*reward, *outcome)),
        _ => None,
    });
    let advice = records.iter().rev().find_map(|r| match r {
        Record::Advice { advice, passed, .. } => Some((*advice, *passed)),
        _ => None,
    });
    let mut out = Vec::new();
    let mut push = |what: &str, expected: String, actual: Option<String>, ok: bool| {
        out.push(Check {
            what: what.to_string(),
            expected,
            actual: actual
                .unwrap_or_else(|| "nothing (the command produced no such record)".into()),
            ok,
        });
    };
    let close = |a: f64, b: f64, tol: f64| (a - b).abs() <= tol;
    if let Some(s) = &e.state {
        let actual = engine.state().to_string();
        push("state", s.clone(), Some(actual.clone()), actual == *s);
    }
    if let Some(a) = e.action {
        let got = last_step.map(|s| s.0);
        push(
            "action",
            a.to_string(),
            got.map(|g| g.to_string()),
            got == Some(a),
        );
    }
    if let Some(a) = e.advised {
        let got = last_step.map(|s| s.1);
        push(
            "advised",
            a.to_string(),
            got.map(|g| g.to_string()),
            got == Some(a),
        );
    }
    if let Some(a) = e.refused {
        let got = last_step.map(|s| s.2);
        push(
            "refused",
            a.to_string(),
            got.map(|g| g.to_string()),
            got == Some(a),
        );
    }
    if let Some(r) = e.reward {
        let got = last_step.map(|s| s.3);
        push(
            "reward",
            r.to_string(),
            got.map(|g| g.to_string()),
            got.is_some_and(|g| close(g, r, 1e-9)),
        );
    }
    if let Some(a) = e.next_action {
        let got = engine.next_action();
        push(
            "next_action",
            a.to_string(),
            Some(got.to_string()),
            got == a,
        );
    }
    if let Some(o) = e.outcome {
        let got = last_end.map(|x| x.1);
        push(
            "outcome",
            format!("{o:?}").to_lowercase(),
            got.map(|g| format!("{g:?}").to_lowercase()),
            got == Some(o),
        );
    }
    if let Some(r) = e.episode_reward {
        let got = last_end.map(|x| x.0);
        push(
            "episode_reward",
            r.to_string(),
            got.map(|g| g.to_string()),
            got.is_some_and(|g| close(g, r, 1e-9)),
        );
    }
    if let Some(n) = e.episodes {
        let got = engine.episodes();
        push("episodes", n.to_string(), Some(got.to_string()), got == n);
    }
    if let Some(p) = e.passed {
        let got = advice.map(|a| a.1);
        push(
            "passed",
            p.to_string(),
            got.map(|g| g.to_string()),
            got == Some(p),
        );
    }
    if let Some(l) = e.label {
        let got = advice.map(|a| a.0.label);
        push(
            "label",
            l.to_string(),
            got.map(|g| g.to_string()),
            got == Some(l),
        );
    }
    if let Some(c) = e.confidence {
        let got = advice.map(|a| a.0.confidence.value());
        push(
            "confidence",
            format!("{c:.3}"),
            got.map(|g| format!("{g:.3}")),
            got.is_some_and(|g| close(g, c, 0.005)),
        );
    }
    if let Some(h) = &e.q_hash {
        let got = engine.learner().q.hash();
        push("q_hash", h.clone(), Some(got.clone()), got == *h);
    }
    out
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
        ];
        for (text, want) in cases {
            let err = Script::parse(p, text).err().expect(text).to_string();
            assert!(err.contains(want), "{text:?} gave {err}");
        }
    }
}
