//! Bounded fuzzing of every parser of outside input: arbitrary bytes, and valid files with
//! random edits (bytes changed, inserted, deleted, the file cut short), must give a result or
//! an error, never a panic. Each property runs a fixed number of cases (proptest's shrinking
//! names the smallest failing input); the seeds are fixed, so a run is the same every time.

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, FileFailurePersistence, RngAlgorithm, TestRng, TestRunner};

use apprentice::engine::journal::{Journal, Line};
use apprentice::engine::script::Script;
use apprentice::engine::{Event, Params, Session};
use apprentice::fusion::neuron::FusionNeuron;
use apprentice::gesture::import::parse_skeleton;
use apprentice::gesture::skeleton::parse_native;
use apprentice::gesture::GestureModel;
use apprentice::learn::QTable;
use apprentice::speech::audio::read_wav;
use apprentice::speech::lexicon::{parse_commands, parse_dictionary};
use apprentice::speech::manifest::read_manifest;
use apprentice::speech::replay::read_sidecar;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// An edit of a file: where (a fraction of its length), what, and how.
#[derive(Clone, Debug)]
enum Edit {
    Set(f64, u8),
    Insert(f64, Vec<u8>),
    Delete(f64, usize),
    Truncate(f64),
}

fn edit() -> impl Strategy<Value = Edit> {
    let at = 0.0..1.0f64;
    // Bytes that matter to the parsers more often than chance would pick them.
    let byte = prop_oneof![
        any::<u8>(),
        prop::sample::select(b"0123456789.-+eE,;:{}[]\"\n\r\t #=".to_vec()),
    ];
    prop_oneof![
        3 => (at.clone(), byte.clone()).prop_map(|(a, b)| Edit::Set(a, b)),
        2 => (at.clone(), prop::collection::vec(byte, 1..8)).prop_map(|(a, b)| Edit::Insert(a, b)),
        2 => (at.clone(), 1..32usize).prop_map(|(a, n)| Edit::Delete(a, n)),
        1 => at.prop_map(Edit::Truncate),
    ]
}

fn apply(valid: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut b = valid.to_vec();
    for e in edits {
        let pos = |f: f64, len: usize| ((f * len as f64) as usize).min(len);
        match e {
            Edit::Set(f, v) if !b.is_empty() => {
                let i = pos(*f, b.len() - 1);
                b[i] = *v;
            }
            Edit::Set(..) => {}
            Edit::Insert(f, v) => {
                let i = pos(*f, b.len());
                b.splice(i..i, v.iter().copied());
            }
            Edit::Delete(f, n) => {
                let i = pos(*f, b.len());
                let j = (i + n).min(b.len());
                b.drain(i..j);
            }
            Edit::Truncate(f) => {
                let i = pos(*f, b.len());
                b.truncate(i);
            }
        }
    }
    b
}

/// Arbitrary bytes, or the valid input with 1 to 6 edits.
fn inputs(valid: Vec<u8>) -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        1 => prop::collection::vec(any::<u8>(), 0..512),
        3 => prop::collection::vec(edit(), 1..6).prop_map(move |e| apply(&valid, &e)),
    ]
}

/// A runner of `cases` cases from a fixed seed, which keeps no failure files.
fn runner(cases: u32, seed: [u8; 32]) -> TestRunner {
    let config = Config {
        cases,
        failure_persistence: Some(Box::new(FileFailurePersistence::Off)),
        ..Config::default()
    };
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &seed))
}

/// Runs `check` on `cases` inputs made from `valid`; a panic fails the test with the input.
fn fuzz(name: &str, valid: Vec<u8>, cases: u32, check: impl Fn(&[u8])) {
    let seed = name.bytes().fold([7u8; 32], |mut s, b| {
        s[b as usize % 32] ^= b;
        s
    });
    runner(cases, seed)
        .run(&inputs(valid), |bytes| {
            check(&bytes);
            Ok(())
        })
        .unwrap_or_else(|e| panic!("{name}: {e}"));
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A file for the parsers that read one.
fn file(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn read(rel: &str) -> Vec<u8> {
    std::fs::read(root().join(rel)).unwrap()
}

/// The first `n` lines of a committed file.
fn head(rel: &str, n: usize) -> Vec<u8> {
    let t = String::from_utf8(read(rel)).unwrap();
    let mut out: String = t.lines().take(n).collect::<Vec<_>>().join("\n");
    out.push('\n');
    out.into_bytes()
}

#[test]
fn skeleton_files_in_every_format() {
    let p = Path::new("g.csv");
    let native = head("recordings/gestures/test/abort-5.csv", 40);
    fuzz("native", native, 256, |b| {
        let _ = parse_native(p, &text(b));
        let _ = parse_skeleton(p, &text(b));
    });
    let lms: Vec<String> = (0..33)
        .map(|i| {
            format!(
                "{{\"x\":{},\"y\":-0.{i},\"z\":0.1,\"visibility\":0.9}}",
                i % 3
            )
        })
        .collect();
    let jsonl: String = (0..6)
        .map(|f| {
            format!(
                "{{\"t\":{},\"world_landmarks\":[{}]}}\n",
                f as f64 * 0.033,
                lms.join(",")
            )
        })
        .collect();
    fuzz("mediapipe jsonl", jsonl.into_bytes(), 256, |b| {
        let _ = parse_skeleton(p, &text(b));
    });
    let mut csv = String::from("frame,landmark,x,y,z,visibility\n");
    for f in 0..5 {
        for lm in ["0", "left_wrist", "16"] {
            csv.push_str(&format!("{f},{lm},0.1,-0.{f},0.0,0.9\n"));
        }
    }
    fuzz("mediapipe csv", csv.into_bytes(), 256, |b| {
        let _ = parse_skeleton(p, &text(b));
    });
    let msrc: String = (0..4)
        .map(|f| {
            let mut v = vec![format!("{}", 33 * f)];
            for j in 0..20 {
                v.extend([
                    format!("0.{j}"),
                    format!("{}", j as f64 * 0.1),
                    "2.5".into(),
                    "1".into(),
                ]);
            }
            v.join(" ") + "\n"
        })
        .collect();
    fuzz("msrc-12", msrc.into_bytes(), 256, |b| {
        let _ = parse_skeleton(p, &text(b));
    });
}

#[test]
fn wav_files() {
    let dir = tempfile::tempdir().unwrap();
    // A short committed recording; most edits land in its header.
    let mut valid = read("recordings/speech/espeak-en-us/abort-1.wav");
    valid.truncate(44 + 4000);
    let fix = |b: &mut Vec<u8>| {
        // Keep RIFF and data sizes consistent with the cut, so edits reach the fields.
        let n = b.len() as u32;
        b[4..8].copy_from_slice(&(n - 8).to_le_bytes());
        b[40..44].copy_from_slice(&(n - 44).to_le_bytes());
    };
    fix(&mut valid);
    fuzz("wav", valid, 256, |b| {
        let p = file(dir.path(), "f.wav", b);
        let _ = read_wav(&p);
    });
    // Header fields alone: rate, channels, bits, sizes anywhere in their range.
    let header = read("recordings/speech/espeak-en-us/abort-1.wav")[..44 + 64].to_vec();
    let runner_input = prop::collection::vec((0..44usize, any::<u8>()), 1..6);
    runner(256, [3; 32])
        .run(&runner_input, |edits| {
            let mut b = header.clone();
            for (i, v) in edits {
                b[i] = v;
            }
            let p = file(dir.path(), "h.wav", &b);
            let _ = read_wav(&p);
            Ok(())
        })
        .unwrap();
}

#[test]
fn journals() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("valid.jsonl");
    let mut s = Session::new(3, Params::default(), Some(&path)).unwrap();
    s.handle(Event::Advise {
        advice: apprentice::advice::Advice::keystroke(apprentice::advice::Label::GET),
        evidence: Some(apprentice::evidence::Evidence::Keystroke {
            key: "g ünïcode".into(),
        }),
    })
    .unwrap();
    for _ in 0..40 {
        s.handle(Event::Step).unwrap();
    }
    s.handle(Event::RunEpisodes { count: 3 }).unwrap();
    s.finish().unwrap();
    let valid = std::fs::read(&path).unwrap();
    fuzz("journal", valid.clone(), 256, |b| {
        let p = file(dir.path(), "j.jsonl", b);
        let _ = Journal::read(&p);
    });
    // Edited journals that stay short to run (at most 2,000 steps and episodes asked for)
    // replay to a result or an error.
    fuzz("journal replay", valid.clone(), 128, |b| {
        let p = file(dir.path(), "r.jsonl", b);
        let Ok(j) = Journal::read(&p) else { return };
        let work: u64 = j
            .lines
            .iter()
            .map(|(_, l)| match l {
                Line::Steps(n) => *n,
                Line::Event(Event::RunEpisodes { count }) => *count as u64 * 200,
                Line::Event(Event::Set { .. }) => 1_000_000,
                _ => 1,
            })
            .sum();
        if work <= 2_000 + j.lines.len() as u64 && j.header.params.world.max_steps <= 1_000 {
            let _ = apprentice::engine::journal::replay(&p);
        }
    });
    // Replay checks steps and runs against the episodes the check and end lines record: an
    // edited journal that records few episodes replays quickly (or is refused) whatever its
    // steps and runs claim, with no filter on them.
    fuzz("journal replay, claims", valid.clone(), 128, |b| {
        let p = file(dir.path(), "c.jsonl", b);
        let Ok(j) = Journal::read(&p) else { return };
        let recorded = j
            .lines
            .iter()
            .map(|(_, l)| match l {
                Line::Check(c) => c.first.saturating_add(c.count),
                Line::End(e) => e.episodes,
                _ => 0,
            })
            .max()
            .unwrap_or(0);
        let ended = j.lines.iter().any(|(_, l)| matches!(l, Line::End(_)));
        if ended && recorded <= 50 && j.header.params.world.max_steps <= 1_000 {
            let _ = apprentice::engine::journal::replay(&p);
        }
    });
    // Cut anywhere (a crash), a journal replays or is an error; never a panic.
    for cut in (0..valid.len()).step_by(7) {
        let p = file(dir.path(), "cut.jsonl", &valid[..cut]);
        let _ = apprentice::engine::journal::replay(&p);
    }
}

#[test]
fn scripts() {
    let p = Path::new("s.toml");
    for example in ["examples/paper-sequence.toml", "examples/multimodal.toml"] {
        fuzz(example, read(example), 256, |b| {
            let _ = Script::parse(p, &text(b));
        });
    }
}

#[test]
fn q_tables_models_and_sidecars() {
    let dir = tempfile::tempdir().unwrap();
    let p = Path::new("q.json");
    fuzz(
        "q-table",
        QTable::zeros().to_json().into_bytes(),
        128,
        |b| {
            let _ = QTable::from_json(p, &text(b));
        },
    );
    fuzz(
        "fusion neuron",
        read("models/fusion-neuron.json"),
        48,
        |b| {
            let _ = FusionNeuron::load(&file(dir.path(), "n.json", b));
        },
    );
    fuzz("gesture model", read("models/gesture.json"), 32, |b| {
        let _ = GestureModel::load(&file(dir.path(), "g.json", b));
    });
    let wav = dir.path().join("u.wav");
    std::fs::write(&wav, b"").unwrap();
    fuzz(
        "sidecar",
        read("recordings/speech/espeak-en-us/abort-1.nbest.json"),
        128,
        |b| {
            std::fs::write(dir.path().join("u.nbest.json"), b).unwrap();
            let _ = read_sidecar(&wav);
        },
    );
}

#[test]
fn lexicon_files() {
    let p = Path::new("lexicon/sentences.txt");
    fuzz(
        "sentence templates",
        read("lexicon/sentences.txt"),
        256,
        |b| {
            let _ = parse_commands(&text(b), p);
        },
    );
    let dict = head("lexicon/cmudict-en-us.dict", 200);
    fuzz("dictionary", dict, 256, |b| {
        let _ = parse_dictionary(&text(b), Path::new("d.dict"));
    });
}

#[test]
fn speech_manifests_and_recogniser_replies() {
    let dir = tempfile::tempdir().unwrap();
    fuzz(
        "manifest",
        head("recordings/speech/manifest.tsv", 30),
        128,
        |b| {
            let _ = read_manifest(&file(dir.path(), "m.tsv", b));
        },
    );
    let google = br#"{"results": [{"alternatives": [{"transcript": "go left", "confidence": 0.9}, {"transcript": "go lift"}]}, {"alternatives": [{"transcript": "now"}]}]}"#;
    fuzz("google reply", google.to_vec(), 256, |b| {
        let _ = apprentice::speech::google::parse_response(&text(b));
    });
    fuzz(
        "openai reply",
        br#"{"text": " Pick it up. "}"#.to_vec(),
        256,
        |b| {
            let _ = apprentice::speech::openai::parse_response(&text(b));
        },
    );
}

#[test]
fn the_edits_do_change_the_inputs() {
    // The fuzzing above would prove nothing if the edits left the valid files as they were.
    let valid = b"0123456789".repeat(10);
    let mut runner = TestRunner::deterministic();
    let mut changed = 0;
    for _ in 0..50 {
        let e = prop::collection::vec(edit(), 1..6)
            .new_tree(&mut runner)
            .unwrap()
            .current();
        changed += (apply(&valid, &e) != valid) as u32;
    }
    assert!(changed >= 40, "{changed} of 50");
}
