//! Offline recognition with PocketSphinx (Debian's 5prealpha library and its US-English model),
//! through a small hand-written FFI.
//!
//! The decoder is loaded once per process and shared (behind a mutex) by the open-vocabulary
//! and the grammar backend, which only switch its search. Its log goes to a file or nowhere.

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, MutexGuard};

use super::audio::Audio;
use super::recognizer::{BackendConfig, Decoded, Hypothesis, Recognizer, Utterance};
use super::SpeechError;

/// Debian's location of the US-English model (package `pocketsphinx-en-us`).
pub const DEFAULT_MODEL: &str = "/usr/share/pocketsphinx/model/en-us";

mod decoder;
mod ffi;

pub use decoder::check_model;
use decoder::{clean, Decoder, Searched};

/// Which search the shared decoder runs for an utterance.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Search {
    /// The model's trigram language model (open vocabulary).
    LanguageModel,
    /// A JSGF grammar, registered under this name.
    Grammar { name: String, jsgf: String },
}

static DECODER: Mutex<Option<Decoder>> = Mutex::new(None);
/// The microphone's decoder (running cepstral mean), used while the trainer speaks.
static LIVE_DECODER: Mutex<Option<Decoder>> = Mutex::new(None);
/// The microphone's second decoder, for the domain search (fed at the same time).
static LIVE_DOMAIN_DECODER: Mutex<Option<Decoder>> = Mutex::new(None);
static LOADS: AtomicUsize = AtomicUsize::new(0);

/// How many times this process has loaded a PocketSphinx model for files (once, normally;
/// the microphone's decoder is loaded once more, on first use).
pub fn model_loads() -> usize {
    LOADS.load(Ordering::SeqCst)
}

/// Which of the process's decoders: files share one (it switches searches), the microphone
/// has one per search so both can be fed while the trainer speaks.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Files,
    Live,
    LiveDomain,
}

/// The process's decoder of a kind, loaded first if needed.
fn lock_decoder(
    config: &BackendConfig,
    kind: Kind,
) -> Result<MutexGuard<'static, Option<Decoder>>, SpeechError> {
    let model = config
        .pocketsphinx_model
        .clone()
        .unwrap_or_else(|| PathBuf::from(DEFAULT_MODEL));
    let cell = match kind {
        Kind::Files => &DECODER,
        Kind::Live => &LIVE_DECODER,
        Kind::LiveDomain => &LIVE_DOMAIN_DECODER,
    };
    let mut guard = cell.lock().unwrap_or_else(|e| e.into_inner());
    if guard.as_ref().is_none_or(|d| d.model != model) {
        // A failed load keeps the decoder already loaded.
        *guard = Some(Decoder::load(
            &model,
            config.pocketsphinx_log.as_deref(),
            &config.pocketsphinx_args,
            kind != Kind::Files,
        )?);
        if kind == Kind::Files {
            LOADS.fetch_add(1, Ordering::SeqCst);
        }
    }
    Ok(guard)
}

/// Runs `f` on the process's decoder for files, loading it first if needed.
fn with_decoder<T>(
    config: &BackendConfig,
    f: impl FnOnce(&mut Decoder) -> Result<T, SpeechError>,
) -> Result<T, SpeechError> {
    let mut guard = lock_decoder(config, Kind::Files)?;
    f(guard.as_mut().expect("loaded by lock_decoder"))
}

/// One search of an utterance decoded while it is spoken, on a microphone decoder (held for
/// the whole utterance). Dropping it unfinished ends the utterance.
struct LiveSearch {
    guard: MutexGuard<'static, Option<Decoder>>,
    open: bool,
}

impl LiveSearch {
    fn start(config: &BackendConfig, kind: Kind, search: &Search) -> Result<Self, SpeechError> {
        let mut guard = lock_decoder(config, kind)?;
        let d = guard.as_mut().expect("loaded by lock_decoder");
        d.select(search)?;
        d.start()?;
        Ok(LiveSearch { guard, open: true })
    }

    fn decoder(&mut self) -> &mut Decoder {
        self.guard.as_mut().expect("loaded by lock_decoder")
    }

    fn end(&mut self) -> Result<Searched, SpeechError> {
        self.open = false;
        self.decoder().end()
    }
}

impl Drop for LiveSearch {
    fn drop(&mut self) {
        if self.open {
            // SAFETY: valid decoder with an utterance started.
            unsafe { ffi::ps_end_utt(self.decoder().ps) };
        }
    }
}

/// An utterance decoded while it is spoken: the open-vocabulary search and, for the product's
/// recogniser, the domain search on a second decoder, both fed every chunk as it comes.
pub struct Stream {
    open: LiveSearch,
    domain: Option<LiveSearch>,
}

impl Utterance for Stream {
    fn feed(&mut self, samples: &[i16]) -> Result<(), SpeechError> {
        self.open.decoder().process(samples, false)?;
        match &mut self.domain {
            Some(d) => d.decoder().process(samples, false),
            None => Ok(()),
        }
    }

    fn partial(&mut self) -> Option<String> {
        self.open
            .decoder()
            .hypothesis()
            .map(|(t, _)| clean(&t))
            .filter(|t| !t.is_empty())
    }

    /// Both searches' final passes run at once, one per thread (the end-of-speech latency is
    /// the slower of the two, not their sum).
    fn finish(mut self: Box<Self>) -> Result<Decoded, SpeechError> {
        let Stream { open, domain } = &mut *self;
        let (open, domain) = std::thread::scope(|s| {
            let domain = domain.as_mut().map(|d| {
                d.open = false;
                let decoder: &mut Decoder = d.decoder();
                s.spawn(move || decoder.end())
            });
            let open = open.end();
            let domain = domain.map(|h| {
                h.join().unwrap_or_else(|_| {
                    Err(SpeechError::backend(
                        "pocketsphinx",
                        "the domain search failed",
                    ))
                })
            });
            (open, domain)
        });
        Ok(open?.with_domain(domain.transpose()?))
    }
}

/// The PocketSphinx recogniser, with the search it runs and, optionally, the domain search it
/// runs next to it (a second pass over the same audio).
pub struct PocketSphinx {
    config: BackendConfig,
    search: Search,
    domain: Option<Search>,
    name: &'static str,
}

impl PocketSphinx {
    /// Open vocabulary: the model's language model. Loads the model now (once per process).
    pub fn open_vocabulary(config: &BackendConfig) -> Result<PocketSphinx, SpeechError> {
        Self::with_search(config, Search::LanguageModel, "pocketsphinx")
    }

    /// Open vocabulary, and every utterance also decoded by the domain search (the grammar
    /// of the command sentences), whose scores the product's confidence compares.
    pub fn verified(config: &BackendConfig, domain: Search) -> Result<PocketSphinx, SpeechError> {
        with_decoder(config, |d| d.select(&domain))?;
        let mut p = Self::open_vocabulary(config)?;
        p.domain = Some(domain);
        Ok(p)
    }

    /// The decoder running `search`, reported under `name`.
    pub fn with_search(
        config: &BackendConfig,
        search: Search,
        name: &'static str,
    ) -> Result<PocketSphinx, SpeechError> {
        with_decoder(config, |d| d.select(&search))?;
        Ok(PocketSphinx {
            config: config.clone(),
            search,
            domain: None,
            name,
        })
    }
}

impl Recognizer for PocketSphinx {
    fn name(&self) -> &'static str {
        self.name
    }

    fn recognize(&mut self, audio: &Audio) -> Result<Vec<Hypothesis>, SpeechError> {
        with_decoder(&self.config, |d| {
            d.select(&self.search)?;
            Ok(d.decode(&audio.samples)?.nbest)
        })
    }

    fn decode(&mut self, audio: &Audio) -> Result<Decoded, SpeechError> {
        with_decoder(&self.config, |d| {
            d.select(&self.search)?;
            let open = d.decode(&audio.samples)?;
            let domain = match &self.domain {
                Some(search) => {
                    d.select(search)?;
                    Some(d.decode(&audio.samples)?)
                }
                None => None,
            };
            Ok(open.with_domain(domain))
        })
    }

    fn start_utterance(&mut self) -> Result<Option<Box<dyn Utterance>>, SpeechError> {
        let open = LiveSearch::start(&self.config, Kind::Live, &self.search)?;
        let domain = match &self.domain {
            Some(search) => Some(LiveSearch::start(&self.config, Kind::LiveDomain, search)?),
            None => None,
        };
        Ok(Some(Box::new(Stream { open, domain })))
    }
}

#[cfg(test)]
mod tests;
