//! The recognition-driven conditions of the paper's Figs. 8 and 9: advice that reaches the
//! robot through the committed recordings, recognised once per experiment.
//!
//! Speech uses each recording's stored N-best list (the sidecar the offline recogniser wrote)
//! and DOCKS; gesture uses the committed model on the held-out test repetitions.

use std::path::Path;
use std::sync::OnceLock;

use crate::advice::{Label, Modality, Recognition};
use crate::bundled::{gesture_test_dir, speech_manifest};
use crate::error::InputError;
use crate::fusion::{Fuser, Method};
use crate::gesture::GestureModel;
use crate::speech::{eval::read_manifest, Backend, ConfidenceRule, SpeechChannel, SpeechError};

use super::trainer::{RecognitionPool, RecordedTrainer};

/// Why a recorded pool could not be built. Clone, because a pool is built once per process
/// and every condition that needs it gets the same answer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RecordedError {
    /// A committed recording, manifest or model that is missing or malformed.
    #[error("{0}")]
    Input(#[from] InputError),
    /// The recogniser failed for another reason.
    #[error("{0}")]
    Recognizer(String),
    /// The pool lacks these advice classes.
    #[error("no recording of {0}")]
    Missing(String),
}

impl From<SpeechError> for RecordedError {
    fn from(e: SpeechError) -> Self {
        match e {
            SpeechError::Input(i) => RecordedError::Input(i),
            other => RecordedError::Recognizer(other.to_string()),
        }
    }
}

/// Every in-domain speech recording recognised from its sidecar N-best list, by spoken class.
pub fn speech_pool(manifest: &Path) -> Result<RecognitionPool, RecordedError> {
    let items = read_manifest(manifest)?;
    // The paper's experiments use the paper's confidence γA (the product rejects with its
    // N-best confidence instead).
    let mut channel = SpeechChannel::new(Backend::Replay)?.with_rule(ConfidenceRule::Paper);
    let mut pool = Vec::new();
    for item in items {
        let Some(label) = item.label else { continue };
        let r = channel.recognize_wav(&item.file)?;
        pool.push((label, r.recognition()));
    }
    Ok(RecognitionPool::new(pool))
}

/// Every test gesture classified by the committed model, by performed class.
pub fn gesture_pool(dir: &Path) -> Result<RecognitionPool, RecordedError> {
    let model = GestureModel::load_default()?;
    let files = crate::gesture::eval::skeleton_files(dir)?;
    let mut pool = Vec::new();
    for f in files {
        let rec = crate::gesture::import::read_skeleton(&f)?;
        let label = crate::gesture::eval::true_label(&f, &rec)?;
        if label.is_advice() {
            pool.push((label, model.classify_recording(&f, &rec).recognition()));
        }
    }
    Ok(RecognitionPool::new(pool))
}

fn cached(
    cell: &'static OnceLock<Result<RecognitionPool, RecordedError>>,
    load: impl FnOnce() -> Result<RecognitionPool, RecordedError>,
) -> Result<RecognitionPool, RecordedError> {
    let pool = cell.get_or_init(load).clone()?;
    match pool.missing().as_slice() {
        [] => Ok(pool),
        missing => Err(RecordedError::Missing(
            missing
                .iter()
                .map(|l| l.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        )),
    }
}

/// The bundled speech pool, recognised once per process.
pub fn bundled_speech() -> Result<RecognitionPool, RecordedError> {
    static POOL: OnceLock<Result<RecognitionPool, RecordedError>> = OnceLock::new();
    cached(&POOL, || speech_pool(&speech_manifest()))
}

/// The bundled gesture pool, classified once per process.
pub fn bundled_gesture() -> Result<RecognitionPool, RecordedError> {
    static POOL: OnceLock<Result<RecognitionPool, RecordedError>> = OnceLock::new();
    cached(&POOL, || gesture_pool(&gesture_test_dir()))
}

fn own(r: Option<&Recognition>, modality: Modality) -> Option<crate::advice::Advice> {
    r.and_then(|r| r.advice(modality))
}

/// Speech-only advice: the channel's own label and confidence γA.
pub fn speech_trainer(p: f64) -> Result<RecordedTrainer, RecordedError> {
    Ok(RecordedTrainer {
        p,
        speech: Some(bundled_speech()?),
        gesture: None,
        fuse: Box::new(|s, _| own(s, Modality::Speech)),
    })
}

/// Gesture-only advice: the channel's own label and confidence γV (`still` gives none).
pub fn gesture_trainer(p: f64) -> Result<RecordedTrainer, RecordedError> {
    Ok(RecordedTrainer {
        p,
        speech: None,
        gesture: Some(bundled_gesture()?),
        fuse: Box::new(|_, g| own(g, Modality::Gesture)),
    })
}

/// Both channels at once, fused by `method` (paper §IV-C).
pub fn multimodal_trainer(p: f64, method: Method) -> Result<RecordedTrainer, RecordedError> {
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
