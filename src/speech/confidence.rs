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

use serde::{Deserialize, Serialize};

use super::recognizer::Hypothesis;

/// Which confidence the channel reports.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ConfidenceRule {
    /// The paper's: label and γA of the closest (hypothesis, sentence) pair; never rejects.
    Paper,
    /// The product's: γ averaged over the N-best list, weighed by the recogniser's scores;
    /// rejects below the acceptance threshold.
    #[default]
    Nbest,
}

/// The parameters of the N-best confidence (chosen on the tuning recordings only).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NbestParams {
    /// T: the score difference (recogniser units) that weighs a hypothesis e⁻¹ times less.
    pub temperature: f64,
    /// ρ: the weight ratio of consecutive hypotheses when the list has no scores.
    pub rank_decay: f64,
    /// Utterances whose confidence is below this are rejected (no advice).
    pub accept: f64,
}

impl Default for NbestParams {
    fn default() -> Self {
        NbestParams {
            temperature: 400.0,
            rank_decay: 0.5,
            accept: 0.5,
        }
    }
}

/// The weight of every hypothesis, summing to 1 (empty for an empty list).
pub fn weights(nbest: &[Hypothesis], params: &NbestParams) -> Vec<f64> {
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
mod tests {
    use super::*;

    #[test]
    fn weights_follow_the_scores_or_the_rank() {
        let p = NbestParams::default();
        let h = |s: Option<f64>| Hypothesis::new("x", s);
        let w = weights(&[h(Some(-1000.0)), h(Some(-1400.0))], &p);
        // e^0 : e^-1, normalised.
        let e = (-1.0f64).exp();
        assert!((w[0] - 1.0 / (1.0 + e)).abs() < 1e-12 && (w[1] - e / (1.0 + e)).abs() < 1e-12);
        let w = weights(&[h(Some(-3.0)), h(None), h(None)], &p);
        assert!((w[0] - 4.0 / 7.0).abs() < 1e-12 && (w[2] - 1.0 / 7.0).abs() < 1e-12);
        assert_eq!(weights(&[h(None)], &p), [1.0]);
        assert!(weights(&[], &p).is_empty());
    }

    #[test]
    fn a_class_only_a_weak_hypothesis_supports_scores_little() {
        let mut a = [0.0; 8];
        a[3] = 1.0; // the unlikely hypothesis is an exact command
        let mut b = [0.0; 8];
        b[3] = 0.2;
        let c = pooled(&[0.1, 0.9], &[a, b]);
        assert!((c[3] - (0.1 + 0.18)).abs() < 1e-12);
    }
}
