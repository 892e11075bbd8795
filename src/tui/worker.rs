//! The learner thread: it owns the session (engine and journal) and runs it, stepping on its
//! own while not paused, so the screen never waits for learning.

use std::path::PathBuf;
use std::thread::JoinHandle;
use std::time::Duration;

use crossbeam_channel::{Receiver, RecvTimeoutError, Sender};

use crate::advice::Advice;
use crate::engine::{Event, JournalOptions, Params, Record, Session};
use crate::world::{Action, State};

/// What the screen asks of the learner.
#[derive(Debug)]
pub enum Command {
    Engine(Event),
    /// Pause between automatic steps.
    Delay(Duration),
    Quit,
}

/// What the learner state looks like after the last event.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    pub state: State,
    pub next_action: Action,
    pub episodes: u32,
    pub step: u32,
    pub episode_reward: f64,
    pub pending: Option<Advice>,
    pub paused: bool,
    pub params: Params,
    pub q_hash: String,
}

/// What the learner reports.
#[derive(Debug)]
pub enum Update {
    Records(Vec<Record>),
    Snapshot(Snapshot),
    /// The session cannot go on (the journal cannot be written).
    Failed(String),
    /// The session is closed; its journal is complete.
    Closed {
        q_hash: String,
    },
    /// A recognition channel reports.
    Channel(super::channels::ChannelUpdate),
}

fn snapshot(session: &Session) -> Snapshot {
    let e = session.engine();
    Snapshot {
        state: e.state(),
        next_action: e.next_action(),
        episodes: e.episodes(),
        step: e.steps_in_episode(),
        episode_reward: e.episode_reward(),
        pending: e.pending_advice().copied(),
        paused: e.is_paused(),
        params: e.params(),
        q_hash: e.learner().q.hash(),
    }
}

/// Starts the learner on its own thread; the session starts paused.
pub fn spawn(
    seed: u64,
    params: Params,
    journal: Option<PathBuf>,
    options: JournalOptions,
    updates: Sender<Update>,
) -> Result<(Sender<Command>, JoinHandle<()>), crate::engine::SessionError> {
    let mut session = Session::with_options(seed, params, journal.as_deref(), options)?;
    let (tx, rx) = crossbeam_channel::unbounded();
    let handle = std::thread::Builder::new()
        .name("learner".into())
        .spawn(move || {
            if let Err(e) = session.handle(Event::Pause) {
                let _ = updates.send(Update::Failed(e.to_string()));
                return;
            }
            let _ = updates.send(Update::Snapshot(snapshot(&session)));
            run(session, rx, updates);
        })
        .expect("the learner thread starts");
    Ok((tx, handle))
}

/// Steps this slow or slower (and single steps while paused) are journalled record by record.
const STEP_RECORDS_FROM: Duration = Duration::from_millis(50);

fn run(mut session: Session, rx: Receiver<Command>, updates: Sender<Update>) {
    let mut delay = Duration::from_millis(200);
    loop {
        let paused = session.engine().is_paused();
        let command = if paused {
            rx.recv().map_err(|_| RecvTimeoutError::Disconnected)
        } else {
            rx.recv_timeout(delay)
        };
        let event = match command {
            Ok(Command::Engine(event)) => event,
            Ok(Command::Delay(d)) => {
                delay = d;
                continue;
            }
            Ok(Command::Quit) | Err(RecvTimeoutError::Disconnected) => break,
            Err(RecvTimeoutError::Timeout) => Event::Step,
        };
        match session
            .journal_steps(paused || delay >= STEP_RECORDS_FROM)
            .and_then(|()| session.handle(event))
        {
            Ok(records) => {
                let _ = updates.send(Update::Records(records));
                let _ = updates.send(Update::Snapshot(snapshot(&session)));
            }
            Err(e) => {
                let _ = updates.send(Update::Failed(e.to_string()));
                return;
            }
        }
    }
    match session.finish() {
        Ok(engine) => {
            let _ = updates.send(Update::Closed {
                q_hash: engine.learner().q.hash(),
            });
        }
        Err(e) => {
            let _ = updates.send(Update::Failed(e.to_string()));
        }
    }
}
