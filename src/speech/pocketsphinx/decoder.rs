//! One loaded PocketSphinx decoder (the C objects it owns), the checks of a model folder before
//! it is loaded, and what a search makes of an utterance.

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::{Path, PathBuf};

use super::{ffi, Search};
use crate::speech::recognizer::{Decoded, DomainDecode, Hypothesis};
use crate::speech::{SpeechError, NBEST};

/// One loaded PocketSphinx decoder. The C objects are owned here and freed on drop.
pub(super) struct Decoder {
    pub(super) ps: *mut ffi::ps_decoder_t,
    config: *mut ffi::cmd_ln_t,
    /// The strings the configuration points into (sphinxbase keeps the pointers).
    _argv: Vec<CString>,
    default_search: CString,
    grammars: Vec<String>,
}

// A decoder is used by one thread at a time: behind its model's mutex, or held by one
// utterance (whose final pass may run on another thread, never at once with this one).
unsafe impl Send for Decoder {}

impl Drop for Decoder {
    fn drop(&mut self) {
        // SAFETY: both pointers came from ps_init / cmd_ln_parse_r and are freed once.
        unsafe {
            ffi::ps_free(self.ps);
            ffi::cmd_ln_free_r(self.config);
        }
    }
}

pub(super) fn setup_err(m: impl Into<String>) -> SpeechError {
    SpeechError::Setup(m.into())
}

pub(super) fn cstring(s: &str) -> Result<CString, SpeechError> {
    CString::new(s).map_err(|_| setup_err(format!("a NUL byte in {s:?}")))
}

/// Sends the library's log to `log` (appended) or nowhere.
pub(super) fn silence_log(log: Option<&Path>) -> Result<(), SpeechError> {
    match log {
        Some(path) => {
            let p = cstring(&path.to_string_lossy())?;
            // SAFETY: p is a valid C string for the duration of the call.
            if unsafe { ffi::err_set_logfile(p.as_ptr()) } < 0 {
                return Err(setup_err(format!(
                    "{}: cannot open the PocketSphinx log file",
                    path.display()
                )));
            }
        }
        // SAFETY: NULL disables logging (err.h).
        None => unsafe { ffi::err_set_logfp(std::ptr::null_mut::<c_void>()) },
    }
    Ok(())
}

const REINSTALL: &str = "reinstall the Debian package pocketsphinx-en-us (scripts/setup) or set \
                         APPRENTICE_POCKETSPHINX_MODEL";

/// How a binary "s3" model file lays out its dimensions before the count of its values.
#[derive(Clone, Copy)]
enum S3 {
    /// `means`, `variances`: n_mgau, n_feat, n_density, n_feat vector lengths.
    Gaussians,
    /// `transition_matrices`, `mixture_weights`: three dimensions.
    ThreeDims,
}

/// Checks that an s3 file is as long as its header says: a truncated one makes the library
/// exit the process instead of returning an error.
fn check_s3(path: &Path, layout: S3) -> Result<(), SpeechError> {
    let bad = |m: String| setup_err(format!("{}: {m}; {REINSTALL}", path.display()));
    let bytes = std::fs::read(path).map_err(|e| bad(format!("cannot read ({e})")))?;
    let Some(end) = bytes.windows(7).take(4096).position(|w| w == b"endhdr\n") else {
        return Err(bad("not a PocketSphinx model file (no s3 header)".into()));
    };
    let header = String::from_utf8_lossy(&bytes[..end]);
    let checksum = header.lines().any(|l| l.trim() == "chksum0 yes");
    let mut pos = end + 7;
    let word = |at: usize, big: bool| -> Option<u32> {
        let b: [u8; 4] = bytes.get(at..at + 4)?.try_into().ok()?;
        Some(if big {
            u32::from_be_bytes(b)
        } else {
            u32::from_le_bytes(b)
        })
    };
    let truncated = || bad(format!("truncated ({} bytes)", bytes.len()));
    let big = match word(pos, false).ok_or_else(truncated)? {
        0x1122_3344 => false,
        0x4433_2211 => true,
        _ => {
            return Err(bad(
                "not a PocketSphinx model file (no byte-order mark)".into()
            ))
        }
    };
    pos += 4;
    let dims = match layout {
        S3::Gaussians => 3 + word(pos + 4, big).ok_or_else(truncated)? as usize,
        S3::ThreeDims => 3,
    };
    if dims > 64 {
        return Err(bad("damaged header (too many dimensions)".into()));
    }
    pos += 4 * dims;
    let n = word(pos, big).ok_or_else(truncated)? as u64;
    let expected = pos as u64 + 4 + 4 * n + if checksum { 4 } else { 0 };
    if bytes.len() as u64 != expected {
        return Err(bad(format!(
            "truncated or damaged: {} bytes where its header says {expected}",
            bytes.len()
        )));
    }
    Ok(())
}

/// Checks every file of a model folder before the library sees it: the library calls `exit()`
/// on a missing or truncated acoustic-model file.
pub fn check_model(model: &Path) -> Result<(), SpeechError> {
    let hmm = model.join("en-us");
    let file = |p: PathBuf| -> Result<PathBuf, SpeechError> {
        match std::fs::metadata(&p) {
            Ok(m) if m.is_file() && m.len() > 0 => Ok(p),
            Ok(m) if m.is_file() => Err(setup_err(format!(
                "{}: empty PocketSphinx model file; {REINSTALL}",
                p.display()
            ))),
            _ => Err(setup_err(format!(
                "{}: PocketSphinx model file missing; {REINSTALL}",
                p.display()
            ))),
        }
    };
    file(model.join("en-us.lm.bin"))?;
    file(model.join("cmudict-en-us.dict"))?;
    for name in ["mdef", "noisedict"] {
        file(hmm.join(name))?;
    }
    for (name, layout) in [
        ("means", S3::Gaussians),
        ("variances", S3::Gaussians),
        ("transition_matrices", S3::ThreeDims),
    ] {
        check_s3(&file(hmm.join(name))?, layout)?;
    }
    // The mixture weights come whole or quantised (sendump).
    match file(hmm.join("mixture_weights")) {
        Ok(p) => check_s3(&p, S3::ThreeDims),
        Err(_) => file(hmm.join("sendump")).map(|_| ()),
    }
}

/// What the decoder's log says went wrong (its errors, else its last lines), for a message.
pub(super) fn log_tail(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let mut lines: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with("ERROR") || l.starts_with("FATAL"))
        .collect();
    if lines.is_empty() {
        lines = text.lines().filter(|l| !l.trim().is_empty()).collect();
    }
    let tail = lines[lines.len().saturating_sub(3)..].join(" | ");
    match tail.is_empty() {
        true => String::new(),
        false => format!("; decoder log: {tail}"),
    }
}

impl Decoder {
    pub(super) fn load(
        model: &Path,
        log: Option<&Path>,
        extra: &[String],
        live: bool,
    ) -> Result<Decoder, SpeechError> {
        check_model(model)?;
        // The log of the load goes to a file of our own, quoted in the error if it fails; then
        // to where it was asked to go (or nowhere).
        let capture = crate::io::create_fresh(|n| {
            std::env::temp_dir().join(format!(
                "apprentice-pocketsphinx-{}-{n}.log",
                std::process::id()
            ))
        })
        .map_err(|e| setup_err(format!("cannot create a temporary log file: {e}")))?
        .0;
        silence_log(Some(&capture))?;
        let loaded = Self::load_logged(model, extra, live);
        // SAFETY: fflush(NULL) flushes every open output stream, the log's among them.
        unsafe { ffi::fflush(std::ptr::null_mut()) };
        let restored = silence_log(log);
        let loaded = loaded.map_err(|e| match e {
            SpeechError::Setup(m) => SpeechError::Setup(format!("{m}{}", log_tail(&capture))),
            other => other,
        });
        let _ = std::fs::remove_file(&capture);
        let decoder = loaded?;
        restored?;
        Ok(decoder)
    }

    pub(super) fn load_logged(
        model: &Path,
        extra: &[String],
        live: bool,
    ) -> Result<Decoder, SpeechError> {
        let hmm = model.join("en-us");
        let lm = model.join("en-us.lm.bin");
        let dict = model.join("cmudict-en-us.dict");
        let args = [
            "apprentice",
            "-hmm",
            &hmm.to_string_lossy(),
            "-lm",
            &lm.to_string_lossy(),
            "-dict",
            &dict.to_string_lossy(),
            // Cepstral mean from the utterance itself (files), or a running mean that the
            // microphone's decoder carries from utterance to utterance, as PocketSphinx's
            // continuous mode does: a batch mean is only known once the utterance has ended,
            // so it would hold all the search back until then. The library's spectral noise removal
            // (its noise estimate is reset for every utterance by `ps_start_stream`); no
            // voice activity detection, which cut words short in noise (docs/speech.md).
            "-cmn",
            if live { "live" } else { "batch" },
            "-remove_noise",
            "yes",
            "-remove_silence",
            "no",
            // The microphone's decoder skips the second, flat-lexicon pass: it runs over the
            // whole utterance once speech has ended, about 0.1 s of the 0.12 s left after a
            // 1-second command; the tree pass and the lattice's N-best stay (docs/speech.md).
            // Files keep it, so their results and sidecars stay as they were.
            "-fwdflat",
            if live { "no" } else { "yes" },
            // At most 4000 active HMMs a frame (the library's default is 30000): decoding a
            // 1-second command takes about half the time, and on the committed recordings
            // the labels are as accurate (docs/speech.md).
            "-maxhmmpf",
            "4000",
            // The language model's result from its forward passes, not rescored on the
            // lattice: its best path's acoustic score is then on the same per-frame
            // normalised scale as the grammar search's, which the product's confidence
            // compares (the lattice's scores add each frame's best senone score back).
            // The N-best list still comes from the lattice.
            "-bestpath",
            "no",
        ];
        // The library refuses an option given twice: an extra option replaces the built-in one.
        let (program, pairs) = args.split_first().expect("the program name is first");
        let args = std::iter::once(program.to_string())
            .chain(
                pairs
                    .chunks(2)
                    .filter(|kv| !extra.iter().any(|e| e == kv[0]))
                    .flatten()
                    .map(|s| s.to_string()),
            )
            .chain(extra.iter().cloned())
            .map(|s| cstring(&s))
            .collect::<Result<Vec<_>, _>>()?;
        let mut argv: Vec<*mut c_char> = args.iter().map(|s| s.as_ptr() as *mut c_char).collect();
        // SAFETY: argv holds argc valid C strings that outlive the configuration (kept in
        // `_argv`); ps_args() is the library's static argument table.
        let config = unsafe {
            ffi::cmd_ln_parse_r(
                std::ptr::null_mut(),
                ffi::ps_args(),
                argv.len() as i32,
                argv.as_mut_ptr(),
                1,
            )
        };
        if config.is_null() {
            return Err(setup_err("PocketSphinx rejected its configuration"));
        }
        // SAFETY: config is a valid configuration; ps_init retains it.
        let ps = unsafe { ffi::ps_init(config) };
        if ps.is_null() {
            // SAFETY: config came from cmd_ln_parse_r and is not used after this.
            unsafe { ffi::cmd_ln_free_r(config) };
            return Err(setup_err(format!(
                "{}: PocketSphinx could not load its model",
                model.display()
            )));
        }
        // SAFETY: ps is valid; the returned name (if any) is owned by the decoder and copied
        // at once.
        let name = unsafe { ffi::ps_get_search(ps) };
        if name.is_null() {
            // SAFETY: both came from the library and are not used after this.
            unsafe {
                ffi::ps_free(ps);
                ffi::cmd_ln_free_r(config);
            }
            return Err(setup_err(
                "PocketSphinx loaded no search from its language model",
            ));
        }
        let default_search = unsafe { CStr::from_ptr(name) }.to_owned();
        Ok(Decoder {
            ps,
            config,
            _argv: args,
            default_search,
            grammars: Vec::new(),
        })
    }

    pub(super) fn select(&mut self, search: &Search) -> Result<(), SpeechError> {
        let name = match search {
            Search::LanguageModel => self.default_search.clone(),
            Search::Grammar { name, jsgf } => {
                let cname = cstring(name)?;
                if !self.grammars.contains(name) {
                    let cjsgf = cstring(jsgf)?;
                    // SAFETY: valid decoder and C strings; the library copies the grammar.
                    if unsafe { ffi::ps_set_jsgf_string(self.ps, cname.as_ptr(), cjsgf.as_ptr()) }
                        < 0
                    {
                        return Err(setup_err(format!(
                            "PocketSphinx rejected the JSGF grammar {name:?}"
                        )));
                    }
                    self.grammars.push(name.clone());
                }
                cname
            }
        };
        // SAFETY: valid decoder; the search was registered above or at init.
        if unsafe { ffi::ps_set_search(self.ps, name.as_ptr()) } < 0 {
            return Err(setup_err(format!("PocketSphinx has no search {name:?}")));
        }
        Ok(())
    }

    /// Decodes one utterance: the best hypothesis, then the lattice's N-best, deduplicated and
    /// sorted by score (best first), at most `NBEST`, and the best path's acoustic score.
    pub(super) fn decode(&mut self, samples: &[i16]) -> Result<Searched, SpeechError> {
        self.start()?;
        if let Err(e) = self.process(samples, true) {
            // SAFETY: valid decoder with an utterance started.
            unsafe { ffi::ps_end_utt(self.ps) };
            return Err(e);
        }
        self.end()
    }

    /// Starts an utterance on a fresh stream: the noise estimate starts afresh, so a file's
    /// result never depends on what was decoded before.
    pub(super) fn start(&mut self) -> Result<(), SpeechError> {
        // SAFETY: valid decoder.
        let ok = unsafe { ffi::ps_start_stream(self.ps) >= 0 && ffi::ps_start_utt(self.ps) >= 0 };
        ok.then_some(())
            .ok_or_else(|| SpeechError::backend("pocketsphinx", "cannot start an utterance"))
    }

    /// Feeds samples of the current utterance (`whole`: they are all of it).
    pub(super) fn process(&mut self, samples: &[i16], whole: bool) -> Result<(), SpeechError> {
        // SAFETY: valid decoder; samples is a live slice of n samples.
        let r = unsafe {
            ffi::ps_process_raw(self.ps, samples.as_ptr(), samples.len(), 0, whole as c_int)
        };
        (r >= 0)
            .then_some(())
            .ok_or_else(|| SpeechError::backend("pocketsphinx", "cannot process the audio"))
    }

    /// The best hypothesis so far (during an utterance: the partial one).
    pub(super) fn hypothesis(&mut self) -> Option<(String, i32)> {
        let mut score = 0i32;
        // SAFETY: the hypothesis string is owned by the decoder and copied at once.
        let best = unsafe { ffi::ps_get_hyp(self.ps, &mut score) };
        (!best.is_null()).then(|| {
            let text = unsafe { CStr::from_ptr(best) }
                .to_string_lossy()
                .into_owned();
            (text, score)
        })
    }

    /// The acoustic log-likelihood of the best path (the sum over its segments) and the frames
    /// its segments cover (a path that did not reach the end of the utterance covers fewer);
    /// after the utterance ended.
    ///
    /// Senone scores are normalised to the best of each frame, so no segment's acoustic score
    /// can be above 0. PocketSphinx 5prealpha's language-model search still reports one for a
    /// sentence start `<s>` inside the utterance (a pause): its language score is given as the
    /// model's probability of a sentence start (−19,208 for a pause in "right please"), which
    /// the search never applied, and the acoustic score as the rest of what the search did
    /// add (+18,813). Such a segment counts with that sum, its path score over those frames
    /// (−395 there), at most 0.
    pub(super) fn best_path(&mut self) -> (f64, u32) {
        let (mut acoustic, mut frames) = (0.0, 0u32);
        // SAFETY: the iterator is used per the header: prob and frames, then next (which
        // frees it at the end); valid decoder.
        unsafe {
            let mut seg = ffi::ps_seg_iter(self.ps);
            while !seg.is_null() {
                let (mut ascr, mut lscr, mut lback) = (0i32, 0i32, 0i32);
                ffi::ps_seg_prob(seg, &mut ascr, &mut lscr, &mut lback);
                let (mut sf, mut ef): (c_int, c_int) = (0, -1);
                ffi::ps_seg_frames(seg, &mut sf, &mut ef);
                acoustic += match ascr > 0 {
                    true => f64::from(ascr.saturating_add(lscr).min(0)),
                    false => f64::from(ascr),
                };
                frames += (ef - sf + 1).max(0) as u32;
                seg = ffi::ps_seg_next(seg);
            }
        }
        (acoustic, frames)
    }

    /// Ends the utterance and reads its N-best list and its best path's acoustic score.
    pub(super) fn end(&mut self) -> Result<Searched, SpeechError> {
        // SAFETY: valid decoder with an utterance started.
        if unsafe { ffi::ps_end_utt(self.ps) } < 0 {
            return Err(SpeechError::backend(
                "pocketsphinx",
                "cannot end the utterance",
            ));
        }
        let best = self.hypothesis();
        let mut hyps: Vec<(String, i32)> = Vec::new();
        // ps_nbest() already stands on the first path: read the current hypothesis before
        // moving on (pocketsphinx_batch -nbest calls next first and drops the top one).
        // SAFETY: the iterator is used per the header: hyp, then next (which frees it at
        // the end), or free when we stop early.
        unsafe {
            let mut it = ffi::ps_nbest(self.ps);
            let mut taken = 0;
            while !it.is_null() {
                let mut s = 0i32;
                let h = ffi::ps_nbest_hyp(it, &mut s);
                if !h.is_null() {
                    hyps.push((CStr::from_ptr(h).to_string_lossy().into_owned(), s));
                }
                taken += 1;
                if taken >= 4 * NBEST {
                    ffi::ps_nbest_free(it);
                    break;
                }
                it = ffi::ps_nbest_next(it);
            }
        }
        let (acoustic, frames) = self.best_path();
        Ok(Searched {
            nbest: tidy_nbest(best, hyps),
            acoustic,
            frames,
        })
    }
}

/// What one search made of an utterance.
pub(super) struct Searched {
    pub(super) nbest: Vec<Hypothesis>,
    /// The best path's acoustic log-likelihood, and the frames it covers.
    acoustic: f64,
    frames: u32,
}

impl Searched {
    /// Joins the open-vocabulary search's result with the domain search's, when it ran.
    pub(super) fn with_domain(self, domain: Option<Searched>) -> Decoded {
        Decoded {
            domain: domain.map(|d| DomainDecode {
                nbest: d.nbest,
                acoustic: d.acoustic,
                frames: d.frames,
                open_acoustic: self.acoustic,
                open_frames: self.frames,
            }),
            nbest: self.nbest,
        }
    }
}

/// Text of a decoder hypothesis without sentence markers and fillers.
pub(super) fn clean(text: &str) -> String {
    crate::speech::lexicon::normalize(text).join(" ")
}

/// The decoder's best hypothesis first, then the lattice's paths: deduplicated (by cleaned
/// text, keeping the best score), sorted by score (best first, stable), at most [`NBEST`];
/// empty hypotheses (silence) dropped. Every score is a lattice path score, so scores are
/// comparable within a list: the best hypothesis takes its path's score, or the best path's
/// when the lattice lacks it (`ps_get_hyp`'s own score is on another scale).
pub(super) fn tidy_nbest(
    best: Option<(String, i32)>,
    lattice: Vec<(String, i32)>,
) -> Vec<Hypothesis> {
    let mut paths: Vec<(String, i32)> = Vec::new();
    for (text, score) in lattice {
        let text = clean(&text);
        if text.is_empty() {
            continue;
        }
        match paths.iter_mut().find(|(t, _)| *t == text) {
            Some(entry) => entry.1 = entry.1.max(score),
            None => paths.push((text, score)),
        }
    }
    paths.sort_by_key(|h| std::cmp::Reverse(h.1));
    if let Some((text, own)) = best
        .map(|(t, s)| (clean(&t), s))
        .filter(|(t, _)| !t.is_empty())
    {
        let score = match paths.iter().position(|(t, _)| *t == text) {
            Some(i) => paths.remove(i).1,
            None => paths.first().map_or(own, |p| p.1),
        };
        paths.insert(0, (text, score));
    }
    paths.truncate(NBEST);
    paths
        .into_iter()
        .map(|(t, s)| Hypothesis::new(t, Some(s as f64)))
        .collect()
}
