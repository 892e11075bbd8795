//! Journals and their typed evidence: every committed journal replays, journals of format 2
//! (free JSON evidence) are read into the typed evidence and still reproduce, and a new
//! journal gives back the evidence it was written with.

use std::path::{Path, PathBuf};

use apprentice::advice::Label;
use apprentice::advisor::{ChannelOptions, FileAdvisor};
use apprentice::engine::journal::{replay, Journal, Line, FORMAT_2, VERSION};
use apprentice::engine::script::Advisor;
use apprentice::engine::{Event, Params, Record, Session};
use apprentice::evidence::Evidence;
use apprentice::speech::Backend;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Every journal under `dir` (its first line names the journal format).
fn journals_under(dir: &Path, found: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            journals_under(&p, found);
        } else if p.extension().is_some_and(|x| x == "jsonl") {
            let text = std::fs::read_to_string(&p).unwrap_or_default();
            if text
                .lines()
                .next()
                .is_some_and(|l| l.contains("\"apprentice-journal\""))
            {
                found.push(p);
            }
        }
    }
}

/// The advice events' evidence of a journal, in order.
fn evidence_of(path: &Path) -> Vec<Option<Evidence>> {
    Journal::read(path)
        .unwrap()
        .lines
        .into_iter()
        .filter_map(|(_, l)| match l {
            Line::Event(Event::Advise { evidence, .. }) => Some(evidence),
            _ => None,
        })
        .collect()
}

#[test]
fn every_committed_journal_replays_and_reproduces() {
    let mut found = Vec::new();
    for dir in ["tests", "docs", "recordings", "examples"] {
        journals_under(&root().join(dir), &mut found);
    }
    assert!(
        found.len() >= 4,
        "the format-2 journals of tests/data: {found:?}"
    );
    for path in found {
        let report = replay(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(report.reproduced(), "{}: {report:?}", path.display());
        assert!(report.events > 0, "{}", path.display());
    }
}

#[test]
fn format_2_evidence_is_read_into_the_typed_one() {
    let dir = root().join("tests/data/journals");
    assert_eq!(
        Journal::read(&dir.join("format2-screen.jsonl"))
            .unwrap()
            .header
            .version,
        FORMAT_2
    );
    // The screen: a fused utterance, a fused live gesture window, a key.
    let screen = evidence_of(&dir.join("format2-screen.jsonl"));
    let Some(Evidence::Fused(f)) = &screen[0] else {
        panic!("{screen:?}")
    };
    let s = f.speech.as_ref().expect("the utterance");
    assert_eq!(
        (s.label, s.rule, s.hypothesis.as_str()),
        (Label::GET, None, "pick it up")
    );
    assert_eq!(s.nbest.len(), 10);
    let Some(Evidence::Fused(f)) = &screen[1] else {
        panic!("{screen:?}")
    };
    let g = f.gesture.as_ref().expect("the gesture window");
    assert_eq!(
        (g.label, g.time, g.counts[1]),
        (Label::GO_RIGHT, Some(1.6333), 5)
    );
    assert_eq!(screen[2], Some(Evidence::Keystroke { key: "g".into() }));
    // A script: an utterance, a whole gesture file (the same shape as the screen's), fused.
    let script = evidence_of(&dir.join("format2-script.jsonl"));
    let Some(Evidence::Gesture(g)) = &script[1] else {
        panic!("{script:?}")
    };
    assert_eq!((g.time, g.windows, g.counts[1]), (None, Some(27), 5));
    assert!(matches!(&script[0], Some(Evidence::Speech(s)) if s.label == Label::GET));
    assert!(matches!(&script[2], Some(Evidence::Fused(f))
        if f.speech.is_some() && f.gesture.as_ref().is_some_and(|g| g.counts[5] == 3)));
    // The demo's simulated trainer.
    let demo = evidence_of(&dir.join("format2-demo.jsonl"));
    assert!(!demo.is_empty());
    assert!(demo.iter().all(|e| *e
        == Some(Evidence::Simulated {
            trainer: "oracle".into()
        })));
}

#[test]
fn a_format_2_journal_whose_evidence_is_not_understood_still_replays_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("odd.jsonl");
    let header = std::fs::read_to_string(root().join("tests/data/journals/format2-demo.jsonl"))
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string();
    let advise = r#"{"event":{"kind":"advise","advice":{"label":"get","confidence":1.0,"modality":"keystroke"},"input":{"said":"café"}}}"#;
    std::fs::write(&path, format!("{header}\n{advise}\n{{\"steps\":3}}\n")).unwrap();
    let report = replay(&path).unwrap();
    assert!(report.reproduced(), "{report:?}");
    assert_eq!(report.steps, 3);
    assert_eq!(
        evidence_of(&path),
        vec![Some(Evidence::NotUnderstood {
            json: r#"{"said":"café"}"#.into()
        })]
    );
}

#[test]
fn a_new_journal_gives_back_its_typed_evidence() {
    let wav = root().join("recordings/speech/festival-kal/get-2.wav");
    let gesture = root().join("recordings/gestures/test/go_right-5.csv");
    let mut channels = FileAdvisor::new(&ChannelOptions::default());
    let (a, speech) = channels.speech(&wav, Some(Backend::Replay)).unwrap();
    let (b, gest) = channels.gesture(&gesture).unwrap();
    let (c, fused) = channels
        .fused(&wav, Some(Backend::Replay), &gesture, None)
        .unwrap();
    let Evidence::Speech(s) = &speech else {
        panic!("{speech:?}")
    };
    assert!(s.rule.is_some(), "the rule the channel used is kept");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("typed.jsonl");
    let options = apprentice::engine::JournalOptions {
        step_records: true,
        ..Default::default()
    };
    let mut session = Session::with_options(9, Params::default(), Some(&path), options).unwrap();
    let written = vec![speech, gest, fused];
    for (advice, evidence) in [a, b, c].into_iter().zip(written.clone()) {
        session
            .handle(Event::Advise {
                advice,
                evidence: Some(evidence),
            })
            .unwrap();
        session.handle(Event::Step).unwrap();
    }
    session.handle(Event::RunEpisodes { count: 2 }).unwrap();
    session.finish().unwrap();
    let journal = Journal::read(&path).unwrap();
    assert_eq!(journal.header.version, VERSION);
    let read: Vec<Evidence> = evidence_of(&path).into_iter().flatten().collect();
    assert_eq!(read, written);
    let records: Vec<Evidence> = journal
        .lines
        .into_iter()
        .filter_map(|(_, l)| match l {
            Line::Record(Record::Advice { evidence, .. }) => evidence,
            _ => None,
        })
        .collect();
    assert_eq!(records, written, "the advice records keep it too");
    let report = replay(&path).unwrap();
    assert!(report.reproduced(), "{report:?}");
    assert!(report.digests >= 2);
}
