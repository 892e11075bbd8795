//! The table-cleaning world of SPEC §1 (paper §III), with Gymnasium's `reset`/`step` vocabulary.

use std::collections::VecDeque;
use std::fmt;
use std::sync::OnceLock;

use rand::Rng;
use serde::{Deserialize, Serialize};

/// Reward of every step that does not end the episode.
pub const STEP_REWARD: f64 = -0.01;
/// Reward of the step that cleans the table and puts everything away.
pub const SUCCESS_REWARD: f64 = 1.0;
/// Reward of a failure: `abort`, or a refused action in the strict world.
pub const FAILURE_REWARD: f64 = -1.0;

/// The robot's seven actions, in the order of the advice classes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Action {
    GoLeft,
    GoRight,
    GoHome,
    Get,
    Drop,
    Clean,
    Abort,
}

impl Action {
    pub const ALL: [Action; 7] = [
        Action::GoLeft,
        Action::GoRight,
        Action::GoHome,
        Action::Get,
        Action::Drop,
        Action::Clean,
        Action::Abort,
    ];
    pub const COUNT: usize = 7;

    pub fn index(self) -> usize {
        self as usize
    }

    pub fn from_index(i: usize) -> Option<Action> {
        Action::ALL.get(i).copied()
    }

    /// The name as the paper writes it ("go left").
    pub fn name(self) -> &'static str {
        match self {
            Action::GoLeft => "go left",
            Action::GoRight => "go right",
            Action::GoHome => "go home",
            Action::Get => "get",
            Action::Drop => "drop",
            Action::Clean => "clean",
            Action::Abort => "abort",
        }
    }
}

impl fmt::Display for Action {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HandObject {
    Empty,
    Cup,
    Sponge,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Place {
    Home,
    Left,
    Right,
}

/// Where the cup is: on one side of the table, or in the hand.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CupPosition {
    Left,
    Right,
    Hand,
}

/// Which side of the table the cup starts on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    Left,
    Right,
}

impl Side {
    fn cup(self) -> CupPosition {
        match self {
            Side::Left => CupPosition::Left,
            Side::Right => CupPosition::Right,
        }
    }
}

/// `[hand_object, hand_position, cup_position, sides]`; the sponge is at home unless in hand.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct State {
    pub hand_object: HandObject,
    pub hand_position: Place,
    pub cup_position: CupPosition,
    pub left_clean: bool,
    pub right_clean: bool,
}

/// A state's index in `0..StateId::COUNT`, for tables.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct StateId(pub u16);

impl StateId {
    /// 3 objects × 3 hand positions × 3 cup positions × 4 side conditions (some never reached:
    /// the cup is in the hand exactly when the hand holds the cup).
    pub const COUNT: usize = 108;

    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl State {
    /// The start of an episode: hand empty at home, both sides dirty, the cup on `cup`.
    pub fn start(cup: Side) -> State {
        State {
            hand_object: HandObject::Empty,
            hand_position: Place::Home,
            cup_position: cup.cup(),
            left_clean: false,
            right_clean: false,
        }
    }

    #[inline]
    pub fn id(&self) -> StateId {
        let o = self.hand_object as u16;
        let h = self.hand_position as u16;
        let c = self.cup_position as u16;
        let s = self.left_clean as u16 | (self.right_clean as u16) << 1;
        StateId(((o * 3 + h) * 3 + c) * 4 + s)
    }

    /// The state with this id, or `None` past the table.
    pub fn from_id(id: StateId) -> Option<State> {
        let i = id.index();
        if i >= StateId::COUNT {
            return None;
        }
        let s = i % 4;
        let c = (i / 4) % 3;
        let h = (i / 12) % 3;
        let o = i / 36;
        Some(State {
            hand_object: [HandObject::Empty, HandObject::Cup, HandObject::Sponge][o],
            hand_position: [Place::Home, Place::Left, Place::Right][h],
            cup_position: [CupPosition::Left, CupPosition::Right, CupPosition::Hand][c],
            left_clean: s & 1 == 1,
            right_clean: s & 2 == 2,
        })
    }

    /// Whether the state can occur: the cup is in the hand exactly when the hand holds the cup.
    pub fn is_consistent(&self) -> bool {
        (self.hand_object == HandObject::Cup) == (self.cup_position == CupPosition::Hand)
    }

    /// Both sides clean and the hand empty at home (the sponge is then home too).
    #[inline]
    pub fn is_success(&self) -> bool {
        self.left_clean
            && self.right_clean
            && self.hand_object == HandObject::Empty
            && self.hand_position == Place::Home
    }

    fn cup_is_at(&self, place: Place) -> bool {
        matches!(
            (place, self.cup_position),
            (Place::Left, CupPosition::Left) | (Place::Right, CupPosition::Right)
        )
    }

    /// The effect of `action`, or `None` if its condition does not hold (the action is refused).
    /// `abort` is not handled here: it always ends the episode.
    #[inline]
    pub fn apply(&self, action: Action) -> Option<State> {
        let mut next = *self;
        match action {
            Action::GoLeft => next.hand_position = Place::Left,
            Action::GoRight => next.hand_position = Place::Right,
            Action::GoHome => next.hand_position = Place::Home,
            Action::Get => {
                if self.hand_object != HandObject::Empty {
                    return None;
                }
                if self.hand_position == Place::Home {
                    next.hand_object = HandObject::Sponge;
                } else if self.cup_is_at(self.hand_position) {
                    next.hand_object = HandObject::Cup;
                    next.cup_position = CupPosition::Hand;
                } else {
                    return None;
                }
            }
            Action::Drop => match (self.hand_object, self.hand_position) {
                (HandObject::Sponge, Place::Home) => next.hand_object = HandObject::Empty,
                (HandObject::Cup, Place::Left) => {
                    next.hand_object = HandObject::Empty;
                    next.cup_position = CupPosition::Left;
                }
                (HandObject::Cup, Place::Right) => {
                    next.hand_object = HandObject::Empty;
                    next.cup_position = CupPosition::Right;
                }
                _ => return None,
            },
            Action::Clean => {
                if self.hand_object != HandObject::Sponge || self.cup_is_at(self.hand_position) {
                    return None;
                }
                match self.hand_position {
                    Place::Left => next.left_clean = true,
                    Place::Right => next.right_clean = true,
                    Place::Home => return None,
                }
            }
            Action::Abort => return None,
        }
        Some(next)
    }

    /// A three-line picture of the table, for terminals.
    pub fn render(&self) -> String {
        let side = |clean: bool| if clean { "clean" } else { "dirty" };
        let cup = |p: CupPosition| if self.cup_position == p { "cup" } else { "" };
        let sponge = if self.hand_object == HandObject::Sponge {
            ""
        } else {
            "sponge"
        };
        let holding = match self.hand_object {
            HandObject::Empty => "hand",
            HandObject::Cup => "hand+cup",
            HandObject::Sponge => "hand+sponge",
        };
        let at = |p: Place| if self.hand_position == p { holding } else { "" };
        format!(
            "{:^13}|{:^13}|{:^13}\n{:^13}|{:^13}|{:^13}\n{:^13}|{:^13}|{:^13}",
            format!("left {}", side(self.left_clean)),
            "home",
            format!("right {}", side(self.right_clean)),
            cup(CupPosition::Left),
            sponge,
            cup(CupPosition::Right),
            at(Place::Left),
            at(Place::Home),
            at(Place::Right),
        )
    }
}

impl fmt::Display for State {
    /// One line: `hand=empty@home cup=left left=dirty right=dirty`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let obj = match self.hand_object {
            HandObject::Empty => "empty",
            HandObject::Cup => "cup",
            HandObject::Sponge => "sponge",
        };
        let pos = match self.hand_position {
            Place::Home => "home",
            Place::Left => "left",
            Place::Right => "right",
        };
        let cup = match self.cup_position {
            CupPosition::Left => "left",
            CupPosition::Right => "right",
            CupPosition::Hand => "hand",
        };
        let side = |c: bool| if c { "clean" } else { "dirty" };
        write!(
            f,
            "hand={obj}@{pos} cup={cup} left={} right={}",
            side(self.left_clean),
            side(self.right_clean)
        )
    }
}

/// World settings (SPEC §1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WorldParams {
    /// Steps after which an episode is truncated.
    pub max_steps: u32,
    /// Every refused action is a failure (an ablation; off by default).
    pub strict: bool,
    /// Fix the cup's start side; `None` draws it per episode from the seeded stream.
    pub start_cup: Option<Side>,
}

impl Default for WorldParams {
    fn default() -> Self {
        WorldParams {
            max_steps: 100,
            strict: false,
            start_cup: None,
        }
    }
}

/// How an episode ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    Success,
    Failure,
    Truncated,
}

/// What one step did.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Step {
    pub state: State,
    pub reward: f64,
    /// The action's condition did not hold: nothing changed.
    pub refused: bool,
    /// The episode ended by success or failure.
    pub terminated: bool,
    /// The episode ended by reaching the step limit.
    pub truncated: bool,
}

impl Step {
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }

    /// How the episode ended, if this step ended it.
    pub fn outcome(&self) -> Option<Outcome> {
        if self.terminated {
            Some(if self.reward > 0.0 {
                Outcome::Success
            } else {
                Outcome::Failure
            })
        } else if self.truncated {
            Some(Outcome::Truncated)
        } else {
            None
        }
    }
}

/// The environment: a state, a step counter and the rules.
#[derive(Clone, Debug)]
pub struct World {
    pub params: WorldParams,
    state: State,
    steps: u32,
}

impl World {
    pub fn new(params: WorldParams) -> World {
        World {
            params,
            state: State::start(params.start_cup.unwrap_or(Side::Left)),
            steps: 0,
        }
    }

    /// Starts an episode; the cup's side comes from `rng` unless fixed by the parameters.
    pub fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> State {
        let side = self.params.start_cup.unwrap_or_else(|| {
            if rng.random::<bool>() {
                Side::Right
            } else {
                Side::Left
            }
        });
        self.reset_to(State::start(side))
    }

    /// Starts an episode from a given state.
    pub fn reset_to(&mut self, state: State) -> State {
        self.state = state;
        self.steps = 0;
        state
    }

    pub fn state(&self) -> State {
        self.state
    }

    /// Steps taken in this episode.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// Performs `action`.
    #[inline]
    pub fn step(&mut self, action: Action) -> Step {
        self.steps += 1;
        let (state, reward, refused, terminated) = match action {
            Action::Abort => (self.state, FAILURE_REWARD, false, true),
            _ => match self.state.apply(action) {
                Some(next) if next.is_success() => (next, SUCCESS_REWARD, false, true),
                Some(next) => (next, STEP_REWARD, false, false),
                None if self.params.strict => (self.state, FAILURE_REWARD, true, true),
                None => (self.state, STEP_REWARD, true, false),
            },
        };
        self.state = state;
        let truncated = !terminated && self.steps >= self.params.max_steps;
        Step {
            state,
            reward,
            refused,
            terminated,
            truncated,
        }
    }
}

/// Breadth-first distances to success, and the optimal action per state with fixed
/// tie-breaking: the first action in [`Action::ALL`] order on a shortest path.
pub struct Oracle {
    distance: Vec<Option<u32>>,
    best: Vec<Option<Action>>,
}

impl Oracle {
    /// The oracle of the (deterministic, non-strict) world, computed once per process.
    pub fn get() -> &'static Oracle {
        static ORACLE: OnceLock<Oracle> = OnceLock::new();
        ORACLE.get_or_init(Oracle::compute)
    }

    fn compute() -> Oracle {
        let n = StateId::COUNT;
        let states: Vec<State> = (0..n)
            .map(|i| State::from_id(StateId(i as u16)).expect("id in range"))
            .collect();
        // Reverse edges: who reaches whom by a (non-refused, non-abort) action.
        let mut preds: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (i, s) in states.iter().enumerate() {
            if s.is_success() {
                continue; // terminal
            }
            for a in Action::ALL {
                if let Some(t) = s.apply(a) {
                    preds[t.id().index()].push(i);
                }
            }
        }
        let mut distance = vec![None; n];
        let mut queue = VecDeque::new();
        for (i, s) in states.iter().enumerate() {
            if s.is_success() {
                distance[i] = Some(0);
                queue.push_back(i);
            }
        }
        while let Some(t) = queue.pop_front() {
            let d = distance[t].expect("queued states have a distance");
            for &p in &preds[t] {
                if distance[p].is_none() {
                    distance[p] = Some(d + 1);
                    queue.push_back(p);
                }
            }
        }
        let best = states
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let d = distance[i].filter(|&d| d > 0)?;
                Action::ALL.into_iter().find(|&a| {
                    s.apply(a)
                        .is_some_and(|t| distance[t.id().index()] == Some(d - 1))
                })
            })
            .collect();
        Oracle { distance, best }
    }

    /// Actions still needed to succeed from `state` (0 at success, `None` if unreachable).
    pub fn distance(&self, state: State) -> Option<u32> {
        self.distance[state.id().index()]
    }

    /// The shortest-path action from `state`; `None` at success.
    pub fn action(&self, state: State) -> Option<Action> {
        self.best[state.id().index()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use Action::*;

    const SHORTEST: [Action; 15] = [
        Get, GoRight, Clean, GoHome, Drop, GoLeft, Get, GoRight, Drop, GoHome, Get, GoLeft, Clean,
        GoHome, Drop,
    ];
    const PAPER: [Action; 16] = [
        Get, GoRight, Clean, GoHome, Drop, GoLeft, Get, GoRight, Drop, GoHome, Get, GoLeft, Get,
        Clean, GoHome, Drop,
    ];

    fn run(world: &mut World, actions: &[Action]) -> (f64, Vec<Step>) {
        let steps: Vec<Step> = actions.iter().map(|&a| world.step(a)).collect();
        (steps.iter().map(|s| s.reward).sum(), steps)
    }

    fn at(hand_object: HandObject, hand_position: Place, cup_position: CupPosition) -> State {
        State {
            hand_object,
            hand_position,
            cup_position,
            left_clean: false,
            right_clean: false,
        }
    }

    #[test]
    fn shortest_success_takes_15_actions_from_either_cup_side() {
        let oracle = Oracle::get();
        for side in [Side::Left, Side::Right] {
            assert_eq!(oracle.distance(State::start(side)), Some(15));
            // Following the oracle reaches success in exactly 15 steps.
            let mut w = World::new(WorldParams::default());
            let mut s = w.reset_to(State::start(side));
            let mut n = 0;
            while let Some(a) = oracle.action(s) {
                let step = w.step(a);
                s = step.state;
                n += 1;
                assert!(!step.refused);
                if step.done() {
                    assert_eq!(step.outcome(), Some(Outcome::Success));
                    break;
                }
            }
            assert_eq!(n, 15);
        }
    }

    #[test]
    fn spec_sequence_succeeds_with_reward_one_minus_14_steps() {
        let mut w = World::new(WorldParams::default());
        w.reset_to(State::start(Side::Left));
        let (total, steps) = run(&mut w, &SHORTEST);
        assert!(steps[..14].iter().all(|s| !s.done() && !s.refused));
        assert_eq!(steps[14].outcome(), Some(Outcome::Success));
        assert!((total - (1.0 - 14.0 * 0.01)).abs() < 1e-12);
    }

    #[test]
    fn paper_sequence_succeeds_with_one_refusal_and_fails_when_strict() {
        let mut w = World::new(WorldParams::default());
        w.reset_to(State::start(Side::Left));
        let (total, steps) = run(&mut w, &PAPER);
        let refused: Vec<usize> = (0..16).filter(|&i| steps[i].refused).collect();
        assert_eq!(
            refused,
            vec![12],
            "only the second get (13th action) is refused"
        );
        assert_eq!(steps[15].outcome(), Some(Outcome::Success));
        assert!((total - (1.0 - 15.0 * 0.01)).abs() < 1e-12);

        let mut strict = World::new(WorldParams {
            strict: true,
            ..WorldParams::default()
        });
        strict.reset_to(State::start(Side::Left));
        let steps: Vec<Step> = PAPER[..13].iter().map(|&a| strict.step(a)).collect();
        assert!(steps[..12].iter().all(|s| !s.done()));
        assert_eq!(steps[12].outcome(), Some(Outcome::Failure));
        assert_eq!(steps[12].reward, FAILURE_REWARD);
    }

    #[test]
    fn get_takes_the_sponge_at_home_and_the_cup_where_it_is() {
        let s = at(HandObject::Empty, Place::Home, CupPosition::Left);
        assert_eq!(s.apply(Get).unwrap().hand_object, HandObject::Sponge);
        let s = at(HandObject::Empty, Place::Left, CupPosition::Left);
        let t = s.apply(Get).unwrap();
        assert_eq!(
            (t.hand_object, t.cup_position),
            (HandObject::Cup, CupPosition::Hand)
        );
    }

    #[test]
    fn get_is_refused_with_a_full_hand_or_where_nothing_lies() {
        assert!(at(HandObject::Empty, Place::Right, CupPosition::Left)
            .apply(Get)
            .is_none());
        assert!(at(HandObject::Sponge, Place::Home, CupPosition::Left)
            .apply(Get)
            .is_none());
        assert!(at(HandObject::Cup, Place::Left, CupPosition::Hand)
            .apply(Get)
            .is_none());
    }

    #[test]
    fn drop_puts_the_sponge_home_and_the_cup_on_a_side() {
        let t = at(HandObject::Sponge, Place::Home, CupPosition::Left)
            .apply(Drop)
            .unwrap();
        assert_eq!(t.hand_object, HandObject::Empty);
        for (place, cup) in [
            (Place::Left, CupPosition::Left),
            (Place::Right, CupPosition::Right),
        ] {
            let t = at(HandObject::Cup, place, CupPosition::Hand)
                .apply(Drop)
                .unwrap();
            assert_eq!((t.hand_object, t.cup_position), (HandObject::Empty, cup));
        }
    }

    #[test]
    fn drop_is_refused_elsewhere_or_with_an_empty_hand() {
        for place in [Place::Left, Place::Right] {
            assert!(at(HandObject::Sponge, place, CupPosition::Left)
                .apply(Drop)
                .is_none());
        }
        assert!(at(HandObject::Cup, Place::Home, CupPosition::Hand)
            .apply(Drop)
            .is_none());
        assert!(at(HandObject::Empty, Place::Home, CupPosition::Left)
            .apply(Drop)
            .is_none());
    }

    #[test]
    fn go_always_moves_the_hand_and_going_where_it_is_changes_nothing() {
        let s = at(HandObject::Cup, Place::Home, CupPosition::Hand);
        for (a, p) in [
            (GoLeft, Place::Left),
            (GoRight, Place::Right),
            (GoHome, Place::Home),
        ] {
            let t = s.apply(a).unwrap();
            assert_eq!(t.hand_position, p);
            assert_eq!(t.apply(a).unwrap(), t);
        }
    }

    #[test]
    fn clean_cleans_the_side_under_the_sponge_unless_the_cup_is_there() {
        let t = at(HandObject::Sponge, Place::Right, CupPosition::Left)
            .apply(Clean)
            .unwrap();
        assert!(t.right_clean && !t.left_clean);
        let t = at(HandObject::Sponge, Place::Left, CupPosition::Right)
            .apply(Clean)
            .unwrap();
        assert!(t.left_clean && !t.right_clean);
        // Refusals: the cup is on that side, at home, without the sponge.
        assert!(at(HandObject::Sponge, Place::Left, CupPosition::Left)
            .apply(Clean)
            .is_none());
        assert!(at(HandObject::Sponge, Place::Home, CupPosition::Left)
            .apply(Clean)
            .is_none());
        assert!(at(HandObject::Empty, Place::Right, CupPosition::Left)
            .apply(Clean)
            .is_none());
        assert!(at(HandObject::Cup, Place::Right, CupPosition::Hand)
            .apply(Clean)
            .is_none());
    }

    #[test]
    fn abort_always_fails_and_refusal_costs_a_step() {
        let mut w = World::new(WorldParams::default());
        w.reset_to(State::start(Side::Left));
        let s = w.step(Drop);
        assert!(s.refused && !s.done());
        assert_eq!(s.reward, STEP_REWARD);
        assert_eq!(s.state, State::start(Side::Left));
        let s = w.step(Abort);
        assert_eq!(s.outcome(), Some(Outcome::Failure));
        assert_eq!(s.reward, FAILURE_REWARD);
    }

    #[test]
    fn episodes_are_truncated_at_the_step_limit() {
        let mut w = World::new(WorldParams {
            max_steps: 3,
            ..WorldParams::default()
        });
        w.reset_to(State::start(Side::Right));
        assert!(!w.step(GoLeft).done());
        assert!(!w.step(GoRight).done());
        let s = w.step(GoLeft);
        assert!(s.truncated && !s.terminated);
        assert_eq!(s.outcome(), Some(Outcome::Truncated));
        assert_eq!(s.reward, STEP_REWARD);
    }

    #[test]
    fn reset_draws_the_cup_side_from_the_stream_unless_fixed() {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let mut w = World::new(WorldParams::default());
        let sides: std::collections::HashSet<_> =
            (0..32).map(|_| w.reset(&mut rng).cup_position).collect();
        assert_eq!(sides.len(), 2);
        let mut w = World::new(WorldParams {
            start_cup: Some(Side::Right),
            ..WorldParams::default()
        });
        assert!((0..8).all(|_| w.reset(&mut rng).cup_position == CupPosition::Right));
    }

    #[test]
    fn render_shows_objects_and_sides() {
        let text = State::start(Side::Left).render();
        assert!(text.contains("left dirty") && text.contains("right dirty"));
        assert!(text.contains("cup") && text.contains("sponge") && text.contains("hand"));
        assert_eq!(
            State::start(Side::Left).to_string(),
            "hand=empty@home cup=left left=dirty right=dirty"
        );
    }

    fn consistent_state() -> impl Strategy<Value = State> {
        (0..StateId::COUNT as u16)
            .prop_map(|i| State::from_id(StateId(i)).unwrap())
            .prop_filter("consistent", |s| s.is_consistent())
    }

    proptest! {
        #[test]
        fn state_ids_round_trip(i in 0..StateId::COUNT as u16) {
            let s = State::from_id(StateId(i)).unwrap();
            prop_assert_eq!(s.id(), StateId(i));
        }

        #[test]
        fn every_non_terminal_state_can_still_succeed(s in consistent_state()) {
            let oracle = Oracle::get();
            prop_assert!(oracle.distance(s).is_some());
            if !s.is_success() {
                let a = oracle.action(s).unwrap();
                let t = s.apply(a).unwrap();
                prop_assert_eq!(oracle.distance(t).unwrap() + 1, oracle.distance(s).unwrap());
            }
        }
    }
}
