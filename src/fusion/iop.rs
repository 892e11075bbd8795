//! Bayesian fusion beyond the paper: the Independent Opinion Pool over the two modalities'
//! label distributions, P(λ) ∝ P_A(λ) · P_V(λ) (as in MIA-IRL, Trick et al., RA-L 2022; with a
//! uniform prior the prior terms cancel).
//!
//! A modality without advice (none, or the gesture *still*) enters as the uniform distribution,
//! so the pool then returns the other modality's opinion unchanged.

use crate::advice::{Confidence, Label, Recognition};

/// Every opinion is mixed with this much of the uniform distribution, so that two modalities
/// that are certain of different labels still pool to a distribution (not to all zeros).
pub const SMOOTHING: f64 = 1e-3;

const LABELS: usize = Label::GESTURE.len();

/// One modality's belief over the eight labels (indexed by [`Label::index`]), summing to 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Opinion(pub [f64; LABELS]);

impl Opinion {
    /// Knowing nothing: every label equally likely.
    pub fn uniform() -> Opinion {
        Opinion([1.0 / LABELS as f64; LABELS])
    }

    /// The normalised scores; negative or non-finite scores count as 0, all zero is uniform.
    pub fn from_scores(scores: &[f64; LABELS]) -> Opinion {
        let clean = scores.map(|s| if s.is_finite() && s > 0.0 { s } else { 0.0 });
        let sum: f64 = clean.iter().sum();
        if sum > 0.0 {
            Opinion(clean.map(|s| s / sum)).smoothed()
        } else {
            Opinion::uniform()
        }
    }

    /// An opinion from a label and confidence alone: with probability γ the label, otherwise
    /// nothing known about the seven advice classes. `still` carries no advice: uniform.
    pub fn from_cue(label: Label, confidence: Confidence) -> Opinion {
        if !label.is_advice() {
            return Opinion::uniform();
        }
        let g = confidence.value();
        let rest = (1.0 - g) / Label::ADVICE.len() as f64;
        let mut p = [0.0; LABELS];
        for l in Label::ADVICE {
            p[l.index()] = rest;
        }
        p[label.index()] += g;
        Opinion(p).smoothed()
    }

    /// A modality's result: its scores, or its label and confidence when all scores are zero;
    /// uniform when it gave no advice.
    pub fn from_recognition(recognition: Option<&Recognition>) -> Opinion {
        match recognition {
            Some(r) if r.label.is_advice() => {
                if r.scores.iter().any(|s| s.is_finite() && *s > 0.0) {
                    Opinion::from_scores(&r.scores)
                } else {
                    Opinion::from_cue(r.label, r.confidence)
                }
            }
            _ => Opinion::uniform(),
        }
    }

    fn smoothed(self) -> Opinion {
        Opinion(
            self.0
                .map(|p| (1.0 - SMOOTHING) * p + SMOOTHING / LABELS as f64),
        )
    }

    pub fn probability(&self, label: Label) -> f64 {
        self.0[label.index()]
    }
}

/// The Independent Opinion Pool of two opinions: their normalised product.
pub fn independent_opinion_pool(speech: &Opinion, gesture: &Opinion) -> Opinion {
    let mut p = [0.0; LABELS];
    for (i, pi) in p.iter_mut().enumerate() {
        *pi = speech.0[i] * gesture.0[i];
    }
    let sum: f64 = p.iter().sum();
    if sum > 0.0 && sum.is_finite() {
        Opinion(p.map(|x| x / sum))
    } else {
        Opinion::uniform()
    }
}

/// The most probable advice class of a pooled opinion and its probability as the confidence.
/// Ties go to the speech label, then the gesture label, then the first in [`Label::ADVICE`].
pub fn decide(pooled: &Opinion, preferred: [Option<Label>; 2]) -> (Label, Confidence) {
    let best = Label::ADVICE
        .into_iter()
        .map(|l| pooled.probability(l))
        .fold(0.0f64, f64::max);
    let label = preferred
        .into_iter()
        .flatten()
        .chain(Label::ADVICE)
        .find(|l| l.is_advice() && pooled.probability(*l) == best)
        .expect("the maximum is attained by some advice class");
    (label, Confidence::clamped(best))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn conf(c: f64) -> Confidence {
        Confidence::new(c).unwrap()
    }

    #[test]
    fn agreeing_opinions_strengthen_each_other() {
        let a = Opinion::from_cue(Label::GET, conf(0.6));
        let v = Opinion::from_cue(Label::GET, conf(0.6));
        let (l, c) = decide(&independent_opinion_pool(&a, &v), [None, None]);
        assert_eq!(l, Label::GET);
        assert!(c.value() > a.probability(Label::GET));
        assert!(c.value() > 0.9, "{c:?}");
    }

    #[test]
    fn conflicting_opinions_go_to_the_more_confident() {
        let a = Opinion::from_cue(Label::GO_LEFT, conf(0.9));
        let v = Opinion::from_cue(Label::DROP, conf(0.5));
        let (l, c) = decide(
            &independent_opinion_pool(&a, &v),
            [Some(Label::GO_LEFT), None],
        );
        assert_eq!(l, Label::GO_LEFT);
        assert!(c.value() < a.probability(Label::GO_LEFT));
    }

    #[test]
    fn a_modality_without_advice_is_uniform_and_leaves_the_other_unchanged() {
        let v = Opinion::from_scores(&[0.0, 0.0, 0.0, 4.0, 0.0, 0.0, 0.0, 1.0]);
        for none in [
            Opinion::from_recognition(None),
            Opinion::from_cue(Label::Still, conf(1.0)),
        ] {
            assert_eq!(none, Opinion::uniform());
            let pooled = independent_opinion_pool(&none, &v);
            for l in Label::GESTURE {
                assert!((pooled.probability(l) - v.probability(l)).abs() < 1e-12);
            }
            let (l, c) = decide(&pooled, [None, None]);
            assert_eq!(l, Label::GET);
            assert!((c.value() - 0.8).abs() < 0.01);
        }
    }

    #[test]
    fn speech_scores_without_mass_on_still_overrule_a_still_majority() {
        // Gesture window: 3 × still, 2 × clean; speech: mostly clean.
        let v = Opinion::from_scores(&[0.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 3.0]);
        let a = Opinion::from_scores(&[0.1, 0.1, 0.1, 0.1, 0.1, 0.9, 0.1, 0.0]);
        let pooled = independent_opinion_pool(&a, &v);
        assert!(pooled.probability(Label::Still) < 0.01);
        assert_eq!(decide(&pooled, [None, None]).0, Label::CLEAN);
    }

    #[test]
    fn certain_conflict_still_pools_and_breaks_the_tie_for_speech() {
        let a = Opinion::from_cue(Label::ABORT, conf(1.0));
        let v = Opinion::from_cue(Label::CLEAN, conf(1.0));
        let pooled = independent_opinion_pool(&a, &v);
        let (l, c) = decide(&pooled, [Some(Label::ABORT), Some(Label::CLEAN)]);
        assert_eq!(l, Label::ABORT);
        assert!((c.value() - 0.5).abs() < 1e-3);
    }

    #[test]
    fn bad_scores_do_not_poison_the_pool() {
        let a = Opinion::from_scores(&[f64::NAN, -1.0, f64::INFINITY, 1.0, 0.0, 0.0, 0.0, 0.0]);
        let (l, _) = decide(&a, [None, None]);
        assert_eq!(l, Label::GET);
        assert_eq!(Opinion::from_scores(&[0.0; 8]), Opinion::uniform());
    }

    proptest! {
        #[test]
        fn pooled_opinions_are_distributions(
            a in proptest::array::uniform8(0.0..10.0f64),
            v in proptest::array::uniform8(0.0..10.0f64),
        ) {
            let p = independent_opinion_pool(&Opinion::from_scores(&a), &Opinion::from_scores(&v));
            let sum: f64 = p.0.iter().sum();
            prop_assert!((sum - 1.0).abs() < 1e-9);
            prop_assert!(p.0.iter().all(|x| (0.0..=1.0).contains(x)));
        }
    }
}
