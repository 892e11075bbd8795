//! Expectations of a scripted `[[do]]` entry, checked against the records it produced.

use serde::{Deserialize, Serialize};

use crate::advice::Label;
use crate::engine::{Engine, Record};
use crate::world::{Action, Outcome};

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

/// One expectation checked.
#[derive(Debug, Clone, Serialize)]
pub struct Check {
    pub what: String,
    pub expected: String,
    pub actual: String,
    pub ok: bool,
}

impl Expect {
    /// Checks every expectation given against the command's records and the engine after it.
    pub fn check(&self, records: &[Record], engine: &Engine) -> Vec<Check> {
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
        let outcome = |o: Outcome| format!("{o:?}").to_lowercase();
        let mut c = Checks::default();
        c.same("state", &self.state, Some(engine.state().to_string()));
        c.same("action", &self.action, last_step.map(|s| s.0));
        c.same("advised", &self.advised, last_step.map(|s| s.1));
        c.same("refused", &self.refused, last_step.map(|s| s.2));
        c.near("reward", self.reward, last_step.map(|s| s.3), 1e-9, None);
        c.same("next_action", &self.next_action, Some(engine.next_action()));
        c.same(
            "outcome",
            &self.outcome.map(outcome),
            last_end.map(|e| outcome(e.1)),
        );
        c.near(
            "episode_reward",
            self.episode_reward,
            last_end.map(|e| e.0),
            1e-9,
            None,
        );
        c.same("episodes", &self.episodes, Some(engine.episodes()));
        c.same("passed", &self.passed, advice.map(|a| a.1));
        c.same("label", &self.label, advice.map(|a| a.0.label));
        c.near(
            "confidence",
            self.confidence,
            advice.map(|a| a.0.confidence.value()),
            0.005,
            Some(3),
        );
        c.same("q_hash", &self.q_hash, Some(engine.learner().q.hash()));
        c.0
    }
}

/// The checks of one command, in the order the fields are declared.
#[derive(Default)]
struct Checks(Vec<Check>);

impl Checks {
    /// An expectation met when the command produced exactly the expected value.
    fn same<T: PartialEq + std::fmt::Display>(
        &mut self,
        what: &str,
        expected: &Option<T>,
        actual: Option<T>,
    ) {
        if let Some(e) = expected {
            let ok = actual.as_ref() == Some(e);
            self.push(what, e.to_string(), actual.map(|a| a.to_string()), ok);
        }
    }

    /// A number within `tol` of the expected one, shown with `digits` decimals if given.
    fn near(
        &mut self,
        what: &str,
        expected: Option<f64>,
        actual: Option<f64>,
        tol: f64,
        digits: Option<usize>,
    ) {
        if let Some(e) = expected {
            let show = |v: f64| match digits {
                Some(d) => format!("{v:.d$}"),
                None => v.to_string(),
            };
            let ok = actual.is_some_and(|a| (a - e).abs() <= tol);
            self.push(what, show(e), actual.map(show), ok);
        }
    }

    fn push(&mut self, what: &str, expected: String, actual: Option<String>, ok: bool) {
        self.0.push(Check {
            what: what.to_string(),
            expected,
            actual: actual
                .unwrap_or_else(|| "nothing (the command produced no such record)".into()),
            ok,
        });
    }
}
