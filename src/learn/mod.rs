//! Tabular SARSA with ε-greedy selection and policy shaping (SPEC §2, paper §III).

mod qtable;

pub use qtable::{QTable, QTableError};

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::advice::Advice;
use crate::world::{Action, Outcome, State, World, WorldParams};

/// Learning parameters, defaults from the paper (§III and §V).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LearnParams {
    /// Learning rate α.
    pub alpha: f64,
    /// Discount factor γ.
    pub gamma: f64,
    /// Exploration rate ε of ε-greedy selection.
    pub epsilon: f64,
    /// Advice is followed only when its confidence exceeds θmin.
    pub theta_min: f64,
}

impl Default for LearnParams {
    fn default() -> Self {
        LearnParams {
            alpha: 0.3,
            gamma: 0.9,
            epsilon: 0.1,
            theta_min: 0.25,
        }
    }
}

/// A parameter outside its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{name} = {value} is out of range: expected {expected}")]
pub struct InvalidParam {
    pub name: &'static str,
    pub value: f64,
    pub expected: &'static str,
}

impl LearnParams {
    /// Checks every parameter once, at construction of a learner.
    pub fn validate(&self) -> Result<(), InvalidParam> {
        let check = |name, value: f64, lo: f64, hi: f64, expected| {
            if value.is_finite() && (lo..=hi).contains(&value) {
                Ok(())
            } else {
                Err(InvalidParam {
                    name,
                    value,
                    expected,
                })
            }
        };
        check("alpha", self.alpha, 0.0, 1.0, "0 <= alpha <= 1")?;
        check("gamma", self.gamma, 0.0, 1.0, "0 <= gamma <= 1")?;
        check("epsilon", self.epsilon, 0.0, 1.0, "0 <= epsilon <= 1")?;
        check("theta_min", self.theta_min, 0.0, 1.0, "0 <= theta_min <= 1")
    }
}

/// The action chosen for a step and whether advice chose it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Choice {
    pub action: Action,
    pub advised: bool,
}

/// The SARSA learner: a Q-table and its parameters. It draws nothing itself; every random
/// choice comes from the generator passed in.
#[derive(Clone, Debug, PartialEq)]
pub struct Sarsa {
    pub params: LearnParams,
    pub q: QTable,
}

impl Sarsa {
    pub fn new(params: LearnParams) -> Result<Sarsa, InvalidParam> {
        params.validate()?;
        Ok(Sarsa {
            params,
            q: QTable::zeros(),
        })
    }

    /// ε-greedy: a uniformly random action with probability ε, otherwise a greedy one (ties
    /// broken uniformly at random, so an untrained table explores evenly).
    pub fn epsilon_greedy<R: Rng + ?Sized>(&self, state: State, rng: &mut R) -> Action {
        if rng.random::<f64>() < self.params.epsilon {
            return Action::ALL[rng.random_range(0..Action::COUNT)];
        }
        // One pass: the best value and the set of actions that share it, as a bit mask.
        let row = self.q.row(state);
        let (mut best, mut ties) = (row[0], 1u8);
        for (i, &v) in row.iter().enumerate().skip(1) {
            if v > best {
                best = v;
                ties = 1 << i;
            } else if v == best {
                ties |= 1 << i;
            }
        }
        let n = ties.count_ones();
        if n > 1 {
            for _ in 0..rng.random_range(0..n) {
                ties &= ties - 1; // drop the lowest tied action
            }
        }
        Action::ALL[ties.trailing_zeros() as usize]
    }

    /// Policy shaping: follow `advice` when its confidence exceeds θmin, otherwise keep the
    /// ε-greedy `proposed` action.
    pub fn shape(&self, proposed: Action, advice: Option<&Advice>) -> Choice {
        match advice.filter(|a| a.passes(self.params.theta_min)) {
            Some(a) => Choice {
                action: a.label.action().expect("passing advice is an advice class"),
                advised: true,
            },
            None => Choice {
                action: proposed,
                advised: false,
            },
        }
    }

    /// The SARSA update of Q(s, a) towards r + γ Q(s', a'), with `next` = (s', a') the action
    /// actually taken next, or `None` when the step ended the episode.
    pub fn update(
        &mut self,
        state: State,
        action: Action,
        reward: f64,
        next: Option<(State, Action)>,
    ) {
        let target = match next {
            Some((s, a)) => reward + self.params.gamma * self.q.get(s, a),
            None => reward,
        };
        let q = self.q.get_mut(state, action);
        *q += self.params.alpha * (target - *q);
    }
}

/// Follows the greedy action of `q` (first best on ties) from `start` until the episode ends.
pub fn greedy_rollout(
    q: &QTable,
    params: WorldParams,
    start: State,
) -> (Vec<Action>, Option<Outcome>) {
    let mut world = World::new(params);
    let mut s = world.reset_to(start);
    let mut actions = Vec::new();
    for _ in 0..params.max_steps {
        let row = q.row(s);
        let best = (0..row.len())
            .max_by(|&a, &b| row[a].total_cmp(&row[b]).then(b.cmp(&a)))
            .expect("seven actions");
        let a = Action::ALL[best];
        actions.push(a);
        let step = world.step(a);
        s = step.state;
        if step.done() {
            return (actions, step.outcome());
        }
    }
    (actions, None)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::advice::{Confidence, Label, Modality};
    use crate::world::Side;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn defaults_are_the_papers() {
        let p = LearnParams::default();
        assert_eq!(
            (p.alpha, p.gamma, p.epsilon, p.theta_min),
            (0.3, 0.9, 0.1, 0.25)
        );
        assert!(LearnParams { alpha: 1.5, ..p }.validate().is_err());
    }

    #[test]
    fn greedy_picks_the_best_action_and_explores_with_epsilon() {
        let s = State::start(Side::Left);
        let mut agent = Sarsa::new(LearnParams {
            epsilon: 0.0,
            ..LearnParams::default()
        })
        .unwrap();
        *agent.q.get_mut(s, Action::Get) = 0.5;
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        assert!((0..100).all(|_| agent.epsilon_greedy(s, &mut rng) == Action::Get));
        agent.params.epsilon = 1.0;
        let seen: std::collections::HashSet<_> = (0..500)
            .map(|_| agent.epsilon_greedy(s, &mut rng))
            .collect();
        assert_eq!(seen.len(), 7);
    }

    #[test]
    fn advice_above_threshold_replaces_the_proposal() {
        let agent = Sarsa::new(LearnParams::default()).unwrap();
        let weak = Advice::new(
            Label::CLEAN,
            Confidence::new(0.2).unwrap(),
            Modality::Speech,
        );
        let strong = Advice::new(
            Label::CLEAN,
            Confidence::new(0.3).unwrap(),
            Modality::Speech,
        );
        assert_eq!(
            agent.shape(Action::GoLeft, Some(&weak)),
            Choice {
                action: Action::GoLeft,
                advised: false
            }
        );
        assert_eq!(
            agent.shape(Action::GoLeft, Some(&strong)),
            Choice {
                action: Action::Clean,
                advised: true
            }
        );
    }

    #[test]
    fn update_moves_q_towards_the_sarsa_target() {
        let s = State::start(Side::Left);
        let t = s.apply(Action::Get).unwrap();
        let mut agent = Sarsa::new(LearnParams::default()).unwrap();
        *agent.q.get_mut(t, Action::GoRight) = 1.0;
        agent.update(s, Action::Get, -0.01, Some((t, Action::GoRight)));
        let expected = 0.3 * (-0.01 + 0.9 * 1.0);
        assert!((agent.q.get(s, Action::Get) - expected).abs() < 1e-12);
        agent.update(t, Action::Abort, -1.0, None);
        assert!((agent.q.get(t, Action::Abort) + 0.3).abs() < 1e-12);
    }
}
