//! The speech and gesture panels: what they show, and what the channels' reports change in
//! it. A recognition that gives advice goes on to the fusion window.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use super::App;
use crate::advice::Label;
use crate::engine::Event;
use crate::evidence::GestureEvidence;
use crate::fusion::Heard;
use crate::gesture::live::StreamStatus;
use crate::gesture::skeleton::Point;
use crate::gesture::{Frame, WindowOutput};
use crate::tui::msg::{ChannelUpdate, HypothesisMatch};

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
    /// With two recognisers: each one's hypothesis and decision, a line each.
    pub pair: Vec<String>,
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
    /// A live skeleton stream's status, when the session listens for one.
    pub stream: Option<StreamStatus>,
    /// When the stream's last frame arrived (the panel shows its age).
    pub last_frame_at: Option<Instant>,
}

/// Which input view the screen shows when there is room for one only.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Focus {
    Speech,
    Gesture,
}

impl App {
    pub(super) fn channel(&mut self, update: ChannelUpdate, now: Instant) -> Option<Event> {
        match update {
            ChannelUpdate::SpeechBusy(t) => {
                self.focus = Focus::Speech;
                self.speech_view.level = None;
                self.speech_view.partial = None;
                self.speech = ChannelStatus::Busy(t);
            }
            ChannelUpdate::SpeechReady => {
                if matches!(self.speech, ChannelStatus::Busy(_)) {
                    self.speech = self.speech_idle.clone();
                }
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
                    pair: r.pair_lines(),
                };
                let heard = Heard::new(r.recognition(), self.clock(now), *r);
                let moment = self.window.hear_speech(&self.fuser, heard).cloned();
                return self.advise(moment);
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
                if self.gesture_view.stream.is_some() {
                    self.gesture_view.last_frame_at = Some(now);
                }
            }
            ChannelUpdate::GestureStream(status) => {
                // A tracker that comes, stalls or goes is shown.
                if self.gesture_view.stream.as_ref().map(|s| s.link) != Some(status.link) {
                    self.focus = Focus::Gesture;
                }
                self.gesture_view.stream = Some(status);
            }
            ChannelUpdate::GestureFailed(e) => {
                self.log(format!("gesture: {e}"));
                self.focus = Focus::Gesture;
                self.gesture_view.playing = false;
                self.gesture_view.frame = None;
                self.gesture_view.error = Some(e.clone());
                self.gesture = ChannelStatus::Failed(e);
            }
            ChannelUpdate::GestureLive {
                file,
                output,
                stream,
            } => {
                self.gesture_view.output = Some(output);
                self.gesture_view.file = Some(file.clone());
                self.gesture = ChannelStatus::Result {
                    label: output.label,
                    confidence: output.confidence.value(),
                    detail: match &stream {
                        Some(_) => format!("stream, t = {:.1} s", output.time),
                        None => format!("live, t = {:.1} s", output.time),
                    },
                };
                if let Some(advice) = output.advice {
                    self.log(format!(
                        "gesture: {} {:.2} at {:.1} s",
                        advice.label,
                        advice.confidence.value(),
                        output.time
                    ));
                    let heard = Heard::new(
                        output.recognition(),
                        self.clock(now),
                        GestureEvidence::live(file, &output).with_stream(stream),
                    );
                    let moment = self.window.hear_gesture(&self.fuser, heard).cloned();
                    return self.advise(moment);
                }
            }
            ChannelUpdate::GestureDone(file) => self.gesture_ended(&file, "finished"),
            ChannelUpdate::GestureCancelled(file) => self.gesture_ended(&file, "stopped"),
        }
        None
    }

    fn gesture_ended(&mut self, file: &Path, how: &str) {
        self.gesture_view.playing = false;
        self.log(format!("gesture: {} {how}", file.display()));
        match &mut self.gesture {
            ChannelStatus::Result { detail, .. } => *detail = how.to_string(),
            other => *other = ChannelStatus::Idle(format!("{} {how}", file.display())),
        }
    }
}
