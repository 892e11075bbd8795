//! Advice from recorded files, as scripts give it: the speech and gesture channels and the fuser
//! turn a recording (or a pair) into one advice, with the evidence the journal keeps ([`crate::evidence`]; SPEC §8: modality, input, label and
//! confidence).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use crate::advice::{Advice, Confidence, Label, Modality, Recognition};
use crate::engine::script::Advisor;
use crate::error::InputError;
use crate::evidence::{Evidence, FusedEvidence, GestureEvidence, SpeechEvidence};
use crate::fusion::{Fuser, Heard, Method, Window};
use crate::gesture::{GestureModel, GestureResult};
use crate::speech::{
    Backend, BackendConfig, Lexicon, PocketSphinxModel, SpeechChannel, SpeechResult,
};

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
pub struct FileAdvisor {
    default_backend: Backend,
    speech_config: BackendConfig,
    speech: HashMap<Backend, SpeechChannel>,
    /// The PocketSphinx model the open-vocabulary and grammar channels share, once loaded.
    pocketsphinx: Option<PocketSphinxModel>,
    gesture_model: Option<PathBuf>,
    gesture: Option<GestureModel>,
    fuser: Fuser,
}

impl FileAdvisor {
    /// Channels that build what they need on first use.
    pub fn new(options: &ChannelOptions) -> FileAdvisor {
        FileAdvisor {
            default_backend: options.asr,
            speech_config: options.speech_config.clone(),
            speech: HashMap::new(),
            pocketsphinx: None,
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
                Ok(e.insert(SpeechChannel::with_model(
                    backend,
                    &self.speech_config,
                    Lexicon::bundled().clone(),
                    &mut self.pocketsphinx,
                )?))
            }
        }
    }

    /// What the speech channel makes of a recording.
    pub fn recognize(&mut self, wav: &Path, asr: Option<Backend>) -> anyhow::Result<SpeechResult> {
        Ok(self.speech_channel(asr)?.recognize_wav(wav)?)
    }

    /// The evidence of the utterance just recognised, with its hypotheses' own matches.
    fn speech_evidence(&mut self, r: &SpeechResult, asr: Option<Backend>) -> SpeechEvidence {
        let matches = self
            .speech
            .get(&asr.unwrap_or(self.default_backend))
            .map(SpeechChannel::take_matches)
            .unwrap_or_default();
        SpeechEvidence::from(r).with_matches(matches)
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

impl Advisor for FileAdvisor {
    fn speech(&mut self, wav: &Path, asr: Option<Backend>) -> anyhow::Result<(Advice, Evidence)> {
        let r = self.recognize(wav, asr)?;
        Ok((
            as_advice(&r.recognition(), Modality::Speech),
            Evidence::Speech(Box::new(self.speech_evidence(&r, asr))),
        ))
    }

    fn gesture(&mut self, file: &Path) -> anyhow::Result<(Advice, Evidence)> {
        let r = self.classify(file)?;
        Ok((
            as_advice(&r.recognition(), Modality::Gesture),
            Evidence::Gesture(GestureEvidence::from(&r)),
        ))
    }

    fn fused(
        &mut self,
        wav: &Path,
        asr: Option<Backend>,
        gesture: &Path,
        method: Option<Method>,
    ) -> anyhow::Result<(Advice, Evidence)> {
        let s = self.recognize(wav, asr)?;
        let speech = self.speech_evidence(&s, asr);
        let g = self.classify(gesture)?;
        let fuser = match method {
            Some(m) => Fuser::new(m),
            None => self.fuser.clone(),
        };
        // A script's pair is of one moment: both heard at once.
        let heard = |r: Recognition| Some(Heard::new(r, Duration::ZERO, ()));
        let advice = Window::new()
            .hear_both(&fuser, heard(s.recognition()), heard(g.recognition()))
            .map_or_else(
                || Advice::new(Label::Still, Confidence::ZERO, Modality::Fused),
                |m| m.advice,
            );
        let evidence = Evidence::Fused(Box::new(FusedEvidence {
            method: fuser.method(),
            speech: Some(speech),
            gesture: Some(GestureEvidence::from(&g)),
        }));
        Ok((advice, evidence))
    }
}
