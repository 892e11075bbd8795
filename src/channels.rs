//! The recognition channels as frontends use them: a recording in, one advice out, with the
//! evidence the journal keeps (SPEC §8: modality, input, label and confidence).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde_json::json;

use crate::advice::{Advice, Confidence, Label, Modality, Recognition};
use crate::engine::script::AdviceChannels;
use crate::error::InputError;
use crate::fusion::{Fuser, Method};
use crate::gesture::{GestureModel, GestureResult};
use crate::speech::{Backend, BackendConfig, Lexicon, SpeechChannel, SpeechResult};

/// How recordings become advice: the speech recogniser, the gesture model, the fusion method.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelOptions {
    /// The speech recogniser (in scripts: for advice that names none).
    pub asr: Backend,
    /// How speech and gesture advice of one moment are fused.
    pub fusion: Method,
    /// The gesture model; `None` is the committed one.
    pub gesture_model: Option<PathBuf>,
    /// Where the speech recognisers are and how to reach them (built by the command line).
    pub speech_config: BackendConfig,
}

impl Default for ChannelOptions {
    fn default() -> Self {
        ChannelOptions {
            asr: Backend::Pocketsphinx,
            fusion: Method::Model,
            gesture_model: None,
            speech_config: BackendConfig::default(),
        }
    }
}

/// Speech channels (one per backend, each built once), the gesture model and the fuser.
pub struct RecordingChannels {
    default_backend: Backend,
    speech_config: BackendConfig,
    speech: HashMap<Backend, SpeechChannel>,
    gesture_model: Option<PathBuf>,
    gesture: Option<GestureModel>,
    fuser: Fuser,
}

impl RecordingChannels {
    /// Channels that build what they need on first use.
    pub fn new(options: &ChannelOptions) -> RecordingChannels {
        RecordingChannels {
            default_backend: options.asr,
            speech_config: options.speech_config.clone(),
            speech: HashMap::new(),
            gesture_model: options.gesture_model.clone(),
            gesture: None,
            fuser: Fuser::new(options.fusion),
        }
    }

    fn speech_channel(&mut self, asr: Option<Backend>) -> anyhow::Result<&mut SpeechChannel> {
        let backend = asr.unwrap_or(self.default_backend);
        match self.speech.entry(backend) {
            std::collections::hash_map::Entry::Occupied(e) => Ok(e.into_mut()),
            std::collections::hash_map::Entry::Vacant(e) => {
                Ok(e.insert(SpeechChannel::with_config(
                    backend,
                    &self.speech_config,
                    Lexicon::bundled().clone(),
                )?))
            }
        }
    }

    /// What the speech channel makes of a recording.
    pub fn recognize(&mut self, wav: &Path, asr: Option<Backend>) -> anyhow::Result<SpeechResult> {
        Ok(self.speech_channel(asr)?.recognize_wav(wav)?)
    }

    /// What the gesture channel makes of a skeleton file.
    pub fn classify(&mut self, file: &Path) -> anyhow::Result<GestureResult> {
        if self.gesture.is_none() {
            self.gesture = Some(load_gesture_model(self.gesture_model.as_deref())?);
        }
        let model = self.gesture.as_ref().expect("loaded above");
        Ok(model.classify_file(file)?)
    }
}

/// The journal's evidence for an utterance: the file, the N-best list and the match.
pub fn speech_evidence(r: &SpeechResult) -> serde_json::Value {
    json!({
        "wav": r.file,
        "backend": r.backend,
        "nbest": r.nbest,
        "hypothesis": r.hypothesis,
        "sentence": r.sentence,
        "distance": r.distance,
        "label": r.label,
        "confidence": r.confidence,
        "accepted": r.accepted,
        "paper_label": r.paper_label,
        "paper_confidence": r.paper_confidence,
    })
}

/// The journal's evidence for a gesture file.
pub fn gesture_evidence(r: &GestureResult) -> serde_json::Value {
    json!({
        "gesture": r.file,
        "label": r.label,
        "confidence": r.confidence,
        "windows": r.windows,
        "scores": r.scores,
    })
}

/// The journal's evidence for a fused advice: the method and each channel's own evidence
/// (`null` for a channel that had none).
pub fn fused_evidence(
    method: Method,
    speech: Option<serde_json::Value>,
    gesture: Option<serde_json::Value>,
) -> serde_json::Value {
    json!({ "method": method, "speech": speech, "gesture": gesture })
}

/// The gesture model at `path`, or the committed one: what every channel loads on first use.
pub fn load_gesture_model(path: Option<&Path>) -> Result<GestureModel, InputError> {
    match path {
        Some(p) => GestureModel::load(p),
        None => GestureModel::load_default(),
    }
}

/// A modality's advice, or `still` (no advice) with its confidence for the record.
fn as_advice(r: &Recognition, modality: Modality) -> Advice {
    r.advice(modality)
        .unwrap_or_else(|| Advice::new(r.label, r.confidence, modality))
}

impl AdviceChannels for RecordingChannels {
    fn speech(
        &mut self,
        wav: &Path,
        asr: Option<Backend>,
    ) -> anyhow::Result<(Advice, serde_json::Value)> {
        let r = self.recognize(wav, asr)?;
        Ok((
            as_advice(&r.recognition(), Modality::Speech),
            speech_evidence(&r),
        ))
    }

    fn gesture(&mut self, file: &Path) -> anyhow::Result<(Advice, serde_json::Value)> {
        let r = self.classify(file)?;
        Ok((
            as_advice(&r.recognition(), Modality::Gesture),
            gesture_evidence(&r),
        ))
    }

    fn fused(
        &mut self,
        wav: &Path,
        asr: Option<Backend>,
        gesture: &Path,
        method: Option<Method>,
    ) -> anyhow::Result<(Advice, serde_json::Value)> {
        let s = self.recognize(wav, asr)?;
        let g = self.classify(gesture)?;
        let fuser = match method {
            Some(m) => Fuser::new(m),
            None => self.fuser.clone(),
        };
        let (sr, gr) = (s.recognition(), g.recognition());
        let advice = fuser
            .fuse(Some(&sr), Some(&gr))
            .unwrap_or_else(|| Advice::new(Label::Still, Confidence::ZERO, Modality::Fused));
        let evidence = fused_evidence(
            fuser.method(),
            Some(speech_evidence(&s)),
            Some(gesture_evidence(&g)),
        );
        Ok((advice, evidence))
    }
}
