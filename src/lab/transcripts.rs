//! Stored transcripts of a 1-best recogniser (a Whisper server through `--asr openai`), so its
//! figures replay without the server: `recordings/speech/whisper/MODEL.tsv`, written by
//! `apprentice speech-eval --asr openai --save-transcripts FILE` (scripts/make-whisper-transcripts)
//! and read by `speech-eval --transcripts FILE`.
//!
//! The file is tab-separated with the header `file text avg_logprob no_speech_prob`; `file` is
//! relative to the transcripts file's folder, a score the server did not give is empty, and an
//! empty `text` is a reply with nothing recognised (replayed as the same error). Scores are
//! written in Rust's shortest round-trip form, so a replay gives the very same numbers.

use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};

use crate::error::InputError;
use crate::speech::audio::Audio;
use crate::speech::manifest::read_tsv;
use crate::speech::recognizer::{Decoded, Hypothesis, Recognizer};
use crate::speech::SpeechError;

const HEADER: [&str; 4] = ["file", "text", "avg_logprob", "no_speech_prob"];

/// What the recogniser gave for one recording: its 1-best, or `None` for an empty result.
pub type Entry = Option<Hypothesis>;

/// The transcripts of one file, by recording.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Transcripts {
    /// Where they were read from (for messages).
    pub source: PathBuf,
    entries: BTreeMap<PathBuf, Entry>,
}

/// A path with `.` and `a/..` removed, made absolute against the working directory, so the
/// same file named from two folders is one key.
fn key(path: &Path) -> PathBuf {
    let abs = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_default().join(path)
    };
    let mut out = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// `to` relative to the folder `from` (both made absolute first).
fn relative(to: &Path, from: &Path) -> PathBuf {
    let (to, from) = (key(to), key(from));
    let common = to
        .components()
        .zip(from.components())
        .take_while(|(a, b)| a == b)
        .count();
    let mut out = PathBuf::new();
    for _ in from.components().skip(common) {
        out.push("..");
    }
    for c in to.components().skip(common) {
        out.push(c);
    }
    out
}

fn folder(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

fn number(path: &Path, line: usize, name: &str, field: &str) -> Result<Option<f64>, InputError> {
    if field.is_empty() {
        return Ok(None);
    }
    match field.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(Some(x)),
        _ => Err(InputError::at_line(
            path,
            line,
            format!("{name} `{field}` is not a finite number"),
        )),
    }
}

impl Transcripts {
    /// Reads a transcripts file; a malformed line is an error naming it.
    pub fn read(path: &Path) -> Result<Transcripts, InputError> {
        let dir = folder(path);
        let mut entries = BTreeMap::new();
        for (line, f) in read_tsv(path, &HEADER)? {
            let entry = if f[1].trim().is_empty() {
                None
            } else {
                Some(Hypothesis {
                    avg_logprob: number(path, line, "avg_logprob", &f[2])?,
                    no_speech_prob: number(path, line, "no_speech_prob", &f[3])?,
                    ..Hypothesis::new(f[1].trim(), None)
                })
            };
            if entries.insert(key(&dir.join(&f[0])), entry).is_some() {
                return Err(InputError::at_line(
                    path,
                    line,
                    format!("{} is listed twice", f[0]),
                ));
            }
        }
        Ok(Transcripts {
            source: path.to_path_buf(),
            entries,
        })
    }

    /// The transcripts of `path` if it exists (to add to), else none.
    pub fn read_or_empty(path: &Path) -> Result<Transcripts, InputError> {
        if path.exists() {
            Self::read(path)
        } else {
            Ok(Transcripts {
                source: path.to_path_buf(),
                entries: BTreeMap::new(),
            })
        }
    }

    /// Sets (or replaces) the entry of one recording.
    pub fn insert(&mut self, wav: &Path, entry: Entry) {
        self.entries.insert(key(wav), entry);
    }

    /// The entry of one recording, if the file has one.
    pub fn get(&self, wav: &Path) -> Option<&Entry> {
        self.entries.get(&key(wav))
    }

    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The file's text, recordings sorted by path relative to `path`'s folder.
    pub fn to_tsv(&self, path: &Path) -> String {
        let dir = folder(path);
        let mut rows: Vec<(String, &Entry)> = self
            .entries
            .iter()
            .map(|(wav, e)| (relative(wav, dir).to_string_lossy().into_owned(), e))
            .collect();
        rows.sort_by(|a, b| a.0.cmp(&b.0));
        let mut out = HEADER.join("\t");
        out.push('\n');
        let num = |x: Option<f64>| x.map(|x| x.to_string()).unwrap_or_default();
        for (file, e) in rows {
            let (text, lp, ns) = match e {
                Some(h) => (
                    h.text
                        .chars()
                        .map(|c| if c.is_control() { ' ' } else { c })
                        .collect::<String>(),
                    num(h.avg_logprob),
                    num(h.no_speech_prob),
                ),
                None => (String::new(), String::new(), String::new()),
            };
            out.push_str(&format!("{file}\t{}\t{lp}\t{ns}\n", text.trim()));
        }
        out
    }

    /// Writes the file (atomically) at `path`.
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        crate::io::write_atomic(path, self.to_tsv(path).as_bytes())
    }
}

/// Replays stored transcripts as a recogniser: a recording's 1-best, no server.
impl Recognizer for Transcripts {
    fn name(&self) -> &'static str {
        "transcripts"
    }

    fn recognize(&mut self, _audio: &Audio) -> Result<Vec<Hypothesis>, SpeechError> {
        Err(SpeechError::backend(
            "transcripts",
            "live audio has no stored transcript; transcripts only replay recordings",
        ))
    }

    fn decode_file(&mut self, path: &Path) -> Result<Decoded, SpeechError> {
        match self.get(path) {
            Some(Some(h)) => Ok(vec![h.clone()].into()),
            Some(None) => Err(SpeechError::backend(
                "transcripts",
                "empty result: nothing was recognised",
            )),
            None => Err(InputError::new(
                &self.source,
                format!(
                    "no transcript of {}; make them with `apprentice speech-eval --asr openai \
                     --save-transcripts FILE`",
                    path.display()
                ),
            )
            .into()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scored(text: &str, lp: Option<f64>, ns: Option<f64>) -> Hypothesis {
        Hypothesis {
            avg_logprob: lp,
            no_speech_prob: ns,
            ..Hypothesis::new(text, None)
        }
    }

    #[test]
    fn transcripts_round_trip_exactly_relative_to_their_folder() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("whisper/tiny.en.tsv");
        let a = dir.path().join("tune/get-2-white10.wav");
        let b = dir.path().join("festival-kal/ood-1.wav");
        let c = dir.path().join("heldout/go_left-1-clean.wav");
        let mut t = Transcripts::read_or_empty(&out).unwrap();
        assert!(t.is_empty());
        // A score with all 17 digits, a text with a tab in it, a reply with nothing in it.
        let lp = -0.699_673_642_714_818_4;
        t.insert(&a, Some(scored("Pick it\tup.", Some(lp), Some(0.0909))));
        t.insert(&b, None);
        t.insert(&c, Some(scored("go left", None, None)));
        t.write(&out).unwrap();
        let text = std::fs::read_to_string(&out).unwrap();
        assert!(
            text.contains("../tune/get-2-white10.wav\tPick it up.\t-0.6996736427148184\t0.0909\n"),
            "{text}"
        );
        assert!(text.contains("../festival-kal/ood-1.wav\t\t\t\n"), "{text}");
        let back = Transcripts::read(&out).unwrap();
        assert_eq!(back.len(), 3);
        let h = back.get(&a).unwrap().as_ref().unwrap();
        assert_eq!(
            (h.text.as_str(), h.avg_logprob, h.no_speech_prob),
            ("Pick it up.", Some(lp), Some(0.0909))
        );
        // The same recording named through another folder is the same entry.
        let other = dir.path().join("heldout/../tune/./get-2-white10.wav");
        assert_eq!(back.get(&other), back.get(&a));
        let mut r = back.clone();
        assert_eq!(
            r.decode_file(&c).unwrap().nbest,
            vec![scored("go left", None, None)]
        );
        let e = r.decode_file(&b).unwrap_err().to_string();
        assert!(e.contains("empty result"), "{e}");
        let e = r.decode_file(&dir.path().join("x.wav")).unwrap_err();
        assert!(
            e.input_error().is_some() && e.to_string().contains("no transcript of"),
            "{e}"
        );
    }

    /// The committed transcripts replayed give exactly the decisions the openai backend makes
    /// when a server answers with the same text and scores (a local 127.0.0.1 server sending
    /// each stored transcript back as `verbose_json`): the figures in docs/speech.md replay.
    #[test]
    fn the_committed_transcripts_replay_to_the_openai_backends_decisions() {
        use crate::lab::speech_eval::evaluate;
        use crate::speech::http::test_server::{start, Reply};
        use crate::speech::manifest::read_manifest;
        use crate::speech::{Backend, BackendConfig, Lexicon, SpeechChannel, SpeechResult};
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/speech");
        let items: Vec<_> = ["tune.tsv", "heldout.tsv"]
            .iter()
            .flat_map(|m| read_manifest(&root.join(m)).unwrap())
            .collect();
        for model in ["tiny.en", "base"] {
            let t = Transcripts::read(&root.join(format!("whisper/{model}.tsv"))).unwrap();
            let mut replies = Vec::new();
            for item in &items {
                let entry = t.get(&item.file);
                assert!(entry.is_some(), "{model}: no transcript of {:?}", item.file);
                let reply = match entry.unwrap() {
                    Some(h) => {
                        let mut segment = serde_json::json!({"text": h.text, "tokens": [1]});
                        if let Some(x) = h.avg_logprob {
                            segment["avg_logprob"] = x.into();
                        }
                        if let Some(x) = h.no_speech_prob {
                            segment["no_speech_prob"] = x.into();
                        }
                        serde_json::json!({"text": h.text, "segments": [segment]})
                    }
                    None => serde_json::json!({"text": ""}),
                };
                replies.push(Reply::new(200, &reply.to_string()));
            }
            let (url, _rx) = start(replies);
            let config = BackendConfig {
                openai_base_url: Some(url),
                ..BackendConfig::default()
            };
            let lexicon = Lexicon::bundled().clone();
            let mut live =
                SpeechChannel::with_config(Backend::Openai, &config, lexicon.clone()).unwrap();
            let mut replay = SpeechChannel::with_recognizer(Box::new(t), lexicon);
            let (a, b) = (evaluate(&mut live, &items), evaluate(&mut replay, &items));
            assert_eq!(a.results.len(), items.len());
            let mut accepted = 0;
            for ((file, _, x), (_, _, y)) in a.results.iter().zip(&b.results) {
                let decision = |r: &Option<SpeechResult>| {
                    r.as_ref().map(|r| {
                        (
                            r.label,
                            r.confidence,
                            r.accepted,
                            r.rule,
                            r.one_best.clone(),
                        )
                    })
                };
                assert_eq!(decision(x), decision(y), "{model}: {file:?}");
                accepted += usize::from(x.as_ref().is_some_and(|r| r.accepted));
            }
            assert!(accepted > 0, "{model}: something is accepted");
            assert_eq!(a.failures.len(), b.failures.len(), "{model}");
        }
    }

    #[test]
    fn a_malformed_transcripts_file_names_its_line() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.tsv");
        for (text, line, what) in [
            ("file\ttext\n", 1, "header"),
            (
                "file\ttext\tavg_logprob\tno_speech_prob\na.wav\tgo\n",
                2,
                "4 tab",
            ),
            (
                "file\ttext\tavg_logprob\tno_speech_prob\na.wav\tgo\tlow\t0.1\n",
                2,
                "avg_logprob `low`",
            ),
            (
                "file\ttext\tavg_logprob\tno_speech_prob\na.wav\tgo\t-1\tNaN\n",
                2,
                "no_speech_prob",
            ),
            (
                "file\ttext\tavg_logprob\tno_speech_prob\na.wav\tgo\t\t\n./a.wav\tgo\t\t\n",
                3,
                "twice",
            ),
        ] {
            std::fs::write(&p, text).unwrap();
            let e = Transcripts::read(&p).unwrap_err();
            assert_eq!(e.line, Some(line), "{text}: {e}");
            assert!(e.to_string().contains(what), "{e}");
        }
    }
}
