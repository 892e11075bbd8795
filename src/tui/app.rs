//! The screen's state: what the learner and the channels last reported, and what keys mean.
//! It keeps only what it draws: the latest snapshot, the decimated curve, the last log lines.

use std::collections::VecDeque;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use crossterm::event::KeyEvent;

use super::curve::Curve;
use super::keys::{self, Binding, KeyAction};
use super::msg::{ChannelUpdate, HypothesisMatch, Snapshot, Update};
use crate::advice::{Advice, Label, Modality, Recognition};
use crate::engine::{Event, ParamChange, Record};
use crate::evidence::{Evidence, FusedEvidence, GestureEvidence, SpeechEvidence};
use crate::fusion::{Fuser, Method};
use crate::gesture::skeleton::Point;
use crate::gesture::{Frame, WindowOutput};

/// Speech and gesture advice this close in time are fused as one moment.
pub const FUSION_WINDOW: Duration = Duration::from_secs(2);

/// Delays between automatic steps, slowest first; `+` and `-` move along it.
pub const SPEEDS_MS: [u64; 8] = [1000, 500, 200, 100, 50, 20, 5, 0];

/// Episodes `F` runs without drawing each step.
pub const FAST_FORWARD: u32 = 50;

/// How much `[` `]` change θmin and `e` `E` change ε.
pub const PARAM_STEP: f64 = 0.05;

/// A modality's last advice: what it recognised, when, and the evidence for the journal.
#[derive(Clone, Debug)]
pub struct Heard<E> {
    pub recognition: Recognition,
    pub at: Instant,
    pub evidence: E,
}

/// What a channel panel shows.
#[derive(Clone, Debug, PartialEq)]
pub enum ChannelStatus {
    /// Not configured in this session.
    Off,
    Idle(String),
    /// Working (listening, decoding, playing a file).
    Busy(String),
    /// The channel's last result: a label and confidence, with a line of evidence.
    Result {
        label: Label,
        confidence: f64,
        detail: String,
    },
    /// The channel failed; the rest of the screen keeps working.
    Failed(String),
}

/// What the speech channel's view shows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SpeechView {
    /// While recording: the last level (dBFS) and the time so far.
    pub level: Option<(f64, Duration)>,
    /// While recording: the recogniser's best hypothesis so far.
    pub partial: Option<String>,
    /// The last utterance's hypotheses, best first, and the one DOCKS chose.
    pub matches: Vec<HypothesisMatch>,
    pub chosen: Option<usize>,
    /// The confidence rule's decision on the last utterance, in words.
    pub decision: Option<String>,
}

/// What the gesture channel's view shows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GestureView {
    pub file: Option<PathBuf>,
    pub frame: Option<Frame>,
    /// Where each joint was last tracked, to mark a lost joint where it was.
    pub last_seen: Vec<Option<Point>>,
    pub output: Option<WindowOutput>,
    pub playing: bool,
    /// Why the last file could not be played (shown in place of the figure).
    pub error: Option<String>,
}

/// The last fused advice: its inputs, where it came from, when.
#[derive(Clone, Debug)]
pub struct Fused {
    pub advice: Advice,
    pub speech: Option<Recognition>,
    pub gesture: Option<Recognition>,
    pub at: Instant,
}

impl Fused {
    pub fn from(&self) -> &'static str {
        match (&self.speech, &self.gesture) {
            (Some(_), Some(_)) => "speech + gesture",
            (Some(_), None) => "speech",
            _ => "gesture",
        }
    }
}

/// Which input view the screen shows when there is room for one only.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Focus {
    Speech,
    Gesture,
}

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
    pub last_speech: Option<Heard<SpeechEvidence>>,
    pub last_gesture: Option<Heard<GestureEvidence>>,
    pub fused: Option<Fused>,
    pub show_help: bool,
    pub show_policy: bool,
    /// Replay: the verdict at the end, and whether it reproduced.
    pub verdict: Option<(String, bool)>,
    /// Replay: events done, of how many, and whether it plays.
    pub replay_at: Option<(usize, usize, bool)>,
    /// The moment drawn (countdowns); the event loop sets it before each frame.
    pub now: Instant,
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
        App {
            mode: Mode::Train,
            snapshot: None,
            curve: Curve::new(),
            successes: 0,
            log: VecDeque::new(),
            speech: idle(hints.speech),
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
            last_speech: None,
            last_gesture: None,
            fused: None,
            show_help: false,
            show_policy: false,
            verdict: None,
            replay_at: None,
            now: Instant::now(),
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
                self.fused = None;
                self.log("replay: back to the start".into());
            }
            Update::Verdict { text, reproduced } => {
                self.log(text.clone());
                self.verdict = Some((text, reproduced));
            }
        }
        None
    }

    fn channel(&mut self, update: ChannelUpdate, now: Instant) -> Option<Event> {
        match update {
            ChannelUpdate::SpeechBusy(t) => {
                self.focus = Focus::Speech;
                self.speech_view.level = None;
                self.speech_view.partial = None;
                self.speech = ChannelStatus::Busy(t);
            }
            ChannelUpdate::SpeechPartial(p) => {
                self.focus = Focus::Speech;
                self.speech = ChannelStatus::Busy(format!("hearing \"{p}\"… t to stop"));
                self.speech_view.partial = Some(p);
            }
            ChannelUpdate::SpeechLevel { dbfs, elapsed } => {
                self.focus = Focus::Speech;
                self.speech_view.level = Some((dbfs, elapsed));
                self.speech = ChannelStatus::Busy(format!(
                    "recording {:.1} s… t to stop",
                    elapsed.as_secs_f64()
                ));
            }
            ChannelUpdate::SpeechFailed(e) => {
                self.log(format!("speech: {e}"));
                self.speech_view.level = None;
                self.speech_view.partial = None;
                self.speech = ChannelStatus::Failed(e);
            }
            ChannelUpdate::Speech {
                evidence: r,
                matches,
            } => {
                self.focus = Focus::Speech;
                let heard = r.nbest.first().map_or("", |h| h.text.as_str());
                self.speech = ChannelStatus::Result {
                    label: r.label,
                    confidence: r.confidence.value(),
                    detail: format!("heard \"{heard}\" ≈ \"{}\"", r.sentence),
                };
                self.log(format!(
                    "speech: \"{heard}\" matched \"{}\" (distance {}): {} {:.2}",
                    r.sentence,
                    r.distance,
                    r.label,
                    r.confidence.value()
                ));
                self.speech_view = SpeechView {
                    level: None,
                    partial: None,
                    chosen: matches.iter().position(|m| m.text == r.hypothesis),
                    matches,
                    decision: Some(r.decision()),
                };
                self.last_speech = Some(Heard {
                    recognition: r.recognition(),
                    at: now,
                    evidence: *r,
                });
                return self.fuse(now);
            }
            ChannelUpdate::GestureBusy(t) => {
                self.focus = Focus::Gesture;
                self.gesture_view.playing = true;
                self.gesture_view.error = None;
                self.gesture = ChannelStatus::Busy(t);
            }
            ChannelUpdate::GestureFrame(frame) => {
                self.focus = Focus::Gesture;
                self.gesture_view.error = None;
                let seen = &mut self.gesture_view.last_seen;
                seen.resize(frame.joints.len(), None);
                for (s, j) in seen.iter_mut().zip(frame.joints.iter()) {
                    if j.is_some() {
                        *s = *j;
                    }
                }
                self.gesture_view.frame = Some(frame);
            }
            ChannelUpdate::GestureFailed(e) => {
                self.log(format!("gesture: {e}"));
                self.focus = Focus::Gesture;
                self.gesture_view.playing = false;
                self.gesture_view.frame = None;
                self.gesture_view.error = Some(e.clone());
                self.gesture = ChannelStatus::Failed(e);
            }
            ChannelUpdate::GestureLive { file, output } => {
                self.gesture_view.output = Some(output);
                self.gesture_view.file = Some(file.clone());
                self.gesture = ChannelStatus::Result {
                    label: output.label,
                    confidence: output.confidence.value(),
                    detail: format!("live, t = {:.1} s", output.time),
                };
                if let Some(advice) = output.advice {
                    self.log(format!(
                        "gesture: {} {:.2} at {:.1} s",
                        advice.label,
                        advice.confidence.value(),
                        output.time
                    ));
                    self.last_gesture = Some(Heard {
                        recognition: output.recognition(),
                        at: now,
                        evidence: GestureEvidence::live(file, &output),
                    });
                    return self.fuse(now);
                }
            }
            ChannelUpdate::GestureDone(file) => self.gesture_ended(&file, "finished"),
            ChannelUpdate::GestureCancelled(file) => self.gesture_ended(&file, "stopped"),
        }
        None
    }

    fn gesture_ended(&mut self, file: &std::path::Path, how: &str) {
        self.gesture_view.playing = false;
        self.log(format!("gesture: {} {how}", file.display()));
        match &mut self.gesture {
            ChannelStatus::Result { detail, .. } => *detail = how.to_string(),
            other => *other = ChannelStatus::Idle(format!("{} {how}", file.display())),
        }
    }

    /// Fuses the modalities' latest advice of this moment into one (paper §IV-C). A replay
    /// shows the channels but takes its advice from the journal.
    fn fuse(&mut self, now: Instant) -> Option<Event> {
        fn recent<E: Clone>(h: &Option<Heard<E>>, now: Instant) -> Option<Heard<E>> {
            h.as_ref()
                .filter(|h| now.duration_since(h.at) <= FUSION_WINDOW)
                .cloned()
        }
        let (speech, gesture) = (
            recent(&self.last_speech, now),
            recent(&self.last_gesture, now),
        );
        let advice = self.fuser.fuse(
            speech.as_ref().map(|h| &h.recognition),
            gesture.as_ref().map(|h| &h.recognition),
        )?;
        debug_assert_eq!(advice.modality, Modality::Fused);
        self.fused = Some(Fused {
            advice,
            speech: speech.as_ref().map(|h| h.recognition),
            gesture: gesture.as_ref().map(|h| h.recognition),
            at: now,
        });
        if self.mode == Mode::Replay {
            return None;
        }
        Some(Event::Advise {
            advice,
            evidence: Some(Evidence::Fused(Box::new(FusedEvidence {
                method: self.fuser.method(),
                speech: speech.map(|h| h.evidence),
                gesture: gesture.map(|h| h.evidence),
            }))),
        })
    }

    /// How long the fusion window stays open for the other modality, if one is waited for.
    pub fn fusion_countdown(&self) -> Option<(Duration, &'static str)> {
        let f = self.fused.as_ref()?;
        let missing = match (&f.speech, &f.gesture) {
            (Some(_), None) => "gesture",
            (None, Some(_)) => "speech",
            _ => return None,
        };
        FUSION_WINDOW
            .checked_sub(self.now.saturating_duration_since(f.at))
            .filter(|d| !d.is_zero())
            .map(|d| (d, missing))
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
                    Method::Iop => Method::Model,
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
pub(crate) mod tests {
    use super::*;
    use crate::advice::{Confidence, Modality};
    use crossterm::event::{KeyCode, KeyModifiers};

    pub(crate) fn speech(label: Label, c: f64) -> ChannelUpdate {
        let lexicon = crate::speech::Lexicon::bundled().clone();
        let docks = crate::speech::Docks::new(&lexicon);
        let m = docks
            .match_texts(&lexicon, &[label.as_str().replace('_', " ").as_str()])
            .unwrap();
        let mut scores = [0.0; 8];
        scores[label.index()] = c;
        let r = SpeechEvidence {
            wav: None,
            backend: "test".into(),
            nbest: vec![],
            hypothesis: m.hypothesis.clone(),
            sentence: m.sentence.clone(),
            distance: m.distance,
            rule: Some(crate::speech::ConfidenceRule::Nbest),
            label,
            confidence: Confidence::new(c).unwrap(),
            accepted: true,
            scores,
            verified: None,
            one_best: None,
            paper_label: label,
            paper_confidence: Confidence::new(c).unwrap(),
        };
        ChannelUpdate::Speech {
            evidence: Box::new(r),
            matches: vec![],
        }
    }

    pub(crate) fn gesture(label: Label, c: f64) -> ChannelUpdate {
        let mut counts = [0u8; 8];
        counts[label.index()] = (c * 5.0).round() as u8;
        ChannelUpdate::GestureLive {
            file: "g.csv".into(),
            output: WindowOutput {
                time: 1.0,
                label,
                confidence: Confidence::new(c).unwrap(),
                counts,
                full: true,
                advice: Some(Advice::new(
                    label,
                    Confidence::new(c).unwrap(),
                    Modality::Gesture,
                )),
            },
        }
    }

    fn app() -> App {
        App::new(None, Fuser::new(Method::Model), ChannelHints::default())
    }

    fn advised(e: Option<Event>) -> Advice {
        match e {
            Some(Event::Advise { advice, .. }) => advice,
            other => panic!("expected advice, got {other:?}"),
        }
    }

    fn key(c: KeyCode) -> KeyEvent {
        KeyEvent::new(c, KeyModifiers::NONE)
    }

    #[test]
    fn speech_and_gesture_of_one_moment_are_fused_and_later_ones_are_not() {
        let mut app = app();
        let t0 = Instant::now();
        let a = advised(app.update_at(Update::Channel(speech(Label::Clean, 0.8)), t0));
        assert_eq!(a.modality, Modality::Fused);
        assert!((a.confidence.value() - (1.8f64).ln() / 3f64.ln()).abs() < 1e-9);
        app.now = t0 + Duration::from_millis(500);
        let (left, waiting) = app.fusion_countdown().expect("waits for the gesture");
        assert_eq!((left, waiting), (Duration::from_millis(1500), "gesture"));
        // Agreeing gesture within the window: both count (eq. 4, φ = γA + γV).
        let b = advised(app.update_at(
            Update::Channel(gesture(Label::Clean, 0.6)),
            t0 + Duration::from_millis(500),
        ));
        assert!((b.confidence.value() - (2.4f64).ln() / 3f64.ln()).abs() < 1e-9);
        assert_eq!(app.fused.as_ref().unwrap().from(), "speech + gesture");
        assert_eq!(app.fusion_countdown(), None, "both inputs are in");
        // A gesture long after the utterance is fused alone.
        let c = advised(app.update_at(
            Update::Channel(gesture(Label::Get, 0.6)),
            t0 + Duration::from_secs(5),
        ));
        assert_eq!(c.label, Label::Get);
        assert!((c.confidence.value() - (1.6f64).ln() / 3f64.ln()).abs() < 1e-9);
    }

    #[test]
    fn the_partial_hypothesis_shows_while_the_trainer_speaks() {
        let mut app = app();
        let partial = ChannelUpdate::SpeechPartial("pick it".into());
        assert!(app.update(Update::Channel(partial)).is_none());
        assert_eq!(
            app.speech,
            ChannelStatus::Busy("hearing \"pick it\"… t to stop".into())
        );
        assert!(
            app.last_speech.is_none(),
            "a partial hypothesis is no advice"
        );
    }

    #[test]
    fn a_failing_channel_shows_in_its_panel_only() {
        let mut app = app();
        assert!(app
            .update(Update::Channel(ChannelUpdate::SpeechFailed(
                "microphone: no input device".into()
            )))
            .is_none());
        assert_eq!(
            app.speech,
            ChannelStatus::Failed("microphone: no input device".into())
        );
        assert_eq!(app.gesture, ChannelStatus::Off);
        assert!(app.error.is_none());
    }

    #[test]
    fn keys_steer_theta_epsilon_method_and_fast_forward_by_engine_events() {
        let mut app = app();
        let set = |r: Option<Request>| match r {
            Some(Request::Engine(events)) => events,
            other => panic!("expected engine events, got {other:?}"),
        };
        assert_eq!(
            set(app.key(key(KeyCode::Char(']')))),
            vec![Event::Set {
                change: ParamChange::ThetaMin(0.3)
            }]
        );
        assert_eq!(
            set(app.key(key(KeyCode::Char('e')))),
            vec![Event::Set {
                change: ParamChange::Epsilon(0.05)
            }]
        );
        assert_eq!(
            set(app.key(key(KeyCode::Char('m')))),
            vec![Event::Set {
                change: ParamChange::FusionMethod(Method::Neuron)
            }]
        );
        // The method changes when the engine has recorded it, so a replay changes it too.
        assert_eq!(app.fuser.method(), Method::Model);
        app.update(Update::Records(vec![Record::ParamSet {
            change: ParamChange::FusionMethod(Method::Neuron),
        }]));
        assert_eq!(app.fuser.method(), Method::Neuron);
        // Paused: F resumes, runs 50 episodes and pauses again.
        assert_eq!(
            set(app.key(key(KeyCode::Char('F')))),
            vec![
                Event::Resume,
                Event::RunEpisodes { count: 50 },
                Event::Pause
            ]
        );
    }

    #[test]
    fn help_opens_and_closes_and_esc_stops_a_gesture_before_quitting() {
        let mut app = app();
        assert_eq!(app.key(key(KeyCode::Char('?'))), None);
        assert!(app.show_help);
        assert_eq!(app.key(key(KeyCode::Esc)), None);
        assert!(!app.show_help);
        app.update(Update::Channel(ChannelUpdate::GestureBusy(
            "playing".into(),
        )));
        assert_eq!(app.key(key(KeyCode::Char('f'))), Some(Request::StopGesture));
        assert_eq!(app.key(key(KeyCode::Esc)), Some(Request::StopGesture));
        app.update(Update::Channel(ChannelUpdate::GestureCancelled(
            "g.csv".into(),
        )));
        assert_eq!(app.key(key(KeyCode::Esc)), Some(Request::Quit));
    }

    #[test]
    fn a_fast_forward_keeps_only_the_lines_it_can_show() {
        let mut engine = crate::engine::Engine::new(1, Default::default()).unwrap();
        let records = engine.apply(Event::RunEpisodes { count: 50 });
        let mut app = app();
        app.update(Update::Records(records));
        assert_eq!(app.curve.episodes(), 50);
        assert_eq!(app.log.len(), LOG_LINES);
        assert!(app.log.back().unwrap().contains("episode 50 ended"));
    }
}
