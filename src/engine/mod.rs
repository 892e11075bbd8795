//! The session engine: the one owner of the world and the learner (SPEC §8).
//!
//! Every frontend (the scripted mode, replay, the experiments, the terminal screen) sends it
//! [`Event`]s and reads the [`Record`]s it emits; nothing else changes learning state.

pub mod journal;
pub mod script;
mod session;

pub use session::{JournalOptions, Session, SessionError};

use std::path::PathBuf;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::advice::Advice;
use crate::evidence::Evidence;
use crate::fusion::Method;
use crate::learn::{InvalidParam, LearnParams, Sarsa};
use crate::world::{Action, Outcome, State, World, WorldParams};

/// Every parameter of a session.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    pub world: WorldParams,
    pub learn: LearnParams,
}

impl Params {
    /// Checks every parameter once: the learner's ranges and at least one step an episode.
    pub fn validate(&self) -> Result<(), InvalidParam> {
        self.learn.validate()?;
        if self.world.max_steps == 0 {
            return Err(InvalidParam {
                name: "max_steps",
                value: 0.0,
                expected: "max_steps >= 1",
            });
        }
        Ok(())
    }
}

/// A change of one parameter during a session.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ParamChange {
    Alpha(f64),
    Gamma(f64),
    Epsilon(f64),
    ThetaMin(f64),
    MaxSteps(u32),
    Strict(bool),
    /// How the screen fuses the advice that follows (paper §IV-C); journalled so a replay
    /// shows it, the learner does not read it.
    FusionMethod(Method),
    /// The screen's pause between automatic steps, milliseconds; journalled, not learnt from.
    StepDelayMs(u64),
}

/// What a frontend asks of the engine.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Event {
    /// Advice for the next step, with the evidence it was recognised from (the key, the
    /// utterance and the rule's decision, the gesture, …), kept in the journal.
    Advise {
        advice: Advice,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        evidence: Option<Evidence>,
    },
    /// Perform the robot's next action (the advised one, if advice passed θmin).
    Step,
    /// Run whole episodes without further advice.
    RunEpisodes {
        count: u32,
    },
    Pause,
    Resume,
    Set {
        change: ParamChange,
    },
    /// Save the Q-table (JSON, written atomically).
    Save {
        path: PathBuf,
    },
    /// Replace the Q-table by one saved before; the record keeps the hash that was loaded.
    Load {
        path: PathBuf,
    },
}

/// What the engine did, in order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Record {
    Advice {
        episode: u32,
        step: u32,
        advice: Advice,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        evidence: Option<Evidence>,
        /// Whether its confidence exceeds θmin, so that the next step follows it.
        passed: bool,
    },
    Step {
        episode: u32,
        /// 1 for the first step of an episode.
        step: u32,
        state: State,
        /// The ε-greedy proposal before advice.
        proposed: Action,
        action: Action,
        advised: bool,
        refused: bool,
        reward: f64,
        next_state: State,
        /// The action the robot will perform next unless advised otherwise.
        next_action: Action,
    },
    EpisodeEnd {
        episode: u32,
        reward: f64,
        steps: u32,
        outcome: Outcome,
    },
    Paused,
    Resumed,
    ParamSet {
        change: ParamChange,
    },
    Saved {
        path: PathBuf,
        q_hash: String,
    },
    Loaded {
        path: PathBuf,
        q_hash: String,
    },
    /// An event the engine would not carry out, and why (the session goes on).
    Rejected {
        reason: String,
    },
}

/// The world, the learner and the one random stream that drives them.
#[derive(Clone, Debug)]
pub struct Engine {
    seed: u64,
    params: Params,
    world: World,
    agent: Sarsa,
    rng: ChaCha8Rng,
    state: State,
    proposed: Action,
    /// The last transition (s, a, r), whose update waits for the action actually taken next.
    pending: Option<(State, Action, f64)>,
    advice: Option<Advice>,
    episode: u32,
    step: u32,
    episode_reward: f64,
    paused: bool,
}

impl Engine {
    pub fn new(seed: u64, params: Params) -> Result<Engine, InvalidParam> {
        params.validate()?;
        let agent = Sarsa::new(params.learn)?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut world = World::new(params.world);
        let state = world.reset(&mut rng);
        let proposed = agent.epsilon_greedy(state, &mut rng);
        Ok(Engine {
            seed,
            params,
            world,
            agent,
            rng,
            state,
            proposed,
            pending: None,
            advice: None,
            episode: 0,
            step: 0,
            episode_reward: 0.0,
            paused: false,
        })
    }

    pub fn seed(&self) -> u64 {
        self.seed
    }

    pub fn params(&self) -> Params {
        self.params
    }

    pub fn state(&self) -> State {
        self.state
    }

    /// The action the robot will perform at the next step unless advice overrides it.
    pub fn next_action(&self) -> Action {
        self.proposed
    }

    /// Advice waiting for the next step.
    pub fn pending_advice(&self) -> Option<&Advice> {
        self.advice.as_ref()
    }

    /// Episodes completed so far.
    pub fn episodes(&self) -> u32 {
        self.episode
    }

    /// Steps taken in the current episode.
    pub fn steps_in_episode(&self) -> u32 {
        self.step
    }

    pub fn episode_reward(&self) -> f64 {
        self.episode_reward
    }

    pub fn is_paused(&self) -> bool {
        self.paused
    }

    pub fn learner(&self) -> &Sarsa {
        &self.agent
    }

    /// Carries out one event, passing every record it produces to `sink`, in order.
    pub fn handle<F: FnMut(Record)>(&mut self, event: Event, sink: &mut F) {
        match event {
            Event::Advise { advice, evidence } => {
                let passed = advice.passes(self.params.learn.theta_min);
                self.advice = Some(advice);
                sink(Record::Advice {
                    episode: self.episode,
                    step: self.step,
                    advice,
                    evidence,
                    passed,
                });
            }
            Event::Step => self.step_once(sink),
            Event::RunEpisodes { count } => {
                if self.paused {
                    sink(Record::Rejected {
                        reason: "run_episodes while paused: resume first".to_string(),
                    });
                    return;
                }
                let target = self.episode.saturating_add(count);
                while self.episode < target {
                    self.step_once(sink);
                }
            }
            Event::Pause => {
                self.paused = true;
                sink(Record::Paused);
            }
            Event::Resume => {
                self.paused = false;
                sink(Record::Resumed);
            }
            Event::Set { change } => match self.apply_change(change) {
                Ok(()) => sink(Record::ParamSet { change }),
                Err(e) => sink(Record::Rejected {
                    reason: e.to_string(),
                }),
            },
            Event::Save { path } => match self.agent.q.save(&path) {
                Ok(()) => sink(Record::Saved {
                    path,
                    q_hash: self.agent.q.hash(),
                }),
                Err(e) => sink(Record::Rejected {
                    reason: e.to_string(),
                }),
            },
            Event::Load { path } => match crate::learn::QTable::load(&path) {
                Ok(q) => {
                    self.agent.q = q;
                    sink(Record::Loaded {
                        path,
                        q_hash: self.agent.q.hash(),
                    })
                }
                Err(e) => sink(Record::Rejected {
                    reason: e.to_string(),
                }),
            },
        }
    }

    /// [`Engine::handle`], collecting the records.
    pub fn apply(&mut self, event: Event) -> Vec<Record> {
        let mut out = Vec::new();
        self.handle(event, &mut |r| out.push(r));
        out
    }

    fn apply_change(&mut self, change: ParamChange) -> Result<(), InvalidParam> {
        let mut p = self.params;
        match change {
            ParamChange::Alpha(v) => p.learn.alpha = v,
            ParamChange::Gamma(v) => p.learn.gamma = v,
            ParamChange::Epsilon(v) => p.learn.epsilon = v,
            ParamChange::ThetaMin(v) => p.learn.theta_min = v,
            ParamChange::MaxSteps(v) => p.world.max_steps = v,
            ParamChange::Strict(v) => p.world.strict = v,
            ParamChange::FusionMethod(_) | ParamChange::StepDelayMs(_) => {}
        }
        p.validate()?;
        self.params = p;
        self.agent.params = p.learn;
        self.world.params = p.world;
        Ok(())
    }

    /// One SARSA step with policy shaping (SPEC §2).
    fn step_once<F: FnMut(Record)>(&mut self, sink: &mut F) {
        let advice = self.advice.take();
        let choice = self.agent.shape(self.proposed, advice.as_ref());
        let state = self.state;
        // The previous transition learns from the action actually taken now, advised or not.
        if let Some((s, a, r)) = self.pending.take() {
            self.agent.update(s, a, r, Some((state, choice.action)));
        }
        let step = self.world.step(choice.action);
        self.step += 1;
        self.episode_reward += step.reward;
        let proposed_before = self.proposed;
        if step.terminated {
            self.agent.update(state, choice.action, step.reward, None);
        } else if step.truncated {
            // Truncation is not an end of the task: bootstrap from the action SARSA would take.
            let next = self.agent.epsilon_greedy(step.state, &mut self.rng);
            self.agent
                .update(state, choice.action, step.reward, Some((step.state, next)));
        } else {
            self.pending = Some((state, choice.action, step.reward));
        }
        let (next_state, finished) = if step.done() {
            let ended = (self.episode, self.episode_reward, self.step, step.outcome());
            self.episode += 1;
            self.step = 0;
            self.episode_reward = 0.0;
            (self.world.reset(&mut self.rng), Some(ended))
        } else {
            (step.state, None)
        };
        self.state = next_state;
        self.proposed = self.agent.epsilon_greedy(next_state, &mut self.rng);
        sink(Record::Step {
            episode: finished.map_or(self.episode, |f| f.0),
            step: finished.map_or(self.step, |f| f.2),
            state,
            proposed: proposed_before,
            action: choice.action,
            advised: choice.advised,
            refused: step.refused,
            reward: step.reward,
            next_state: step.state,
            next_action: self.proposed,
        });
        if let Some((episode, reward, steps, Some(outcome))) = finished {
            sink(Record::EpisodeEnd {
                episode,
                reward,
                steps,
                outcome,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::advice::{Confidence, Label, Modality};
    use crate::world::{Oracle, Side};

    fn engine(seed: u64) -> Engine {
        Engine::new(seed, Params::default()).unwrap()
    }

    #[test]
    fn the_next_action_is_known_before_it_is_performed() {
        let mut e = engine(5);
        for _ in 0..50 {
            let announced = e.next_action();
            let recs = e.apply(Event::Step);
            let Record::Step { action, .. } = recs[0] else {
                panic!("first record is the step")
            };
            assert_eq!(action, announced);
        }
    }

    #[test]
    fn advice_above_threshold_is_followed_once_then_consumed() {
        let mut e = engine(1);
        let recs = e.apply(Event::Advise {
            advice: Advice::keystroke(Label::ABORT),
            evidence: None,
        });
        assert!(matches!(recs[0], Record::Advice { passed: true, .. }));
        let recs = e.apply(Event::Step);
        assert!(matches!(
            recs[0],
            Record::Step {
                action: Action::Abort,
                advised: true,
                ..
            }
        ));
        assert!(matches!(
            recs[1],
            Record::EpisodeEnd {
                outcome: Outcome::Failure,
                ..
            }
        ));
        let recs = e.apply(Event::Step);
        assert!(matches!(recs[0], Record::Step { advised: false, .. }));
    }

    #[test]
    fn advice_at_or_below_threshold_is_recorded_but_not_followed() {
        let mut e = engine(2);
        let weak = Advice::new(
            Label::ABORT,
            Confidence::new(0.25).unwrap(),
            Modality::Speech,
        );
        let recs = e.apply(Event::Advise {
            advice: weak,
            evidence: None,
        });
        assert!(matches!(recs[0], Record::Advice { passed: false, .. }));
        let proposed = e.next_action();
        let recs = e.apply(Event::Step);
        assert!(
            matches!(recs[0], Record::Step { action, advised: false, .. } if action == proposed)
        );
    }

    #[test]
    fn the_update_uses_the_action_actually_taken_next() {
        // With ε = 0 and α = 1, Q(s0, a0) becomes r + γ Q(s1, advised) after the next step.
        let params = Params {
            learn: LearnParams {
                alpha: 1.0,
                epsilon: 0.0,
                ..LearnParams::default()
            },
            world: WorldParams {
                start_cup: Some(Side::Left),
                ..WorldParams::default()
            },
        };
        let mut e = Engine::new(0, params).unwrap();
        e.agent.q = crate::learn::QTable::zeros();
        let s0 = e.state();
        e.apply(Event::Advise {
            advice: Advice::keystroke(Label::GET),
            evidence: None,
        });
        e.apply(Event::Step);
        let s1 = e.state();
        *e.agent.q.get_mut(s1, Action::GoRight) = 0.5;
        e.apply(Event::Advise {
            advice: Advice::keystroke(Label::GO_RIGHT),
            evidence: None,
        });
        e.apply(Event::Step);
        let expected = -0.01 + 0.9 * 0.5;
        assert!((e.agent.q.get(s0, Action::Get) - expected).abs() < 1e-12);
    }

    #[test]
    fn oracle_advice_on_every_step_succeeds_in_15_steps() {
        let mut e = engine(9);
        let mut records = Vec::new();
        loop {
            let a = Oracle::get().action(e.state()).unwrap();
            e.handle(
                Event::Advise {
                    advice: Advice::keystroke(Label::from(a)),
                    evidence: None,
                },
                &mut |r| records.push(r),
            );
            e.handle(Event::Step, &mut |r| records.push(r));
            if e.episodes() == 1 {
                break;
            }
        }
        let end = records.last().unwrap();
        assert!(matches!(
            end,
            Record::EpisodeEnd { steps: 15, outcome: Outcome::Success, reward, .. } if (reward - 0.86).abs() < 1e-9
        ));
    }

    #[test]
    fn run_episodes_completes_that_many_and_is_rejected_while_paused() {
        let mut e = engine(3);
        let recs = e.apply(Event::RunEpisodes { count: 4 });
        let ends = recs
            .iter()
            .filter(|r| matches!(r, Record::EpisodeEnd { .. }))
            .count();
        assert_eq!((ends, e.episodes()), (4, 4));
        e.apply(Event::Pause);
        let recs = e.apply(Event::RunEpisodes { count: 1 });
        assert!(matches!(recs[0], Record::Rejected { .. }));
        assert_eq!(e.episodes(), 4);
        e.apply(Event::Resume);
        e.apply(Event::RunEpisodes { count: 1 });
        assert_eq!(e.episodes(), 5);
    }

    #[test]
    fn set_changes_a_parameter_and_rejects_bad_values() {
        let mut e = engine(3);
        let recs = e.apply(Event::Set {
            change: ParamChange::ThetaMin(0.9),
        });
        assert!(matches!(recs[0], Record::ParamSet { .. }));
        assert_eq!(e.params().learn.theta_min, 0.9);
        let recs = e.apply(Event::Set {
            change: ParamChange::Alpha(2.0),
        });
        assert!(matches!(recs[0], Record::Rejected { .. }));
        assert_eq!(e.params().learn.alpha, 0.3);
    }

    #[test]
    fn a_saved_q_table_loads_and_a_missing_one_is_rejected() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("q.json");
        let mut a = engine(3);
        a.apply(Event::RunEpisodes { count: 5 });
        a.apply(Event::Save { path: path.clone() });
        let mut b = engine(8);
        let recs = b.apply(Event::Load { path: path.clone() });
        assert_eq!(
            recs,
            vec![Record::Loaded {
                path,
                q_hash: a.learner().q.hash()
            }]
        );
        assert_eq!(b.learner().q, a.learner().q);
        let recs = b.apply(Event::Load {
            path: dir.path().join("none.json"),
        });
        assert!(matches!(&recs[0], Record::Rejected { reason } if reason.contains("none.json")));
        assert_eq!(
            b.learner().q,
            a.learner().q,
            "a failed load changes nothing"
        );
    }

    #[test]
    fn screen_settings_are_recorded_without_changing_learning() {
        let mut e = engine(3);
        let before = e.params();
        for change in [
            ParamChange::FusionMethod(Method::Iop),
            ParamChange::StepDelayMs(20),
        ] {
            assert_eq!(
                e.apply(Event::Set { change }),
                vec![Record::ParamSet { change }]
            );
        }
        assert_eq!(e.params(), before);
        let line = serde_json::to_string(&Event::Set {
            change: ParamChange::FusionMethod(Method::Neuron),
        })
        .unwrap();
        assert_eq!(
            line,
            r#"{"kind":"set","change":{"fusion_method":"neuron"}}"#
        );
    }

    #[test]
    fn same_seed_same_run() {
        let run = |seed| {
            let mut e = engine(seed);
            e.apply(Event::RunEpisodes { count: 20 });
            (e.learner().q.hash(), e.state())
        };
        assert_eq!(run(11), run(11));
        assert_ne!(run(11).0, run(12).0);
    }
}
