//! Simulated trainers: who advises the agent in an experiment, and how well (SPEC §2).

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::advice::{Advice, Confidence, Label, Modality, Recognition};
use crate::world::{Oracle, State};

/// A simulated trainer. It holds no state of its own: every draw comes from `rng`, so one
/// trainer serves all agents of a condition at once.
pub trait Trainer: Send + Sync {
    /// Advice for the step about to be taken in `state`, or `None` for no advice.
    fn advise(&self, state: State, rng: &mut ChaCha8Rng) -> Option<Advice>;
}

/// No advice at all: autonomous SARSA.
pub struct Autonomous;

impl Trainer for Autonomous {
    fn advise(&self, _: State, _: &mut ChaCha8Rng) -> Option<Advice> {
        None
    }
}

/// How often a simulated trainer advises a step when a condition does not say (`p=`).
pub const DEFAULT_ADVICE_RATE: f64 = 0.3;

/// With probability `p`, the shortest-path action with confidence 1.
pub struct OracleTrainer {
    pub p: f64,
}

impl Default for OracleTrainer {
    fn default() -> Self {
        OracleTrainer {
            p: DEFAULT_ADVICE_RATE,
        }
    }
}

impl Trainer for OracleTrainer {
    fn advise(&self, state: State, rng: &mut ChaCha8Rng) -> Option<Advice> {
        if rng.random::<f64>() >= self.p {
            return None;
        }
        let action = Oracle::get().action(state)?;
        Some(Advice::new(
            Label::from(action),
            Confidence::ONE,
            Modality::Simulated,
        ))
    }
}

/// With probability `p`, the shortest-path action, replaced with probability `q` by a random
/// other label; right labels get a confidence drawn from `right`, wrong ones from `wrong`.
pub struct NoisyTrainer {
    pub p: f64,
    pub q: f64,
    pub right: (f64, f64),
    pub wrong: (f64, f64),
}

impl Default for NoisyTrainer {
    fn default() -> Self {
        NoisyTrainer {
            p: DEFAULT_ADVICE_RATE,
            q: 0.3,
            right: (0.5, 1.0),
            wrong: (0.0, 0.5),
        }
    }
}

fn draw(rng: &mut ChaCha8Rng, (lo, hi): (f64, f64)) -> Confidence {
    Confidence::clamped(lo + (hi - lo) * rng.random::<f64>())
}

impl Trainer for NoisyTrainer {
    fn advise(&self, state: State, rng: &mut ChaCha8Rng) -> Option<Advice> {
        if rng.random::<f64>() >= self.p {
            return None;
        }
        let right = Label::from(Oracle::get().action(state)?);
        let (label, confidence) = if rng.random::<f64>() < self.q {
            let others: Vec<Label> = Label::ADVICE.into_iter().filter(|&l| l != right).collect();
            let label = others[rng.random_range(0..others.len())];
            (label, draw(rng, self.wrong))
        } else {
            (right, draw(rng, self.right))
        };
        Some(Advice::new(label, confidence, Modality::Simulated))
    }
}

/// Recognitions of recorded advice, grouped by the class the trainer meant (SPEC §2: "a random
/// repetition of that class is recognised, and the recognised label and confidence reach the
/// robot, which may be wrong").
#[derive(Clone, Debug, Default)]
pub struct RecognitionPool {
    by_class: Vec<Vec<Recognition>>,
}

impl RecognitionPool {
    /// A pool from (meant class, recognition) pairs.
    pub fn new(items: impl IntoIterator<Item = (Label, Recognition)>) -> RecognitionPool {
        let mut by_class = vec![Vec::new(); Label::GESTURE.len()];
        for (label, r) in items {
            by_class[label.index()].push(r);
        }
        RecognitionPool { by_class }
    }

    /// Classes with no recording.
    pub fn missing(&self) -> Vec<Label> {
        Label::ADVICE
            .into_iter()
            .filter(|l| self.by_class[l.index()].is_empty())
            .collect()
    }

    /// The recognitions of the recordings of one class.
    pub fn class(&self, label: Label) -> &[Recognition] {
        &self.by_class[label.index()]
    }

    /// A random repetition of `label`.
    pub fn draw(&self, label: Label, rng: &mut ChaCha8Rng) -> Option<&Recognition> {
        let reps = &self.by_class[label.index()];
        (!reps.is_empty()).then(|| &reps[rng.random_range(0..reps.len())])
    }
}

/// How the two recognitions of one moment become one advice (speech, gesture → fused).
pub type FuseFn =
    dyn Fn(Option<&Recognition>, Option<&Recognition>) -> Option<Advice> + Send + Sync;

/// A trainer whose advice reaches the robot through recordings: with probability `p` it means
/// the shortest-path action, and a random repetition of that class is recognised by each
/// channel it uses; `fuse` turns the channels' recognitions into the advice the robot gets.
pub struct RecordedTrainer {
    pub p: f64,
    pub speech: Option<RecognitionPool>,
    pub gesture: Option<RecognitionPool>,
    pub fuse: Box<FuseFn>,
}

impl Trainer for RecordedTrainer {
    fn advise(&self, state: State, rng: &mut ChaCha8Rng) -> Option<Advice> {
        if rng.random::<f64>() >= self.p {
            return None;
        }
        let meant = Label::from(Oracle::get().action(state)?);
        let speech = self.speech.as_ref().and_then(|p| p.draw(meant, rng));
        let gesture = self.gesture.as_ref().and_then(|p| p.draw(meant, rng));
        (self.fuse)(speech, gesture)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::Side;
    use rand::SeedableRng;

    #[test]
    fn the_oracle_advises_about_p_of_the_steps_with_the_shortest_path_action() {
        let t = OracleTrainer { p: 0.3 };
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let s = State::start(Side::Left);
        let advice: Vec<_> = (0..10_000).filter_map(|_| t.advise(s, &mut rng)).collect();
        assert!((2800..3200).contains(&advice.len()), "{}", advice.len());
        assert!(advice
            .iter()
            .all(|a| a.label == Label::Get && a.confidence == Confidence::ONE));
    }

    #[test]
    fn the_noisy_trainer_mislabels_about_q_of_its_advice_with_the_wrong_confidences() {
        let t = NoisyTrainer {
            p: 1.0,
            q: 0.25,
            right: (0.6, 1.0),
            wrong: (0.0, 0.4),
        };
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let s = State::start(Side::Left);
        let advice: Vec<_> = (0..4000).filter_map(|_| t.advise(s, &mut rng)).collect();
        let wrong: Vec<_> = advice.iter().filter(|a| a.label != Label::Get).collect();
        assert!((900..1100).contains(&wrong.len()), "{}", wrong.len());
        assert!(wrong.iter().all(|a| a.confidence.value() <= 0.4));
        assert!(advice
            .iter()
            .filter(|a| a.label == Label::Get)
            .all(|a| a.confidence.value() >= 0.6));
    }
}

#[cfg(test)]
mod recorded_tests {
    use super::*;
    use crate::world::Side;
    use rand::SeedableRng;

    fn rec(label: Label, c: f64) -> Recognition {
        let mut scores = [0.0; 8];
        scores[label.index()] = c;
        Recognition {
            label,
            confidence: Confidence::new(c).unwrap(),
            scores,
        }
    }

    #[test]
    fn recorded_advice_is_what_the_drawn_repetition_was_recognised_as() {
        // Every "get" recording is misrecognised as "drop" with 0.6; the trainer relays it.
        let pool = RecognitionPool::new(Label::ADVICE.into_iter().map(|l| {
            (
                l,
                if l == Label::Get {
                    rec(Label::Drop, 0.6)
                } else {
                    rec(l, 0.9)
                },
            )
        }));
        assert!(pool.missing().is_empty());
        let t = RecordedTrainer {
            p: 1.0,
            speech: Some(pool),
            gesture: None,
            fuse: Box::new(|s, _| s.and_then(|r| r.advice(Modality::Speech))),
        };
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let a = t.advise(State::start(Side::Left), &mut rng).unwrap();
        assert_eq!((a.label, a.confidence.value()), (Label::Drop, 0.6));
        let pool = RecognitionPool::new([(Label::Get, rec(Label::Get, 1.0))]);
        assert_eq!(pool.missing().len(), 6);
    }
}
