//! Speech advice (paper §IV-A, SPEC §3): audio → a pluggable recogniser's N-best list →
//! DOCKS phonetic matching against the command sentences → label λA and confidence γA.
//!
//! [`SpeechChannel`] is the one entry point frontends need: built once from a [`Backend`]
//! (the PocketSphinx model is then loaded once per process), it turns a WAV file or captured
//! audio into a [`SpeechResult`] that keeps the evidence (N-best, matched sentence, distance).

pub mod audio;
pub mod confidence;
pub mod denoise;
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
pub mod roc;
pub mod templates;
pub mod transcripts;
pub mod trim;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::advice::{Advice, Confidence, Label, Modality, Recognition};
use crate::error::InputError;

pub use audio::Audio;
pub use confidence::{
    ConfidenceRule, Gate, Margin, Matching, NbestGate, NbestParams, OneBestEvidence, OneBestParams,
    SpottedCheck, Verdict,
};
pub use docks::{Costs, Docks, DocksMatch};
pub use lexicon::Lexicon;
pub use recognizer::{
    Backend, BackendConfig, Decoded, DomainDecode, Hypothesis, Recognizer, Utterance,
};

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
        Backend::Pocketsphinx => denoise::Denoised::wrap(
            Box::new(pocketsphinx::PocketSphinx::verified(
                config,
                grammar::search(lexicon),
            )?),
            &config.denoise()?,
        ),
        Backend::Grammar => denoise::Denoised::wrap(
            Box::new(grammar::Grammar::new(config, lexicon)?),
            &config.denoise()?,
        ),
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
    /// The label: λA under the paper's rule, argmax c(l) under the N-best rule, the domain
    /// search's sentence's class under the verified rule.
    pub label: Label,
    /// The confidence of the rule: γA = max(0, 1 − L/|s|), the N-best c(λ), or the verified
    /// confidence (confidence.rs).
    pub confidence: Confidence,
    /// For each advice class, the rule's score: the best γ of any (hypothesis, sentence)
    /// pair (paper), or c(l) (N-best).
    pub scores: BTreeMap<Label, f64>,
    /// The rule behind `label`, `confidence` and `scores` (the N-best one when the verified
    /// rule had no domain search to verify with).
    #[serde(default)]
    pub rule: ConfidenceRule,
    /// The domain search's verdict, when the recogniser ran one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verdict: Option<Box<Verdict>>,
    /// What the 1-best rule looked at, for a single hypothesis (or under that rule).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub one_best: Option<Box<OneBestEvidence>>,
    /// The paper's λA and γA (the closest pair), whatever the rule.
    pub paper_label: Label,
    pub paper_confidence: Confidence,
    /// The N-best confidence's label and c(λ), whatever the rule (results from before it
    /// was kept separately have the paper's).
    #[serde(default = "default_label")]
    pub nbest_label: Label,
    #[serde(default)]
    pub nbest_confidence: Confidence,
    /// False when the N-best confidence is below the acceptance threshold: the utterance
    /// gives no advice. Always true under the paper's rule.
    pub accepted: bool,
}

fn default_label() -> Label {
    Label::Still
}

impl SpeechResult {
    /// The result as the shared [`Recognition`] type (scores indexed by [`Label::index`]).
    /// A rejected utterance is `still` with no scores: it gives no advice and no evidence.
    pub fn recognition(&self) -> Recognition {
        let mut scores = [0.0; 8];
        if !self.accepted {
            return Recognition {
                label: Label::Still,
                confidence: self.confidence,
                scores,
            };
        }
        for (l, s) in &self.scores {
            scores[l.index()] = *s;
        }
        Recognition {
            label: self.label,
            confidence: self.confidence,
            scores,
        }
    }

    /// The advice this utterance gives (modality speech); `None` when it was rejected.
    pub fn advice(&self) -> Option<Advice> {
        self.recognition().advice(Modality::Speech)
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
    rule: ConfidenceRule,
    params: NbestParams,
    /// How many hypotheses of a list DOCKS looks at (1: a 1-best recogniser's view).
    limit: usize,
    /// Whether the domain search's result (when the recogniser has one) is used.
    use_domain: bool,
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
            rule: ConfidenceRule::default(),
            params: NbestParams::default(),
            limit: NBEST,
            use_domain: true,
        }
    }

    /// The same channel looking only at the first `k` hypotheses of every list.
    pub fn with_nbest_limit(mut self, k: usize) -> SpeechChannel {
        self.limit = k.clamp(1, NBEST);
        self
    }

    /// The same channel ignoring the domain search, as if the recogniser had none (a cloud
    /// or 1-best recogniser's view): the verified rule is then the N-best confidence.
    pub fn without_domain(mut self) -> SpeechChannel {
        self.use_domain = false;
        self
    }

    /// The same channel reporting `rule`'s label and confidence.
    pub fn with_rule(mut self, rule: ConfidenceRule) -> SpeechChannel {
        self.rule = rule;
        self
    }

    /// The same channel with other N-best confidence parameters.
    pub fn with_params(mut self, params: NbestParams) -> SpeechChannel {
        self.params = params;
        self
    }

    /// Sets other N-best confidence parameters (as [`SpeechChannel::with_params`]).
    pub fn set_params(&mut self, params: NbestParams) {
        self.params = params;
    }

    pub fn rule(&self) -> ConfidenceRule {
        self.rule
    }

    /// How many sentences DOCKS matches against (the templates' expansion).
    pub fn sentence_count(&self) -> usize {
        self.docks.len()
    }

    /// The recogniser's name (`pocketsphinx`, `replay`, …).
    pub fn backend_name(&self) -> &'static str {
        self.recognizer.name()
    }

    pub fn lexicon(&self) -> &Lexicon {
        &self.lexicon
    }

    /// The DOCKS index over the lexicon's sentences, built once with the channel.
    pub fn docks(&self) -> &Docks {
        &self.docks
    }

    /// Recognises a WAV file (or, for replay, its sidecar N-best).
    pub fn recognize_wav(&mut self, path: &Path) -> Result<SpeechResult, SpeechError> {
        let decoded = self.recognizer.decode_file(path)?;
        recognizer::check_nbest(path, &decoded.nbest)?;
        let mut r = self.match_decoded(decoded)?;
        r.file = Some(path.to_path_buf());
        Ok(r)
    }

    /// Recognises captured audio (16 kHz mono).
    pub fn recognize_audio(&mut self, audio: &Audio) -> Result<SpeechResult, SpeechError> {
        let decoded = self.recognizer.decode(audio)?;
        recognizer::check_nbest(Path::new(self.recognizer.name()), &decoded.nbest)?;
        self.match_decoded(decoded)
    }

    /// Starts an utterance that is recognised while it is spoken: feed it audio as it comes
    /// ([`Live::push`]), read the partial hypothesis, and [`Live::finish`] it when speech
    /// ends. Recognisers that cannot decode incrementally get the whole audio at the end.
    pub fn live(&mut self, rate: u32) -> Result<Live<'_>, SpeechError> {
        let resampler = audio::StreamResampler::new(rate).map_err(SpeechError::Capture)?;
        let stream = self.recognizer.start_utterance()?;
        Ok(Live {
            channel: self,
            stream,
            samples: Vec::new(),
            resampler,
        })
    }

    /// Only the recogniser's output (the N-best deduplicated), without DOCKS: what a sidecar
    /// stores.
    pub fn decode_wav(&mut self, path: &Path) -> Result<Decoded, SpeechError> {
        let mut d = self.recognizer.decode_file(path)?;
        d.nbest = dedup_nbest(d.nbest);
        Ok(d)
    }

    /// DOCKS over an N-best list only (no domain search): [`SpeechChannel::match_decoded`].
    pub fn match_hypotheses(&self, nbest: Vec<Hypothesis>) -> Result<SpeechResult, SpeechError> {
        self.match_decoded(nbest.into())
    }

    /// DOCKS over an N-best list (paper §IV-A), then the channel's confidence rule. An empty
    /// list is an error for the utterance.
    pub fn match_decoded(&self, decoded: Decoded) -> Result<SpeechResult, SpeechError> {
        self.match_decoded_with(decoded, &self.params)
    }

    /// [`SpeechChannel::match_decoded`] with other parameters (the live decoders' θρ).
    fn match_decoded_with(
        &self,
        decoded: Decoded,
        params: &NbestParams,
    ) -> Result<SpeechResult, SpeechError> {
        let Decoded { nbest, domain } = decoded;
        let mut nbest = dedup_nbest(nbest);
        nbest.truncate(self.limit);
        let texts: Vec<&str> = nbest.iter().map(|h| h.text.as_str()).collect();
        let phones: Vec<_> = texts.iter().map(|t| self.lexicon.phonemes(t)).collect();
        let (m, each) = self
            .docks
            .analyse(&texts, &phones)
            .filter(|_| !nbest.is_empty())
            .ok_or_else(|| {
                SpeechError::backend(self.recognizer.name(), "empty result: no hypotheses")
            })?;
        // The N-best rule's γ of every hypothesis under its own costs (the paper's: DOCKS's own).
        let spotted_each;
        let nbest_each = if params.nbest_costs == Costs::LEVENSHTEIN {
            &each
        } else {
            spotted_each = self
                .docks
                .analyse_with(&params.nbest_costs, &texts, &phones)
                .expect("a non-empty list has a match")
                .1;
            &spotted_each
        };
        let nbest_rule = {
            let c = confidence::pooled(&confidence::weights(&nbest, params), nbest_each);
            // argmax c(l); ties go to the paper's label, then to the first class.
            let label = Label::ADVICE.into_iter().fold(m.label, |best, l| {
                if c[l.index()] > c[best.index()] {
                    l
                } else {
                    best
                }
            });
            let value = Confidence::clamped(c[label.index()]);
            (label, value, c, value.value() >= params.accept)
        };
        let (nbest_label, nbest_confidence) = (nbest_rule.0, nbest_rule.1);
        // The 1-best rule's evidence under its own matching (the paper's: DOCKS's own).
        let (gammas, one_best) = if params.one_best.matching == Matching::paper() {
            (each[0], OneBestEvidence::new(&each[0], m.label, &nbest[0]))
        } else {
            params
                .one_best
                .matching
                .evidence(&self.docks, &nbest[0], &phones[0])
                .expect("a non-empty list has a match")
        };
        let verdict = domain
            .as_ref()
            .filter(|_| self.use_domain)
            .map(|d| Verdict::new(d, &self.lexicon, params))
            .map(|v| v.checked(one_best, &gammas, (nbest_rule.0, &nbest_rule.2), params));
        let rule = match (self.rule, &verdict) {
            (ConfidenceRule::Verified, None) if nbest.len() == 1 => ConfidenceRule::OneBest,
            (ConfidenceRule::Verified, None) => ConfidenceRule::Nbest,
            (rule, _) => rule,
        };
        let (label, confidence, scores, accepted) = match (rule, &verdict) {
            (ConfidenceRule::Paper, _) => (m.label, m.confidence, m.scores, true),
            (ConfidenceRule::OneBest, _) => {
                let p = &params.one_best;
                let value = Confidence::clamped(one_best.confidence(p));
                let scores = one_best.scores(&gammas, p);
                (
                    one_best.label,
                    value,
                    scores,
                    value.value() >= params.accept,
                )
            }
            (ConfidenceRule::Verified, Some(v)) => match v.decision {
                Some((label, c)) => {
                    let value = Confidence::clamped(c);
                    (label, value, v.scores, value.value() >= params.accept)
                }
                // No whole command sentence: nothing to verify, no advice.
                None => (m.label, Confidence::ZERO, [0.0; 8], false),
            },
            _ => nbest_rule,
        };
        Ok(SpeechResult {
            file: None,
            backend: self.recognizer.name().to_string(),
            hypothesis: m.hypothesis.clone(),
            sentence: m.sentence.clone(),
            distance: m.distance,
            label,
            confidence,
            scores: Label::ADVICE
                .into_iter()
                .map(|l| (l, scores[l.index()]))
                .collect(),
            rule,
            verdict: verdict.map(Box::new),
            one_best: (nbest.len() == 1 || rule == ConfidenceRule::OneBest)
                .then(|| Box::new(one_best)),
            paper_label: m.label,
            paper_confidence: m.confidence,
            nbest_label,
            nbest_confidence,
            accepted,
            nbest,
        })
    }
}

/// An utterance being recognised while it is spoken (see [`SpeechChannel::live`]).
pub struct Live<'a> {
    channel: &'a mut SpeechChannel,
    stream: Option<Box<dyn Utterance>>,
    samples: Vec<i16>,
    resampler: audio::StreamResampler,
}

impl Live<'_> {
    /// Feeds mono samples at the rate given to [`SpeechChannel::live`], in [-1, 1].
    pub fn push(&mut self, mono: &[f32]) -> Result<(), SpeechError> {
        let out = self.resampler.push(mono).map_err(SpeechError::Capture)?;
        self.feed(&out)
    }

    fn feed(&mut self, out: &[f32]) -> Result<(), SpeechError> {
        let start = self.samples.len();
        self.samples
            .extend(out.iter().map(|&x| audio::sample_i16(x)));
        match &mut self.stream {
            Some(s) => s.feed(&self.samples[start..]),
            None => Ok(()),
        }
    }

    /// The recogniser's best hypothesis so far (only for incremental recognisers).
    pub fn partial(&mut self) -> Option<String> {
        self.stream.as_mut().and_then(|s| s.partial())
    }

    /// Seconds of audio fed so far.
    pub fn seconds(&self) -> f64 {
        self.samples.len() as f64 / audio::SAMPLE_RATE as f64
    }

    /// Ends the utterance: the result, and the audio (16 kHz) for saving.
    pub fn finish(mut self) -> Result<(SpeechResult, Audio), SpeechError> {
        let rest = self.resampler.flush().map_err(SpeechError::Capture)?;
        self.feed(&rest)?;
        let audio = Audio {
            samples: std::mem::take(&mut self.samples),
        };
        let (decoded, live) = match self.stream.take() {
            Some(s) => (s.finish()?, true),
            None => (self.channel.recognizer.decode(&audio)?, false),
        };
        // The microphone's decoders verify with their own θρ; a recogniser that decoded the
        // whole audio at the end is verified as a file is.
        let params = NbestParams {
            ratio_threshold: if live {
                self.channel.params.live_ratio_threshold
            } else {
                self.channel.params.ratio_threshold
            },
            ..self.channel.params
        };
        Ok((self.channel.match_decoded_with(decoded, &params)?, audio))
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
        // N-best rule, no scores: rank weights 4/7, 2/7, 1/7 over γ 1, 1 and the lower γ
        // of "go white", so just below 1.
        let pooled = rec.scores[Label::GoRight.index()];
        assert!(pooled > 6.0 / 7.0 && pooled < 1.0, "{pooled}");
        assert_eq!(rec.scores[Label::Still.index()], 0.0);
        assert_eq!(
            (r.paper_label, r.paper_confidence),
            (Label::GoRight, Confidence::ONE)
        );
        let mut paper = SpeechChannel::with_recognizer(
            Box::new(Fixed(vec!["go write", "go right", "go white"])),
            Lexicon::bundled().clone(),
        )
        .with_rule(ConfidenceRule::Paper);
        let p = paper
            .recognize_audio(&Audio {
                samples: vec![0; 160],
            })
            .unwrap();
        assert_eq!(p.recognition().scores[Label::GoRight.index()], 1.0);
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

    struct Scored(Vec<(&'static str, f64)>);

    impl Recognizer for Scored {
        fn name(&self) -> &'static str {
            "scored"
        }
        fn recognize(&mut self, _audio: &Audio) -> Result<Vec<Hypothesis>, SpeechError> {
            Ok(self
                .0
                .iter()
                .map(|(t, s)| Hypothesis::new(*t, Some(*s)))
                .collect())
        }
    }

    #[test]
    fn a_command_word_deep_in_the_list_of_unrelated_speech_is_rejected() {
        // Lattice scores as PocketSphinx gives them: the recogniser is sure of "what time is
        // it"; far down the list is "get", an exact sentence. The paper's rule takes it
        // (γA = 1); the N-best confidence weighs it by its score and rejects the utterance.
        let heard = vec![
            ("what time is it", -27_000.0),
            ("what time is a", -27_040.0),
            ("what time is", -27_100.0),
            ("what's time is it", -27_150.0),
            ("get", -27_900.0),
        ];
        let audio = Audio {
            samples: vec![0; 160],
        };
        let lexicon = || Lexicon::bundled().clone();
        let mut paper = SpeechChannel::with_recognizer(Box::new(Scored(heard.clone())), lexicon())
            .with_rule(ConfidenceRule::Paper);
        let p = paper.recognize_audio(&audio).unwrap();
        assert_eq!((p.label, p.confidence), (Label::Get, Confidence::ONE));
        assert!(p.accepted && p.advice().is_some());
        let mut product = SpeechChannel::with_recognizer(Box::new(Scored(heard)), lexicon());
        let r = product.recognize_audio(&audio).unwrap();
        assert!(!r.accepted, "{r:?}");
        assert!(r.confidence.value() < NbestParams::default().accept);
        assert_eq!(r.advice(), None);
        assert_eq!(r.recognition().label, Label::Still);
        assert_eq!(r.recognition().scores, [0.0; 8]);
        assert_eq!(
            (r.paper_label, r.paper_confidence),
            (Label::Get, Confidence::ONE)
        );
        // The same list, the command first and sure: accepted by both.
        let sure = vec![("pick it up", -26_000.0), ("pick it", -26_500.0)];
        let r = SpeechChannel::with_recognizer(Box::new(Scored(sure)), lexicon())
            .recognize_audio(&audio)
            .unwrap();
        assert!(r.accepted && r.label == Label::Get, "{r:?}");
    }

    /// A recogniser that also ran the domain search, with fixed results.
    struct Verified(Vec<(&'static str, f64)>, Option<DomainDecode>);

    impl Recognizer for Verified {
        fn name(&self) -> &'static str {
            "verified"
        }
        fn recognize(&mut self, _audio: &Audio) -> Result<Vec<Hypothesis>, SpeechError> {
            Scored(self.0.clone()).recognize(_audio)
        }
        fn decode(&mut self, audio: &Audio) -> Result<Decoded, SpeechError> {
            Ok(Decoded {
                nbest: self.recognize(audio)?,
                domain: self.1.clone(),
            })
        }
    }

    #[test]
    fn the_product_rule_verifies_the_grammar_sentence_against_the_open_vocabulary() {
        let audio = Audio {
            samples: vec![0; 160],
        };
        let domain = |sentence: &str, acoustic: f64| DomainDecode {
            nbest: vec![Hypothesis::new(sentence, Some(-4000.0))],
            acoustic,
            frames: 100,
            open_acoustic: -3000.0,
            open_frames: 100,
        };
        // The open vocabulary misheard a command the grammar found, and fits it worse (ρ =
        // θρ + 1): the grammar's label, accepted, although DOCKS on the N-best alone finds
        // nothing.
        let heard = vec![("the bed", -26_700.0), ("the dead of", -26_800.0)];
        let rho = NbestParams::default().ratio_threshold + 1.0;
        let mut ch = SpeechChannel::with_recognizer(
            Box::new(Verified(
                heard.clone(),
                Some(domain("get", -3000.0 + 100.0 * rho)),
            )),
            Lexicon::bundled().clone(),
        );
        let r = ch.recognize_audio(&audio).unwrap();
        assert_eq!(
            (r.rule, r.label, r.accepted),
            (ConfidenceRule::Verified, Label::Get, true)
        );
        let nbest_alone = r.nbest_label == Label::Get && r.nbest_confidence.value() >= 0.5;
        assert!(!nbest_alone, "{r:?}");
        assert!(r
            .verdict
            .as_ref()
            .is_some_and(|v| (v.ratio - rho).abs() < 1e-9));
        assert_eq!(r.advice().map(|a| a.label), Some(Label::Get));
        // Unrelated speech the grammar can only force onto a command: far worse acoustically.
        let mut ch = SpeechChannel::with_recognizer(
            Box::new(Verified(
                vec![("go get the mail", -26_000.0)],
                Some(domain("go get the cup", -3900.0)),
            )),
            Lexicon::bundled().clone(),
        );
        let r = ch.recognize_audio(&audio).unwrap();
        assert!(!r.accepted && r.advice().is_none(), "{r:?}");
        assert_eq!(r.label, Label::Get);
        // Without a domain search (a cloud recogniser) the rule is the N-best confidence…
        let mut ch = SpeechChannel::with_recognizer(
            Box::new(Verified(
                vec![("go left", -26_000.0), ("go lift", -26_300.0)],
                None,
            )),
            Lexicon::bundled().clone(),
        );
        let r = ch.recognize_audio(&audio).unwrap();
        assert_eq!(
            (r.rule, r.label, r.accepted),
            (ConfidenceRule::Nbest, Label::GoLeft, true)
        );
        assert_eq!((r.nbest_label, r.nbest_confidence), (r.label, r.confidence));
        assert_eq!(r.one_best, None);
        // …and for a single text (a Whisper server) the 1-best rule.
        let mut ch = SpeechChannel::with_recognizer(
            Box::new(Verified(vec![("go left", -26_000.0)], None)),
            Lexicon::bundled().clone(),
        );
        let r = ch.recognize_audio(&audio).unwrap();
        assert_eq!(
            (r.rule, r.label, r.accepted),
            (ConfidenceRule::OneBest, Label::GoLeft, true)
        );
        assert_eq!(r.one_best.as_ref().map(|e| e.gamma), Some(1.0));
    }

    #[test]
    fn a_single_text_unsure_of_speech_or_far_from_every_command_is_rejected() {
        let heard = |text: &str, ns: f64, one_best: OneBestParams| {
            let h = Hypothesis {
                no_speech_prob: Some(ns),
                avg_logprob: Some(-0.4),
                ..Hypothesis::new(text, None)
            };
            let params = NbestParams {
                one_best,
                ..NbestParams::default()
            };
            SpeechChannel::with_recognizer(Box::new(Fixed(vec![])), Lexicon::bundled().clone())
                .with_params(params)
                .match_hypotheses(vec![h])
                .unwrap()
        };
        let defaults = OneBestParams::default();
        let sure = heard("pick up the cup", 0.05, defaults);
        assert!(sure.accepted && sure.label == Label::Get, "{sure:?}");
        // Unrelated speech sharing a word with a command: γ of its best class is low.
        let mail = heard("go get the mail", 0.05, defaults);
        assert!(!mail.accepted && mail.advice().is_none(), "{mail:?}");
        // The paper's rule on the same text would accept it as advice.
        assert!(mail.paper_confidence.value() >= 0.5, "{mail:?}");
        // With a no-speech gate (off by default), a text the recogniser thinks was likely
        // not speech is rejected.
        let gated = OneBestParams {
            max_no_speech: 0.4,
            ..defaults
        };
        assert!(heard("pick up the cup", 0.05, gated).accepted);
        assert!(!heard("pick up the cup", 0.7, gated).accepted);
    }

    /// The 1-best rule's result for one text under `matching` (default thresholds).
    fn one_text(text: &str, matching: Matching) -> SpeechResult {
        let params = NbestParams {
            one_best: OneBestParams {
                matching,
                ..OneBestParams::default()
            },
            ..NbestParams::default()
        };
        SpeechChannel::with_recognizer(Box::new(Fixed(vec![])), Lexicon::bundled().clone())
            .with_params(params)
            .match_hypotheses(vec![Hypothesis::new(text, None)])
            .unwrap()
    }

    #[test]
    fn a_phrasing_with_words_the_templates_lack_is_matched_and_gamma_a_is_unchanged() {
        let product = OneBestParams::default().matching;
        assert_ne!(product, Matching::paper());
        // No template says "could you", "head over" or "now" after "to the left".
        let text = "could you head over to the left now";
        let spotted = one_text(text, product);
        let paper = one_text(text, Matching::paper());
        assert!(
            spotted.accepted && spotted.label == Label::GoLeft,
            "{spotted:?}"
        );
        assert!(!paper.accepted, "{paper:?}");
        let (s, p) = (spotted.one_best.unwrap(), paper.one_best.unwrap());
        assert!(s.gamma > p.gamma && s.margin > p.margin, "{s:?} {p:?}");
        // The paper's γA is DOCKS's Levenshtein γ whatever the 1-best matching.
        let lex = Lexicon::bundled();
        let docks = Docks::new(lex).match_texts(lex, &[text]).unwrap();
        assert_eq!(spotted.paper_confidence, docks.confidence);
        assert_eq!(paper.paper_confidence, docks.confidence);
        assert_eq!(spotted.paper_label, docks.label);
        // Unrelated speech still falls short of a command.
        for unrelated in ["go get the mail", "what time is it", "take a seat"] {
            assert!(!one_text(unrelated, product).accepted, "{unrelated}");
        }
    }

    #[test]
    fn the_between_class_margin_lets_one_word_decide_a_long_sentence() {
        let between = Matching::new(2, 2, Margin::Between);
        for (text, label) in [
            ("please head over to your right side now", Label::GoRight),
            ("please head over to your left side now", Label::GoLeft),
        ] {
            let gamma = one_text(text, Matching::new(2, 2, Margin::Gamma));
            let b = one_text(text, between);
            let (g, e) = (gamma.one_best.unwrap(), b.one_best.unwrap());
            assert_eq!((g.label, e.label), (label, label), "{text}");
            // Left and right differ in 3 of 30-odd phonemes: γ's difference stays small, the
            // margin where the classes differ is large.
            assert!(g.margin < 0.15 && e.margin > 0.5, "{text}: {g:?} {e:?}");
        }
        // A sentence itself sits at margin 1, whatever its length.
        let lex = Lexicon::bundled();
        let docks = Docks::new(lex);
        let costs = between.costs;
        for s in [
            "go left",
            "move to the left",
            "can you return to the start please",
        ] {
            let l = docks.match_texts(lex, &[s]).unwrap().label;
            assert_eq!(
                docks.between_margin(&costs, &lex.phonemes(s), l),
                1.0,
                "{s}"
            );
        }
        // Nearer another class than its own: below 0.
        let far = docks.between_margin(&costs, &lex.phonemes("go right"), Label::GoLeft);
        assert!(far < 0.0, "{far}");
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
