//! Simulated trainers: who advises the agent in an experiment, and how well (SPEC §2).

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::advice::{Advice, Confidence, Label, Modality};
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

/// With probability `p`, the shortest-path action with confidence 1.
pub struct OracleTrainer {
    pub p: f64,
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
