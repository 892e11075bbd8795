//! The messages that cross the screen's thread boundaries: what the screen asks of the
//! learner ([`ToLearner`]), and what the learner and the channels report ([`Update`]).

use std::path::PathBuf;
use std::time::Duration;

use crate::advice::Advice;
use crate::engine::{Engine, Event, Params, Record};
use crate::evidence::{SpeechEvidence, StreamEvidence};
use crate::gesture::live::StreamStatus;
use crate::gesture::{Frame, WindowOutput};
use crate::world::{Action, State, StateId};

/// What the screen asks of the learner thread.
#[derive(Debug)]
pub enum ToLearner {
    Engine(Event),
    /// Pause between automatic steps.
    Delay(Duration),
    Quit,
}

/// What the learner state looks like after the last event: all the screen draws of it.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    pub state: State,
    /// The ε-greedy proposal for the next step.
    pub next_action: Action,
    pub episodes: u32,
    pub step: u32,
    pub episode_reward: f64,
    pub pending: Option<Advice>,
    pub paused: bool,
    pub params: Params,
    pub q_hash: String,
    /// Q(s, a) of the current state, in [`Action::ALL`] order.
    pub q_row: [f64; Action::COUNT],
    /// The greedy action of every state (first best on ties), by [`StateId`] index; `None`
    /// while all its values are equal (never learnt from).
    pub greedy: Vec<Option<Action>>,
}

impl Snapshot {
    pub fn of(e: &Engine) -> Snapshot {
        let q = &e.learner().q;
        let mut q_row = [0.0; Action::COUNT];
        q_row.copy_from_slice(q.row(e.state()));
        let greedy = (0..StateId::COUNT)
            .map(|i| {
                let row = q.row(State::from_id(StateId(i as u16)).expect("an id below COUNT"));
                let learnt = row.iter().any(|&v| v != row[0]);
                greedy_index(row).filter(|_| learnt).map(|a| Action::ALL[a])
            })
            .collect();
        Snapshot {
            state: e.state(),
            next_action: e.next_action(),
            episodes: e.episodes(),
            step: e.steps_in_episode(),
            episode_reward: e.episode_reward(),
            pending: e.pending_advice().copied(),
            paused: e.is_paused(),
            params: e.params(),
            q_hash: q.hash(),
            q_row,
            greedy,
        }
    }

    /// What the robot will do at the next step: the pending advice when it passed θmin,
    /// else its own ε-greedy choice; `true` when it is advised (policy shaping, SPEC §2).
    pub fn will_do(&self) -> (Action, bool) {
        match self
            .pending
            .filter(|a| a.passes(self.params.learn.theta_min))
            .and_then(|a| a.label.action())
        {
            Some(a) => (a, true),
            None => (self.next_action, false),
        }
    }
}

/// The index of the largest value, the first on ties.
pub fn greedy_index(row: &[f64]) -> Option<usize> {
    (0..row.len()).max_by(|&a, &b| row[a].total_cmp(&row[b]).then(b.cmp(&a)))
}

pub use crate::speech::HypothesisMatch;

/// What a recognition channel reports to the screen.
#[derive(Debug)]
pub enum ChannelUpdate {
    SpeechBusy(String),
    /// The recogniser is ready (after starting its server): the panel shows its keys again.
    SpeechReady,
    /// While push-to-talk records: the level of the last block (dBFS) and the time so far.
    SpeechLevel {
        dbfs: f64,
        elapsed: Duration,
    },
    /// The recogniser's best hypothesis so far, while the trainer speaks (live decoding).
    SpeechPartial(String),
    /// A recognised utterance and each hypothesis' own match, best first.
    Speech {
        evidence: Box<SpeechEvidence>,
        matches: Vec<HypothesisMatch>,
    },
    SpeechFailed(String),
    GestureBusy(String),
    /// A skeleton frame of the file playing, as it is due.
    GestureFrame(Frame),
    /// A window of the streaming classifier, while a file plays or a live stream runs (then
    /// `file` is the stream's capture and `stream` the frames behind an advice).
    GestureLive {
        file: PathBuf,
        output: WindowOutput,
        stream: Option<StreamEvidence>,
    },
    /// What a live skeleton stream's panel says: the link, counts, gaps, frame rate.
    GestureStream(StreamStatus),
    GestureDone(PathBuf),
    /// Playback was cancelled by the trainer.
    GestureCancelled(PathBuf),
    GestureFailed(String),
}

/// What the learner and the channels report; one channel carries them all to the screen.
#[derive(Debug)]
pub enum Update {
    Records(Vec<Record>),
    Snapshot(Box<Snapshot>),
    /// The session cannot go on (the journal cannot be written, the learner panicked).
    Failed(String),
    /// The session is closed; its journal is complete.
    Closed {
        q_hash: String,
    },
    /// A recognition channel reports.
    Channel(ChannelUpdate),
    /// A journal replayed in the screen: events done, of how many, and whether it plays.
    ReplayAt {
        done: usize,
        events: usize,
        playing: bool,
    },
    /// A journal replayed in the screen starts again from its beginning (a seek back).
    Restart,
    /// A journal replayed in the screen has ended: whether it reproduced, in words.
    Verdict {
        text: String,
        reproduced: bool,
    },
}

/// What the screen asks of a journal being replayed in it.
#[derive(Debug)]
pub enum ToReplayer {
    /// One event.
    Step,
    PlayPause,
    /// Pause between events while playing.
    Delay(Duration),
    /// This many episodes forward (positive) or back (negative).
    Seek(i32),
    Quit,
}
