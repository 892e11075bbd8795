//! The learner thread: it owns the session (engine and journal) and runs it, stepping on its
//! own while not paused, so the screen never waits for learning.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crossbeam_channel::{Receiver, RecvTimeoutError, Sender};

use super::msg::{Snapshot, ToLearner, Update};
use crate::engine::{Event, JournalOptions, Params, Record, Session};

/// Steps this slow or slower (and single steps while paused) are journalled record by record.
const STEP_RECORDS_FROM: Duration = Duration::from_millis(50);

/// While running, records and a snapshot go to the screen at most this often.
const REPORT_EVERY: Duration = Duration::from_millis(15);

/// Runs `f`, turning a panic into an error naming `what` and the panic's message, so that a
/// thread's failure is reported in its panel instead of tearing the screen down.
pub fn catch<T>(what: &str, f: impl FnOnce() -> T) -> Result<T, String> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|payload| {
        let message = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "no message".into());
        format!("{what} panicked: {message}")
    })
}

/// Starts the learner on its own thread; the session starts paused. `first` events (a
/// Q-table to start from) are carried out before anything else.
pub fn spawn(
    seed: u64,
    params: Params,
    journal: Option<PathBuf>,
    options: JournalOptions,
    first: Vec<Event>,
    updates: Sender<Update>,
) -> Result<(Sender<ToLearner>, JoinHandle<()>), crate::engine::SessionError> {
    let session = Session::with_options(seed, params, journal.as_deref(), options)?;
    let (tx, rx) = crossbeam_channel::unbounded();
    let handle = std::thread::Builder::new()
        .name("learner".into())
        .spawn(move || {
            let u = updates.clone();
            if let Err(e) = catch("the learner", move || run(session, first, rx, u)) {
                let _ = updates.send(Update::Failed(e));
            }
        })
        .expect("the learner thread starts");
    Ok((tx, handle))
}

/// Records gathered since the last report, sent with a snapshot when due.
struct Reporter {
    updates: Sender<Update>,
    records: Vec<Record>,
    last: Instant,
}

impl Reporter {
    fn flush(&mut self, session: &Session) {
        let records = std::mem::take(&mut self.records);
        let _ = self.updates.send(Update::Records(records));
        let _ = self
            .updates
            .send(Update::Snapshot(Box::new(Snapshot::of(session.engine()))));
        self.last = Instant::now();
    }
}

fn run(mut session: Session, first: Vec<Event>, rx: Receiver<ToLearner>, updates: Sender<Update>) {
    let mut out = Reporter {
        updates,
        records: Vec::new(),
        last: Instant::now(),
    };
    let mut delay = Duration::from_millis(200);
    let mut queue: std::collections::VecDeque<Event> =
        std::iter::once(Event::Pause).chain(first).collect();
    loop {
        let event = match queue.pop_front() {
            Some(e) => e,
            None => {
                let paused = session.engine().is_paused();
                let command = if paused {
                    rx.recv().map_err(|_| RecvTimeoutError::Disconnected)
                } else {
                    rx.recv_timeout(delay)
                };
                match command {
                    Ok(ToLearner::Engine(event)) => event,
                    Ok(ToLearner::Delay(d)) => {
                        delay = d;
                        continue;
                    }
                    Ok(ToLearner::Quit) | Err(RecvTimeoutError::Disconnected) => break,
                    Err(RecvTimeoutError::Timeout) => Event::Step,
                }
            }
        };
        let automatic = event == Event::Step && !session.engine().is_paused();
        if let Event::Set {
            change: crate::engine::ParamChange::StepDelayMs(ms),
        } = event
        {
            delay = Duration::from_millis(ms);
        }
        // Slow steps (and single steps while paused) are journalled record by record; at
        // full speed only the counts and per-episode digests are.
        let slow = session.engine().is_paused() || delay >= STEP_RECORDS_FROM;
        match session
            .journal_steps(slow)
            .and_then(|()| session.handle(event))
        {
            Ok(records) => {
                out.records.extend(records);
                // Automatic steps at full speed are reported in batches; anything the trainer
                // did is reported at once.
                if !automatic || out.last.elapsed() >= REPORT_EVERY {
                    out.flush(&session);
                }
            }
            Err(e) => {
                out.flush(&session);
                let _ = out.updates.send(Update::Failed(e.to_string()));
                return;
            }
        }
    }
    out.flush(&session);
    match session.finish() {
        Ok(engine) => {
            let _ = out.updates.send(Update::Closed {
                q_hash: engine.learner().q.hash(),
            });
        }
        Err(e) => {
            let _ = out.updates.send(Update::Failed(e.to_string()));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_becomes_an_error_naming_the_thread_and_its_message() {
        let r: Result<(), String> = catch("the learner", || panic!("index out of bounds"));
        assert_eq!(r.unwrap_err(), "the learner panicked: index out of bounds");
        let n = 3;
        let r: Result<(), String> = catch("the gesture player", || panic!("frame {n}"));
        assert_eq!(r.unwrap_err(), "the gesture player panicked: frame 3");
        assert_eq!(catch("x", || 7), Ok(7));
    }

    #[test]
    fn the_learner_reports_batches_and_closes_the_journal_on_quit() {
        let dir = tempfile::tempdir().unwrap();
        let journal = dir.path().join("s.jsonl");
        let (tx, rx) = crossbeam_channel::unbounded();
        // Start from a saved Q-table; the load and a screen setting are journalled and replay.
        let saved = dir.path().join("q.json");
        let mut other = crate::engine::Engine::new(9, Params::default()).unwrap();
        other.apply(Event::RunEpisodes { count: 2 });
        other.apply(Event::Save {
            path: saved.clone(),
        });
        let first = vec![
            Event::Load { path: saved },
            Event::Set {
                change: crate::engine::ParamChange::FusionMethod(crate::fusion::Method::Iop),
            },
        ];
        let (learner, handle) = spawn(
            2,
            Params::default(),
            Some(journal.clone()),
            JournalOptions::default(),
            first,
            tx,
        )
        .unwrap();
        learner
            .send(ToLearner::Engine(Event::RunEpisodes { count: 1 }))
            .unwrap();
        learner.send(ToLearner::Engine(Event::Resume)).unwrap();
        learner
            .send(ToLearner::Engine(Event::RunEpisodes { count: 3 }))
            .unwrap();
        learner.send(ToLearner::Quit).unwrap();
        handle.join().unwrap();
        let updates: Vec<Update> = rx.try_iter().collect();
        let episodes = updates
            .iter()
            .flat_map(|u| match u {
                Update::Records(r) => r.clone(),
                _ => vec![],
            })
            .filter(|r| matches!(r, Record::EpisodeEnd { .. }))
            .count();
        assert_eq!(episodes, 3, "paused: the first run is rejected");
        let loaded = updates.iter().any(|u| {
            matches!(u, Update::Records(r) if r.iter().any(|r| matches!(r, Record::Loaded { q_hash, .. } if *q_hash == other.learner().q.hash())))
        });
        assert!(loaded, "the session starts from the saved table");
        assert!(matches!(updates.last(), Some(Update::Closed { .. })));
        let report = crate::engine::journal::replay(&journal).unwrap();
        assert!(report.reproduced(), "{report:?}");
    }
}
