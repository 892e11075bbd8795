//! Multimodal fusion (paper §IV-C): the speech and gesture results of one moment become one
//! advice with modality *fused*, by one of three methods behind one interface, [`Fuser`]:
//! the paper's mathematical model (eqs. 2–5), its complex-valued quadratic neuron (eqs. 6–8),
//! Bayesian opinion pooling (Independent Opinion Pool, beyond the paper), or reliability-weighted
//! fusion from the channels' own confusion matrices (beyond the paper). Which results are
//! "of one moment" is decided by the [`Window`], the one 2 s window every frontend uses.

pub mod iop;
pub mod model;
pub mod neuron;
pub mod plot;
pub mod reliability;
pub mod window;

pub use window::{Heard, Moment, Window, FUSION_WINDOW};

use std::path::Path;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::advice::{Advice, Confidence, Label, Modality, Recognition};
use crate::error::InputError;
use iop::Opinion;
use model::{Case, Cue, Pair};
use neuron::FusionNeuron;
use reliability::Reliability;

/// The trained default neuron, committed with the code (retrain: `apprentice fuse train`).
pub const DEFAULT_NEURON_PATH: &str = "models/fusion-neuron.json";
const DEFAULT_NEURON_JSON: &str = include_str!("../../models/fusion-neuron.json");

/// The channels' evaluations the reliability method weighs by, committed with the code: the
/// bundled speech recordings and held-out gestures (remake: `apprentice fuse reliability`).
pub const DEFAULT_RELIABILITY_PATH: &str = "models/fusion-reliability.json";
const DEFAULT_RELIABILITY_JSON: &str = include_str!("../../models/fusion-reliability.json");

/// How the two modalities are fused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// The paper's mathematical model, eqs. 2–5.
    Model,
    /// The complex-valued quadratic neuron trained on the model, eqs. 6–8.
    Neuron,
    /// Independent Opinion Pool of the per-label distributions.
    Iop,
    /// Each channel weighted by its own evaluation (confusion matrix and confidences).
    Reliability,
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Method::Model => "model",
            Method::Neuron => "neuron",
            Method::Iop => "iop",
            Method::Reliability => "reliability",
        })
    }
}

impl std::str::FromStr for Method {
    type Err = String;

    /// `model`, `neuron`, `iop` or `reliability`, as on the command line.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        <Method as clap::ValueEnum>::from_str(s.trim(), true).map_err(|_| {
            format!("unknown fusion method {s:?}: expected model, neuron, iop or reliability")
        })
    }
}

/// Saving or loading a fusion neuron failed.
#[derive(Debug, thiserror::Error)]
pub enum FusionError {
    #[error("cannot load the fusion neuron")]
    Input(#[from] InputError),
    #[error("cannot write {path}: {source}")]
    Write {
        path: std::path::PathBuf,
        source: std::io::Error,
    },
}

/// Fuses speech and gesture results by one [`Method`]; holds the neuron or the channels'
/// reliabilities when it needs them.
#[derive(Clone, Debug)]
pub struct Fuser {
    method: Method,
    neuron: Option<Box<FusionNeuron>>,
    reliability: Option<Arc<Reliability>>,
}

impl Fuser {
    /// A fuser by `method`; the neuron method uses the committed default neuron, the
    /// reliability method the committed evaluations.
    pub fn new(method: Method) -> Fuser {
        match method {
            Method::Neuron => Fuser::with_neuron(FusionNeuron::bundled()),
            Method::Reliability => Fuser::with_reliability(Reliability::bundled()),
            _ => Fuser {
                method,
                neuron: None,
                reliability: None,
            },
        }
    }

    /// A fuser by the neuron method with a given (e.g. freshly trained or loaded) neuron.
    pub fn with_neuron(neuron: FusionNeuron) -> Fuser {
        Fuser {
            method: Method::Neuron,
            neuron: Some(Box::new(neuron)),
            reliability: None,
        }
    }

    /// A fuser by the reliability method with the channels' own evaluations.
    pub fn with_reliability(reliability: Reliability) -> Fuser {
        Fuser {
            method: Method::Reliability,
            neuron: None,
            reliability: Some(Arc::new(reliability)),
        }
    }

    pub fn method(&self) -> Method {
        self.method
    }

    /// One advice from the two modalities' results of one moment, with modality fused; `None`
    /// when neither gave advice (no result, or the gesture `still`).
    pub fn fuse(
        &self,
        speech: Option<&Recognition>,
        gesture: Option<&Recognition>,
    ) -> Option<Advice> {
        let cue = |r: Option<&Recognition>| r.and_then(|r| Cue::of(r.label, r.confidence));
        let (a, v) = (cue(speech), cue(gesture));
        match (self.method, &self.reliability) {
            (Method::Iop, _) => Self::pool(
                Opinion::from_recognition(speech),
                Opinion::from_recognition(gesture),
                a,
                v,
            ),
            (Method::Reliability, Some(r)) => r
                .fuse(speech, gesture)
                .map(|(label, c)| Advice::new(label, c, Modality::Fused)),
            _ => self.fuse_cues(a, v),
        }
    }

    /// Fusion of a bare pair: the speech label and confidence (λA, γA) and the gesture label
    /// and confidence (λV, γV). `still` on either side means that side gave no advice.
    pub fn fuse_pair(
        &self,
        label_a: Label,
        conf_a: Confidence,
        label_v: Label,
        conf_v: Confidence,
    ) -> Option<Advice> {
        let (a, v) = (Cue::of(label_a, conf_a), Cue::of(label_v, conf_v));
        if self.method == Method::Reliability {
            let bare = |label, confidence| Recognition {
                label,
                confidence,
                scores: [0.0; 8],
            };
            // Speech never says `still`: it is no result. The gesture's `still` is a result.
            let speech = label_a.is_advice().then(|| bare(label_a, conf_a));
            return self.fuse(speech.as_ref(), Some(&bare(label_v, conf_v)));
        }
        match self.method {
            Method::Iop => Self::pool(
                Opinion::from_cue(label_a, conf_a),
                Opinion::from_cue(label_v, conf_v),
                a,
                v,
            ),
            _ => self.fuse_cues(a, v),
        }
    }

    fn fuse_cues(&self, speech: Option<Cue>, gesture: Option<Cue>) -> Option<Advice> {
        let pair = Pair::new(speech, gesture)?;
        let confidence = match &self.neuron {
            Some(n) if self.method == Method::Neuron => {
                n.confidence(pair.case, pair.speech, pair.gesture)
            }
            _ => model::model_confidence(pair.case, pair.speech, pair.gesture),
        };
        Some(Advice::new(
            pair.label,
            Confidence::clamped(confidence),
            Modality::Fused,
        ))
    }

    fn pool(a: Opinion, v: Opinion, ca: Option<Cue>, cv: Option<Cue>) -> Option<Advice> {
        if ca.is_none() && cv.is_none() {
            return None;
        }
        let pooled = iop::independent_opinion_pool(&a, &v);
        let (label, confidence) = iop::decide(&pooled, [ca.map(|c| c.label), cv.map(|c| c.label)]);
        Some(Advice::new(label, confidence, Modality::Fused))
    }
}

impl Reliability {
    /// The committed evaluations (`models/fusion-reliability.json`, built into the program).
    pub fn bundled() -> Reliability {
        Reliability::from_json(
            Path::new(DEFAULT_RELIABILITY_PATH),
            DEFAULT_RELIABILITY_JSON,
        )
        .expect("the committed reliabilities are valid (checked by a test)")
    }

    /// Reads evaluations saved by [`Reliability::to_file`]; a bad file is an [`InputError`].
    pub fn from_json(path: &Path, text: &str) -> Result<Reliability, InputError> {
        let f: reliability::ReliabilityFile = serde_json::from_str(text).map_err(|e| {
            InputError::at_line(
                path,
                e.line(),
                format!("not a channel reliability file: {e}"),
            )
        })?;
        if f.format_version != reliability::FORMAT_VERSION {
            return Err(InputError::new(
                path,
                format!(
                    "reliability format_version {} is not supported (expected {})",
                    f.format_version,
                    reliability::FORMAT_VERSION
                ),
            ));
        }
        Ok(Reliability::new(f.speech, f.gesture))
    }
}

impl FusionNeuron {
    /// The committed default neuron (`models/fusion-neuron.json`, built into the program).
    pub fn bundled() -> FusionNeuron {
        FusionNeuron::from_json(Path::new(DEFAULT_NEURON_PATH), DEFAULT_NEURON_JSON)
            .expect("the committed default neuron is valid (checked by a test)")
    }

    /// Loads a neuron saved by [`FusionNeuron::save`]; a bad file is an [`InputError`].
    pub fn load(path: &Path) -> Result<FusionNeuron, FusionError> {
        let text = crate::io::read_text(path).map_err(|e| InputError::io(path, &e))?;
        Ok(FusionNeuron::from_json(path, &text)?)
    }

    /// Saves the neuron as JSON, atomically.
    pub fn save(&self, path: &Path) -> Result<(), FusionError> {
        let json = serde_json::to_string_pretty(self).expect("a neuron always serialises");
        crate::io::write_atomic(path, json.as_bytes()).map_err(|source| FusionError::Write {
            path: path.to_path_buf(),
            source,
        })
    }

    fn from_json(path: &Path, text: &str) -> Result<FusionNeuron, InputError> {
        #[derive(Deserialize)]
        struct Version {
            format_version: u32,
        }
        let bad = |line: usize, e: serde_json::Error| {
            InputError::at_line(path, line, format!("not a fusion neuron: {e}"))
        };
        let version: Version = serde_json::from_str(text).map_err(|e| {
            InputError::at_line(
                path,
                e.line(),
                format!("not a fusion neuron (expected a JSON object with format_version): {e}"),
            )
        })?;
        if version.format_version != neuron::FORMAT_VERSION {
            return Err(InputError::new(
                path,
                format!(
                    "fusion neuron format_version {} is not supported (expected {})",
                    version.format_version,
                    neuron::FORMAT_VERSION
                ),
            ));
        }
        let n: FusionNeuron = serde_json::from_str(text).map_err(|e| bad(e.line(), e))?;
        let enc = n.training().encoding;
        if enc.harmonics == 0 || enc.harmonics > neuron::MAX_HARMONICS || !enc.phase.is_finite() {
            return Err(InputError::new(
                path,
                format!(
                    "encoding.harmonics must be in 1..={} and encoding.phase finite",
                    neuron::MAX_HARMONICS
                ),
            ));
        }
        for (name, case) in [("agree", Case::Agree), ("differ", Case::Differ)] {
            let q = n.neuron(case);
            let w = &q.weights;
            if w.nrows() != enc.len() || w.ncols() != enc.len() {
                return Err(InputError::new(
                    path,
                    format!(
                        "{name}.weights is {}×{}, expected {}×{} for {} harmonics",
                        w.nrows(),
                        w.ncols(),
                        enc.len(),
                        enc.len(),
                        enc.harmonics
                    ),
                ));
            }
            if w.iter().any(|c| !c.re.is_finite() || !c.im.is_finite()) {
                return Err(InputError::new(
                    path,
                    format!("{name}.weights holds a non-finite number"),
                ));
            }
            if let Some(c) = w
                .iter()
                .find(|c| c.re.abs() > neuron::MAX_WEIGHT || c.im.abs() > neuron::MAX_WEIGHT)
            {
                return Err(InputError::new(
                    path,
                    format!(
                        "{name}.weights holds {c}: expected parts within ±{} (a neuron's output would overflow)",
                        neuron::MAX_WEIGHT
                    ),
                ));
            }
        }
        Ok(n)
    }
}
