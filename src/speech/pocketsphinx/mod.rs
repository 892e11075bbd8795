//! Offline recognition with PocketSphinx (Debian's 5prealpha library and its US-English model),
//! through a small hand-written FFI.
//!
//! A [`PocketSphinxModel`] is a loaded model, shared (`Clone` is another handle on the same
//! load) by every recogniser built from it: its decoder for files serves the open-vocabulary and
//! the grammar backend, which only switch its search, and it keeps the microphone's decoders
//! between utterances. Whoever builds several recognisers (the screen's files and microphone,
//! a script's backends) loads the model once and hands it to each. Its log goes to a file or
//! nowhere.

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use super::audio::Audio;
use super::recognizer::{BackendConfig, Decoded, Hypothesis, Recognizer, Utterance};
use super::SpeechError;

/// Debian's location of the US-English model (package `pocketsphinx-en-us`).
pub const DEFAULT_MODEL: &str = "/usr/share/pocketsphinx/model/en-us";

mod decoder;
mod ffi;

pub use decoder::check_model;
use decoder::{clean, Decoder, Searched};

/// Which search a decoder runs for an utterance.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Search {
    /// The model's trigram language model (open vocabulary).
    LanguageModel,
    /// A JSGF grammar, registered under this name.
    Grammar { name: String, jsgf: String },
}

/// A loaded PocketSphinx model: the decoder for files (loaded now) and the microphone's
/// decoders (loaded on first use, kept for the next utterance). Cheap to clone: clones share
/// the load.
#[derive(Clone)]
pub struct PocketSphinxModel {
    inner: Arc<Model>,
}

struct Model {
    path: PathBuf,
    log: Option<PathBuf>,
    args: Vec<String>,
    /// Files share one decoder (it switches searches; one file at a time).
    files: Mutex<Decoder>,
    /// The microphone's decoders (running cepstral mean) not in an utterance now: an utterance
    /// takes one per search, so both are fed while the trainer speaks, and gives them back.
    idle_live: Mutex<Vec<Decoder>>,
    /// How many decoders this model has loaded (the files' one and each microphone decoder).
    loads: AtomicUsize,
}

impl PocketSphinxModel {
    /// Loads the model `config` names (Debian's by default) and its decoder for files.
    pub fn load(config: &BackendConfig) -> Result<PocketSphinxModel, SpeechError> {
        let path = config
            .pocketsphinx_model
            .clone()
            .unwrap_or_else(|| PathBuf::from(DEFAULT_MODEL));
        let log = config.pocketsphinx_log.clone();
        let args = config.pocketsphinx_args.clone();
        let files = Decoder::load(&path, log.as_deref(), &args, false)?;
        Ok(PocketSphinxModel {
            inner: Arc::new(Model {
                path,
                log,
                args,
                files: Mutex::new(files),
                idle_live: Mutex::new(Vec::new()),
                loads: AtomicUsize::new(1),
            }),
        })
    }

    /// How many decoders this model has loaded: 1 for files, and one per microphone search
    /// the first time an utterance needs it (the same ones serve every later utterance).
    pub fn loads(&self) -> usize {
        self.inner.loads.load(Ordering::SeqCst)
    }

    /// Runs `f` on the decoder for files.
    fn with_files<T>(
        &self,
        f: impl FnOnce(&mut Decoder) -> Result<T, SpeechError>,
    ) -> Result<T, SpeechError> {
        let mut d = self.inner.files.lock().unwrap_or_else(|e| e.into_inner());
        f(&mut d)
    }

    /// An idle microphone decoder, or a newly loaded one.
    fn take_live(&self) -> Result<Decoder, SpeechError> {
        let idle = self
            .inner
            .idle_live
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .pop();
        match idle {
            Some(d) => Ok(d),
            None => {
                let m = &self.inner;
                let d = Decoder::load(&m.path, m.log.as_deref(), &m.args, true)?;
                m.loads.fetch_add(1, Ordering::SeqCst);
                Ok(d)
            }
        }
    }

    fn give_back_live(&self, decoder: Decoder) {
        self.inner
            .idle_live
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(decoder);
    }
}

/// One search of an utterance decoded while it is spoken, on a microphone decoder it holds for
/// the whole utterance and then gives back to its model. Dropping it unfinished ends the
/// utterance.
struct LiveSearch {
    decoder: Option<Decoder>,
    model: PocketSphinxModel,
    open: bool,
}

impl LiveSearch {
    fn start(model: &PocketSphinxModel, search: &Search) -> Result<Self, SpeechError> {
        let mut d = model.take_live()?;
        let started = d.select(search).and_then(|()| d.start());
        if let Err(e) = started {
            model.give_back_live(d);
            return Err(e);
        }
        Ok(LiveSearch {
            decoder: Some(d),
            model: model.clone(),
            open: true,
        })
    }

    fn decoder(&mut self) -> &mut Decoder {
        self.decoder.as_mut().expect("held until dropped")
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
        if let Some(d) = self.decoder.take() {
            self.model.give_back_live(d);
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
    model: PocketSphinxModel,
    search: Search,
    domain: Option<Search>,
    name: &'static str,
}

impl PocketSphinx {
    /// Open vocabulary: the model's language model.
    pub fn open_vocabulary(model: &PocketSphinxModel) -> Result<PocketSphinx, SpeechError> {
        Self::with_search(model, Search::LanguageModel, "pocketsphinx")
    }

    /// Open vocabulary, and every utterance also decoded by the domain search (the grammar
    /// of the command sentences), whose scores the product's confidence compares.
    pub fn verified(
        model: &PocketSphinxModel,
        domain: Search,
    ) -> Result<PocketSphinx, SpeechError> {
        model.with_files(|d| d.select(&domain))?;
        let mut p = Self::open_vocabulary(model)?;
        p.domain = Some(domain);
        Ok(p)
    }

    /// The decoder running `search`, reported under `name`.
    pub fn with_search(
        model: &PocketSphinxModel,
        search: Search,
        name: &'static str,
    ) -> Result<PocketSphinx, SpeechError> {
        model.with_files(|d| d.select(&search))?;
        Ok(PocketSphinx {
            model: model.clone(),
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
        self.model.with_files(|d| {
            d.select(&self.search)?;
            Ok(d.decode(&audio.samples)?.nbest)
        })
    }

    fn decode(&mut self, audio: &Audio) -> Result<Decoded, SpeechError> {
        self.model.with_files(|d| {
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
        let open = LiveSearch::start(&self.model, &self.search)?;
        let domain = match &self.domain {
            Some(search) => Some(LiveSearch::start(&self.model, search)?),
            None => None,
        };
        Ok(Some(Box::new(Stream { open, domain })))
    }
}

#[cfg(test)]
mod tests;
