//! A trained gesture model: the normalisation fitted on the training set and both networks,
//! saved and loaded with serde (SPEC §8), and classification of whole files.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::augment::Augmentation;
use super::features::{extract, FeatureOptions, Normalisation, FEATURE_DIM};
use super::gwr::GwrParams;
use super::hierarchy::Hierarchy;
use super::import::read_skeleton;
use super::skeleton::{Frame, Gap, Recording};
use super::window::{StreamState, WindowOutput};
use super::GestureError;
use crate::advice::{Advice, Confidence, Label, Recognition};
use crate::error::InputError;

/// Bumped whenever the saved layout changes.
pub const FORMAT_VERSION: u32 = 4;

/// Where the committed default model lives, relative to the project root.
pub const DEFAULT_MODEL: &str = "models/gesture.json";

/// One recording's feature vectors with their labels.
type LabelledSequence = Vec<([f64; FEATURE_DIM], Label)>;

/// How to train a model.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainOptions {
    pub layer1: GwrParams,
    pub layer2: GwrParams,
    pub seed: u64,
    pub features: FeatureOptions,
    pub augmentation: Augmentation,
}

impl Default for TrainOptions {
    fn default() -> Self {
        TrainOptions {
            layer1: GwrParams::layer1(),
            layer2: GwrParams::layer2(),
            seed: 2016,
            features: FeatureOptions::default(),
            augmentation: Augmentation::default(),
        }
    }
}

/// Normalisation and both networks, with how they were trained.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GestureModel {
    pub format_version: u32,
    pub options: TrainOptions,
    /// File names of the training recordings.
    pub trained_on: Vec<String>,
    pub normalisation: Normalisation,
    pub hierarchy: Hierarchy,
}

/// The result for one gesture file: the advice it gives (label, confidence) and every advice
/// the window emitted along the way.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GestureResult {
    pub file: PathBuf,
    pub label: Label,
    pub confidence: Confidence,
    /// The window's label counts / 5 at the moment `label` reached `confidence`.
    pub scores: [f64; 8],
    /// Advice emitted while streaming, with the time it was emitted.
    pub advice: Vec<(f64, Advice)>,
    pub windows: usize,
    /// Tracking gaps too long to interpolate.
    pub gaps: Vec<Gap>,
}

impl GestureResult {
    /// The file's result as what the gesture modality made of it.
    pub fn recognition(&self) -> Recognition {
        Recognition {
            label: self.label,
            confidence: self.confidence,
            scores: self.scores,
        }
    }
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// A recording's label when it has no label column: its file name up to a final `-N`/`_N`
/// (`go_left-3.csv` → go_left).
pub fn label_from_file_name(path: &Path) -> Option<Label> {
    let stem = path.file_stem()?.to_str()?;
    let trimmed = stem.trim_end_matches(|c: char| c.is_ascii_digit());
    let trimmed = trimmed.trim_end_matches(['-', '_', '.']);
    trimmed.parse().ok()
}

impl GestureModel {
    /// The committed default model: `models/gesture.json` under the working directory if it is
    /// there, else under the project's source folder.
    pub fn default_path() -> PathBuf {
        crate::bundled::project_path(DEFAULT_MODEL)
    }

    /// Loads a saved model; a missing, malformed or other-version file is bad input.
    pub fn load(path: &Path) -> Result<GestureModel, InputError> {
        let bytes = std::fs::read(path).map_err(|e| InputError::io(path, &e))?;
        #[derive(Deserialize)]
        struct Version {
            format_version: u32,
        }
        let v: Version = serde_json::from_slice(&bytes)
            .map_err(|e| InputError::new(path, format!("not a gesture model: {e}")))?;
        if v.format_version != FORMAT_VERSION {
            return Err(InputError::new(
                path,
                format!(
                    "gesture model format {} : expected {FORMAT_VERSION}; retrain with `apprentice gesture train`",
                    v.format_version
                ),
            ));
        }
        let model: GestureModel = serde_json::from_slice(&bytes)
            .map_err(|e| InputError::new(path, format!("not a gesture model: {e}")))?;
        model.check().map_err(|m| InputError::new(path, m))?;
        Ok(model)
    }

    /// Loads the default model.
    pub fn load_default() -> Result<GestureModel, InputError> {
        Self::load(&Self::default_path())
    }

    fn check(&self) -> Result<(), String> {
        let (l1, l2) = (&self.hierarchy.layer1, &self.hierarchy.layer2);
        l1.validate().map_err(|e| format!("layer 1: {e}"))?;
        l2.validate().map_err(|e| format!("layer 2: {e}"))?;
        let n = &self.normalisation;
        if (0..FEATURE_DIM).any(|d| !(n.high[d] - n.low[d]).is_normal()) {
            return Err("normalisation has an empty or invalid range".into());
        }
        let m = self.hierarchy.still_margin;
        if !(m.is_finite() && m >= 0.0) {
            return Err(format!("still_margin {m}: expected a number ≥ 0"));
        }
        if l1.dim() != FEATURE_DIM || l2.dim() != 3 * FEATURE_DIM || l1.len() < 2 || l2.len() < 2 {
            return Err("gesture model networks have the wrong shape".into());
        }
        Ok(())
    }

    /// Saves the model atomically as JSON.
    pub fn save(&self, path: &Path) -> Result<(), GestureError> {
        // The same check as loading: never write a file that cannot be read back.
        self.check().map_err(|reason| GestureError::Unloadable {
            path: path.to_path_buf(),
            reason,
        })?;
        let json = serde_json::to_vec(self).expect("a model always serialises");
        crate::io::write_atomic(path, &json).map_err(|source| GestureError::Write {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Trains on labelled recordings (label column, else the file name's label).
    pub fn train(
        recordings: &[(PathBuf, Recording)],
        options: TrainOptions,
    ) -> Result<GestureModel, GestureError> {
        if recordings.is_empty() {
            return Err(GestureError::NoTrainingData);
        }
        let raw = Self::labelled_features(recordings, &options)?;
        let normalisation = Normalisation::fit(raw.iter().flatten().map(|(x, _)| x));
        let sequences: Vec<Vec<_>> = raw
            .into_iter()
            .map(|seq| {
                seq.into_iter()
                    .map(|(x, l)| (normalisation.apply(&x), l))
                    .collect()
            })
            .collect();
        if sequences.iter().all(|s| s.len() < 3) {
            return Err(GestureError::NoTrainingData);
        }
        let hierarchy = Hierarchy::train(&sequences, options.layer1, options.layer2, options.seed);
        Ok(GestureModel {
            format_version: FORMAT_VERSION,
            options,
            trained_on: recordings.iter().map(|(p, _)| file_name(p)).collect(),
            normalisation,
            hierarchy,
        })
    }

    /// The feature sequences of labelled recordings and of their augmentation: a label column,
    /// else the file name's label, for every frame (so augmentation can mirror it).
    fn labelled_features(
        recordings: &[(PathBuf, Recording)],
        options: &TrainOptions,
    ) -> Result<Vec<LabelledSequence>, GestureError> {
        let mut labelled = Vec::with_capacity(recordings.len());
        for (path, rec) in recordings {
            let fallback = label_from_file_name(path);
            let mut frames = rec.frames.clone();
            for f in &mut frames {
                f.label = Some(f.label.or(fallback).ok_or_else(|| {
                    InputError::new(
                        path,
                        "no label: expected a label column or a file name like go_left-1.csv",
                    )
                })?);
            }
            labelled.push(frames);
        }
        Ok(options
            .augmentation
            .apply(&labelled, options.seed)
            .iter()
            .map(|frames| {
                extract(frames, options.features)
                    .into_iter()
                    .filter_map(|s| s.label.map(|l| (s.features, l)))
                    .collect()
            })
            .collect())
    }

    /// Enrolment: continues training this model's networks on a trainer's own labelled
    /// recordings (augmented as this model's were) for `epochs`, keeping its normalisation;
    /// GWR grows neurons where the new trainer differs.
    pub fn enrol(
        &self,
        recordings: &[(PathBuf, Recording)],
        epochs: usize,
        seed: u64,
    ) -> Result<GestureModel, GestureError> {
        if recordings.is_empty() {
            return Err(GestureError::NoTrainingData);
        }
        let options = TrainOptions {
            seed,
            ..self.options
        };
        let sequences: Vec<Vec<_>> = Self::labelled_features(recordings, &options)?
            .into_iter()
            .map(|seq| {
                seq.into_iter()
                    .map(|(x, l)| (self.normalisation.apply(&x), l))
                    .collect()
            })
            .collect();
        let mut model = self.clone();
        model.hierarchy.continue_training(&sequences, epochs, seed);
        model
            .trained_on
            .extend(recordings.iter().map(|(p, _)| file_name(p)));
        Ok(model)
    }

    /// A streaming classifier over this model.
    pub fn stream(self: &Arc<Self>) -> StreamClassifier {
        StreamClassifier::new(Arc::clone(self))
    }

    /// Classifies frames as a stream: every window output, every advice given (with its time,
    /// including a gesture under way when the frames end) and the whole-recording result.
    /// This is the one path from frames to gesture advice (see [`super::emission`]).
    pub fn classify_frames(
        &self,
        frames: &[Frame],
    ) -> (Vec<WindowOutput>, Vec<(f64, Advice)>, Recognition) {
        let mut s = StreamState::new(self.options.features);
        let outs: Vec<WindowOutput> = frames
            .iter()
            .filter_map(|f| s.push(&self.normalisation, &self.hierarchy, f))
            .collect();
        let mut advice: Vec<(f64, Advice)> = outs
            .iter()
            .filter_map(|o| o.advice.map(|a| (o.time, a)))
            .collect();
        advice.extend(s.finish());
        (outs, advice, s.result())
    }

    /// Classifies a whole gesture file.
    pub fn classify_file(&self, path: &Path) -> Result<GestureResult, InputError> {
        let rec = read_skeleton(path)?;
        Ok(self.classify_recording(path, &rec))
    }

    /// Classifies a recording read already.
    pub fn classify_recording(&self, path: &Path, rec: &Recording) -> GestureResult {
        let (outs, advice, r) = self.classify_frames(&rec.frames);
        GestureResult {
            file: path.to_path_buf(),
            label: r.label,
            confidence: r.confidence,
            scores: r.scores,
            advice,
            windows: outs.len(),
            gaps: rec.gaps.clone(),
        }
    }
}

/// A stream classifier that owns (a handle on) its model, for a thread that replays a file or
/// reads a sensor one frame at a time.
#[derive(Clone, Debug)]
pub struct StreamClassifier {
    model: Arc<GestureModel>,
    state: StreamState,
}

impl StreamClassifier {
    pub fn new(model: Arc<GestureModel>) -> Self {
        StreamClassifier {
            state: StreamState::new(model.options.features),
            model,
        }
    }

    /// Forgets everything seen so far (a new recording).
    pub fn reset(&mut self) {
        self.state = StreamState::new(self.model.options.features);
    }

    /// Feeds one frame; returns the window's output when this frame completed a prediction.
    pub fn push(&mut self, frame: &Frame) -> Option<WindowOutput> {
        self.state
            .push(&self.model.normalisation, &self.model.hierarchy, frame)
    }

    /// How many window outputs so far.
    pub fn outputs(&self) -> usize {
        self.state.outputs()
    }

    /// The recording has ended (see [`StreamState::finish`]).
    pub fn finish(&mut self) -> Option<(f64, Advice)> {
        self.state.finish()
    }

    /// The whole-recording result so far (see [`StreamState::result`]).
    pub fn result(&self) -> Recognition {
        self.state.result()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_model_that_could_not_be_loaded_back_is_not_saved() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("g.json");
        let mut model = GestureModel::load_default().unwrap();
        model.save(&path).unwrap();
        assert!(GestureModel::load(&path).is_ok());
        model.normalisation.high[0] = f64::INFINITY;
        let err = model.save(&path).unwrap_err().to_string();
        assert!(err.contains("not saved"), "{err}");
        // The good file stays as it was.
        assert!(GestureModel::load(&path).is_ok());
    }

    #[test]
    fn labels_come_from_file_names() {
        assert_eq!(
            label_from_file_name(Path::new("a/go_left-3.csv")),
            Some(Label::GO_LEFT)
        );
        assert_eq!(
            label_from_file_name(Path::new("still_12.csv")),
            Some(Label::Still)
        );
        assert_eq!(
            label_from_file_name(Path::new("abort.csv")),
            Some(Label::ABORT)
        );
        assert_eq!(label_from_file_name(Path::new("session-1.csv")), None);
    }
}
