//! Recognition pools: what each channel emits for every recording of a set, recognised once and
//! cached next to the recordings (SPEC §2: "a random repetition of that class is recognised, and
//! the recognised label and confidence reach the robot, which may be wrong").
//!
//! A speech pool holds one recognition per utterance of a manifest (the sidecar N-best list the
//! offline recogniser wrote, matched by DOCKS); a gesture pool holds, per skeleton file, the
//! advice the streaming channel emits for it (or `still` when it emits none), so the
//! experiments draw exactly what the trainer screen would send.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::trainer::RecognitionPool;
use crate::advice::{Label, Recognition};
use crate::error::InputError;
use crate::gesture::GestureModel;
use crate::speech::{manifest::read_manifest, Backend, ConfidenceRule, SpeechChannel, SpeechError};

/// Bump when what a pool holds, or how it is computed, changes: older caches are then ignored.
const CACHE_VERSION: u32 = 5;

/// Loading a pool failed.
#[derive(Debug, thiserror::Error)]
pub enum PoolError {
    // The input error is the source (not `transparent`), so the exit-code walk finds it.
    #[error("{0}")]
    Input(#[from] InputError),
    #[error("{0}")]
    Speech(#[from] SpeechError),
}

/// Which channel a pool is of.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Channel {
    Speech,
    Gesture,
}

/// One recording and what its channel made of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Item {
    /// The file, relative to the pool's folder.
    pub file: String,
    /// The class the trainer performed or said.
    pub meant: Label,
    pub recognition: Recognition,
}

/// The recognitions of one set of recordings.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Pool {
    pub channel: Channel,
    /// The manifest or folder the pool was made from, as given.
    pub source: PathBuf,
    pub items: Vec<Item>,
    /// Why the pool could not be cached, for the caller to say (the pool is good; only the
    /// speed-up is lost).
    #[serde(skip)]
    pub cache_note: Option<String>,
}

/// What the cache file holds: the key it was made under and the pool.
#[derive(Serialize, Deserialize)]
struct Cached {
    version: u32,
    key: String,
    pool: Pool,
}

impl Pool {
    /// The recognitions by meant class, for drawing.
    pub fn recognitions(&self) -> RecognitionPool {
        RecognitionPool::new(self.items.iter().map(|i| (i.meant, i.recognition)))
    }

    /// Fig. 7: how often each meant class (row) was recognised as each label (column), with the
    /// average confidence of those recognitions.
    pub fn confusion(&self) -> Confusion {
        let mut c = Confusion::default();
        for i in &self.items {
            let (t, p) = (i.meant.index(), i.recognition.label.index());
            c.count[t][p] += 1;
            c.confidence_sum[t][p] += i.recognition.confidence.value();
        }
        c
    }

    /// What the channel did on these recordings, as the reliability fusion weighs it.
    pub fn evaluation(&self) -> crate::fusion::reliability::Evaluation {
        crate::fusion::reliability::Evaluation::of(
            self.items.iter().map(|i| (i.meant, i.recognition)),
        )
    }

    fn check_complete(&self) -> Result<(), InputError> {
        let missing: Vec<&str> = Label::ADVICE
            .into_iter()
            .filter(|l| !self.items.iter().any(|i| i.meant == *l))
            .map(Label::as_str)
            .collect();
        if missing.is_empty() {
            Ok(())
        } else {
            Err(InputError::new(
                &self.source,
                format!("no recording of {}", missing.join(", ")),
            ))
        }
    }
}

/// Counts and summed confidences, indexed `[meant][recognised]` by [`Label::index`].
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Confusion {
    pub count: [[u32; 8]; 8],
    pub confidence_sum: [[f64; 8]; 8],
}

impl Confusion {
    /// Average confidence of the cell, if any recording fell in it.
    pub fn average(&self, meant: Label, recognised: Label) -> Option<f64> {
        let (t, p) = (meant.index(), recognised.index());
        (self.count[t][p] > 0).then(|| self.confidence_sum[t][p] / f64::from(self.count[t][p]))
    }

    /// Share of recordings recognised as their meant class.
    pub fn accuracy(&self) -> f64 {
        let all: u32 = self.count.iter().flatten().sum();
        let right: u32 = (0..8).map(|i| self.count[i][i]).sum();
        f64::from(right) / f64::from(all.max(1))
    }
}

fn hash_file(h: &mut Sha256, path: &Path) -> Result<(), InputError> {
    let bytes = std::fs::read(path).map_err(|e| InputError::io(path, &e))?;
    h.update((bytes.len() as u64).to_le_bytes());
    h.update(&bytes);
    Ok(())
}

fn hex(h: Sha256) -> String {
    h.finalize()[..8]
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Returns the cached pool at `cache` if it was made under `key`, else computes, caches and
/// returns it. A cache that cannot be written is only a lost speed-up: the pool is still used,
/// with the reason in [`Pool::cache_note`].
fn cached_or(
    cache: &Path,
    key: &str,
    compute: impl FnOnce() -> Result<Pool, PoolError>,
) -> Result<Pool, PoolError> {
    if let Ok(bytes) = std::fs::read(cache) {
        if let Ok(c) = serde_json::from_slice::<Cached>(&bytes) {
            if c.version == CACHE_VERSION && c.key == key {
                return Ok(c.pool);
            }
        }
    }
    let pool = compute()?;
    let c = Cached {
        version: CACHE_VERSION,
        key: key.to_string(),
        pool,
    };
    let json = serde_json::to_vec(&c).expect("a pool always serialises");
    let mut pool = c.pool;
    if let Err(e) = crate::io::write_atomic(cache, &json) {
        pool.cache_note = Some(format!("{}: cannot cache the pool: {e}", cache.display()));
    }
    Ok(pool)
}

/// The speech pool of a manifest (in-domain utterances only: a trainer advising does not say
/// unrelated sentences), replayed from each recording's N-best sidecar and matched by DOCKS
/// against the command sentences, with the confidence `rule` (the paper's experiments use the
/// paper's γA; the product's N-best confidence rejects instead, see docs/speech.md). Cached as
/// `.MANIFEST.pool-speech-RULE.json` next to the manifest, keyed by the recogniser, the command
/// sentences, the manifest and every sidecar.
pub fn speech(manifest: &Path, rule: ConfidenceRule) -> Result<Pool, PoolError> {
    let items = read_manifest(manifest)?;
    let rule_name = match rule {
        ConfidenceRule::Paper => "paper",
        ConfidenceRule::Nbest => "nbest",
        ConfidenceRule::Verified => "verified",
        ConfidenceRule::OneBest => "one_best",
    };
    let mut h = Sha256::new();
    h.update(format!(
        "speech replay, {rule_name} confidence v{CACHE_VERSION}\n"
    ));
    h.update(crate::speech::lexicon::BUNDLED_COMMANDS);
    hash_file(&mut h, manifest)?;
    for item in items.iter().filter(|i| i.label.is_some()) {
        hash_file(&mut h, &crate::speech::replay::sidecar_path(&item.file))?;
    }
    let dir = manifest.parent().unwrap_or(Path::new("."));
    let stem = manifest
        .file_stem()
        .map_or("manifest".into(), |s| s.to_string_lossy());
    let cache = dir.join(format!(".{stem}.pool-speech-{rule_name}.json"));
    cached_or(&cache, &hex(h), || {
        let mut channel = SpeechChannel::new(Backend::Replay)?.with_rule(rule);
        let mut pool = Vec::new();
        for item in items {
            let Some(meant) = item.label else { continue };
            let r = channel.recognize_wav(&item.file)?;
            pool.push(Item {
                file: relative(dir, &item.file),
                meant,
                recognition: r.recognition(),
            });
        }
        Ok(Pool {
            channel: Channel::Speech,
            source: manifest.to_path_buf(),
            items: pool,
            cache_note: None,
        })
    })
}

fn relative(dir: &Path, file: &Path) -> String {
    file.strip_prefix(dir)
        .unwrap_or(file)
        .to_string_lossy()
        .into_owned()
}

/// What the gesture channel sends for one performed gesture: the advice of the one emission
/// rule the screen and scripts use (`gesture::emission`), with the confidence of the gesture as
/// a whole, or `still` (no advice) when the performance gives none.
pub fn gesture_advice(
    model: &GestureModel,
    rec: &crate::gesture::skeleton::Recording,
) -> Recognition {
    model.classify_frames(&rec.frames).2
}

/// The gesture pool of a folder of single-gesture skeleton files, classified by `model`
/// (default: the committed one). Cached as `.pool-gesture.json` in the folder, keyed by the
/// model and every file.
pub fn gesture(dir: &Path, model: Option<&Path>) -> Result<Pool, PoolError> {
    let model_path = model.map_or_else(GestureModel::default_path, Path::to_path_buf);
    let files = crate::gesture::eval::skeleton_files(dir)?;
    let mut h = Sha256::new();
    h.update(format!("gesture v{CACHE_VERSION}\n"));
    hash_file(&mut h, &model_path)?;
    for f in &files {
        h.update(relative(dir, f));
        hash_file(&mut h, f)?;
    }
    cached_or(&dir.join(".pool-gesture.json"), &hex(h), || {
        let model = GestureModel::load(&model_path)?;
        let mut items = Vec::new();
        for f in &files {
            let rec = crate::gesture::import::read_skeleton(f)?;
            items.push(Item {
                file: relative(dir, f),
                meant: crate::gesture::eval::true_label(f, &rec)?,
                recognition: gesture_advice(&model, &rec),
            });
        }
        Ok(Pool {
            channel: Channel::Gesture,
            source: dir.to_path_buf(),
            items,
            cache_note: None,
        })
    })
}

/// Every pool an experiment uses, each loaded once, in the order first asked for (so figures
/// are numbered the same on every run).
#[derive(Debug, Default)]
pub struct Pools {
    /// The speech manifest of the `speech` and `multimodal` conditions.
    pub speech_manifest: PathBuf,
    /// The gesture folder of the `gesture` and `multimodal` conditions.
    pub gesture_dir: PathBuf,
    /// The gesture model (default: the committed one).
    pub gesture_model: Option<PathBuf>,
    /// The speech channel's confidence (default: the paper's γA).
    pub speech_rule: ConfidenceRule,
    loaded: Mutex<Vec<Arc<Pool>>>,
    notes: Mutex<Vec<String>>,
}

impl Pools {
    /// Pools from these recordings.
    pub fn new(speech_manifest: PathBuf, gesture_dir: PathBuf) -> Pools {
        Pools {
            speech_manifest,
            gesture_dir,
            speech_rule: ConfidenceRule::Paper,
            ..Pools::default()
        }
    }

    /// The bundled recordings: the speech manifest and the held-out gesture repetitions.
    pub fn bundled() -> Pools {
        Pools::new(
            crate::bundled::speech_manifest(),
            crate::bundled::gesture_test_dir(),
        )
    }

    /// The pool of `channel` made from `source` (default: this experiment's own recordings).
    pub fn pool(&self, channel: Channel, source: Option<&Path>) -> Result<Arc<Pool>, PoolError> {
        let source = source.unwrap_or(match channel {
            Channel::Speech => &self.speech_manifest,
            Channel::Gesture => &self.gesture_dir,
        });
        let mut loaded = self.loaded.lock().expect("pool loading does not panic");
        if let Some(p) = loaded
            .iter()
            .find(|p| p.channel == channel && p.source == source)
        {
            return Ok(Arc::clone(p));
        }
        let mut pool = match channel {
            Channel::Speech => speech(source, self.speech_rule)?,
            Channel::Gesture => gesture(source, self.gesture_model.as_deref())?,
        };
        // A cache made from another working directory names the recordings its own way.
        pool.source = source.to_path_buf();
        pool.check_complete()?;
        if let Some(note) = pool.cache_note.take() {
            self.notes
                .lock()
                .expect("pool loading does not panic")
                .push(note);
        }
        let pool = Arc::new(pool);
        loaded.push(Arc::clone(&pool));
        Ok(pool)
    }

    /// The speech pool of `manifest` (default: [`Pools::speech_manifest`]).
    pub fn speech(&self, manifest: Option<&Path>) -> Result<Arc<Pool>, PoolError> {
        self.pool(Channel::Speech, manifest)
    }

    /// The gesture pool of `dir` (default: [`Pools::gesture_dir`]).
    pub fn gesture(&self, dir: Option<&Path>) -> Result<Arc<Pool>, PoolError> {
        self.pool(Channel::Gesture, dir)
    }

    /// What loading the pools had to say (a cache that could not be written), once: the
    /// caller shows it.
    pub fn take_notes(&self) -> Vec<String> {
        std::mem::take(&mut *self.notes.lock().expect("pool loading does not panic"))
    }

    /// The pools loaded so far, in the order they were first asked for.
    pub fn loaded(&self) -> Vec<Arc<Pool>> {
        self.loaded
            .lock()
            .expect("pool loading does not panic")
            .clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bundled_pools_cover_every_class_and_are_cached_next_to_the_recordings() {
        let dir = tempfile::tempdir().unwrap();
        let src = crate::bundled::gesture_test_dir();
        for f in std::fs::read_dir(&src).unwrap() {
            let f = f.unwrap().path();
            std::fs::copy(&f, dir.path().join(f.file_name().unwrap())).unwrap();
        }
        let pools = Pools::new(crate::bundled::speech_manifest(), dir.path().into());
        let g = pools.gesture(None).unwrap();
        assert!(dir.path().join(".pool-gesture.json").exists());
        assert_eq!(g.items.len(), 32);
        // The cache is used: a pool read back equals the computed one...
        let again = gesture(dir.path(), None).unwrap();
        assert_eq!(again.items, g.items);
        // ...and a changed recording invalidates it.
        let first = dir.path().join(&g.items[0].file);
        std::fs::write(&first, "not a skeleton").unwrap();
        assert!(gesture(dir.path(), None).is_err());
        let s = pools.speech(None).unwrap();
        assert!(s.confusion().accuracy() > 0.5 && s.confusion().accuracy() < 1.0);
        assert_eq!(pools.loaded().len(), 2);
        // The paper's γA never rejects; the product's N-best confidence rejects some
        // utterances (no advice) and is cached apart.
        let manifest = crate::bundled::speech_manifest();
        let paper = speech(&manifest, ConfidenceRule::Paper).unwrap();
        let nbest = speech(&manifest, ConfidenceRule::Nbest).unwrap();
        let still = |p: &Pool| {
            p.items
                .iter()
                .filter(|i| i.recognition.label == Label::Still)
                .count()
        };
        assert_eq!(still(&paper), 0);
        assert!(still(&nbest) > 0);
        assert!(manifest
            .with_file_name(".manifest.pool-speech-nbest.json")
            .exists());
    }

    #[test]
    fn the_committed_reliabilities_are_the_bundled_pools_evaluations() {
        // Remake with `apprentice fuse reliability --out models/fusion-reliability.json --force`.
        let pools = Pools::bundled();
        let r = crate::fusion::reliability::Reliability::bundled();
        assert_eq!(r.speech(), &pools.speech(None).unwrap().evaluation());
        assert_eq!(r.gesture(), &pools.gesture(None).unwrap().evaluation());
    }

    #[test]
    fn a_set_without_some_class_is_refused_with_its_name() {
        let dir = tempfile::tempdir().unwrap();
        let src = crate::bundled::gesture_test_dir().join("get-5.csv");
        std::fs::copy(src, dir.path().join("get-5.csv")).unwrap();
        let pools = Pools::new(PathBuf::new(), dir.path().into());
        let e = pools.gesture(None).unwrap_err().to_string();
        assert!(e.contains("no recording of go_left"), "{e}");
    }
}
