//! A session: the engine with its journal, so that every frontend journals the same way.

use std::path::Path;

use super::journal::{Existing, Header, JournalWriter};
use super::{Engine, Event, Params, Record};
use crate::learn::InvalidParam;

/// Why a session could not go on.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    #[error("invalid parameters: {0}")]
    Params(#[from] InvalidParam),
    /// The journal's file exists and may not be replaced (bad input: exit status 2).
    #[error("cannot start the session")]
    Exists(#[source] crate::error::InputError),
    /// The journal's path cannot be a file (a folder, or under a file; bad input).
    #[error("cannot start the session")]
    Unusable(#[source] crate::error::InputError),
    #[error("{path}: cannot write the journal")]
    Journal {
        path: String,
        source: std::io::Error,
    },
}

/// Why a journal cannot be written at `path`, if it cannot: a folder, or under a file.
fn unusable(path: &Path) -> Option<String> {
    if path.is_dir() {
        return Some("is a folder: expected the journal's file name".into());
    }
    path.ancestors()
        .skip(1)
        .find(|a| !a.as_os_str().is_empty() && a.exists())
        .filter(|a| !a.is_dir())
        .map(|a| format!("{} is a file, not a folder", a.display()))
}

/// How a session journals.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct JournalOptions {
    /// What to do if the journal's file exists.
    pub existing: Existing,
    /// Write every step and episode record, not only their digests (`--journal-steps`).
    pub step_records: bool,
}

/// The engine plus an optional journal that receives every event and record as it happens.
pub struct Session {
    engine: Engine,
    journal: Option<JournalWriter>,
    /// Step records asked for when the session was made: [`Session::journal_steps`] cannot
    /// turn them off.
    steps_always: bool,
}

impl Session {
    /// A new session; with `journal`, a new file (an existing one is refused) whose header is
    /// written at once.
    pub fn new(seed: u64, params: Params, journal: Option<&Path>) -> Result<Session, SessionError> {
        Session::with_options(seed, params, journal, JournalOptions::default())
    }

    pub fn with_options(
        seed: u64,
        params: Params,
        journal: Option<&Path>,
        options: JournalOptions,
    ) -> Result<Session, SessionError> {
        let engine = Engine::new(seed, params)?;
        let header = Header {
            step_records: options.step_records,
            ..Header::new(seed, params)
        };
        if let Some(p) = journal {
            if let Some(why) = unusable(p) {
                return Err(SessionError::Unusable(crate::error::InputError::new(
                    p, why,
                )));
            }
        }
        let journal = journal
            .map(|p| {
                JournalWriter::create(p, &header, options.existing).map_err(|source| {
                    match source.kind() {
                        std::io::ErrorKind::AlreadyExists => {
                            SessionError::Exists(crate::error::InputError::new(
                                p,
                                "the journal exists already; choose another name or pass --force to replace it",
                            ))
                        }
                        _ => SessionError::Journal {
                            path: p.display().to_string(),
                            source,
                        },
                    }
                })
            })
            .transpose()?;
        Ok(Session {
            engine,
            journal,
            steps_always: options.step_records,
        })
    }

    pub fn engine(&self) -> &Engine {
        &self.engine
    }

    /// The journal's file, as created (a fresh name may differ from the one asked for).
    pub fn journal_path(&self) -> Option<&Path> {
        self.journal.as_ref().map(|j| j.path())
    }

    /// Whether step and episode records are journalled; the screen turns them on while it
    /// steps slowly, where each step is worth reading, and off at full speed (unless they were
    /// asked for with the session's [`JournalOptions`]).
    pub fn journal_steps(&mut self, on: bool) -> Result<(), SessionError> {
        let on = on || self.steps_always;
        match &mut self.journal {
            Some(j) => j.set_step_records(on).map_err(|e| write_error(j, e)),
            None => Ok(()),
        }
    }

    /// Carries out `event`, journals it and its records, and returns the records.
    pub fn handle(&mut self, event: Event) -> Result<Vec<Record>, SessionError> {
        let mut records = Vec::new();
        self.handle_with(event, &mut |r| records.push(r.clone()))?;
        Ok(records)
    }

    /// Carries out `event`, journals it, and passes each record to `sink` as it is produced,
    /// so that a long run keeps no record in memory.
    pub fn handle_with(
        &mut self,
        event: Event,
        sink: &mut dyn FnMut(&Record),
    ) -> Result<(), SessionError> {
        let Some(journal) = &mut self.journal else {
            self.engine.handle(event, &mut |r| sink(&r));
            return Ok(());
        };
        journal.event(&event).map_err(|e| write_error(journal, e))?;
        let mut error = None;
        self.engine.handle(event, &mut |r| {
            if error.is_none() {
                error = journal.record(&r).err();
            }
            sink(&r);
        });
        match error {
            Some(e) => Err(write_error(journal, e)),
            None => Ok(()),
        }
    }

    /// Closes the journal with the final Q-table hash, synced.
    pub fn finish(mut self) -> Result<Engine, SessionError> {
        if let Some(j) = &mut self.journal {
            j.finish(self.engine.episodes(), self.engine.learner().q.hash())
                .map_err(|e| write_error(j, e))?;
        }
        Ok(self.engine)
    }
}

fn write_error(j: &JournalWriter, source: std::io::Error) -> SessionError {
    SessionError::Journal {
        path: j.path().display().to_string(),
        source,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::advice::{Advice, Label};
    use crate::engine::journal::{replay, Journal, Line};
    use crate::evidence::Evidence;

    fn sample_session_with(path: &Path, options: JournalOptions) -> Engine {
        let mut s = Session::with_options(42, Params::default(), Some(path), options).unwrap();
        s.handle(Event::Advise {
            advice: Advice::keystroke(Label::GET),
            evidence: Some(Evidence::Keystroke { key: "g".into() }),
        })
        .unwrap();
        for _ in 0..30 {
            s.handle(Event::Step).unwrap();
        }
        s.handle(Event::RunEpisodes { count: 5 }).unwrap();
        for _ in 0..20 {
            s.handle(Event::Step).unwrap();
        }
        s.finish().unwrap()
    }

    const WITH_STEPS: JournalOptions = JournalOptions {
        step_records: true,
        existing: Existing::Refuse,
    };

    fn sample_session(path: &Path) -> Engine {
        sample_session_with(path, JournalOptions::default())
    }

    fn count(j: &Journal, f: impl Fn(&Line) -> bool) -> usize {
        j.lines.iter().filter(|(_, l)| f(l)).count()
    }

    #[test]
    fn steps_are_journalled_as_counts_with_one_digest_per_episode() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.jsonl");
        let engine = sample_session(&path);
        let j = Journal::read(&path).unwrap();
        assert_eq!(j.header.seed, 42);
        assert_eq!(j.truncated_at, None);
        // The advice, the run; the steps as two counts (before the run, at the end).
        assert_eq!(count(&j, |l| matches!(l, Line::Event(_))), 2);
        let steps: Vec<u64> = j
            .lines
            .iter()
            .filter_map(|(_, l)| match l {
                Line::Steps(n) => Some(*n),
                _ => None,
            })
            .collect();
        assert_eq!(steps, vec![30, 20]);
        // No step records, and the advice only as its event.
        assert_eq!(count(&j, |l| matches!(l, Line::Record(_))), 0);
        let digests: u32 = j
            .lines
            .iter()
            .filter_map(|(_, l)| match l {
                Line::Check(c) => Some(c.count),
                _ => None,
            })
            .sum();
        assert_eq!(digests, engine.episodes(), "one digest per episode");
        let Some((_, Line::End(end))) = j.lines.last() else {
            panic!("journal ends with its end line")
        };
        assert_eq!(end.q_hash, engine.learner().q.hash());
    }

    #[test]
    fn step_records_are_written_when_asked_and_replay_compares_them() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.jsonl");
        sample_session_with(&path, WITH_STEPS);
        let j = Journal::read(&path).unwrap();
        assert_eq!(count(&j, |l| matches!(l, Line::Event(Event::Step))), 50);
        let report = replay(&path).unwrap();
        assert!(report.reproduced(), "{report:?}");
        assert!(report.records > 50, "{report:?}");
        // A changed step record is found at its line.
        let text = std::fs::read_to_string(&path).unwrap();
        let (n, _) = text
            .lines()
            .enumerate()
            .find(|(_, l)| l.contains("\"kind\":\"step\",\"episode\""))
            .unwrap();
        let tampered: Vec<String> = text
            .lines()
            .enumerate()
            .map(|(i, l)| match i == n {
                true => l.replacen("\"reward\":-0.01", "\"reward\":-0.02", 1),
                false => l.to_string(),
            })
            .collect();
        std::fs::write(&path, tampered.join("\n")).unwrap();
        let m = replay(&path).unwrap().mismatch.expect("a difference");
        assert_eq!((m.line, m.episode), (n + 1, 0));
    }

    #[test]
    fn replay_progress_moves_an_episode_at_a_time_inside_one_long_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.jsonl");
        let mut s = Session::new(3, Params::default(), Some(&path)).unwrap();
        s.handle(Event::RunEpisodes { count: 40 }).unwrap();
        for _ in 0..120 {
            s.handle(Event::Step).unwrap();
        }
        s.finish().unwrap();
        let mut seen = Vec::new();
        let report = crate::engine::journal::replay_showing(
            &path,
            &Default::default(),
            &mut |done, total| seen.push((done, total)),
        )
        .unwrap();
        assert!(report.reproduced(), "{report:?}");
        let total = report.episodes;
        assert!(total > 40, "{report:?}");
        // Every episode of the one `run_episodes 40` line is shown as it ends, and so is
        // every episode ended inside the steps line.
        for e in 1..=total {
            assert!(
                seen.contains(&(e, total)),
                "episode {e} not shown: {seen:?}"
            );
        }
        assert!(seen.windows(2).all(|w| w[0].0 <= w[1].0), "{seen:?}");
    }

    #[test]
    fn step_records_can_be_switched_during_a_session() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.jsonl");
        let mut s = Session::new(8, Params::default(), Some(&path)).unwrap();
        for i in 0..300 {
            s.journal_steps((100..200).contains(&i)).unwrap();
            s.handle(Event::Step).unwrap();
        }
        s.finish().unwrap();
        let j = Journal::read(&path).unwrap();
        assert_eq!(count(&j, |l| matches!(l, Line::StepRecords(_))), 2);
        assert_eq!(
            count(&j, |l| matches!(l, Line::Record(Record::Step { .. }))),
            100
        );
        assert!(replay(&path).unwrap().reproduced());
    }

    #[test]
    fn step_records_asked_for_at_the_start_stay_on() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.jsonl");
        let mut s = Session::with_options(8, Params::default(), Some(&path), WITH_STEPS).unwrap();
        for _ in 0..10 {
            s.journal_steps(false).unwrap();
            s.handle(Event::Step).unwrap();
        }
        s.finish().unwrap();
        let j = Journal::read(&path).unwrap();
        assert_eq!(
            count(&j, |l| matches!(l, Line::Record(Record::Step { .. }))),
            10
        );
    }

    #[test]
    fn replay_reproduces_the_records_and_the_q_table() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.jsonl");
        let engine = sample_session(&path);
        let report = replay(&path).unwrap();
        assert!(report.reproduced(), "{report:?}");
        assert_eq!(report.q_hash, engine.learner().q.hash());
        assert_eq!(report.episodes, engine.episodes());
        assert_eq!(report.digests as u32, engine.episodes());
        assert!(report.steps > 50);
    }

    /// Changes the digest of one episode in the journal's check lines.
    fn tamper_digest(path: &Path, episode: u32) {
        let j = Journal::read(path).unwrap();
        let (n, c) = j
            .lines
            .iter()
            .find_map(|(n, l)| match l {
                Line::Check(c) if (c.first..c.first + c.count).contains(&episode) => {
                    Some((*n, c.clone()))
                }
                _ => None,
            })
            .expect("a check line covers the episode");
        let i = ((episode - c.first) / c.group) as usize * 8;
        let d = &c.digests[i..i + 8];
        let text = std::fs::read_to_string(path).unwrap();
        let lines: Vec<String> = text
            .lines()
            .enumerate()
            .map(|(i, l)| match i + 1 == n {
                true => l.replacen(d, "01234567", 1),
                false => l.to_string(),
            })
            .collect();
        std::fs::write(path, lines.join("\n")).unwrap();
    }

    #[test]
    fn a_tampered_journal_does_not_replay_and_names_the_episode() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.jsonl");
        sample_session(&path);
        tamper_digest(&path, 3);
        let report = replay(&path).unwrap();
        assert!(!report.reproduced());
        let m = report.mismatch.expect("a difference");
        assert_eq!((m.episode, m.last_episode), (3, 3), "{m:?}");
    }

    #[test]
    fn a_changed_event_is_found_in_the_first_episode_it_changes() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.jsonl");
        sample_session(&path);
        let text = std::fs::read_to_string(&path).unwrap();
        // Other advice at the start: the first episode goes differently.
        let tampered = text.replace("\"label\":\"get\"", "\"label\":\"abort\"");
        assert_ne!(tampered, text);
        std::fs::write(&path, tampered).unwrap();
        let report = replay(&path).unwrap();
        assert!(!report.reproduced());
        assert_eq!(report.mismatch.expect("a difference").episode, 0);
    }

    #[test]
    fn a_journal_cut_mid_line_replays_up_to_its_last_whole_record() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.jsonl");
        sample_session_with(&path, WITH_STEPS);
        let text = std::fs::read_to_string(&path).unwrap();
        let whole: Vec<&str> = text.lines().collect();
        // Cut in the middle of the 40th line, as a crash during a write would.
        let keep: String = whole[..39].iter().map(|l| format!("{l}\n")).collect();
        let cut = format!("{keep}{}", &whole[39][..whole[39].len() / 2]);
        std::fs::write(&path, cut).unwrap();
        let j = Journal::read(&path).unwrap();
        assert_eq!(j.truncated_at, Some(40));
        assert_eq!(j.lines.len(), 38, "header and the 38 whole lines after it");
        let report = replay(&path).unwrap();
        assert!(report.reproduced(), "{report:?}");
        assert_eq!(report.truncated_at, Some(40));
    }

    #[test]
    fn a_last_line_cut_inside_a_multibyte_character_is_a_cut_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.jsonl");
        let mut s = Session::new(1, Params::default(), Some(&path)).unwrap();
        s.handle(Event::Advise {
            advice: Advice::keystroke(Label::GET),
            evidence: Some(Evidence::Keystroke {
                key: "café ünïcödé".into(),
            }),
        })
        .unwrap();
        drop(s);
        let bytes = std::fs::read(&path).unwrap();
        let at = bytes.windows(2).position(|w| w == "é".as_bytes()).unwrap();
        std::fs::write(&path, &bytes[..at + 1]).unwrap();
        let report = replay(&path).unwrap();
        assert_eq!(report.truncated_at, Some(2));
        assert!(report.reproduced(), "{report:?}");
    }

    #[test]
    fn a_malformed_line_in_the_middle_is_an_error_naming_it() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.jsonl");
        sample_session(&path);
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        lines[2] = "{not json".to_string();
        std::fs::write(&path, lines.join("\n")).unwrap();
        let err = Journal::read(&path).unwrap_err().to_string();
        assert!(err.contains("s.jsonl:3:"), "{err}");
    }

    #[test]
    fn an_existing_journal_is_refused_unless_overwriting() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.jsonl");
        std::fs::write(&path, "keep me").unwrap();
        let err = Session::new(1, Params::default(), Some(&path))
            .err()
            .expect("refused");
        assert!(matches!(err, SessionError::Exists(_)), "{err}");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "keep me");
        let options = JournalOptions {
            existing: Existing::Overwrite,
            ..JournalOptions::default()
        };
        Session::with_options(1, Params::default(), Some(&path), options).unwrap();
        assert!(std::fs::read_to_string(&path)
            .unwrap()
            .starts_with("{\"journal\""));
    }

    #[test]
    fn a_failed_save_replays_as_recorded() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.jsonl");
        let mut s = Session::new(2, Params::default(), Some(&path)).unwrap();
        s.handle(Event::RunEpisodes { count: 2 }).unwrap();
        // A folder cannot be written over: the save fails and is recorded as rejected.
        let recs = s
            .handle(Event::Save {
                path: dir.path().to_path_buf(),
            })
            .unwrap();
        assert!(matches!(recs[0], Record::Rejected { .. }), "{recs:?}");
        s.handle(Event::Save {
            path: dir.path().join("q.json"),
        })
        .unwrap();
        s.finish().unwrap();
        let report = replay(&path).unwrap();
        assert!(report.reproduced(), "{report:?}");
    }
}
