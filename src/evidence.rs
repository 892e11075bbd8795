//! The evidence an advice was recognised from, typed from the channel to the journal and back:
//! scripts, the screen and the demo write it with their `Event::Advise`, replay reads it.
//!
//! Journals of format 2 kept it as free JSON, in one shape per writer; [`Evidence::from_format_2`]
//! reads those shapes into this type, and keeps what it does not understand as its text.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::advice::{Confidence, Label, Recognition};
use crate::fusion::Method;
use crate::gesture::window::WINDOW;
use crate::gesture::{GestureResult, WindowOutput};
use crate::speech::{
    ConfidenceRule, Hypothesis, HypothesisMatch, OneBestEvidence, PairEvidence, SpeechResult,
};

/// What one advice was recognised from, by the channel that recognised it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "channel", rename_all = "snake_case")]
pub enum Evidence {
    /// A key of the trainer screen, as its key bar names it.
    Keystroke {
        key: String,
    },
    Speech(Box<SpeechEvidence>),
    Gesture(GestureEvidence),
    /// Speech and gesture of one moment, fused (paper §IV-C).
    Fused(Box<FusedEvidence>),
    /// A simulated trainer (the demo's oracle).
    Simulated {
        trainer: String,
    },
    /// Evidence of a format-2 journal in none of the shapes its writers made: kept as its JSON
    /// text, shown as not understood. No writer makes it.
    NotUnderstood {
        json: String,
    },
}

/// An utterance and what the speech channel's confidence rule decided on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpeechEvidence {
    /// The recording, when the utterance came from a file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wav: Option<PathBuf>,
    pub backend: String,
    /// The recogniser's hypotheses, best first.
    pub nbest: Vec<Hypothesis>,
    /// DOCKS's closest pair: the hypothesis, the command sentence and their distance.
    pub hypothesis: String,
    pub sentence: String,
    pub distance: usize,
    /// The rule behind `label`, `confidence` and `accepted`; `None` in a format-2 journal,
    /// which did not record it.
    pub rule: Option<ConfidenceRule>,
    pub label: Label,
    pub confidence: Confidence,
    /// False when the rule rejected the utterance: it gave no advice.
    pub accepted: bool,
    /// The rule's score of every label (indexed by [`Label::index`]): what fusion pools.
    pub scores: [f64; 8],
    /// What the verified rule looked at, when the recogniser ran a domain search.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verified: Option<VerifiedEvidence>,
    /// What the 1-best rule looked at, for a single hypothesis (or under that rule).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub one_best: Option<OneBestEvidence>,
    /// The paper's λA and γA (the closest pair), whatever the rule.
    pub paper_label: Label,
    pub paper_confidence: Confidence,
    /// Every hypothesis with the sentence DOCKS matched it to on its own (the speech panel's
    /// list), from the utterance's own search; `None` in journals written before they were
    /// kept (and in format 2), whose replay matches the hypotheses once to show them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub matches: Option<Vec<HypothesisMatch>>,
    /// With two recognisers (`pocketsphinx+whisper`): each one's own decision and what
    /// decided; the fields above are the first's evidence with the pair's decision.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pair: Option<PairEvidence>,
}

/// The domain (grammar) search's sentence, verified against the open vocabulary's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VerifiedEvidence {
    /// The grammar search's best command sentence (empty when it reached none), and its class.
    pub sentence: String,
    pub label: Option<Label>,
    /// ρ: the per-frame acoustic log-likelihood ratio of the grammar's path over the open
    /// vocabulary's.
    pub ratio: f64,
    /// How far (path score) the best sentence of another class is behind.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin: Option<f64>,
}

/// A gesture, whoever classified it: a whole file (scripts) or the sliding window at the
/// moment it advised (the screen).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GestureEvidence {
    /// The skeleton file.
    pub file: PathBuf,
    /// When the window advised, seconds into the file; `None` for a whole file (its end).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<f64>,
    pub label: Label,
    pub confidence: Confidence,
    /// How many of the window's last 5 predictions each label got (indexed by
    /// [`Label::index`]) when the advice was given.
    pub counts: [u8; 8],
    /// Windows classified, for a whole file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub windows: Option<usize>,
    /// For a live stream: `file` is the capture of the stream's segment, and this says which
    /// of its frames the advice was given after (absent in journals before live streams).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stream: Option<StreamEvidence>,
}

/// The frames of a live stream behind a gesture advice (`gesture::live::capture`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StreamEvidence {
    /// Where the stream was listened on.
    pub addr: String,
    /// The capture file's frames up to the advice.
    pub frames: usize,
    /// SHA-256 of those frames' lines (first 8 bytes, hex).
    pub digest: String,
}

/// A fused advice: the method and each channel's own evidence (`None` for a channel that had
/// none in the moment).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FusedEvidence {
    pub method: Method,
    pub speech: Option<SpeechEvidence>,
    pub gesture: Option<GestureEvidence>,
}

impl From<&SpeechResult> for SpeechEvidence {
    fn from(r: &SpeechResult) -> Self {
        SpeechEvidence {
            wav: r.file.clone(),
            backend: r.backend.clone(),
            nbest: r.nbest.clone(),
            hypothesis: r.hypothesis.clone(),
            sentence: r.sentence.clone(),
            distance: r.distance,
            rule: Some(r.rule),
            label: r.label,
            confidence: r.confidence,
            accepted: r.accepted,
            scores: r.recognition().scores,
            // A ratio that is not a number could not be read back from JSON: left out.
            verified: r.verdict.as_ref().filter(|v| v.ratio.is_finite()).map(|v| {
                VerifiedEvidence {
                    sentence: v.sentence.clone(),
                    label: v.label,
                    ratio: v.ratio,
                    margin: v.margin.filter(|m| m.is_finite()),
                }
            }),
            one_best: r.one_best.as_deref().copied(),
            paper_label: r.paper_label,
            paper_confidence: r.paper_confidence,
            matches: None,
            pair: r.pair.as_deref().cloned(),
        }
    }
}

impl SpeechEvidence {
    /// The evidence with the hypotheses' own matches (the channel's
    /// [`crate::speech::SpeechChannel::take_matches`] after the utterance).
    pub fn with_matches(mut self, matches: Vec<HypothesisMatch>) -> Self {
        self.matches = Some(matches);
        self
    }

    /// The utterance as the shared [`Recognition`]: a rejected one is `still` with no scores.
    pub fn recognition(&self) -> Recognition {
        Recognition {
            label: if self.accepted {
                self.label
            } else {
                Label::Still
            },
            confidence: self.confidence,
            scores: if self.accepted { self.scores } else { [0.0; 8] },
        }
    }

    /// The rule's decision in one line, as the speech panel shows it.
    pub fn decision(&self) -> String {
        let outcome = format!(
            "{} {:.2}{}",
            self.label,
            self.confidence.value(),
            if self.accepted { "" } else { " rejected" }
        );
        if let Some(p) = &self.pair {
            return format!("two recognisers: {} → {outcome}", p.decided.describe());
        }
        match (self.rule, &self.verified, &self.one_best) {
            (Some(ConfidenceRule::Verified), Some(v), _) => {
                format!("verified \"{}\" ρ {:.2} → {outcome}", v.sentence, v.ratio)
            }
            (Some(ConfidenceRule::OneBest), _, Some(o)) => {
                format!("1-best γ {:.2} margin {:.2} → {outcome}", o.gamma, o.margin)
            }
            (Some(ConfidenceRule::Nbest), ..) => format!("N-best c(λ) → {outcome}"),
            (Some(ConfidenceRule::Paper), ..) => format!("paper γA → {outcome}"),
            (Some(rule), ..) => format!("{rule:?} → {outcome}"),
            (None, ..) => format!("rule not recorded (journal format 2) → {outcome}"),
        }
    }
}

impl SpeechEvidence {
    /// With two recognisers, a line each: its best hypothesis and its own decision, marked
    /// `▶` where it decided (both when they agreed).
    pub fn pair_lines(&self) -> Vec<String> {
        let Some(p) = &self.pair else {
            return Vec::new();
        };
        let line = |own: Option<&crate::speech::pair::Own>, name: &str, decided: bool| {
            let mark = if decided { "▶" } else { " " };
            match own {
                Some(o) => format!(
                    "{mark} {}: \"{}\" → {} {:.2}{}{}",
                    o.backend,
                    o.hypothesis,
                    o.label,
                    o.confidence.value(),
                    if o.accepted { "" } else { " rejected" },
                    if o.heard { ", word for word" } else { "" }
                ),
                None => format!(
                    "{mark} {name}: {}",
                    p.second_error.as_deref().unwrap_or("heard nothing")
                ),
            }
        };
        use crate::speech::Decider as D;
        let (first, second) = match p.decided {
            D::Agreed | D::AgreedBelow => (true, true),
            D::Rejected => (false, false),
            d => (!d.by_second(), d.by_second()),
        };
        vec![
            line(Some(&p.first), "first", first),
            line(p.second.as_ref(), "second", second),
        ]
    }
}

impl From<&GestureResult> for GestureEvidence {
    fn from(r: &GestureResult) -> Self {
        GestureEvidence {
            file: r.file.clone(),
            time: None,
            label: r.label,
            confidence: r.confidence,
            counts: counts_of(&r.scores),
            windows: Some(r.windows),
            stream: None,
        }
    }
}

impl GestureEvidence {
    /// The window at the moment `output` advised, playing `file`.
    pub fn live(file: PathBuf, output: &WindowOutput) -> GestureEvidence {
        GestureEvidence {
            file,
            time: Some(output.time),
            label: output.label,
            confidence: output.confidence,
            counts: output.counts,
            windows: None,
            stream: None,
        }
    }

    /// The evidence of a live stream's advice (see [`StreamEvidence`]).
    pub fn with_stream(mut self, stream: Option<StreamEvidence>) -> Self {
        self.stream = stream;
        self
    }
}

/// Window counts from scores that are counts / 5.
fn counts_of(scores: &[f64; 8]) -> [u8; 8] {
    scores.map(|s| (s * WINDOW as f64).round().clamp(0.0, f64::from(u8::MAX)) as u8)
}

/// The shapes format-2 journals wrote (see `from_format_2`); serde tries them in this order.
#[derive(Deserialize)]
#[serde(untagged)]
enum Format2 {
    Fused {
        method: Method,
        speech: Option<Format2Speech>,
        gesture: Option<Format2Gesture>,
    },
    Speech(Format2Speech),
    Gesture(Format2Gesture),
    Keystroke {
        key: String,
    },
    Simulated {
        trainer: String,
    },
}

#[derive(Deserialize)]
struct Format2Speech {
    #[serde(default)]
    wav: Option<PathBuf>,
    #[serde(default)]
    backend: String,
    nbest: Vec<Hypothesis>,
    #[serde(default)]
    hypothesis: String,
    #[serde(default)]
    sentence: String,
    #[serde(default)]
    distance: usize,
    label: Label,
    confidence: Confidence,
    /// Journals from before the N-best rule have neither this nor the paper's fields.
    #[serde(default)]
    accepted: Option<bool>,
    #[serde(default)]
    paper_label: Option<Label>,
    #[serde(default)]
    paper_confidence: Option<Confidence>,
}

#[derive(Deserialize)]
struct Format2Gesture {
    gesture: PathBuf,
    label: Label,
    confidence: Confidence,
    /// The screen's live window wrote its time and counts…
    #[serde(default)]
    time: Option<f64>,
    #[serde(default)]
    counts: Option<[u8; 8]>,
    /// …scripts the whole file's scores (counts / 5) and windows.
    #[serde(default)]
    scores: Option<[f64; 8]>,
    #[serde(default)]
    windows: Option<usize>,
}

impl From<Format2Speech> for SpeechEvidence {
    fn from(s: Format2Speech) -> Self {
        let mut scores = [0.0; 8];
        scores[s.label.index()] = s.confidence.value();
        SpeechEvidence {
            wav: s.wav,
            backend: s.backend,
            nbest: s.nbest,
            hypothesis: s.hypothesis,
            sentence: s.sentence,
            distance: s.distance,
            rule: None,
            label: s.label,
            confidence: s.confidence,
            accepted: s.accepted.unwrap_or(true),
            scores,
            verified: None,
            one_best: None,
            paper_label: s.paper_label.unwrap_or(s.label),
            paper_confidence: s.paper_confidence.unwrap_or(s.confidence),
            matches: None,
            pair: None,
        }
    }
}

impl From<Format2Gesture> for GestureEvidence {
    fn from(g: Format2Gesture) -> Self {
        GestureEvidence {
            file: g.gesture,
            time: g.time,
            label: g.label,
            confidence: g.confidence,
            counts: g
                .counts
                .or_else(|| g.scores.as_ref().map(counts_of))
                .unwrap_or_default(),
            windows: g.windows,
            stream: None,
        }
    }
}

impl Evidence {
    /// The typed evidence of a format-2 journal's free JSON `input`: the shapes its writers
    /// made (a key, an utterance, a gesture file or window, a fused advice, the demo's
    /// trainer); anything else is [`Evidence::NotUnderstood`].
    pub fn from_format_2(input: &serde_json::Value) -> Evidence {
        match Format2::deserialize(input) {
            Ok(Format2::Fused {
                method,
                speech,
                gesture,
            }) => Evidence::Fused(Box::new(FusedEvidence {
                method,
                speech: speech.map(SpeechEvidence::from),
                gesture: gesture.map(GestureEvidence::from),
            })),
            Ok(Format2::Speech(s)) => Evidence::Speech(Box::new(s.into())),
            Ok(Format2::Gesture(g)) => Evidence::Gesture(g.into()),
            Ok(Format2::Keystroke { key }) => Evidence::Keystroke { key },
            Ok(Format2::Simulated { trainer }) => Evidence::Simulated { trainer },
            Err(_) => Evidence::NotUnderstood {
                json: input.to_string(),
            },
        }
    }

    /// The utterance and the gesture this evidence holds, each if it has one.
    pub fn channels(&self) -> (Option<&SpeechEvidence>, Option<&GestureEvidence>) {
        match self {
            Evidence::Speech(s) => (Some(s), None),
            Evidence::Gesture(g) => (None, Some(g)),
            Evidence::Fused(f) => (f.speech.as_ref(), f.gesture.as_ref()),
            Evidence::Keystroke { .. }
            | Evidence::Simulated { .. }
            | Evidence::NotUnderstood { .. } => (None, None),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn every_format_2_shape_is_read_into_its_typed_evidence() {
        let speech = json!({"wav": "get-1.wav", "backend": "replay",
            "nbest": [{"text": "get", "score": -3.0}], "hypothesis": "get", "sentence": "get",
            "distance": 0, "label": "get", "confidence": 0.9, "accepted": false,
            "paper_label": "clean", "paper_confidence": 0.5});
        let Evidence::Speech(s) = Evidence::from_format_2(&speech) else {
            panic!("speech")
        };
        assert_eq!((s.label, s.rule, s.accepted), (Label::GET, None, false));
        assert_eq!(
            (s.paper_label, s.paper_confidence.value()),
            (Label::CLEAN, 0.5)
        );
        assert_eq!(s.nbest[0].score, Some(-3.0));
        assert_eq!(s.recognition().label, Label::Still, "rejected: no advice");
        // The screen's live window and a script's whole file: one shape.
        let live = json!({"gesture": "g.csv", "time": 1.5, "label": "go_right",
            "confidence": 0.8, "counts": [0, 4, 0, 0, 0, 0, 0, 1]});
        let file = json!({"gesture": "g.csv", "label": "go_right", "confidence": 0.8,
            "windows": 40, "scores": [0.0, 0.8, 0.0, 0.0, 0.0, 0.0, 0.0, 0.2]});
        let (Evidence::Gesture(l), Evidence::Gesture(f)) = (
            Evidence::from_format_2(&live),
            Evidence::from_format_2(&file),
        ) else {
            panic!("gestures")
        };
        assert_eq!(l.counts, f.counts);
        assert_eq!(
            (l.time, l.windows, f.time, f.windows),
            (Some(1.5), None, None, Some(40))
        );
        let fused = json!({"method": "neuron", "speech": speech, "gesture": null});
        let Evidence::Fused(u) = Evidence::from_format_2(&fused) else {
            panic!("fused")
        };
        assert_eq!((u.method, u.gesture), (Method::Neuron, None));
        assert_eq!(u.speech.unwrap().label, Label::GET);
        assert_eq!(
            Evidence::from_format_2(&json!({"key": "g"})),
            Evidence::Keystroke { key: "g".into() }
        );
        assert_eq!(
            Evidence::from_format_2(&json!({"trainer": "oracle"})),
            Evidence::Simulated {
                trainer: "oracle".into()
            }
        );
        let odd = json!({"said": "café"});
        assert_eq!(
            Evidence::from_format_2(&odd),
            Evidence::NotUnderstood {
                json: odd.to_string()
            }
        );
    }

    #[test]
    fn the_speech_decision_names_the_rule_and_what_it_looked_at() {
        let mut s = SpeechEvidence::from(Format2Speech {
            wav: None,
            backend: "pocketsphinx".into(),
            nbest: vec![Hypothesis::new("pick it up", None)],
            hypothesis: "pick it up".into(),
            sentence: "pick it up".into(),
            distance: 0,
            label: Label::GET,
            confidence: Confidence::new(0.81).unwrap(),
            accepted: Some(true),
            paper_label: None,
            paper_confidence: None,
        });
        assert_eq!(
            s.decision(),
            "rule not recorded (journal format 2) → get 0.81"
        );
        s.rule = Some(ConfidenceRule::Verified);
        s.verified = Some(VerifiedEvidence {
            sentence: "pick up the cup".into(),
            label: Some(Label::GET),
            ratio: 1.234,
            margin: None,
        });
        assert_eq!(
            s.decision(),
            "verified \"pick up the cup\" ρ 1.23 → get 0.81"
        );
        s.accepted = false;
        assert!(s.decision().ends_with("→ get 0.81 rejected"));
    }
}
