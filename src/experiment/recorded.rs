//! The recognition-driven conditions of the paper's Figs. 8 and 9: advice that reaches the
//! robot through the committed recordings, recognised once per experiment.
//!
//! Speech uses each recording's stored N-best list (the sidecar the offline recogniser wrote)
//! and DOCKS; gesture uses the committed model on the held-out test repetitions.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crate::advice::{Label, Modality, Recognition};
use crate::fusion::{Fuser, Method};
use crate::gesture::GestureModel;
use crate::speech::{eval::read_manifest, Backend, SpeechChannel};

use super::trainer::{RecognitionPool, RecordedTrainer};

/// A file of the project: under the working directory if there, else under the source folder.
fn project_path(rel: &str) -> PathBuf {
    let local = PathBuf::from(rel);
    if local.exists() {
        local
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
    }
}

/// The speech recordings' manifest.
pub fn speech_manifest() -> PathBuf {
    project_path("recordings/speech/manifest.tsv")
}

/// The held-out gesture repetitions.
pub fn gesture_test_dir() -> PathBuf {
    project_path("recordings/gestures/test")
}

/// Every in-domain speech recording recognised from its sidecar N-best list, by spoken class.
pub fn speech_pool(manifest: &Path) -> Result<RecognitionPool, String> {
    let items = read_manifest(manifest).map_err(|e| e.to_string())?;
    let mut channel = SpeechChannel::new(Backend::Replay).map_err(|e| e.to_string())?;
    let mut pool = Vec::new();
    for item in items {
        let Some(label) = item.label else { continue };
        let r = channel
            .recognize_wav(&item.file)
            .map_err(|e| e.to_string())?;
        pool.push((label, r.recognition()));
    }
    Ok(RecognitionPool::new(pool))
}

/// Every test gesture classified by the committed model, by performed class.
pub fn gesture_pool(dir: &Path) -> Result<RecognitionPool, String> {
    let model = GestureModel::load_default().map_err(|e| e.to_string())?;
    let files = crate::gesture::eval::skeleton_files(dir).map_err(|e| e.to_string())?;
    let mut pool = Vec::new();
    for f in files {
        let rec = crate::gesture::import::read_skeleton(&f).map_err(|e| e.to_string())?;
        let label = crate::gesture::eval::true_label(&f, &rec).map_err(|e| e.to_string())?;
        if label.is_advice() {
            pool.push((label, model.classify_recording(&f, &rec).recognition()));
        }
    }
    Ok(RecognitionPool::new(pool))
}

fn cached(
    cell: &'static OnceLock<Result<RecognitionPool, String>>,
    load: impl FnOnce() -> Result<RecognitionPool, String>,
) -> Result<RecognitionPool, String> {
    let pool = cell.get_or_init(load).clone()?;
    match pool.missing().as_slice() {
        [] => Ok(pool),
        missing => Err(format!(
            "no recording of {}",
            missing
                .iter()
                .map(|l| l.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )),
    }
}

/// The bundled speech pool, recognised once per process.
pub fn bundled_speech() -> Result<RecognitionPool, String> {
    static POOL: OnceLock<Result<RecognitionPool, String>> = OnceLock::new();
    cached(&POOL, || speech_pool(&speech_manifest()))
}

/// The bundled gesture pool, classified once per process.
pub fn bundled_gesture() -> Result<RecognitionPool, String> {
    static POOL: OnceLock<Result<RecognitionPool, String>> = OnceLock::new();
    cached(&POOL, || gesture_pool(&gesture_test_dir()))
}

fn own(r: Option<&Recognition>, modality: Modality) -> Option<crate::advice::Advice> {
    r.and_then(|r| r.advice(modality))
}

/// Speech-only advice: the channel's own label and confidence γA.
pub fn speech_trainer(p: f64) -> Result<RecordedTrainer, String> {
    Ok(RecordedTrainer {
        p,
        speech: Some(bundled_speech()?),
        gesture: None,
        fuse: Box::new(|s, _| own(s, Modality::Speech)),
    })
}

/// Gesture-only advice: the channel's own label and confidence γV (`still` gives none).
pub fn gesture_trainer(p: f64) -> Result<RecordedTrainer, String> {
    Ok(RecordedTrainer {
        p,
        speech: None,
        gesture: Some(bundled_gesture()?),
        fuse: Box::new(|_, g| own(g, Modality::Gesture)),
    })
}

/// Both channels at once, fused by `method` (paper §IV-C).
pub fn multimodal_trainer(p: f64, method: Method) -> Result<RecordedTrainer, String> {
    let fuser = Fuser::new(method);
    Ok(RecordedTrainer {
        p,
        speech: Some(bundled_speech()?),
        gesture: Some(bundled_gesture()?),
        fuse: Box::new(move |s, g| fuser.fuse(s, g)),
    })
}

/// How often each class is recognised as itself, for a quick look at a pool.
pub fn accuracy(pool: &RecognitionPool) -> f64 {
    let (mut right, mut all) = (0, 0);
    for l in Label::ADVICE {
        for r in pool.class(l) {
            all += 1;
            right += (r.label == l) as usize;
        }
    }
    right as f64 / all.max(1) as f64
}
