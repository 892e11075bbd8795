//! Simulated trainers: who advises the agent in an experiment, and how well (SPEC §2).

use std::time::Duration;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use serde::{Deserialize, Serialize};

use crate::advice::{Advice, Confidence, Label, Modality, Recognition};
use crate::fusion::{Fuser, Heard, Window};
use crate::world::{Oracle, State};

/// A simulated trainer. It holds no state of its own: every draw comes from `rng`, so one
/// trainer serves all agents of a condition at once.
pub trait Trainer: Send + Sync {
    /// Advice for the step about to be taken in `state` of episode `episode` (0-based), or
    /// `None` for no advice.
    fn advise(&self, state: State, episode: u32, rng: &mut ChaCha8Rng) -> Option<Advice>;

    /// Steps between the state the advice was meant for and the step it reaches the robot.
    fn latency(&self) -> u32 {
        0
    }
}

/// No advice at all: autonomous SARSA.
pub struct Autonomous;

impl Trainer for Autonomous {
    fn advise(&self, _: State, _: u32, _: &mut ChaCha8Rng) -> Option<Advice> {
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
    fn advise(&self, state: State, _: u32, rng: &mut ChaCha8Rng) -> Option<Advice> {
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
    fn advise(&self, state: State, _: u32, rng: &mut ChaCha8Rng) -> Option<Advice> {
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
        self.draw_index(label, rng)
            .map(|i| &self.by_class[label.index()][i])
    }

    /// The index in [`RecognitionPool::class`] of a random repetition of `label`.
    pub fn draw_index(&self, label: Label, rng: &mut ChaCha8Rng) -> Option<usize> {
        let n = self.by_class[label.index()].len();
        (n > 0).then(|| rng.random_range(0..n))
    }
}

/// How a trainer's advice reaches the robot: by one channel or both at once, fused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Way {
    Speech,
    Gesture,
    Both,
}

/// How often a trainer advises as the episodes go by: `rate` at first, halving every
/// `half_life` episodes (a parent's scaffolding fading), never below `floor`; constant without
/// a half-life.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdviceRate {
    pub rate: f64,
    pub half_life: Option<f64>,
    pub floor: f64,
}

impl AdviceRate {
    /// A constant rate.
    pub fn constant(rate: f64) -> AdviceRate {
        AdviceRate {
            rate,
            half_life: None,
            floor: 0.0,
        }
    }

    /// The probability of advice at a step of episode `episode` (0-based).
    pub fn at(&self, episode: u32) -> f64 {
        match self.half_life {
            None => self.rate,
            Some(h) => (self.rate * 0.5f64.powf(f64::from(episode) / h)).max(self.floor),
        }
    }
}

/// A trainer whose advice reaches the robot through recordings: at a step of episode e it
/// advises with probability `rate.at(e)`; it means the shortest-path action, or with
/// probability `wrong` another one; it says or shows it by one of `ways` (weighted), a random
/// repetition of the meant class is recognised by each channel used, and one channel's own
/// recognition, or both fused by `fuser`, is what the robot gets, `latency` steps later.
pub struct RecordedTrainer {
    pub rate: AdviceRate,
    pub wrong: f64,
    /// Each way with its weight (weights need not sum to 1).
    pub ways: Vec<(Way, f64)>,
    pub latency: u32,
    /// Draw the same random numbers at every step, advice or not, and pick each channel's
    /// repetition from its own part of one draw: conditions that differ only in their channels
    /// (the grid's speech, gesture and multimodal) then advise at the same steps and hear the
    /// same repetition of a channel they share, for as long as their agents' episodes keep in
    /// step. Off, the draws of [`RecordedTrainer::advise`] are as they always were (the committed
    /// figures depend on them).
    pub aligned: bool,
    speech: Option<RecognitionPool>,
    gesture: Option<RecognitionPool>,
    fuser: Fuser,
    /// The fused advice of every (speech, gesture) pair of repetitions, per meant class, at
    /// `[class][s · gestures + g]`: pools are finite and fusion (the neuron above all) is the
    /// costliest part of a step, so it is done once here.
    fused: Vec<Vec<Option<Advice>>>,
}

impl RecordedTrainer {
    pub fn new(
        rate: AdviceRate,
        wrong: f64,
        ways: Vec<(Way, f64)>,
        speech: Option<RecognitionPool>,
        gesture: Option<RecognitionPool>,
        fuser: Fuser,
        latency: u32,
    ) -> Self {
        let fused = match (&speech, &gesture) {
            (Some(s), Some(g)) if ways.iter().any(|(w, _)| *w == Way::Both) => Label::GESTURE
                .into_iter()
                .map(|l| {
                    let gs = g.class(l);
                    s.class(l)
                        .iter()
                        .flat_map(|a| gs.iter().map(|v| of_one_step(&fuser, Some(a), Some(v))))
                        .collect()
                })
                .collect(),
            _ => Vec::new(),
        };
        RecordedTrainer {
            rate,
            wrong,
            ways,
            latency,
            aligned: false,
            speech,
            gesture,
            fuser,
            fused,
        }
    }

    /// Advice always by the same way, at a constant rate, never wrong, without delay.
    pub fn single(
        way: Way,
        p: f64,
        speech: Option<RecognitionPool>,
        gesture: Option<RecognitionPool>,
        fuser: Fuser,
    ) -> Self {
        Self::new(
            AdviceRate::constant(p),
            0.0,
            vec![(way, 1.0)],
            speech,
            gesture,
            fuser,
            0,
        )
    }

    fn way(&self, rng: &mut ChaCha8Rng) -> Way {
        if let [(w, _)] = self.ways.as_slice() {
            return *w;
        }
        let total: f64 = self.ways.iter().map(|(_, x)| x).sum();
        let mut u = rng.random::<f64>() * total;
        for &(w, x) in &self.ways {
            if u < x {
                return w;
            }
            u -= x;
        }
        self.ways.last().map_or(Way::Both, |(w, _)| *w)
    }
}

/// The advice of a speech and a gesture recognition drawn for one step: of one moment, so
/// heard by the fusion window at once.
fn of_one_step(
    fuser: &Fuser,
    speech: Option<&Recognition>,
    gesture: Option<&Recognition>,
) -> Option<Advice> {
    let heard = |r: Option<&Recognition>| r.map(|r| Heard::new(*r, Duration::ZERO, ()));
    Window::new()
        .hear_both(fuser, heard(speech), heard(gesture))
        .map(|m| m.advice)
}

impl RecordedTrainer {
    /// [`Trainer::advise`] with aligned draws: three at every step (whether to advise, whether
    /// the advice is wrong, and the repetitions: speech's from the low half of the last, gesture's
    /// from the high half), and one way only.
    fn advise_aligned(&self, state: State, episode: u32, rng: &mut ChaCha8Rng) -> Option<Advice> {
        let (advise, wrong, pick) = (
            rng.random::<f64>(),
            rng.random::<f64>(),
            rng.random::<u64>(),
        );
        if advise >= self.rate.at(episode) {
            return None;
        }
        let best = Label::from(Oracle::get().action(state)?);
        let meant = if wrong < self.wrong {
            let others: Vec<Label> = Label::ADVICE.into_iter().filter(|&l| l != best).collect();
            others[(pick >> 48) as usize % others.len()]
        } else {
            best
        };
        let index = |pool: &Option<RecognitionPool>, bits: u64| {
            let n = pool.as_ref()?.class(meant).len();
            (n > 0).then(|| (bits % n as u64) as usize)
        };
        let (s, g) = (
            index(&self.speech, pick & 0xffff_ffff),
            index(&self.gesture, pick >> 32),
        );
        fn class(pool: &Option<RecognitionPool>, meant: Label, i: usize) -> Option<&Recognition> {
            pool.as_ref().map(|p| &p.class(meant)[i])
        }
        match self.ways.first().map_or(Way::Both, |w| w.0) {
            Way::Speech => class(&self.speech, meant, s?)?.advice(Modality::Speech),
            Way::Gesture => class(&self.gesture, meant, g?)?.advice(Modality::Gesture),
            Way::Both => match (s, g) {
                (Some(s), Some(g)) if !self.fused.is_empty() => {
                    self.fused[meant.index()][s * self.gesture.as_ref()?.class(meant).len() + g]
                }
                (s, g) => of_one_step(
                    &self.fuser,
                    s.and_then(|i| class(&self.speech, meant, i)),
                    g.and_then(|i| class(&self.gesture, meant, i)),
                ),
            },
        }
    }
}

impl Trainer for RecordedTrainer {
    fn advise(&self, state: State, episode: u32, rng: &mut ChaCha8Rng) -> Option<Advice> {
        if self.aligned {
            return self.advise_aligned(state, episode, rng);
        }
        if rng.random::<f64>() >= self.rate.at(episode) {
            return None;
        }
        let best = Label::from(Oracle::get().action(state)?);
        let meant = if self.wrong > 0.0 && rng.random::<f64>() < self.wrong {
            let others: Vec<Label> = Label::ADVICE.into_iter().filter(|&l| l != best).collect();
            others[rng.random_range(0..others.len())]
        } else {
            best
        };
        fn draw<'a>(
            pool: &'a Option<RecognitionPool>,
            meant: Label,
            rng: &mut ChaCha8Rng,
        ) -> Option<(&'a Recognition, usize, usize)> {
            let p = pool.as_ref()?;
            let i = p.draw_index(meant, rng)?;
            let class = p.class(meant);
            Some((&class[i], i, class.len()))
        }
        match self.way(rng) {
            Way::Speech => draw(&self.speech, meant, rng)?.0.advice(Modality::Speech),
            Way::Gesture => draw(&self.gesture, meant, rng)?.0.advice(Modality::Gesture),
            Way::Both => match (
                draw(&self.speech, meant, rng),
                draw(&self.gesture, meant, rng),
            ) {
                (Some((_, s, _)), Some((_, g, gs))) if !self.fused.is_empty() => {
                    self.fused[meant.index()][s * gs + g]
                }
                (s, g) => of_one_step(&self.fuser, s.map(|x| x.0), g.map(|x| x.0)),
            },
        }
    }

    fn latency(&self) -> u32 {
        self.latency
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
        let advice: Vec<_> = (0..10_000)
            .filter_map(|_| t.advise(s, 0, &mut rng))
            .collect();
        assert!((2800..3200).contains(&advice.len()), "{}", advice.len());
        assert!(advice
            .iter()
            .all(|a| a.label == Label::GET && a.confidence == Confidence::ONE));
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
        let advice: Vec<_> = (0..4000).filter_map(|_| t.advise(s, 0, &mut rng)).collect();
        let wrong: Vec<_> = advice.iter().filter(|a| a.label != Label::GET).collect();
        assert!((900..1100).contains(&wrong.len()), "{}", wrong.len());
        assert!(wrong.iter().all(|a| a.confidence.value() <= 0.4));
        assert!(advice
            .iter()
            .filter(|a| a.label == Label::GET)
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
                if l == Label::GET {
                    rec(Label::DROP, 0.6)
                } else {
                    rec(l, 0.9)
                },
            )
        }));
        assert!(pool.missing().is_empty());
        let t = RecordedTrainer::single(
            Way::Speech,
            1.0,
            Some(pool.clone()),
            None,
            Fuser::new(crate::fusion::Method::Model),
        );
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let a = t.advise(State::start(Side::Left), 0, &mut rng).unwrap();
        assert_eq!((a.label, a.confidence.value()), (Label::DROP, 0.6));
        assert_eq!(a.modality, Modality::Speech);
        // Both ways, fused: speech says drop (0.6), gesture get (0.9): the model takes get.
        let right = RecognitionPool::new(Label::ADVICE.into_iter().map(|l| (l, rec(l, 0.9))));
        let t = RecordedTrainer::single(
            Way::Both,
            1.0,
            Some(pool.clone()),
            Some(right.clone()),
            Fuser::new(crate::fusion::Method::Model),
        );
        let a = t.advise(State::start(Side::Left), 0, &mut rng).unwrap();
        assert_eq!((a.label, a.modality), (Label::GET, Modality::Fused));
        let pool = RecognitionPool::new([(Label::GET, rec(Label::GET, 1.0))]);
        assert_eq!(pool.missing().len(), 6);
    }

    #[test]
    fn aligned_trainers_advise_at_the_same_steps_with_the_same_repetition() {
        // Speech recordings: a different confidence for each of ten repetitions per class.
        let speech = RecognitionPool::new(
            Label::ADVICE
                .into_iter()
                .flat_map(|l| (0..10).map(move |k| (l, rec(l, 0.5 + 0.05 * f64::from(k))))),
        );
        let gesture = RecognitionPool::new(Label::ADVICE.into_iter().map(|l| (l, rec(l, 0.9))));
        let make = |way| {
            let mut t = RecordedTrainer::single(
                way,
                0.3,
                Some(speech.clone()),
                Some(gesture.clone()),
                Fuser::new(crate::fusion::Method::Model),
            );
            t.aligned = true;
            t
        };
        let (alone, both) = (make(Way::Speech), make(Way::Both));
        let (mut r1, mut r2) = (ChaCha8Rng::seed_from_u64(4), ChaCha8Rng::seed_from_u64(4));
        let s = State::start(Side::Left);
        let mut advised = 0;
        for _ in 0..1000 {
            let (a, b) = (alone.advise(s, 0, &mut r1), both.advise(s, 0, &mut r2));
            assert_eq!(a.is_some(), b.is_some());
            if let (Some(a), Some(b)) = (a, b) {
                // The fused confidence is a function of the speech repetition heard alone.
                let expect = crate::fusion::model::model_confidence(
                    crate::fusion::model::Case::Agree,
                    a.confidence.value(),
                    0.9,
                );
                assert!((b.confidence.value() - expect).abs() < 1e-12);
                advised += 1;
            }
        }
        assert!((250..350).contains(&advised), "{advised}");
    }

    #[test]
    fn a_profile_trainer_is_wrong_mixes_ways_and_fades_as_configured() {
        let right = RecognitionPool::new(Label::ADVICE.into_iter().map(|l| (l, rec(l, 0.9))));
        let t = RecordedTrainer::new(
            AdviceRate {
                rate: 1.0,
                half_life: Some(10.0),
                floor: 0.1,
            },
            0.2,
            vec![(Way::Speech, 3.0), (Way::Gesture, 1.0)],
            Some(right.clone()),
            Some(right),
            Fuser::new(crate::fusion::Method::Model),
            2,
        );
        assert_eq!(t.rate.at(0), 1.0);
        assert!((t.rate.at(10) - 0.5).abs() < 1e-12);
        assert_eq!(t.rate.at(1000), 0.1);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let s = State::start(Side::Left);
        let advice: Vec<_> = (0..4000).filter_map(|_| t.advise(s, 0, &mut rng)).collect();
        assert_eq!(advice.len(), 4000);
        let wrong = advice.iter().filter(|a| a.label != Label::GET).count();
        assert!((700..900).contains(&wrong), "{wrong}");
        let speech = advice
            .iter()
            .filter(|a| a.modality == Modality::Speech)
            .count();
        assert!((2850..3150).contains(&speech), "{speech}");
        let late = (0..4000)
            .filter_map(|_| t.advise(s, 1000, &mut rng))
            .count();
        assert!((300..500).contains(&late), "{late}");
        assert_eq!(t.latency(), 2);
    }
}
