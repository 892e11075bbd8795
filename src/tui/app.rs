//! The screen's state: what the learner and the channels last reported, and what keys mean.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

use super::channels::ChannelUpdate;
use super::worker::{Snapshot, Update};
use crate::advice::{Advice, Label, Modality, Recognition};
use crate::engine::{Event, Record};
use crate::fusion::Fuser;

/// Speech and gesture advice this close in time are fused as one moment.
pub const FUSION_WINDOW: Duration = Duration::from_secs(2);

/// A modality's last advice: what it recognised, when, and the evidence for the journal.
#[derive(Clone, Debug)]
pub struct Heard {
    pub recognition: Recognition,
    pub at: Instant,
    pub evidence: serde_json::Value,
}

/// Delays between automatic steps, slowest first; `+` and `-` move along it.
pub const SPEEDS_MS: [u64; 8] = [1000, 500, 200, 100, 50, 20, 5, 0];

/// The keys that give advice, with their labels.
pub const ADVICE_KEYS: [(char, Label); 7] = [
    ('l', Label::GoLeft),
    ('r', Label::GoRight),
    ('h', Label::GoHome),
    ('g', Label::Get),
    ('d', Label::Drop),
    ('c', Label::Clean),
    ('a', Label::Abort),
];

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

/// What the screen asks for after a key.
#[derive(Debug, PartialEq)]
pub enum Request {
    Engine(Event),
    Delay(Duration),
    Talk,
    SayRecording,
    PlayGesture,
    Quit,
}

/// Everything the screen draws.
#[derive(Debug)]
pub struct App {
    pub snapshot: Option<Snapshot>,
    /// Reward of each finished episode.
    pub rewards: Vec<f64>,
    pub successes: u32,
    pub log: VecDeque<String>,
    pub speech: ChannelStatus,
    pub gesture: ChannelStatus,
    /// The last advice the learner received, and whether it passed θmin.
    pub last_advice: Option<(Advice, bool)>,
    pub speed: usize,
    pub journal: Option<String>,
    pub error: Option<String>,
    pub closed: bool,
    pub fuser: Fuser,
    pub last_speech: Option<Heard>,
    pub last_gesture: Option<Heard>,
    /// The last fused advice and which modalities it came from.
    pub fused: Option<(Advice, String)>,
}

const LOG_LINES: usize = 200;

impl App {
    pub fn new(journal: Option<String>) -> App {
        App {
            snapshot: None,
            rewards: Vec::new(),
            successes: 0,
            log: VecDeque::new(),
            speech: ChannelStatus::Off,
            gesture: ChannelStatus::Off,
            last_advice: None,
            speed: 2,
            journal,
            error: None,
            closed: false,
            fuser: Fuser::new(crate::fusion::Method::Model),
            last_speech: None,
            last_gesture: None,
            fused: None,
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
                for r in records {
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
        }
        None
    }

    fn channel(&mut self, update: ChannelUpdate, now: Instant) -> Option<Event> {
        match update {
            ChannelUpdate::SpeechBusy(t) => self.speech = ChannelStatus::Busy(t),
            ChannelUpdate::SpeechPartial(p) => {
                self.speech = ChannelStatus::Busy(format!("hearing \"{p}\"… t to stop"))
            }
            ChannelUpdate::SpeechFailed(e) => {
                self.log(format!("speech: {e}"));
                self.speech = ChannelStatus::Failed(e);
            }
            ChannelUpdate::Speech(r) => {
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
                self.last_speech = Some(Heard {
                    recognition: r.recognition(),
                    at: now,
                    evidence: crate::channels::speech_evidence(&r),
                });
                return self.fuse(now);
            }
            ChannelUpdate::GestureBusy(t) => self.gesture = ChannelStatus::Busy(t),
            ChannelUpdate::GestureFailed(e) => {
                self.log(format!("gesture: {e}"));
                self.gesture = ChannelStatus::Failed(e);
            }
            ChannelUpdate::GestureLive { file, output } => {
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
                        evidence: serde_json::json!({
                            "gesture": file,
                            "time": output.time,
                            "label": output.label,
                            "confidence": output.confidence,
                            "counts": output.counts,
                        }),
                    });
                    return self.fuse(now);
                }
            }
            ChannelUpdate::GestureDone(file) => {
                self.log(format!("gesture: {} finished", file.display()));
                if let ChannelStatus::Result { detail, .. } = &mut self.gesture {
                    *detail = "finished".into();
                }
            }
        }
        None
    }

    /// Fuses the modalities' latest advice of this moment into one (paper §IV-C).
    fn fuse(&mut self, now: Instant) -> Option<Event> {
        let recent = |h: &Option<Heard>| {
            h.as_ref()
                .filter(|h| now.duration_since(h.at) <= FUSION_WINDOW)
                .cloned()
        };
        let (speech, gesture) = (recent(&self.last_speech), recent(&self.last_gesture));
        let advice = self.fuser.fuse(
            speech.as_ref().map(|h| &h.recognition),
            gesture.as_ref().map(|h| &h.recognition),
        )?;
        let from = match (&speech, &gesture) {
            (Some(_), Some(_)) => "speech + gesture",
            (Some(_), None) => "speech",
            _ => "gesture",
        };
        self.fused = Some((advice, from.to_string()));
        debug_assert_eq!(advice.modality, Modality::Fused);
        Some(Event::Advise {
            advice,
            input: Some(crate::channels::fused_evidence(
                self.fuser.method(),
                speech.map(|h| h.evidence),
                gesture.map(|h| h.evidence),
            )),
        })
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
                self.rewards.push(reward);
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
            Record::ParamSet { change } => self.log(format!("set {change:?}")),
            Record::Saved { path, q_hash } => {
                self.log(format!("saved Q-table {q_hash} to {}", path.display()))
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

    /// What a key asks for.
    pub fn key(&mut self, key: KeyEvent, save_path: &std::path::Path) -> Option<Request> {
        if key.modifiers.contains(KeyModifiers::CONTROL) && key.code == KeyCode::Char('c') {
            return Some(Request::Quit);
        }
        match key.code {
            KeyCode::Esc | KeyCode::Char('q') => Some(Request::Quit),
            KeyCode::Char(' ') => Some(Request::Engine(Event::Step)),
            KeyCode::Enter | KeyCode::Char('p') => Some(Request::Engine(if self.paused() {
                Event::Resume
            } else {
                Event::Pause
            })),
            KeyCode::Char('+') | KeyCode::Char('=') | KeyCode::Right => {
                self.speed = (self.speed + 1).min(SPEEDS_MS.len() - 1);
                Some(Request::Delay(self.delay()))
            }
            KeyCode::Char('-') | KeyCode::Left => {
                self.speed = self.speed.saturating_sub(1);
                Some(Request::Delay(self.delay()))
            }
            KeyCode::Char('s') => Some(Request::Engine(Event::Save {
                path: save_path.to_path_buf(),
            })),
            KeyCode::Char('t') => Some(Request::Talk),
            KeyCode::Char('w') => Some(Request::SayRecording),
            KeyCode::Char('f') => Some(Request::PlayGesture),
            KeyCode::Char(c) => ADVICE_KEYS.iter().find(|(k, _)| *k == c).map(|(_, label)| {
                Request::Engine(Event::Advise {
                    advice: Advice::keystroke(*label),
                    input: Some(serde_json::json!({ "key": c.to_string() })),
                })
            }),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::advice::{Confidence, Modality};
    use crate::gesture::WindowOutput;

    fn speech(label: Label, c: f64) -> ChannelUpdate {
        let lexicon = crate::speech::Lexicon::bundled().clone();
        let docks = crate::speech::Docks::new(&lexicon);
        let m = docks
            .match_texts(&lexicon, &[label.as_str().replace('_', " ").as_str()])
            .unwrap();
        let mut r = crate::speech::SpeechResult {
            file: None,
            backend: "test".into(),
            nbest: vec![],
            hypothesis: m.hypothesis.clone(),
            sentence: m.sentence.clone(),
            distance: m.distance,
            label,
            confidence: Confidence::new(c).unwrap(),
            scores: Default::default(),
            rule: crate::speech::ConfidenceRule::Nbest,
            paper_label: label,
            paper_confidence: Confidence::new(c).unwrap(),
            accepted: true,
        };
        r.scores.insert(label, c);
        ChannelUpdate::Speech(r)
    }

    fn gesture(label: Label, c: f64) -> ChannelUpdate {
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

    fn advised(e: Option<Event>) -> Advice {
        match e {
            Some(Event::Advise { advice, .. }) => advice,
            other => panic!("expected advice, got {other:?}"),
        }
    }

    #[test]
    fn speech_and_gesture_of_one_moment_are_fused_and_later_ones_are_not() {
        let mut app = App::new(None);
        let t0 = Instant::now();
        let a = advised(app.update_at(Update::Channel(speech(Label::Clean, 0.8)), t0));
        assert_eq!(a.modality, Modality::Fused);
        assert!((a.confidence.value() - (1.8f64).ln() / 3f64.ln()).abs() < 1e-9);
        // Agreeing gesture within the window: both count (eq. 4, φ = γA + γV).
        let b = advised(app.update_at(
            Update::Channel(gesture(Label::Clean, 0.6)),
            t0 + Duration::from_millis(500),
        ));
        assert!((b.confidence.value() - (2.4f64).ln() / 3f64.ln()).abs() < 1e-9);
        assert_eq!(app.fused.as_ref().unwrap().1, "speech + gesture");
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
        let mut app = App::new(None);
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
        let mut app = App::new(None);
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
}
