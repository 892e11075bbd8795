//! The paper's mathematical model of audiovisual integration (§IV-C.1, eqs. 2–5).
//!
//! A modality that gave no advice (no utterance, or the gesture *still*) counts as γ = 0, so the
//! fused confidence of a single modality with confidence γ is ln(1 + γ)/ln 3 in both cases of
//! eq. 4: its *single-modality value* (at most ln 2/ln 3 ≈ 0.63).

use crate::advice::{Confidence, Label};

/// ln 3, the largest value of ln(1 + φ) (φ ≤ 2), used by the unity-based normalisation of eq. 5.
const LN_3: f64 = 1.098_612_288_668_109_7;

/// The two cases of eq. 4: both modalities name the same label, or not.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Case {
    Agree,
    Differ,
}

impl Case {
    pub const ALL: [Case; 2] = [Case::Agree, Case::Differ];

    pub fn as_str(self) -> &'static str {
        match self {
            Case::Agree => "agree",
            Case::Differ => "differ",
        }
    }
}

/// What one modality contributes to fusion: a label and its confidence, or nothing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cue {
    pub label: Label,
    pub confidence: Confidence,
}

impl Cue {
    /// The cue of a modality's result; `None` when it gave no advice (`still` carries none).
    pub fn of(label: Label, confidence: Confidence) -> Option<Cue> {
        label.is_advice().then_some(Cue { label, confidence })
    }
}

/// A pair of cues reduced to what eqs. 2–5 need: the fused label, the case and both γ
/// (a missing cue has γ = 0 and takes the other's label, so it neither agrees nor conflicts).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pair {
    pub label: Label,
    pub case: Case,
    pub speech: f64,
    pub gesture: f64,
}

impl Pair {
    /// `None` when neither modality gave advice.
    pub fn new(speech: Option<Cue>, gesture: Option<Cue>) -> Option<Pair> {
        let (label, case) = match (speech, gesture) {
            (None, None) => return None,
            (Some(a), None) => (a.label, Case::Agree),
            (None, Some(v)) => (v.label, Case::Agree),
            (Some(a), Some(v)) => (
                integrated_label(a, v),
                if a.label == v.label {
                    Case::Agree
                } else {
                    Case::Differ
                },
            ),
        };
        let gamma = |c: Option<Cue>| c.map_or(0.0, |c| c.confidence.value());
        Some(Pair {
            label,
            case,
            speech: gamma(speech),
            gesture: gamma(gesture),
        })
    }
}

/// λI, the label of the more confident modality (eq. 2). Tie rule: when both confidences are
/// equal, speech wins. The rule only names the label: with different labels and equal confidences
/// φ = 0, so γI = 0 and the advice never passes θmin.
pub fn integrated_label(speech: Cue, gesture: Cue) -> Label {
    if gesture.confidence.value() > speech.confidence.value() {
        gesture.label
    } else {
        speech.label
    }
}

/// φ, the likeness parameter (eq. 4): γA + γV when the labels agree, |γA − γV| when they differ.
pub fn likeness(case: Case, speech: f64, gesture: f64) -> f64 {
    match case {
        Case::Agree => speech + gesture,
        Case::Differ => (speech - gesture).abs(),
    }
}

/// γI = ln(1 + φ)/ln 3 (eq. 3 normalised by eq. 5: Γ = [ln 1, ln 3], φ ∈ [0, 2]).
pub fn integrated_confidence(likeness: f64) -> Confidence {
    Confidence::clamped((1.0 + likeness).ln() / LN_3)
}

/// γI of a case at the confidences (γA, γV): the function the neuron learns (paper Fig. 6).
pub fn model_confidence(case: Case, speech: f64, gesture: f64) -> f64 {
    integrated_confidence(likeness(case, speech, gesture)).value()
}

/// The confidence a single modality with confidence γ fuses to when the other gives no advice.
pub fn single_modality_value(confidence: f64) -> f64 {
    model_confidence(Case::Agree, confidence, 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn cue(label: Label, c: f64) -> Option<Cue> {
        Cue::of(label, Confidence::new(c).unwrap())
    }

    fn fuse(a: Option<Cue>, v: Option<Cue>) -> Option<(Label, f64)> {
        Pair::new(a, v).map(|p| (p.label, model_confidence(p.case, p.speech, p.gesture)))
    }

    #[test]
    fn ln3_constant_is_ln_3() {
        assert!((LN_3 - 3f64.ln()).abs() < 1e-15);
    }

    #[test]
    fn agreement_at_full_confidence_is_one_and_nothing_is_zero() {
        let (l, g) = fuse(cue(Label::GET, 1.0), cue(Label::GET, 1.0)).unwrap();
        assert_eq!(l, Label::GET);
        assert!((g - 1.0).abs() < 1e-12);
        let (_, g) = fuse(cue(Label::GET, 0.0), cue(Label::GET, 0.0)).unwrap();
        assert_eq!(g, 0.0);
    }

    #[test]
    fn the_paper_cases() {
        // Same labels: φ = γA + γV strengthens the advice (0.8 and 0.9 → ln 2.7/ln 3).
        let (l, g) = fuse(cue(Label::GO_LEFT, 0.8), cue(Label::GO_LEFT, 0.9)).unwrap();
        assert_eq!(l, Label::GO_LEFT);
        assert!((g - 2.7f64.ln() / 3f64.ln()).abs() < 1e-12);
        assert!(g > 0.9);
        // Different labels: the more confident one wins, φ = |γA − γV| diminishes it.
        let (l, g) = fuse(cue(Label::GO_LEFT, 0.3), cue(Label::DROP, 0.9)).unwrap();
        assert_eq!(l, Label::DROP);
        assert!((g - 1.6f64.ln() / 3f64.ln()).abs() < 1e-12);
        let (l, _) = fuse(cue(Label::GO_LEFT, 0.9), cue(Label::DROP, 0.3)).unwrap();
        assert_eq!(l, Label::GO_LEFT);
        // Equally confident and different: nothing is left of either.
        let (l, g) = fuse(cue(Label::CLEAN, 0.7), cue(Label::ABORT, 0.7)).unwrap();
        assert_eq!(l, Label::CLEAN, "tie rule: speech wins");
        assert_eq!(g, 0.0);
    }

    #[test]
    fn a_modality_without_advice_counts_as_zero() {
        let expect = 1.6f64.ln() / 3f64.ln();
        for (a, v) in [
            (cue(Label::GET, 0.6), None),
            (None, cue(Label::GET, 0.6)),
            (cue(Label::GET, 0.6), cue(Label::Still, 1.0)),
        ] {
            let (l, g) = fuse(a, v).unwrap();
            assert_eq!(l, Label::GET);
            assert!((g - expect).abs() < 1e-12);
            assert!((single_modality_value(0.6) - expect).abs() < 1e-12);
        }
        assert_eq!(fuse(None, cue(Label::Still, 0.9)), None);
        assert_eq!(fuse(None, None), None);
    }

    #[test]
    fn agreement_can_fall_below_a_raw_input_confidence() {
        // Why the invariant below compares with single-modality values, not with raw γ:
        // a confident speech cue and a weak agreeing gesture fuse to less than the speech γ.
        let (_, g) = fuse(cue(Label::GET, 0.9), cue(Label::GET, 0.05)).unwrap();
        assert!(g < 0.9);
        assert!(g > single_modality_value(0.9));
    }

    proptest! {
        #[test]
        fn integrated_confidence_is_a_confidence(a in 0.0..=1.0f64, v in 0.0..=1.0f64) {
            for case in Case::ALL {
                let g = model_confidence(case, a, v);
                prop_assert!((0.0..=1.0).contains(&g));
            }
        }

        #[test]
        fn agreement_never_lowers_below_either_single_modality_value(
            a in 0.0..=1.0f64, v in 0.0..=1.0f64
        ) {
            let (_, g) = fuse(cue(Label::DROP, a), cue(Label::DROP, v)).unwrap();
            prop_assert!(g >= single_modality_value(a));
            prop_assert!(g >= single_modality_value(v));
        }

        #[test]
        fn disagreement_never_raises_above_the_larger_input(
            a in 0.0..=1.0f64, v in 0.0..=1.0f64
        ) {
            let (l, g) = fuse(cue(Label::GO_HOME, a), cue(Label::ABORT, v)).unwrap();
            let larger = a.max(v);
            prop_assert!(g <= single_modality_value(larger));
            // … nor above the larger raw confidence (ln(1 + x)/ln 3 ≤ x on [0, 1]).
            prop_assert!(g <= larger + 1e-15);
            prop_assert_eq!(l, if v > a { Label::ABORT } else { Label::GO_HOME });
        }
    }
}
