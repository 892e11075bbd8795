//! The recogniser interface: audio in, up to 10 hypotheses out. One file per backend; the
//! backends depend on this file, never the other way ([`super::build`] picks one).

use std::path::Path;
use std::time::Duration;

use serde::{Deserialize, Serialize};

use super::audio::{read_wav, Audio};
use super::SpeechError;
use crate::error::InputError;

/// One recognition hypothesis: its text and the backend's score where it gives one
/// (PocketSphinx: log path score; Google: confidence of the top alternative), and what a
/// Whisper-class server says of its transcript (OpenAI's `verbose_json` segments).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Hypothesis {
    pub text: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub score: Option<f64>,
    /// The mean log-probability of the transcript's tokens (natural log; 0 is certain).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub avg_logprob: Option<f64>,
    /// The recogniser's probability that the audio holds no speech at all.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub no_speech_prob: Option<f64>,
}

impl Hypothesis {
    pub fn new(text: impl Into<String>, score: Option<f64>) -> Self {
        Hypothesis {
            text: text.into(),
            score,
            avg_logprob: None,
            no_speech_prob: None,
        }
    }
}

/// The best path of a domain-constrained second search over the same utterance (the JSGF
/// grammar of the command sentences), with the acoustic scores a likelihood-ratio test
/// compares: the grammar's best path against the open-vocabulary search's best path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainDecode {
    /// The grammar search's hypotheses, best first (lattice path scores): a command sentence
    /// when the search reached the end of one.
    pub nbest: Vec<Hypothesis>,
    /// Acoustic log-likelihood of the grammar's best path (sum over its segments, in the
    /// decoder's log base, 1.0001), and the frames (10 ms) its segments cover.
    pub acoustic: f64,
    pub frames: u32,
    /// The same for the open-vocabulary search's best path over the same audio.
    pub open_acoustic: f64,
    pub open_frames: u32,
}

impl DomainDecode {
    /// ρ: log P(audio | best command path) − log P(audio | best free path), per frame of each
    /// path, in the decoder's log base: about 0 when the grammar found what the open vocabulary
    /// heard, more and more negative the further the audio is from every command sentence.
    pub fn ratio(&self) -> f64 {
        self.acoustic / f64::from(self.frames.max(1))
            - self.open_acoustic / f64::from(self.open_frames.max(1))
    }
}

/// The longest hypothesis a recogniser's reply (or a sidecar) may hold, in characters: a spoken
/// command is a few words, and DOCKS's time grows with a hypothesis's phones.
pub const MAX_HYPOTHESIS_CHARS: usize = 1000;
/// The most hypotheses of one N-best list.
pub const MAX_NBEST: usize = 100;

/// Refuses an N-best list longer than [`MAX_NBEST`] or with a hypothesis longer than
/// [`MAX_HYPOTHESIS_CHARS`], before DOCKS sees it; `source` is the file (or recogniser).
pub fn check_nbest(source: &Path, nbest: &[Hypothesis]) -> Result<(), InputError> {
    if nbest.len() > MAX_NBEST {
        return Err(InputError::new(
            source,
            format!("{} hypotheses: at most {MAX_NBEST}", nbest.len()),
        ));
    }
    match nbest
        .iter()
        .find(|h| h.text.chars().count() > MAX_HYPOTHESIS_CHARS)
    {
        Some(h) => Err(InputError::new(
            source,
            format!(
                "a hypothesis of {} characters: at most {MAX_HYPOTHESIS_CHARS}",
                h.text.chars().count()
            ),
        )),
        None => Ok(()),
    }
}

/// A recogniser's whole output for one utterance: the N-best list and, for a recogniser that
/// also runs the domain-constrained search, that search's result.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Decoded {
    pub nbest: Vec<Hypothesis>,
    pub domain: Option<DomainDecode>,
}

impl From<Vec<Hypothesis>> for Decoded {
    fn from(nbest: Vec<Hypothesis>) -> Self {
        Decoded {
            nbest,
            domain: None,
        }
    }
}

/// Turns audio into an N-best list. Implementations keep their expensive state (a loaded
/// model, an HTTP agent) between calls.
pub trait Recognizer: Send {
    /// The backend's name as written on the command line.
    fn name(&self) -> &'static str;

    /// Hypotheses for 16 kHz mono audio, best first.
    fn recognize(&mut self, audio: &Audio) -> Result<Vec<Hypothesis>, SpeechError>;

    /// The N-best list and, where the recogniser has one, the domain search's result.
    fn decode(&mut self, audio: &Audio) -> Result<Decoded, SpeechError> {
        Ok(self.recognize(audio)?.into())
    }

    /// [`Recognizer::decode`] for a WAV file (replay: its sidecar).
    fn decode_file(&mut self, path: &Path) -> Result<Decoded, SpeechError> {
        let audio = read_wav(path)?;
        self.decode(&audio)
    }

    /// Starts decoding an utterance while it is spoken, for recognisers that can
    /// (PocketSphinx); `None` for the others, which get the whole utterance at the end.
    fn start_utterance(&mut self) -> Result<Option<Box<dyn Utterance>>, SpeechError> {
        Ok(None)
    }

    /// Whether what the recogniser depends on still runs (the server it started); an error
    /// once it does not, said as the next utterance would say it.
    fn health(&mut self) -> Result<(), SpeechError> {
        Ok(())
    }
}

/// An utterance being decoded while it is spoken (16 kHz mono samples fed as they come).
pub trait Utterance {
    fn feed(&mut self, samples: &[i16]) -> Result<(), SpeechError>;
    /// The best hypothesis so far, if any.
    fn partial(&mut self) -> Option<String>;
    /// Ends the utterance: its N-best list, best first (and the domain search's result).
    fn finish(self: Box<Self>) -> Result<Decoded, SpeechError>;
}

/// The recognisers to choose from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Backend {
    /// Offline, open vocabulary: PocketSphinx with its US-English language model.
    Pocketsphinx,
    /// Offline, closed set: PocketSphinx restricted to a JSGF grammar of the command sentences.
    Grammar,
    /// Google Cloud Speech-to-Text v1 (`speech:recognize`).
    Google,
    /// An OpenAI-compatible `/v1/audio/transcriptions` server.
    Openai,
    /// Whisper on this machine: the OpenAI-compatible backend against `scripts/whisper-server`,
    /// started on a free port and stopped at the end (or `APPRENTICE_OPENAI_BASE_URL`'s server).
    Whisper,
    /// Both on every utterance: PocketSphinx live (its N-best and domain search) and Whisper
    /// on the finished utterance (as `whisper`), one decision from the two.
    #[value(name = "pocketsphinx+whisper")]
    #[serde(rename = "pocketsphinx+whisper")]
    PocketsphinxWhisper,
    /// The N-best list stored next to each recording (`NAME.nbest.json`).
    Replay,
}

impl Backend {
    pub fn as_str(self) -> &'static str {
        match self {
            Backend::Pocketsphinx => "pocketsphinx",
            Backend::Grammar => "grammar",
            Backend::Google => "google",
            Backend::Openai => "openai",
            Backend::Whisper => "whisper",
            Backend::PocketsphinxWhisper => "pocketsphinx+whisper",
            Backend::Replay => "replay",
        }
    }
}

impl std::fmt::Display for Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Where the cloud backends are and how to reach them. The API keys are never printed:
/// `Debug` hides them.
#[derive(Clone, Default, PartialEq, Eq)]
pub struct BackendConfig {
    /// Google `speech:recognize` URL (default: Google's v1 endpoint).
    pub google_endpoint: Option<String>,
    pub google_api_key: Option<String>,
    /// A key from the generic `GOOGLE_API_KEY`: sent only to Google's own endpoint.
    pub google_generic_key: Option<String>,
    /// Base URL of the OpenAI-compatible server (the path `/v1/audio/transcriptions` is added).
    pub openai_base_url: Option<String>,
    pub openai_api_key: Option<String>,
    /// A key from the generic `OPENAI_API_KEY`: sent only to OpenAI's own endpoint, never to
    /// the default local server or another URL.
    pub openai_generic_key: Option<String>,
    /// Model name sent to the OpenAI-compatible server (default `whisper-1`).
    pub openai_model: Option<String>,
    /// BCP-47 language code (default `en-US`).
    pub language: Option<String>,
    /// Timeout of one HTTP request (default 15 s).
    pub timeout: Option<Duration>,
    /// PocketSphinx model folder (default Debian's `/usr/share/pocketsphinx/model/en-us`).
    pub pocketsphinx_model: Option<std::path::PathBuf>,
    /// A file for PocketSphinx's log (default: no log at all).
    pub pocketsphinx_log: Option<std::path::PathBuf>,
    /// Extra decoder options, e.g. `["-beam", "1e-40"]` (after the built-in ones, so they win).
    pub pocketsphinx_args: Vec<String>,
    /// The speech enhancer before the PocketSphinx backends (`APPRENTICE_DENOISE`: `off`, or
    /// settings over the defaults, see [`super::denoise::DenoiseParams::parse`]); on when unset.
    pub denoise: Option<String>,
    /// The vocabulary hint of the recognisers that take one (Whisper's prompt, Google's
    /// phrases): the lexicon's short commands unless replaced or turned off.
    pub hint: super::hint::HintChoice,
    /// The model of the server `--asr whisper` starts.
    pub whisper_model: super::whisper::WhisperModel,
    /// The command that starts that server (default `scripts/whisper-server`).
    pub whisper_server: Option<std::path::PathBuf>,
    /// How long it may take to answer (default [`super::whisper::DEFAULT_START_TIMEOUT`]).
    pub whisper_start_timeout: Option<Duration>,
}

impl std::fmt::Debug for BackendConfig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let hidden = |k: &Option<String>| k.as_ref().map(|_| "<hidden>");
        f.debug_struct("BackendConfig")
            .field("google_endpoint", &self.google_endpoint)
            .field("google_api_key", &hidden(&self.google_api_key))
            .field("google_generic_key", &hidden(&self.google_generic_key))
            .field("openai_base_url", &self.openai_base_url)
            .field("openai_api_key", &hidden(&self.openai_api_key))
            .field("openai_generic_key", &hidden(&self.openai_generic_key))
            .field("openai_model", &self.openai_model)
            .field("language", &self.language)
            .field("timeout", &self.timeout)
            .field("pocketsphinx_model", &self.pocketsphinx_model)
            .field("pocketsphinx_log", &self.pocketsphinx_log)
            .field("pocketsphinx_args", &self.pocketsphinx_args)
            .field("denoise", &self.denoise)
            .field("hint", &self.hint)
            .field("whisper_model", &self.whisper_model)
            .field("whisper_server", &self.whisper_server)
            .field("whisper_start_timeout", &self.whisper_start_timeout)
            .finish()
    }
}

/// How long one request to a recogniser may take, unless configured…
pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(15);
/// …and the range a configured value is clamped to.
pub const TIMEOUTS: std::ops::RangeInclusive<Duration> =
    Duration::from_millis(100)..=Duration::from_secs(600);

/// A timeout in seconds as configured (`APPRENTICE_SPEECH_TIMEOUT`, read by the command line),
/// and what was done with it if it was not usable as given, for the caller to say: not a number (or not above 0) gives the default, a value out of [`TIMEOUTS`]
/// (`inf`, `1e20`) is clamped.
pub fn timeout_from(text: &str) -> (Duration, Option<String>) {
    let (lo, hi) = (*TIMEOUTS.start(), *TIMEOUTS.end());
    match text.trim().parse::<f64>() {
        Ok(s) if s > 0.0 && s.is_finite() || s == f64::INFINITY => {
            if s > hi.as_secs_f64() {
                (hi, Some(format!("clamped to {} s", hi.as_secs())))
            } else if s < lo.as_secs_f64() {
                (lo, Some(format!("clamped to {} s", lo.as_secs_f64())))
            } else {
                (Duration::from_secs_f64(s), None)
            }
        }
        _ => (
            DEFAULT_TIMEOUT,
            Some(format!(
                "not a number of seconds above 0; using {} s",
                DEFAULT_TIMEOUT.as_secs()
            )),
        ),
    }
}

impl BackendConfig {
    /// The speech enhancer's settings; a setting it does not understand is a setup error.
    pub fn denoise(&self) -> Result<super::denoise::DenoiseParams, SpeechError> {
        match &self.denoise {
            None => Ok(Default::default()),
            Some(text) => super::denoise::DenoiseParams::parse(text)
                .map_err(|e| SpeechError::Setup(format!("APPRENTICE_DENOISE={text}: {e}"))),
        }
    }

    pub fn timeout(&self) -> Duration {
        self.timeout.unwrap_or(DEFAULT_TIMEOUT)
    }

    pub fn language(&self) -> &str {
        self.language.as_deref().unwrap_or("en-US")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timeouts_from_the_environment_are_validated_and_clamped() {
        let s = |x: f64| Duration::from_secs_f64(x);
        for (text, want, said) in [
            ("2.5", s(2.5), None),
            (" 30 ", s(30.0), None),
            ("inf", s(600.0), Some("clamped to 600 s")),
            ("1e20", s(600.0), Some("clamped to 600 s")),
            ("0.001", s(0.1), Some("clamped to 0.1 s")),
            ("-3", DEFAULT_TIMEOUT, Some("not a number")),
            ("0", DEFAULT_TIMEOUT, Some("not a number")),
            ("NaN", DEFAULT_TIMEOUT, Some("not a number")),
            ("-inf", DEFAULT_TIMEOUT, Some("not a number")),
            ("soon", DEFAULT_TIMEOUT, Some("not a number")),
        ] {
            let (got, note) = timeout_from(text);
            assert_eq!(got, want, "{text}");
            match said {
                Some(w) => assert!(
                    note.as_deref().unwrap_or("").contains(w),
                    "{text}: {note:?}"
                ),
                None => assert_eq!(note, None, "{text}"),
            }
        }
    }
}
