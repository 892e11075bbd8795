//! Two recognisers on one utterance (`--asr pocketsphinx+whisper`): each one's own product
//! decision (PocketSphinx: the verified rule over its N-best and domain search; Whisper: the
//! 1-best rule over its text; both with the heard-word-for-word rule), then one decision from
//! the two. The order of the steps, and what each may do, was written down before the
//! parameters were swept on the tuning sets (`speech-eval --sweep-pair`, the criterion every
//! speech sweep uses: commands right and accepted plus unrelated sentences rejected):
//!
//! 1. A text heard word for word as a command sentence decides (the second's first: a
//!    Whisper text is a transcript, a PocketSphinx list is a guess at one).
//! 2. Both accept the same label: taken, at the higher confidence.
//! 3. Both accept different labels: the more confident one, when it reaches
//!    [`PairParams::conflict`]; else rejected.
//! 4. One accepts: taken when its confidence reaches its lone threshold
//!    ([`PairParams::first_alone`], [`PairParams::second_alone`]); else rejected.
//! 5. Neither accepts: their labels agree and each confidence reaches
//!    [`PairParams::agree_floor`]: taken, at the chance that either is right if they were
//!    independent (1 − (1 − a)(1 − b)); else rejected.
//!
//! A second recogniser that fails on the utterance for another reason than hearing nothing
//! (its server stopped) leaves the first to decide alone, as it would on its own.

use serde::{Deserialize, Serialize};

use crate::advice::{Confidence, Label};

use super::SpeechResult;

/// The thresholds of the two-recogniser decision (`None`: that step never accepts).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairParams {
    /// The first recogniser's acceptance alone (the other rejected) counts from this
    /// confidence up.
    pub first_alone: Option<f64>,
    /// The second recogniser's acceptance alone counts from this confidence up.
    pub second_alone: Option<f64>,
    /// Two acceptances of different labels: the more confident one counts from this up.
    pub conflict: Option<f64>,
    /// Two rejections of the same label count when both confidences reach this.
    pub agree_floor: Option<f64>,
}

impl Default for PairParams {
    /// Chosen on the tuning sets (tune.tsv and tune-voices.tsv, Whisper base with the
    /// lexicon's hint) by `speech-eval --sweep-pair`; docs/speech.md has the sweep.
    fn default() -> Self {
        PairParams {
            first_alone: Some(0.9),
            second_alone: Some(0.5),
            conflict: None,
            agree_floor: Some(0.3),
        }
    }
}

/// What decided a pair's utterance.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Decider {
    /// The second's text is a command sentence word for word.
    SecondHeard,
    /// The first's list holds a command sentence word for word.
    FirstHeard,
    /// Both accepted the same label.
    Agreed,
    /// Both accepted, different labels: the first was the more confident.
    FirstInConflict,
    /// Both accepted, different labels: the second was the more confident.
    SecondInConflict,
    /// Only the first accepted, confidently enough.
    FirstAlone,
    /// Only the second accepted, confidently enough.
    SecondAlone,
    /// Neither accepted, but both named the same label confidently enough.
    AgreedBelow,
    /// Rejected: what there was did not reach any step's threshold.
    Rejected,
    /// The second failed on this utterance (not for hearing nothing): the first alone.
    FirstOnly,
}

impl Decider {
    /// A few words for the screen's panel and `recognize`.
    pub fn describe(self) -> &'static str {
        match self {
            Decider::SecondHeard => "second heard a command word for word",
            Decider::FirstHeard => "first heard a command word for word",
            Decider::Agreed => "both agree",
            Decider::FirstInConflict => "they disagree; the first is more confident",
            Decider::SecondInConflict => "they disagree; the second is more confident",
            Decider::FirstAlone => "only the first accepts",
            Decider::SecondAlone => "only the second accepts",
            Decider::AgreedBelow => "both name it, below their thresholds",
            Decider::Rejected => "neither is sure enough",
            Decider::FirstOnly => "the second failed; the first alone",
        }
    }

    /// Whether the second recogniser's result gave the decision (else the first's, or both).
    pub fn by_second(self) -> bool {
        matches!(
            self,
            Decider::SecondHeard | Decider::SecondInConflict | Decider::SecondAlone
        )
    }
}

/// One recogniser's own decision, as the pair saw it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Own {
    pub backend: String,
    /// The hypothesis DOCKS matched best.
    pub hypothesis: String,
    pub label: Label,
    pub confidence: Confidence,
    pub accepted: bool,
    /// Whether it heard a command sentence word for word.
    pub heard: bool,
}

impl Own {
    pub fn of(r: &SpeechResult) -> Own {
        Own {
            backend: r.backend.clone(),
            hypothesis: r.hypothesis.clone(),
            label: r.label,
            confidence: r.confidence,
            accepted: r.accepted,
            heard: r.heard.is_some(),
        }
    }
}

/// Both recognisers' own decisions and what decided; kept in the pair's [`SpeechResult`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairEvidence {
    pub first: Own,
    /// The second's decision; `None` when it failed on the utterance.
    pub second: Option<Own>,
    /// The second's error, when it failed (an empty result is a rejection, not an error).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub second_error: Option<String>,
    pub decided: Decider,
}

/// The decision of the pair, from both recognisers' own results.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    pub label: Label,
    pub confidence: Confidence,
    pub accepted: bool,
    pub decided: Decider,
}

fn at_least(c: Confidence, threshold: Option<f64>) -> bool {
    threshold.is_some_and(|t| c.value() >= t)
}

fn lower(a: Confidence, b: Confidence) -> Confidence {
    if a <= b {
        a
    } else {
        b
    }
}

/// The pair's decision (module documentation): `second` is `None` when the second
/// recogniser heard nothing at all (a rejection of its own).
pub fn decide(first: &Own, second: Option<&Own>, p: &PairParams) -> Outcome {
    let take = |o: &Own, decided| Outcome {
        label: o.label,
        confidence: o.confidence,
        accepted: true,
        decided,
    };
    let rejected = |o: &Own| Outcome {
        label: o.label,
        confidence: o.confidence,
        accepted: false,
        decided: Decider::Rejected,
    };
    let Some(second) = second else {
        if first.heard {
            return take(first, Decider::FirstHeard);
        }
        return if first.accepted && at_least(first.confidence, p.first_alone) {
            take(first, Decider::FirstAlone)
        } else {
            rejected(first)
        };
    };
    if second.heard {
        return take(second, Decider::SecondHeard);
    }
    if first.heard {
        return take(first, Decider::FirstHeard);
    }
    let more = if first.confidence >= second.confidence {
        first
    } else {
        second
    };
    match (first.accepted, second.accepted) {
        (true, true) if first.label == second.label => take(more, Decider::Agreed),
        (true, true) => {
            let decided = if std::ptr::eq(more, first) {
                Decider::FirstInConflict
            } else {
                Decider::SecondInConflict
            };
            if at_least(more.confidence, p.conflict) {
                take(more, decided)
            } else {
                rejected(more)
            }
        }
        (true, false) if at_least(first.confidence, p.first_alone) => {
            take(first, Decider::FirstAlone)
        }
        (false, true) if at_least(second.confidence, p.second_alone) => {
            take(second, Decider::SecondAlone)
        }
        (false, false)
            if first.label == second.label
                && at_least(lower(first.confidence, second.confidence), p.agree_floor) =>
        {
            let (a, b) = (first.confidence.value(), second.confidence.value());
            Outcome {
                confidence: Confidence::clamped(1.0 - (1.0 - a) * (1.0 - b)),
                ..take(more, Decider::AgreedBelow)
            }
        }
        _ => rejected(more),
    }
}

/// The pair's result: the first's evidence (its N-best, matches and verdict) with the
/// pair's label, confidence, scores and acceptance, and both recognisers' own decisions.
/// `second` is the second's result, `Ok(None)` when it heard nothing, or its error.
pub fn combine(
    first: SpeechResult,
    second: Result<Option<SpeechResult>, String>,
    p: &PairParams,
) -> SpeechResult {
    let own_first = Own::of(&first);
    let (outcome, own_second, error) = match &second {
        Ok(s) => {
            let own = s.as_ref().map(Own::of);
            (decide(&own_first, own.as_ref(), p), own, None)
        }
        Err(e) => {
            let outcome = Outcome {
                label: first.label,
                confidence: first.confidence,
                accepted: first.accepted,
                decided: Decider::FirstOnly,
            };
            (outcome, None, Some(e.clone()))
        }
    };
    let second_name = own_second
        .as_ref()
        .map_or_else(|| String::from("second"), |o| o.backend.clone());
    let scores = match (&second, outcome.decided.by_second()) {
        (Ok(Some(s)), true) => s.scores.clone(),
        _ => first.scores.clone(),
    };
    SpeechResult {
        backend: format!("{}+{}", first.backend, second_name),
        label: outcome.label,
        confidence: outcome.confidence,
        accepted: outcome.accepted,
        scores,
        pair: Some(Box::new(PairEvidence {
            first: own_first,
            second: own_second,
            second_error: error,
            decided: outcome.decided,
        })),
        ..first
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn own(label: Label, confidence: f64, accepted: bool, heard: bool) -> Own {
        Own {
            backend: "x".into(),
            hypothesis: String::new(),
            label,
            confidence: Confidence::clamped(confidence),
            accepted,
            heard,
        }
    }

    const ALL: PairParams = PairParams {
        first_alone: Some(0.8),
        second_alone: Some(0.6),
        conflict: Some(0.9),
        agree_floor: Some(0.3),
    };

    #[test]
    fn each_step_decides_in_its_order() {
        let d = |a: &Own, b: Option<&Own>, p: &PairParams| {
            let o = decide(a, b, p);
            (o.label, o.accepted, o.decided)
        };
        let left = own(Label::GO_LEFT, 0.95, true, false);
        let right_heard = own(Label::GO_RIGHT, 1.0, true, true);
        // 1. word for word: the second's first, then the first's.
        assert_eq!(
            d(
                &own(Label::GO_LEFT, 1.0, true, true),
                Some(&right_heard),
                &ALL
            ),
            (Label::GO_RIGHT, true, Decider::SecondHeard)
        );
        assert_eq!(
            d(
                &own(Label::GO_LEFT, 1.0, true, true),
                Some(&own(Label::GO_RIGHT, 0.99, true, false)),
                &ALL
            ),
            (Label::GO_LEFT, true, Decider::FirstHeard)
        );
        // 2. agreement, at the higher confidence.
        let o = decide(
            &own(Label::GET, 0.7, true, false),
            Some(&own(Label::GET, 0.8, true, false)),
            &ALL,
        );
        assert_eq!((o.label, o.decided), (Label::GET, Decider::Agreed));
        assert_eq!(o.confidence, Confidence::clamped(0.8));
        // 3. conflict: the more confident from `conflict` up, else rejected.
        assert_eq!(
            d(&left, Some(&own(Label::GO_RIGHT, 0.7, true, false)), &ALL),
            (Label::GO_LEFT, true, Decider::FirstInConflict)
        );
        assert_eq!(
            d(
                &own(Label::GO_LEFT, 0.85, true, false),
                Some(&own(Label::GO_RIGHT, 0.7, true, false)),
                &ALL
            ),
            (Label::GO_LEFT, false, Decider::Rejected)
        );
        // 4. alone, each at its own threshold.
        assert_eq!(
            d(
                &own(Label::DROP, 0.79, true, false),
                Some(&own(Label::GET, 0.2, false, false)),
                &ALL
            ),
            (Label::DROP, false, Decider::Rejected)
        );
        assert_eq!(
            d(
                &own(Label::DROP, 0.81, true, false),
                Some(&own(Label::GET, 0.2, false, false)),
                &ALL
            ),
            (Label::DROP, true, Decider::FirstAlone)
        );
        assert_eq!(
            d(
                &own(Label::DROP, 0.1, false, false),
                Some(&own(Label::GET, 0.61, true, false)),
                &ALL
            ),
            (Label::GET, true, Decider::SecondAlone)
        );
        // 5. two rejections of one label, both from the floor up.
        assert_eq!(
            d(
                &own(Label::CLEAN, 0.3, false, false),
                Some(&own(Label::CLEAN, 0.4, false, false)),
                &ALL
            ),
            (Label::CLEAN, true, Decider::AgreedBelow)
        );
        assert_eq!(
            d(
                &own(Label::CLEAN, 0.29, false, false),
                Some(&own(Label::CLEAN, 0.4, false, false)),
                &ALL
            ),
            (Label::CLEAN, false, Decider::Rejected)
        );
        // `None`: that step never accepts.
        let none = PairParams {
            first_alone: None,
            second_alone: None,
            conflict: None,
            agree_floor: None,
        };
        assert!(!decide(&left, Some(&own(Label::GO_RIGHT, 0.1, true, false)), &none).accepted);
        assert!(!decide(&left, Some(&own(Label::GET, 0.1, false, false)), &none).accepted);
        assert!(decide(&left, Some(&own(Label::GO_LEFT, 0.1, true, false)), &none).accepted);
    }

    #[test]
    fn a_second_that_heard_nothing_is_a_rejection_of_its_own() {
        let first = own(Label::ABORT, 0.85, true, false);
        assert!(decide(&first, None, &ALL).accepted);
        let strict = PairParams {
            first_alone: Some(0.9),
            ..ALL
        };
        assert!(!decide(&first, None, &strict).accepted);
        let heard = own(Label::ABORT, 1.0, true, true);
        assert_eq!(decide(&heard, None, &strict).decided, Decider::FirstHeard);
    }
}
