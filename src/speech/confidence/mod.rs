//! The product's confidence: DOCKS over the whole N-best list, each hypothesis weighed by how
//! much the recogniser believes it, next to the paper's γA (docs/speech.md).
//!
//! The paper takes the single closest (hypothesis, sentence) pair of the 10-best list,
//! λA = argmin L and γA = max(0, 1 − L/|s|). Any one of ten hypotheses can then carry an
//! unrelated sentence onto a command: "go get the mail" has "get" somewhere in its 10-best.
//! The N-best confidence instead averages, for every class l, the best γ of each hypothesis
//! h_k, weighted by the hypothesis's share of the list:
//!
//! c(l) = Σ_k w_k γ_k(l) / Σ_k w_k, with w_k = exp((s_k − s_1) / T)
//!
//! where s_k is the recogniser's score of h_k (PocketSphinx's path score) and T a temperature
//! in score units; a list without scores (one hypothesis, or a cloud recogniser's) is weighed
//! by rank, w_k = ρ^(k−1). The label is argmax c(l), the confidence c(λ); below the
//! acceptance threshold the utterance is rejected and gives no advice.

mod one_best;
mod verified;

use serde::{Deserialize, Serialize};

pub use one_best::{Matching, OneBestEvidence, OneBestParams};
pub use verified::{NbestAgreement, OneBestAgreement, Verdict, VerifiedAgreement};

use super::docks::Costs;
use super::recognizer::Hypothesis;

/// Which confidence the channel reports.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ConfidenceRule {
    /// The paper's: label and γA of the closest (hypothesis, sentence) pair; never rejects.
    Paper,
    /// γ averaged over the N-best list, weighed by the recogniser's scores; rejects below the
    /// acceptance threshold.
    Nbest,
    /// The product's: the command sentence of the domain (grammar) search, verified against
    /// the open-vocabulary search by their acoustic likelihood ratio; rejects below the
    /// acceptance threshold. Without a domain search (cloud recognisers, old sidecars) it is
    /// the N-best confidence, or for a single hypothesis the 1-best rule.
    #[default]
    Verified,
    /// For a recogniser that gives one text (a Whisper-class server): DOCKS's γ of the text's
    /// best class, its margin over the second-best class and the recogniser's own scores
    /// (avg_logprob, no_speech_prob) must all pass their thresholds.
    OneBest,
}

/// The parameters of the N-best confidence (chosen on the tuning recordings only).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConfidenceParams {
    /// T: the score difference (recogniser units) that weighs a hypothesis e⁻¹ times less.
    pub temperature: f64,
    /// ρ: the weight ratio of consecutive hypotheses when the list has no scores.
    pub rank_decay: f64,
    /// Utterances whose confidence is below this are rejected (no advice).
    pub min_confidence: f64,
    /// θρ: the per-frame log-likelihood ratio (decoder log units) at which the verified
    /// confidence is ½, the acceptance threshold's default. Chosen on the whole tuning set
    /// (`recordings/speech/tune-all.tsv`, eleven voices): the most commands right and accepted
    /// with at least 80 % of the unrelated sentences rejected (docs/speech.md).
    pub ratio_threshold: f64,
    /// θρ for the microphone's decoders (fed while the trainer speaks, without the
    /// flat-lexicon pass), where ρ sits higher than on files. Chosen by the same rule on the
    /// same tuning set, through those decoders (`cargo run --release --example live_eval --
    /// recordings/speech/tune-all.tsv`, docs/speech.md).
    pub live_ratio_threshold: f64,
    /// S: how fast the verified confidence rises with the ratio around θρ (it only spreads
    /// the confidence, so that thresholds other than ½ sweep ρ's range; not tuned).
    pub ratio_scale: f64,
    /// The 1-best rule's thresholds.
    pub one_best: OneBestParams,
    /// The verified rule's second piece of evidence: the open vocabulary's 1-best, spotted
    /// against the templates under the 1-best rule's matching ([`VerifiedAgreement`]).
    pub agreement: VerifiedAgreement,
    /// The N-best rule's edit costs for every hypothesis's γ (the paper's Levenshtein
    /// distance, or spotting costs).
    pub nbest_costs: Costs,
    /// How many of the list's first hypotheses the heard-word-for-word rule reads (`None`:
    /// off). The product's rule takes a command sentence heard word for word (fillers around
    /// it aside) whatever its other evidence says. The first only: chosen on the whole tuning
    /// set, where reading further down the 10-best list takes unrelated sentences for
    /// commands (docs/speech.md).
    #[serde(default = "heard_default")]
    pub heard_word_for_word: Option<usize>,
}

fn heard_default() -> Option<usize> {
    ConfidenceParams::default().heard_word_for_word
}

fn logistic(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

impl Default for ConfidenceParams {
    fn default() -> Self {
        ConfidenceParams {
            temperature: 400.0,
            rank_decay: 0.5,
            min_confidence: 0.5,
            ratio_threshold: 3.0,
            live_ratio_threshold: 5.75,
            ratio_scale: 4.0,
            one_best: OneBestParams::default(),
            agreement: VerifiedAgreement::default(),
            nbest_costs: Costs::quarters(3, 3),
            heard_word_for_word: Some(1),
        }
    }
}

/// The weight of every hypothesis, summing to 1 (empty for an empty list).
pub fn weights(nbest: &[Hypothesis], params: &ConfidenceParams) -> Vec<f64> {
    let scores: Option<Vec<f64>> = nbest.iter().map(|h| h.score).collect();
    let raw: Vec<f64> = match scores {
        Some(s) if !s.is_empty() && params.temperature > 0.0 => {
            let top = s.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            s.iter()
                .map(|x| ((x - top) / params.temperature).exp())
                .collect()
        }
        _ => (0..nbest.len())
            .map(|k| params.rank_decay.powi(k as i32))
            .collect(),
    };
    let total: f64 = raw.iter().sum();
    raw.iter().map(|w| w / total).collect()
}

/// c(l) for every class (indexed by `Label::index`) from each hypothesis's class scores.
pub fn pooled(weights: &[f64], each: &[[f64; 8]]) -> [f64; 8] {
    let mut c = [0.0; 8];
    for (w, scores) in weights.iter().zip(each) {
        for (c, s) in c.iter_mut().zip(scores) {
            *c += w * s;
        }
    }
    c
}

#[cfg(test)]
mod tests;
