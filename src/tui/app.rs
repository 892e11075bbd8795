//! The screen's state: what the learner and the channels last reported, and what keys mean.
//! It keeps only what it draws: the latest snapshot, the decimated curve, the last log lines,
//! the channel panels (`panels.rs`) and the fusion window's last moment; which recognitions
//! are of one moment is the [`Window`]'s to decide, not the screen's.

use std::collections::VecDeque;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use crossterm::event::KeyEvent;

use super::curve::Curve;
use super::keys::{self, Binding, KeyAction};
use super::msg::{Snapshot, Update};
use crate::advice::{Advice, Label, Modality};
use crate::engine::{Event, ParamChange, Record};
use crate::evidence::{Evidence, FusedEvidence, GestureEvidence, SpeechEvidence};
use crate::fusion::{Fuser, Method, Moment, Window};

mod panels;

pub use panels::{ChannelStatus, Focus, GestureView, SpeechView};

/// Delays between automatic steps, slowest first; `+` and `-` move along it.
pub const SPEEDS_MS: [u64; 8] = [1000, 500, 200, 100, 50, 20, 5, 0];

/// Episodes `F` runs without drawing each step.
pub const FAST_FORWARD: u32 = 50;

/// How much `[` `]` change θmin and `e` `E` change ε.
pub const PARAM_STEP: f64 = 0.05;

/// What the screen asks for after a key.
#[derive(Debug, PartialEq)]
pub enum Request {
    /// Events for the learner, in order.
    Engine(Vec<Event>),
    Delay(Duration),
    Talk,
    SayRecording,
    PlayGesture,
    StopGesture,
    /// Replay: seek by this many episodes.
    Seek(i32),
    /// Replay: one event.
    StepReplay,
    /// Replay: play or pause.
    PlayPause,
    Quit,
}

/// Whether the screen trains or replays a journal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Train,
    Replay,
}

/// What the channel panels say before any input arrives.
#[derive(Clone, Debug, Default)]
pub struct ChannelHints {
    pub speech: String,
    pub gesture: String,
}

/// Everything the screen draws.
#[derive(Debug)]
pub struct App {
    pub mode: Mode,
    pub snapshot: Option<Box<Snapshot>>,
    pub curve: Curve,
    pub successes: u32,
    pub log: VecDeque<String>,
    pub speech: ChannelStatus,
    /// What the speech panel shows when nothing happens (its keys).
    pub speech_idle: ChannelStatus,
    pub gesture: ChannelStatus,
    pub speech_view: SpeechView,
    pub gesture_view: GestureView,
    pub focus: Focus,
    /// The last advice the learner received, and whether it passed θmin.
    pub last_advice: Option<(Advice, bool)>,
    pub speed: usize,
    pub journal: Option<String>,
    /// Why the learner stopped, if it did.
    pub error: Option<String>,
    pub closed: bool,
    pub fuser: Fuser,
    /// The channels' last recognitions, with the evidence the journal keeps, and the last
    /// moment fused from them.
    pub window: Window<SpeechEvidence, GestureEvidence>,
    pub show_help: bool,
    pub show_policy: bool,
    /// Replay: the verdict at the end, and whether it reproduced.
    pub verdict: Option<(String, bool)>,
    /// Replay: events done, of how many, and whether it plays.
    pub replay_at: Option<(usize, usize, bool)>,
    /// The moment drawn (countdowns); the event loop sets it before each frame.
    pub now: Instant,
    /// Where the fusion window's clock starts.
    pub started: Instant,
    /// Where `s` saves and `o` loads the Q-table.
    pub qtable: PathBuf,
}

const LOG_LINES: usize = 200;

impl App {
    pub fn new(journal: Option<String>, fuser: Fuser, hints: ChannelHints) -> App {
        let idle = |h: String| {
            if h.is_empty() {
                ChannelStatus::Off
            } else {
                ChannelStatus::Idle(h)
            }
        };
        let started = Instant::now();
        App {
            mode: Mode::Train,
            snapshot: None,
            curve: Curve::new(),
            successes: 0,
            log: VecDeque::new(),
            speech: idle(hints.speech.clone()),
            speech_idle: idle(hints.speech),
            gesture: idle(hints.gesture),
            speech_view: SpeechView::default(),
            gesture_view: GestureView::default(),
            focus: Focus::Speech,
            last_advice: None,
            speed: 2,
            journal,
            error: None,
            closed: false,
            fuser,
            window: Window::new(),
            show_help: false,
            show_policy: false,
            verdict: None,
            replay_at: None,
            now: started,
            started,
            qtable: PathBuf::from("qtable.json"),
        }
    }

    /// The key table of this mode.
    pub fn keys(&self) -> &'static [Binding] {
        match self.mode {
            Mode::Train => keys::TRAIN,
            Mode::Replay => keys::REPLAY,
        }
    }

    pub fn log(&mut self, line: String) {
        if self.log.len() == LOG_LINES {
            self.log.pop_front();
        }
        self.log.push_back(line);
    }

    /// Takes in what the learner or a channel reported; returns advice to send the learner.
    pub fn update(&mut self, update: Update) -> Option<Event> {
        self.update_at(update, Instant::now())
    }

    pub fn update_at(&mut self, update: Update, now: Instant) -> Option<Event> {
        match update {
            Update::Channel(c) => return self.channel(c, now),
            Update::Snapshot(s) => self.snapshot = Some(s),
            Update::Records(records) => {
                // A fast-forward brings thousands of steps: only the last lines can show.
                let skip = records
                    .iter()
                    .filter(|r| matches!(r, Record::Step { .. }))
                    .count()
                    .saturating_sub(LOG_LINES);
                let mut steps = 0;
                for r in records {
                    let is_step = matches!(r, Record::Step { .. });
                    steps += usize::from(is_step);
                    if is_step && steps <= skip {
                        continue;
                    }
                    self.record(r);
                }
            }
            Update::Failed(e) => {
                self.log(format!("learner stopped: {e}"));
                self.error = Some(e);
            }
            Update::Closed { q_hash } => {
                self.log(format!("session closed, Q-table {q_hash}"));
                self.closed = true;
            }
            Update::ReplayAt {
                done,
                events,
                playing,
            } => self.replay_at = Some((done, events, playing)),
            Update::Restart => {
                self.curve = Curve::new();
                self.successes = 0;
                self.last_advice = None;
                self.window.forget_moment();
                self.log("replay: back to the start".into());
            }
            Update::Verdict { text, reproduced } => {
                self.log(text.clone());
                self.verdict = Some((text, reproduced));
            }
        }
        None
    }

    /// The fusion window's time of `t`.
    fn clock(&self, t: Instant) -> Duration {
        t.saturating_duration_since(self.started)
    }

    /// The advice of a moment the window fused (paper §IV-C), for the learner. A replay shows
    /// the channels but takes its advice from the journal.
    fn advise(&self, moment: Option<Moment<SpeechEvidence, GestureEvidence>>) -> Option<Event> {
        let m = moment?;
        if self.mode == Mode::Replay {
            return None;
        }
        Some(Event::Advise {
            advice: m.advice,
            evidence: Some(Evidence::Fused(Box::new(FusedEvidence {
                method: self.fuser.method(),
                speech: m.speech.map(|h| h.evidence),
                gesture: m.gesture.map(|h| h.evidence),
            }))),
        })
    }

    /// How long the fusion window stays open for the other modality, if one is waited for.
    pub fn fusion_countdown(&self) -> Option<(Duration, Modality)> {
        self.window.waiting(self.clock(self.now))
    }

    fn record(&mut self, r: Record) {
        match r {
            Record::Advice { advice, passed, .. } => {
                self.last_advice = Some((advice, passed));
                self.log(format!(
                    "advice {} ({} {:.2}) {}",
                    advice.label,
                    advice.modality,
                    advice.confidence.value(),
                    if passed {
                        "passed θmin"
                    } else {
                        "below θmin: ignored"
                    }
                ));
            }
            Record::Step {
                episode,
                step,
                action,
                advised,
                refused,
                reward,
                ..
            } => {
                let how = match (advised, refused) {
                    (true, true) => " (advised, refused)",
                    (true, false) => " (advised)",
                    (false, true) => " (refused)",
                    (false, false) => "",
                };
                self.log(format!(
                    "ep {} step {step}: {action}{how} {reward:+.2}",
                    episode + 1
                ));
            }
            Record::EpisodeEnd {
                episode,
                reward,
                steps,
                outcome,
            } => {
                self.curve.push(reward);
                if outcome == crate::world::Outcome::Success {
                    self.successes += 1;
                }
                self.log(format!(
                    "episode {} ended: {:?} after {steps} steps, reward {reward:.2}",
                    episode + 1,
                    outcome
                ));
            }
            Record::Paused => self.log("paused".into()),
            Record::Resumed => self.log("running".into()),
            Record::ParamSet { change } => {
                if let ParamChange::FusionMethod(m) = change {
                    if self.fuser.method() != m {
                        self.fuser = Fuser::new(m);
                    }
                }
                self.log(describe_change(change));
            }
            Record::Saved { path, q_hash } => {
                self.log(format!("saved Q-table {q_hash} to {}", path.display()))
            }
            Record::Loaded { path, q_hash } => {
                self.log(format!("loaded Q-table {q_hash} from {}", path.display()))
            }
            Record::Rejected { reason } => self.log(format!("not done: {reason}")),
        }
    }

    pub fn paused(&self) -> bool {
        self.snapshot.as_ref().is_none_or(|s| s.paused)
    }

    pub fn delay(&self) -> Duration {
        Duration::from_millis(SPEEDS_MS[self.speed])
    }

    fn params(&self) -> crate::engine::Params {
        self.snapshot
            .as_ref()
            .map_or_else(Default::default, |s| s.params)
    }

    fn set(change: ParamChange) -> Option<Request> {
        Some(Request::Engine(vec![Event::Set { change }]))
    }

    /// A new speed: the learner's delay, and a journalled record of it.
    fn speed_to(&mut self, speed: usize) -> Option<Request> {
        self.speed = speed;
        if self.mode == Mode::Replay {
            return Some(Request::Delay(self.delay()));
        }
        Some(Request::Engine(vec![Event::Set {
            change: ParamChange::StepDelayMs(SPEEDS_MS[speed]),
        }]))
    }

    /// What a key asks for, by the mode's key table.
    pub fn key(&mut self, key: KeyEvent) -> Option<Request> {
        let action = keys::action(self.keys(), &key)?;
        if self.show_help {
            // The overlay takes ? and Esc; any other key closes it and acts.
            self.show_help = false;
            if matches!(action, KeyAction::Help | KeyAction::Back) {
                return None;
            }
        }
        let replay = self.mode == Mode::Replay;
        let p = self.params();
        match action {
            KeyAction::Quit => Some(Request::Quit),
            KeyAction::Back if self.gesture_view.playing && !replay => Some(Request::StopGesture),
            KeyAction::Back => Some(Request::Quit),
            KeyAction::Help => {
                self.show_help = true;
                None
            }
            KeyAction::TogglePolicy => {
                self.show_policy = !self.show_policy;
                None
            }
            KeyAction::Step if replay => Some(Request::StepReplay),
            KeyAction::RunPause if replay => Some(Request::PlayPause),
            KeyAction::SeekBack => Some(Request::Seek(-1)),
            KeyAction::SeekForward => Some(Request::Seek(1)),
            KeyAction::SeekStart => Some(Request::Seek(i32::MIN)),
            KeyAction::SeekEnd => Some(Request::Seek(i32::MAX)),
            KeyAction::Faster => self.speed_to((self.speed + 1).min(SPEEDS_MS.len() - 1)),
            KeyAction::Slower => self.speed_to(self.speed.saturating_sub(1)),
            _ if replay => None,
            KeyAction::Step => Some(Request::Engine(vec![Event::Step])),
            KeyAction::RunPause => Some(Request::Engine(vec![if self.paused() {
                Event::Resume
            } else {
                Event::Pause
            }])),
            KeyAction::FastForward => {
                let run = Event::RunEpisodes {
                    count: FAST_FORWARD,
                };
                Some(Request::Engine(if self.paused() {
                    vec![Event::Resume, run, Event::Pause]
                } else {
                    vec![run]
                }))
            }
            KeyAction::ThetaDown => Self::set(ParamChange::ThetaMin(round(
                (p.learn.theta_min - PARAM_STEP).max(0.0),
            ))),
            KeyAction::ThetaUp => Self::set(ParamChange::ThetaMin(round(
                (p.learn.theta_min + PARAM_STEP).min(1.0),
            ))),
            KeyAction::EpsilonDown => Self::set(ParamChange::Epsilon(round(
                (p.learn.epsilon - PARAM_STEP).max(0.0),
            ))),
            KeyAction::EpsilonUp => Self::set(ParamChange::Epsilon(round(
                (p.learn.epsilon + PARAM_STEP).min(1.0),
            ))),
            KeyAction::Method => {
                let next = match self.fuser.method() {
                    Method::Model => Method::Neuron,
                    Method::Neuron => Method::Iop,
                    Method::Iop => Method::Reliability,
                    Method::Reliability => Method::Model,
                };
                Self::set(ParamChange::FusionMethod(next))
            }
            KeyAction::Save => Some(Request::Engine(vec![Event::Save {
                path: self.qtable.clone(),
            }])),
            KeyAction::Load => Some(Request::Engine(vec![Event::Load {
                path: self.qtable.clone(),
            }])),
            KeyAction::Talk => Some(Request::Talk),
            KeyAction::SayRecording => Some(Request::SayRecording),
            KeyAction::PlayGesture if self.gesture_view.playing => Some(Request::StopGesture),
            KeyAction::PlayGesture => Some(Request::PlayGesture),
            KeyAction::Advise(label) => Some(Request::Engine(vec![Event::Advise {
                advice: Advice::keystroke(label),
                evidence: Some(Evidence::Keystroke {
                    key: label_key(label),
                }),
            }])),
        }
    }
}

/// Parameters moved by keys stay on the 0.05 grid despite floating-point sums.
fn round(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}

/// The key that advises `label`, as the journal keeps it.
fn label_key(label: Label) -> String {
    keys::TRAIN
        .iter()
        .find(|b| b.action == KeyAction::Advise(label))
        .map_or_else(|| label.to_string(), |b| b.shown.to_string())
}

fn describe_change(change: ParamChange) -> String {
    match change {
        ParamChange::Alpha(v) => format!("set α = {v}"),
        ParamChange::Gamma(v) => format!("set γ = {v}"),
        ParamChange::Epsilon(v) => format!("set ε = {v:.2}"),
        ParamChange::ThetaMin(v) => format!("set θmin = {v:.2}"),
        ParamChange::MaxSteps(v) => format!("set max steps = {v}"),
        ParamChange::Strict(v) => format!("set strict = {v}"),
        ParamChange::FusionMethod(m) => format!("set fusion method = {m}"),
        ParamChange::StepDelayMs(0) => "set speed = fastest".to_string(),
        ParamChange::StepDelayMs(ms) => format!("set speed = {ms} ms/step"),
    }
}

#[cfg(test)]
pub(crate) mod tests;
