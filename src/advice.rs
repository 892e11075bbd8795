//! The vocabulary every stage shares: advice labels, modalities, confidences and advice.
//!
//! Speech and gesture recognisers produce an [`Advice`], fusion combines two of them into one,
//! and the engine applies it by policy shaping (SPEC §2).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::world::Action;

/// What a trainer can say or show: one of the robot's seven actions as advice, or `Still`, the
/// gesture class for "no gesture", which never carries advice (SPEC §4.5). The advice classes
/// are the actions themselves, so there is no second list of them to keep in step.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Label {
    /// Advice to take this action.
    Advice(Action),
    /// No gesture (a gesture class only; speech never says it).
    Still,
}

impl Label {
    pub const GO_LEFT: Label = Label::Advice(Action::GoLeft);
    pub const GO_RIGHT: Label = Label::Advice(Action::GoRight);
    pub const GO_HOME: Label = Label::Advice(Action::GoHome);
    pub const GET: Label = Label::Advice(Action::Get);
    pub const DROP: Label = Label::Advice(Action::Drop);
    pub const CLEAN: Label = Label::Advice(Action::Clean);
    pub const ABORT: Label = Label::Advice(Action::Abort);

    /// The eight gesture classes: the advice classes and `still`.
    pub const GESTURE: [Label; 8] = {
        let mut a = [Label::Still; 8];
        let mut i = 0;
        while i < Action::COUNT {
            a[i] = Label::Advice(Action::ALL[i]);
            i += 1;
        }
        a
    };

    /// The seven advice classes, in the paper's order (every gesture class but `still`).
    pub const ADVICE: [Label; 7] = {
        let mut a = [Label::Still; 7];
        let mut i = 0;
        while i < Action::COUNT {
            a[i] = Label::Advice(Action::ALL[i]);
            i += 1;
        }
        a
    };

    /// The names of [`Label::GESTURE`] as written in files.
    const NAMES: [&'static str; 8] = [
        "go_left", "go_right", "go_home", "get", "drop", "clean", "abort", "still",
    ];

    /// The label as written in files, JSON and on the command line (`go_left`, …).
    pub fn as_str(self) -> &'static str {
        Label::NAMES[self.index()]
    }

    /// Index in [`Label::GESTURE`] (advice classes first, `still` last).
    pub fn index(self) -> usize {
        match self {
            Label::Advice(a) => a.index(),
            Label::Still => Action::COUNT,
        }
    }

    /// The robot action this advice asks for; `None` for `still`.
    pub fn action(self) -> Option<Action> {
        match self {
            Label::Advice(a) => Some(a),
            Label::Still => None,
        }
    }

    /// Whether the label is advice (every class except `still`).
    pub fn is_advice(self) -> bool {
        self != Label::Still
    }
}

impl From<Action> for Label {
    fn from(action: Action) -> Self {
        Label::Advice(action)
    }
}

/// As the variants were once spelled (`GoLeft`, `Still`), so messages and snapshots read alike.
impl fmt::Debug for Label {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Label::Advice(a) => fmt::Debug::fmt(a, f),
            Label::Still => f.write_str("Still"),
        }
    }
}

impl Serialize for Label {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl<'de> Deserialize<'de> for Label {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Name;
        impl serde::de::Visitor<'_> for Name {
            type Value = Label;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a label")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Label, E> {
                Label::NAMES
                    .iter()
                    .position(|n| *n == v)
                    .map(|i| Label::GESTURE[i])
                    .ok_or_else(|| E::unknown_variant(v, &Label::NAMES))
            }
        }
        d.deserialize_str(Name)
    }
}

impl fmt::Display for Label {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A string that names no label.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown label {0:?}: expected one of go_left, go_right, go_home, get, drop, clean, abort, still")]
pub struct UnknownLabel(pub String);

impl FromStr for Label {
    type Err = UnknownLabel;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let norm = s.trim().to_ascii_lowercase().replace([' ', '-'], "_");
        Label::GESTURE
            .into_iter()
            .find(|l| l.as_str() == norm)
            .ok_or_else(|| UnknownLabel(s.to_string()))
    }
}

/// Where a piece of advice came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Modality {
    /// A key pressed by the trainer, or a label in a script: confidence 1.
    Keystroke,
    Speech,
    Gesture,
    /// Speech and gesture integrated into one advice (paper §IV-C).
    Fused,
    /// A simulated trainer in an experiment.
    Simulated,
}

impl fmt::Display for Modality {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Modality::Keystroke => "keystroke",
            Modality::Speech => "speech",
            Modality::Gesture => "gesture",
            Modality::Fused => "fused",
            Modality::Simulated => "simulated",
        })
    }
}

/// A confidence γ, always in [0, 1].
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd, Default, Serialize)]
#[serde(transparent)]
pub struct Confidence(f64);

/// A number that is not a confidence.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("confidence {0} is not in [0, 1]")]
pub struct InvalidConfidence(pub f64);

impl Confidence {
    pub const ZERO: Confidence = Confidence(0.0);
    pub const ONE: Confidence = Confidence(1.0);

    /// A confidence from a number in [0, 1]; anything else (NaN included) is an error.
    pub fn new(value: f64) -> Result<Self, InvalidConfidence> {
        if (0.0..=1.0).contains(&value) {
            Ok(Confidence(value))
        } else {
            Err(InvalidConfidence(value))
        }
    }

    /// A confidence from any number, clamped into [0, 1] (NaN becomes 0).
    pub fn clamped(value: f64) -> Self {
        if value.is_nan() {
            Confidence(0.0)
        } else {
            Confidence(value.clamp(0.0, 1.0))
        }
    }

    pub fn value(self) -> f64 {
        self.0
    }
}

impl<'de> Deserialize<'de> for Confidence {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = f64::deserialize(d)?;
        Confidence::new(v).map_err(serde::de::Error::custom)
    }
}

impl fmt::Display for Confidence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:.2}", self.0)
    }
}

/// One piece of advice for the robot's next step: a label with the confidence it was recognised
/// with, and where it came from.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Advice {
    pub label: Label,
    pub confidence: Confidence,
    pub modality: Modality,
}

impl Advice {
    pub fn new(label: Label, confidence: Confidence, modality: Modality) -> Self {
        Advice {
            label,
            confidence,
            modality,
        }
    }

    /// Advice from a key or a script line: confidence 1 (SPEC §2).
    pub fn keystroke(label: Label) -> Self {
        Advice::new(label, Confidence::ONE, Modality::Keystroke)
    }

    /// Whether policy shaping follows this advice under threshold θmin: the label must be an
    /// advice class and its confidence must exceed θmin (SPEC §2, paper §V: γI > θmin).
    pub fn passes(&self, theta_min: f64) -> bool {
        self.label.is_advice() && self.confidence.value() > theta_min
    }
}

/// What one modality (speech or gesture) made of one moment: its best label and confidence, and
/// a non-negative score for every label (indexed by [`Label::index`]; speech gives `still` 0).
/// The scores are what Bayesian fusion pools; they need not sum to 1.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Recognition {
    pub label: Label,
    pub confidence: Confidence,
    pub scores: [f64; 8],
}

impl Recognition {
    /// The advice this recognition gives, from `modality`; `None` for `still`, which carries none.
    pub fn advice(&self, modality: Modality) -> Option<Advice> {
        self.label
            .is_advice()
            .then(|| Advice::new(self.label, self.confidence, modality))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_round_trip_through_text_and_json() {
        for l in Label::GESTURE {
            assert_eq!(l.as_str().parse::<Label>().unwrap(), l);
            let json = serde_json::to_string(&l).unwrap();
            assert_eq!(json, format!("\"{}\"", l.as_str()));
            assert_eq!(serde_json::from_str::<Label>(&json).unwrap(), l);
        }
        assert_eq!("Go Left".parse::<Label>().unwrap(), Label::GO_LEFT);
        assert!("left".parse::<Label>().is_err());
    }

    #[test]
    fn advice_labels_map_onto_actions() {
        for l in Label::ADVICE {
            let a = l.action().expect("advice class has an action");
            assert_eq!(Label::from(a), l);
        }
        assert_eq!(Label::Still.action(), None);
    }

    #[test]
    fn confidence_rejects_values_outside_the_unit_interval() {
        assert!(Confidence::new(1.01).is_err());
        assert!(Confidence::new(-0.1).is_err());
        assert!(Confidence::new(f64::NAN).is_err());
        assert_eq!(Confidence::clamped(2.0), Confidence::ONE);
        assert!(serde_json::from_str::<Confidence>("1.5").is_err());
    }

    #[test]
    fn advice_passes_only_above_threshold_and_never_for_still() {
        let a = Advice::new(Label::GET, Confidence::new(0.25).unwrap(), Modality::Speech);
        assert!(!a.passes(0.25));
        assert!(a.passes(0.2));
        let s = Advice::new(Label::Still, Confidence::ONE, Modality::Gesture);
        assert!(!s.passes(0.0));
    }
}
