//! Speech advice (paper §IV-A, SPEC §3): audio → a pluggable recogniser's N-best list →
//! DOCKS phonetic matching against the command sentences → label λA and confidence γA.
//!
//! [`SpeechChannel`] is the one entry point frontends need: built once from a [`Backend`]
//! (the PocketSphinx model is then loaded once per process), it turns a WAV file or captured
//! audio into a [`SpeechResult`] that keeps the evidence (N-best, matched sentence, distance).

pub mod audio;
pub mod docks;
pub mod eval;
pub mod google;
pub mod grammar;
mod http;
pub mod lexicon;
pub mod lts;
pub mod mic;

pub mod numbers;
pub mod openai;
pub mod pocketsphinx;
pub mod recognizer;
pub mod replay;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::advice::{Advice, Confidence, Label, Modality, Recognition};
use crate::error::InputError;

pub use audio::Audio;
pub use docks::{Docks, DocksMatch};
pub use lexicon::Lexicon;
pub use recognizer::{Backend, BackendConfig, Hypothesis, Recognizer};

/// The most hypotheses DOCKS looks at (the paper's 10-best).
pub const NBEST: usize = 10;

/// What can go wrong turning speech into advice.
#[derive(Debug, thiserror::Error)]
pub enum SpeechError {
    /// A malformed or unreadable input file (WAV, sidecar, command sentences).
    // The input error is the source (not `transparent`), so the exit-code walk finds it.
    #[error("{0}")]
    Input(#[from] InputError),
    /// A recogniser failed on this utterance (server unreachable, HTTP error, bad reply…).
    #[error("{backend}: {message}")]
    Backend {
        backend: &'static str,
        message: String,
    },
    /// The recogniser could not be set up (model missing, no API key…).
    #[error("{0}")]
    Setup(String),
    /// Audio capture failed (no input device, stream error).
    #[error("{0}")]
    Capture(String),
}

impl SpeechError {
    /// The bad input behind this error, if that is what it is.
    pub fn input_error(&self) -> Option<&InputError> {
        match self {
            SpeechError::Input(e) => Some(e),
            _ => None,
        }
    }

    pub(crate) fn backend(backend: &'static str, message: impl Into<String>) -> Self {
        SpeechError::Backend {
            backend,
            message: message.into(),
        }
    }
}

/// The recogniser for a backend choice.
pub fn build(
    backend: Backend,
    config: &BackendConfig,
    lexicon: &Lexicon,
) -> Result<Box<dyn Recognizer>, SpeechError> {
    Ok(match backend {
        Backend::Pocketsphinx => Box::new(pocketsphinx::PocketSphinx::open_vocabulary(config)?),
        Backend::Grammar => Box::new(grammar::Grammar::new(config, lexicon)?),
        Backend::Google => Box::new(google::Google::new(config)?),
        Backend::Openai => Box::new(openai::OpenAi::new(config)?),
        Backend::Replay => Box::new(replay::Replay),
    })
}

/// What the speech channel made of one utterance, with all its evidence.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpeechResult {
    /// The recording, when the utterance came from a file.
    pub file: Option<PathBuf>,
    /// The recogniser that produced the hypotheses.
    pub backend: String,
    /// Up to 10 hypotheses, best first, duplicates removed.
    pub nbest: Vec<Hypothesis>,
    /// The hypothesis DOCKS matched best.
    pub hypothesis: String,
    /// The command sentence it matched.
    pub sentence: String,
    /// Levenshtein distance in phonemes between the two.
    pub distance: usize,
    /// λA: the label of the matched sentence.
    pub label: Label,
    /// γA = max(0, 1 − L/|s|).
    pub confidence: Confidence,
    /// For each advice class, the best confidence of any (hypothesis, sentence) pair.
    pub scores: BTreeMap<Label, f64>,
}

impl SpeechResult {
    /// The result as the shared [`Recognition`] type (scores indexed by [`Label::index`]).
    pub fn recognition(&self) -> Recognition {
        let mut scores = [0.0; 8];
        for (l, s) in &self.scores {
            scores[l.index()] = *s;
        }
        Recognition {
            label: self.label,
            confidence: self.confidence,
            scores,
        }
    }

    /// The advice this utterance gives (modality speech).
    pub fn advice(&self) -> Advice {
        Advice::new(self.label, self.confidence, Modality::Speech)
    }
}

/// Removes repeated hypotheses (same words after normalisation), keeps the first of each and
/// at most [`NBEST`].
pub fn dedup_nbest(nbest: Vec<Hypothesis>) -> Vec<Hypothesis> {
    let mut seen = std::collections::HashSet::new();
    nbest
        .into_iter()
        .filter(|h| seen.insert(lexicon::normalize(&h.text).join(" ")))
        .take(NBEST)
        .collect()
}

/// The speech channel: a recogniser and DOCKS over the command sentences. Build it once and
/// reuse it for every utterance.
pub struct SpeechChannel {
    recognizer: Box<dyn Recognizer>,
    lexicon: Lexicon,
    docks: Docks,
}

impl SpeechChannel {
    /// A channel with the bundled command sentences and the backend configured from the
    /// environment (see [`BackendConfig::from_env`]).
    pub fn new(backend: Backend) -> Result<SpeechChannel, SpeechError> {
        Self::with_config(
            backend,
            &BackendConfig::from_env(),
            Lexicon::bundled().clone(),
        )
    }

    /// A channel with an explicit backend configuration and lexicon.
    pub fn with_config(
        backend: Backend,
        config: &BackendConfig,
        lexicon: Lexicon,
    ) -> Result<SpeechChannel, SpeechError> {
        let recognizer = build(backend, config, &lexicon)?;
        Ok(Self::with_recognizer(recognizer, lexicon))
    }

    /// A channel around any recogniser.
    pub fn with_recognizer(recognizer: Box<dyn Recognizer>, lexicon: Lexicon) -> SpeechChannel {
        let docks = Docks::new(&lexicon);
        SpeechChannel {
            recognizer,
            lexicon,
            docks,
        }
    }

    /// The recogniser's name (`pocketsphinx`, `replay`, …).
    pub fn backend_name(&self) -> &'static str {
        self.recognizer.name()
    }

    pub fn lexicon(&self) -> &Lexicon {
        &self.lexicon
    }

    /// Recognises a WAV file (or, for replay, its sidecar N-best).
    pub fn recognize_wav(&mut self, path: &Path) -> Result<SpeechResult, SpeechError> {
        let nbest = self.recognizer.recognize_file(path)?;
        let mut r = self.match_hypotheses(nbest)?;
        r.file = Some(path.to_path_buf());
        Ok(r)
    }

    /// Recognises captured audio (16 kHz mono).
    pub fn recognize_audio(&mut self, audio: &Audio) -> Result<SpeechResult, SpeechError> {
        let nbest = self.recognizer.recognize(audio)?;
        self.match_hypotheses(nbest)
    }

    /// Only the recogniser's N-best (deduplicated), without DOCKS: what a sidecar stores.
    pub fn nbest_wav(&mut self, path: &Path) -> Result<Vec<Hypothesis>, SpeechError> {
        Ok(dedup_nbest(self.recognizer.recognize_file(path)?))
    }

    /// DOCKS over an N-best list (paper §IV-A). An empty list is an error for the utterance.
    pub fn match_hypotheses(&self, nbest: Vec<Hypothesis>) -> Result<SpeechResult, SpeechError> {
        let nbest = dedup_nbest(nbest);
        let texts: Vec<&str> = nbest.iter().map(|h| h.text.as_str()).collect();
        let m = self
            .docks
            .match_texts(&self.lexicon, &texts)
            .filter(|_| !nbest.is_empty())
            .ok_or_else(|| {
                SpeechError::backend(self.recognizer.name(), "empty result: no hypotheses")
            })?;
        Ok(SpeechResult {
            file: None,
            backend: self.recognizer.name().to_string(),
            hypothesis: m.hypothesis.clone(),
            sentence: m.sentence.clone(),
            distance: m.distance,
            label: m.label,
            confidence: m.confidence,
            scores: Label::ADVICE
                .into_iter()
                .map(|l| (l, m.scores[l.index()]))
                .collect(),
            nbest,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Fixed(Vec<&'static str>);

    impl Recognizer for Fixed {
        fn name(&self) -> &'static str {
            "fixed"
        }
        fn recognize(&mut self, _audio: &Audio) -> Result<Vec<Hypothesis>, SpeechError> {
            Ok(self.0.iter().map(|t| Hypothesis::new(*t, None)).collect())
        }
    }

    #[test]
    fn the_channel_keeps_the_evidence_and_fills_the_recognition() {
        let mut ch = SpeechChannel::with_recognizer(
            Box::new(Fixed(vec!["go write", "go right", "go white"])),
            Lexicon::bundled().clone(),
        );
        let r = ch
            .recognize_audio(&Audio {
                samples: vec![0; 160],
            })
            .unwrap();
        assert_eq!(r.label, Label::GoRight);
        assert_eq!(r.nbest.len(), 3);
        assert_eq!(
            r.hypothesis, "go write",
            "the first of two equal matches wins"
        );
        let rec = r.recognition();
        assert_eq!(rec.label, Label::GoRight);
        assert_eq!(rec.scores[Label::GoRight.index()], 1.0);
        assert_eq!(rec.scores[Label::Still.index()], 0.0);
        let json = serde_json::to_value(&r).unwrap();
        for key in [
            "file",
            "nbest",
            "sentence",
            "distance",
            "label",
            "confidence",
        ] {
            assert!(json.get(key).is_some(), "{key}");
        }
    }

    #[test]
    fn the_channel_can_move_to_a_worker_thread() {
        fn assert_send<T: Send>() {}
        assert_send::<SpeechChannel>();
        assert_send::<SpeechResult>();
    }

    #[test]
    fn an_empty_result_is_an_error_not_a_panic() {
        let mut ch =
            SpeechChannel::with_recognizer(Box::new(Fixed(vec![])), Lexicon::bundled().clone());
        let e = ch.recognize_audio(&Audio { samples: vec![] }).unwrap_err();
        assert_eq!(e.to_string(), "fixed: empty result: no hypotheses");
    }

    #[test]
    fn duplicates_are_removed_after_normalisation() {
        let n = dedup_nbest(vec![
            Hypothesis::new("go left", Some(-1.0)),
            Hypothesis::new("<s> go left </s>", Some(-2.0)),
            Hypothesis::new("go lift", Some(-3.0)),
        ]);
        assert_eq!(n.len(), 2);
        assert_eq!(n[1].text, "go lift");
    }
}
