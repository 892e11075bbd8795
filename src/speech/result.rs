//! What the speech channel made of one utterance: [`SpeechResult`], with all its evidence.

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::advice::{Advice, Confidence, Label, Modality, Recognition};

use super::{ConfidenceRule, HeardSentence, Hypothesis, OneBestEvidence, PairEvidence, Verdict};

/// What the speech channel made of one utterance, with all its evidence.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpeechResult {
    /// The recording, when the utterance came from a file.
    pub file: Option<PathBuf>,
    /// The recogniser that produced the hypotheses.
    pub backend: String,
    /// Up to 10 hypotheses, best first, duplicates removed.
    pub nbest: Vec<Hypothesis>,
    /// The hypothesis DOCKS matched best.
    pub hypothesis: String,
    /// The command sentence it matched.
    pub sentence: String,
    /// Levenshtein distance in phonemes between the two.
    pub distance: usize,
    /// The label: λA under the paper's rule, argmax c(l) under the N-best rule, the domain
    /// search's sentence's class under the verified rule.
    pub label: Label,
    /// The confidence of the rule: γA = max(0, 1 − L/|s|), the N-best c(λ), or the verified
    /// confidence (confidence.rs).
    pub confidence: Confidence,
    /// For each advice class, the rule's score: the best γ of any (hypothesis, sentence)
    /// pair (paper), or c(l) (N-best).
    pub scores: BTreeMap<Label, f64>,
    /// The rule behind `label`, `confidence` and `scores` (the N-best one when the verified
    /// rule had no domain search to verify with).
    #[serde(default)]
    pub rule: ConfidenceRule,
    /// The domain search's verdict, when the recogniser ran one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verdict: Option<Box<Verdict>>,
    /// What the 1-best rule looked at, for a single hypothesis (or under that rule).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub one_best: Option<Box<OneBestEvidence>>,
    /// The command sentence a hypothesis was heard as word for word, when the
    /// heard-word-for-word rule took it (the product's rule only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heard: Option<HeardSentence>,
    /// The paper's λA and γA (the closest pair), whatever the rule.
    pub paper_label: Label,
    pub paper_confidence: Confidence,
    /// The N-best confidence's label and c(λ), whatever the rule (results from before it
    /// was kept separately have the paper's).
    #[serde(default = "default_label")]
    pub nbest_label: Label,
    #[serde(default)]
    pub nbest_confidence: Confidence,
    /// False when the N-best confidence is below the acceptance threshold: the utterance
    /// gives no advice. Always true under the paper's rule.
    pub accepted: bool,
    /// With two recognisers: each one's own decision and what decided (the fields above
    /// are then the first's evidence with the pair's label, confidence and acceptance).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pair: Option<Box<PairEvidence>>,
}

fn default_label() -> Label {
    Label::Still
}

impl SpeechResult {
    /// The result as the shared [`Recognition`] type (scores indexed by [`Label::index`]).
    /// A rejected utterance is `still` with no scores: it gives no advice and no evidence.
    pub fn recognition(&self) -> Recognition {
        let mut scores = [0.0; 8];
        if !self.accepted {
            return Recognition {
                label: Label::Still,
                confidence: self.confidence,
                scores,
            };
        }
        for (l, s) in &self.scores {
            scores[l.index()] = *s;
        }
        Recognition {
            label: self.label,
            confidence: self.confidence,
            scores,
        }
    }

    /// The advice this utterance gives (modality speech); `None` when it was rejected.
    pub fn advice(&self) -> Option<Advice> {
        self.recognition().advice(Modality::Speech)
    }
}
