//! A session: the engine with its journal, so that every frontend journals the same way.

use std::path::Path;

use super::journal::{End, Header, JournalWriter, Line};
use super::{Engine, Event, Params, Record};
use crate::learn::InvalidParam;

/// Why a session could not go on.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    #[error("invalid parameters: {0}")]
    Params(#[from] InvalidParam),
    #[error("{path}: cannot write the journal: {source}")]
    Journal {
        path: String,
        source: std::io::Error,
    },
}

/// The engine plus an optional journal that receives every event and record as it happens.
pub struct Session {
    engine: Engine,
    journal: Option<JournalWriter>,
}

impl Session {
    /// A new session; with `journal`, the header is written at once.
    pub fn new(seed: u64, params: Params, journal: Option<&Path>) -> Result<Session, SessionError> {
        let engine = Engine::new(seed, params)?;
        let journal = journal
            .map(|p| {
                JournalWriter::create(p, &Header::new(seed, params)).map_err(|source| {
                    SessionError::Journal {
                        path: p.display().to_string(),
                        source,
                    }
                })
            })
            .transpose()?;
        Ok(Session { engine, journal })
    }

    pub fn engine(&self) -> &Engine {
        &self.engine
    }

    /// Carries out `event`, journals it and its records, and returns the records.
    pub fn handle(&mut self, event: Event) -> Result<Vec<Record>, SessionError> {
        self.write(&Line::Event(event.clone()))?;
        let records = self.engine.apply(event);
        for r in &records {
            self.write(&Line::Record(r.clone()))?;
        }
        Ok(records)
    }

    /// Closes the journal with the final Q-table hash.
    pub fn finish(mut self) -> Result<Engine, SessionError> {
        let end = Line::End(End {
            episodes: self.engine.episodes(),
            q_hash: self.engine.learner().q.hash(),
        });
        self.write(&end)?;
        Ok(self.engine)
    }

    fn write(&mut self, line: &Line) -> Result<(), SessionError> {
        match &mut self.journal {
            Some(j) => j.write(line).map_err(|source| SessionError::Journal {
                path: j.path().display().to_string(),
                source,
            }),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::advice::{Advice, Label};
    use crate::engine::journal::{replay, Journal};

    fn sample_session(path: &Path) -> Engine {
        let mut s = Session::new(42, Params::default(), Some(path)).unwrap();
        s.handle(Event::Advise {
            advice: Advice::keystroke(Label::Get),
            input: Some(serde_json::json!({"key": "g"})),
        })
        .unwrap();
        for _ in 0..30 {
            s.handle(Event::Step).unwrap();
        }
        s.handle(Event::RunEpisodes { count: 5 }).unwrap();
        s.finish().unwrap()
    }

    #[test]
    fn journal_round_trip_keeps_every_event_and_record() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.jsonl");
        let engine = sample_session(&path);
        let j = Journal::read(&path).unwrap();
        assert_eq!(j.header.seed, 42);
        assert_eq!(j.truncated_at, None);
        let events = j
            .lines
            .iter()
            .filter(|(_, l)| matches!(l, Line::Event(_)))
            .count();
        assert_eq!(events, 32);
        let Some((_, Line::End(end))) = j.lines.last() else {
            panic!("journal ends with its end line")
        };
        assert_eq!(end.q_hash, engine.learner().q.hash());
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
        assert!(report.steps > 30);
    }

    #[test]
    fn a_tampered_journal_does_not_replay() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.jsonl");
        sample_session(&path);
        let text = std::fs::read_to_string(&path).unwrap();
        // Change the first recorded reward.
        let tampered = text.replacen("\"reward\":-0.01", "\"reward\":-0.02", 1);
        assert_ne!(tampered, text);
        std::fs::write(&path, tampered).unwrap();
        let report = replay(&path).unwrap();
        assert!(!report.reproduced());
        assert!(report.mismatch.is_some());
    }

    #[test]
    fn a_journal_cut_mid_line_replays_up_to_its_last_whole_record() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.jsonl");
        sample_session(&path);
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
    fn a_malformed_line_in_the_middle_is_an_error_naming_it() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.jsonl");
        sample_session(&path);
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        lines[4] = "{not json".to_string();
        std::fs::write(&path, lines.join("\n")).unwrap();
        let err = Journal::read(&path).unwrap_err().to_string();
        assert!(err.contains("s.jsonl:5:"), "{err}");
    }
}
