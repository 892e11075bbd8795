//! Reliability-weighted fusion (beyond the paper): each channel's vote counts as much as its own
//! evaluation says it can be trusted. A channel is described by what it did on recordings whose
//! class is known — its confusion matrix (Fig. 7) and how confident it was when right and when
//! wrong — and the two channels' results are combined as independent evidence about the class
//! the trainer meant:
//!
//! P(m | A, V) ∝ P_A(λA, γA | m) · P_V(λV, γV | m),   P_c(λ, γ | m) = C_c[m][λ] · f_c(γ | λ = m)
//!
//! with C_c the row-normalised confusion matrix and f_c the histogram of the channel's
//! confidences among its right (λ = m) or its wrong (λ ≠ m) answers. The label is the most
//! probable advice class, the confidence the square of its lead over the runner-up: a channel
//! that is often wrong, or whose confidence says little, moves the posterior little.

use serde::{Deserialize, Serialize};

use crate::advice::{Confidence, Label, Recognition};

const LABELS: usize = Label::GESTURE.len();
const CLASSES: usize = Label::ADVICE.len();

/// Confidence histogram bins on [0, 1] (the last one closed).
pub const BINS: usize = 5;

/// One observation's worth of a prior is added to counts before normalising (spread evenly over
/// a confusion row's cells): a confusion never seen is unlikely, not impossible, and twenty
/// right answers out of twenty still say the channel is nearly always right.
const PRIOR_COUNT: f64 = 1.0;

/// What a channel did on an evaluation set: counts, from which the probabilities are derived.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// `[meant][recognised]`, meant an advice class, recognised any of the eight labels.
    pub confusion: [[u32; LABELS]; CLASSES],
    /// Confidences of the right answers, by bin.
    pub right: [u32; BINS],
    /// Confidences of the wrong answers (another label, or `still`), by bin.
    pub wrong: [u32; BINS],
}

impl Evaluation {
    /// The evaluation of (meant class, recognition) pairs; a meant `still` is left out (a
    /// trainer advising never means it).
    pub fn of(items: impl IntoIterator<Item = (Label, Recognition)>) -> Evaluation {
        let mut e = Evaluation::default();
        for (meant, r) in items {
            if !meant.is_advice() {
                continue;
            }
            e.confusion[meant.index()][r.label.index()] += 1;
            let bins = if r.label == meant {
                &mut e.right
            } else {
                &mut e.wrong
            };
            bins[bin(r.confidence)] += 1;
        }
        e
    }

    /// Share of the answers that were right.
    pub fn accuracy(&self) -> f64 {
        let all: u32 = self.confusion.iter().flatten().sum();
        let right: u32 = (0..CLASSES).map(|m| self.confusion[m][m]).sum();
        f64::from(right) / f64::from(all.max(1))
    }
}

fn bin(c: Confidence) -> usize {
    ((c.value() * BINS as f64) as usize).min(BINS - 1)
}

fn normalised<const N: usize>(counts: &[u32; N]) -> [f64; N] {
    shrunk(counts, &[1.0 / N as f64; N])
}

/// Counts with one observation's worth of `prior` (a distribution) added, normalised.
fn shrunk<const N: usize>(counts: &[u32; N], prior: &[f64; N]) -> [f64; N] {
    let total: f64 = counts.iter().map(|&c| f64::from(c)).sum::<f64>() + PRIOR_COUNT;
    std::array::from_fn(|i| (f64::from(counts[i]) + PRIOR_COUNT * prior[i]) / total)
}

/// One channel's likelihoods, derived once from its [`Evaluation`].
#[derive(Clone, Debug, PartialEq)]
struct Channel {
    /// P(recognised | meant).
    confusion: [[f64; LABELS]; CLASSES],
    right: [f64; BINS],
    wrong: [f64; BINS],
}

impl Channel {
    fn new(e: &Evaluation) -> Channel {
        // The right and the wrong answers' confidences are each shrunk towards those of all
        // answers: a channel never seen wrong has no evidence that its wrong answers would be
        // less sure, so its confidence then says nothing either way.
        let all: [u32; BINS] = std::array::from_fn(|i| e.right[i] + e.wrong[i]);
        let all = normalised(&all);
        Channel {
            confusion: e.confusion.map(|row| normalised(&row)),
            right: shrunk(&e.right, &all),
            wrong: shrunk(&e.wrong, &all),
        }
    }

    /// P(λ, γ | m): how likely this result is when the trainer meant `meant`.
    fn likelihood(&self, meant: usize, r: &Recognition) -> f64 {
        let l = r.label.index();
        let density = if l == meant { &self.right } else { &self.wrong };
        self.confusion[meant][l] * density[bin(r.confidence)]
    }
}

/// The two channels' evaluations, and the likelihoods fusion uses.
#[derive(Clone, Debug, PartialEq)]
pub struct Reliability {
    speech: Evaluation,
    gesture: Evaluation,
    channels: [Channel; 2],
}

/// The file form of a [`Reliability`]: the evaluations only.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReliabilityFile {
    pub format_version: u32,
    pub speech: Evaluation,
    pub gesture: Evaluation,
}

/// The format of [`ReliabilityFile`].
pub const FORMAT_VERSION: u32 = 1;

impl Reliability {
    pub fn new(speech: Evaluation, gesture: Evaluation) -> Reliability {
        let channels = [Channel::new(&speech), Channel::new(&gesture)];
        Reliability {
            speech,
            gesture,
            channels,
        }
    }

    pub fn speech(&self) -> &Evaluation {
        &self.speech
    }

    pub fn gesture(&self) -> &Evaluation {
        &self.gesture
    }

    /// The posterior over the seven advice classes given each channel's result (`None`: that
    /// channel said nothing, no evidence); `None` when neither gave advice.
    pub fn posterior(
        &self,
        speech: Option<&Recognition>,
        gesture: Option<&Recognition>,
    ) -> Option<[f64; CLASSES]> {
        let advises = |r: Option<&Recognition>| r.is_some_and(|r| r.label.is_advice());
        if !advises(speech) && !advises(gesture) {
            return None;
        }
        let mut p = [1.0 / CLASSES as f64; CLASSES];
        for (channel, r) in self.channels.iter().zip([speech, gesture]) {
            if let Some(r) = r {
                for (m, pm) in p.iter_mut().enumerate() {
                    *pm *= channel.likelihood(m, r);
                }
            }
        }
        let sum: f64 = p.iter().sum();
        Some(p.map(|x| x / sum))
    }

    /// The most probable advice class, with the square of its lead over the runner-up
    /// (posterior probabilities) as the confidence: advice passes the paper's θmin = 0.25 when
    /// its label is at least 0.5 more probable than any other, e.g. 0.75 against 0.25.
    /// Following wrong advice costs the learner more than a step without advice, so a conflict
    /// the evidence cannot settle is better left out (docs/fusion.md: the lead and its square
    /// measured on the grid). Ties go to the speech label, then the gesture label, then the
    /// first in [`Label::ADVICE`].
    pub fn fuse(
        &self,
        speech: Option<&Recognition>,
        gesture: Option<&Recognition>,
    ) -> Option<(Label, Confidence)> {
        let p = self.posterior(speech, gesture)?;
        let best = p.iter().copied().fold(0.0f64, f64::max);
        let mut sorted = p;
        sorted.sort_by(|a, b| b.total_cmp(a));
        let lead = sorted[0] - sorted[1];
        let label = [speech, gesture]
            .into_iter()
            .flatten()
            .map(|r| r.label)
            .chain(Label::ADVICE)
            .find(|l| l.is_advice() && p[l.index()] == best)
            .expect("the maximum is attained by some advice class");
        Some((label, Confidence::clamped(lead * lead)))
    }

    pub fn to_file(&self) -> ReliabilityFile {
        ReliabilityFile {
            format_version: FORMAT_VERSION,
            speech: self.speech.clone(),
            gesture: self.gesture.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn rec(label: Label, c: f64) -> Recognition {
        let mut scores = [0.0; LABELS];
        scores[label.index()] = c;
        Recognition {
            label,
            confidence: Confidence::new(c).unwrap(),
            scores,
        }
    }

    /// A channel right `right` times in 10 for every class, its wrong answers spread evenly over
    /// the six other classes, at confidence `conf_right` when right and `conf_wrong` when wrong.
    fn channel(right: usize, conf_right: f64, conf_wrong: f64) -> Evaluation {
        Evaluation::of(Label::ADVICE.into_iter().enumerate().flat_map(|(i, m)| {
            (0..60).map(move |k| {
                if k < 6 * right {
                    (m, rec(m, conf_right))
                } else {
                    (m, rec(Label::ADVICE[(i + 1 + k % 6) % CLASSES], conf_wrong))
                }
            })
        }))
    }

    #[test]
    fn disagreement_goes_to_the_more_reliable_channel_whatever_the_confidences() {
        // Speech right 9 times in 10, gesture 6: both equally confident always.
        let r = Reliability::new(channel(9, 0.9, 0.9), channel(6, 0.9, 0.9));
        let (l, _) = r
            .fuse(Some(&rec(Label::GET, 0.9)), Some(&rec(Label::DROP, 0.9)))
            .unwrap();
        assert_eq!(l, Label::GET);
        let r = Reliability::new(channel(6, 0.9, 0.9), channel(9, 0.9, 0.9));
        let (l, _) = r
            .fuse(Some(&rec(Label::GET, 0.9)), Some(&rec(Label::DROP, 0.9)))
            .unwrap();
        assert_eq!(l, Label::DROP);
    }

    #[test]
    fn a_confidence_the_channel_only_has_when_wrong_is_discounted() {
        // Speech is right at 0.9 and wrong at 0.3: a speech result at 0.3 loses to gesture.
        let r = Reliability::new(channel(8, 0.9, 0.3), channel(7, 0.9, 0.9));
        let (l, _) = r
            .fuse(Some(&rec(Label::GET, 0.3)), Some(&rec(Label::DROP, 0.9)))
            .unwrap();
        assert_eq!(l, Label::DROP);
        let (l, _) = r
            .fuse(Some(&rec(Label::GET, 0.9)), Some(&rec(Label::DROP, 0.9)))
            .unwrap();
        assert_eq!(l, Label::GET);
    }

    #[test]
    fn an_unsettled_conflict_is_left_below_the_papers_threshold() {
        // Both channels right 7 times in 10 and as confident when wrong: a conflict is even.
        let r = Reliability::new(channel(7, 0.9, 0.9), channel(7, 0.9, 0.9));
        let (_, c) = r
            .fuse(Some(&rec(Label::GET, 0.9)), Some(&rec(Label::DROP, 0.9)))
            .unwrap();
        assert!(c.value() < 0.25, "{c:?}");
        let (_, c) = r
            .fuse(Some(&rec(Label::GET, 0.9)), Some(&rec(Label::GET, 0.9)))
            .unwrap();
        assert!(c.value() > 0.9, "{c:?}");
    }

    #[test]
    fn agreement_is_more_certain_than_either_alone_and_nothing_is_none() {
        let r = Reliability::new(channel(7, 0.9, 0.9), channel(7, 0.9, 0.9));
        let s = rec(Label::CLEAN, 0.9);
        let alone = r.fuse(Some(&s), None).unwrap().1.value();
        let both = r.fuse(Some(&s), Some(&s)).unwrap().1.value();
        assert!(both > alone && alone > 0.25, "{alone} {both}");
        assert!(r.fuse(None, None).is_none());
        assert!(r.fuse(None, Some(&rec(Label::Still, 1.0))).is_none());
        // A channel with no evaluation at all knows nothing: the other one decides.
        let blind = Reliability::new(Evaluation::default(), channel(7, 0.9, 0.9));
        let (l, _) = blind
            .fuse(Some(&rec(Label::GET, 1.0)), Some(&rec(Label::DROP, 0.9)))
            .unwrap();
        assert_eq!(l, Label::DROP);
    }

    proptest! {
        #[test]
        fn the_posterior_is_a_distribution(
            a in 0usize..7, v in 0usize..8, ca in 0.0..=1.0f64, cv in 0.0..=1.0f64,
            right_a in 0usize..=10, right_v in 0usize..=10,
        ) {
            let r = Reliability::new(channel(right_a, 0.8, 0.4), channel(right_v, 0.9, 0.5));
            let p = r
                .posterior(Some(&rec(Label::ADVICE[a], ca)), Some(&rec(Label::GESTURE[v], cv)))
                .unwrap();
            prop_assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-9);
            prop_assert!(p.iter().all(|x| (0.0..=1.0).contains(x)));
        }
    }
}
