//! The 1-best rule, for a recogniser that gives one text: DOCKS's γ of the text's best class,
//! its margin over the second best and the recogniser's own scores, each against a threshold.

use serde::{Deserialize, Serialize};

use crate::advice::Label;
use crate::speech::docks::{Costs, Docks};
use crate::speech::lexicon::Phone;
use crate::speech::recognizer::Hypothesis;

/// The thresholds of the 1-best rule (chosen on the tuning set only, docs/speech.md).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OneBestParams {
    /// γ of the best class at least this…
    pub min_gamma: f64,
    /// …at least this far above the second-best class's γ…
    pub min_margin: f64,
    /// …the recogniser's mean token log-probability at least this (when it gives one; `None`:
    /// no gate)…
    pub min_logprob: Option<f64>,
    /// …and its no-speech probability at most this (when it gives one; `None`: no gate).
    pub max_no_speech: Option<f64>,
    /// How the text is matched for γ and the margin (the paper's Levenshtein distance, or the
    /// spotting costs).
    #[serde(default = "Matching::paper")]
    pub matching: Matching,
}

/// How the 1-best rule matches a text: DOCKS's edit costs (its margin is the difference of
/// the two best classes' γ).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Matching {
    pub costs: Costs,
}

impl Matching {
    /// The paper's matching: the Levenshtein distance.
    pub fn paper() -> Matching {
        Matching {
            costs: Costs::LEVENSHTEIN,
        }
    }

    /// The spotting costs `insertion` and `outside` in quarters of a substitution (4 and 4:
    /// the Levenshtein distance, which is then the paper's own).
    pub fn new(insertion: u8, outside: u8) -> Matching {
        let costs = Costs::quarters(insertion, outside);
        Matching {
            costs: if costs == Costs::quarters(4, 4) {
                Costs::LEVENSHTEIN
            } else {
                costs
            },
        }
    }

    /// The spotting costs in quarters (insertion, outside): (4, 4) for the Levenshtein
    /// distance.
    pub fn quarters(&self) -> (u8, u8) {
        let scale = 4 / self.costs.unit.max(1);
        (self.costs.insertion * scale, self.costs.outside * scale)
    }

    /// The text's γ of every class (DOCKS under these costs) and its 1-best evidence.
    pub fn evidence(
        &self,
        docks: &Docks,
        h: &Hypothesis,
        phones: &[Phone],
    ) -> Option<([f64; 8], OneBestEvidence)> {
        let (m, each) = docks.analyse_with(&self.costs, &[h.text.as_str()], &[phones.to_vec()])?;
        Some((each[0], OneBestEvidence::new(&each[0], m.label, h)))
    }
}

impl Default for OneBestParams {
    fn default() -> Self {
        // Chosen on the tuning set through tiny.en (`speech-eval --transcripts
        // recordings/speech/whisper/tiny.en.tsv --manifest recordings/speech/tune.tsv
        // --sweep-one-best`): 133/168 commands right and accepted, 32/32 unrelated rejected.
        // Whisper's avg_logprob and no_speech_prob gained nothing there and stay off. The
        // matching was chosen afterwards on the same data with the thresholds (`--sweep-matching`):
        // a hypothesis's extra phonemes at half a substitution, 142/168 and 32/32, with the
        // same thresholds.
        OneBestParams {
            min_gamma: 0.65,
            min_margin: 0.1,
            min_logprob: None,
            max_no_speech: None,
            matching: Matching::new(2, 2),
        }
    }
}

/// What the 1-best rule looks at, kept in the result (for the tuning sweep and the evidence).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OneBestEvidence {
    /// γ of the text's best class (DOCKS), and that class.
    pub gamma: f64,
    pub label: Label,
    /// γ of the best class minus γ of the second best.
    pub margin: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub avg_logprob: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub no_speech_prob: Option<f64>,
}

/// How wide the 1-best rule's logistics are, per piece of evidence (γ and margin, log-prob in
/// nats, no-speech probability): they only spread the confidence, so that thresholds other
/// than ½ sweep each piece's range; not tuned.
pub(super) const ONE_BEST_SCALES: [f64; 4] = [0.05, 0.05, 0.1, 0.05];

impl OneBestEvidence {
    /// The evidence of a hypothesis whose class scores (γ of its closest sentence of each
    /// class, indexed by `Label::index`) are `gammas`; ties of γ go to `tie`'s class.
    pub fn new(gammas: &[f64; 8], tie: Label, h: &Hypothesis) -> OneBestEvidence {
        let label = Label::ADVICE.into_iter().fold(tie, |best, l| {
            if gammas[l.index()] > gammas[best.index()] {
                l
            } else {
                best
            }
        });
        let gamma = gammas[label.index()];
        let second = Label::ADVICE
            .into_iter()
            .filter(|l| *l != label)
            .map(|l| gammas[l.index()])
            .fold(0.0, f64::max);
        OneBestEvidence {
            gamma,
            label,
            margin: gamma - second,
            avg_logprob: h.avg_logprob,
            no_speech_prob: h.no_speech_prob,
        }
    }

    /// The 1-best confidence: every piece of evidence through a logistic that is ½ at its
    /// threshold, c = min_i 1 / (1 + exp(−(x_i − t_i) / s_i)) (the no-speech probability
    /// counted downwards); the weakest piece decides, so c ≥ ½ exactly when all pass. An
    /// absent threshold (−∞, or a no-speech bound of 1) and an absent score take no part.
    pub fn confidence(&self, p: &OneBestParams) -> f64 {
        let logistic = |x: f64, t: f64, s: f64| 1.0 / (1.0 + (-(x - t) / s).exp());
        let [sg, sm, sl, sn] = ONE_BEST_SCALES;
        let mut c =
            logistic(self.gamma, p.min_gamma, sg).min(logistic(self.margin, p.min_margin, sm));
        if let (Some(x), Some(t)) = (self.avg_logprob, p.min_logprob) {
            c = c.min(logistic(x, t, sl));
        }
        if let (Some(x), Some(t)) = (self.no_speech_prob, p.max_no_speech) {
            c = c.min(logistic(t, x, sn));
        }
        // γ = 0 (nothing alike) is no evidence for any class at all.
        if self.gamma <= 0.0 {
            0.0
        } else {
            c
        }
    }

    /// The rule's score of every class: c for the label, c · γ_l / γ for the others.
    pub fn scores(&self, gammas: &[f64; 8], p: &OneBestParams) -> [f64; 8] {
        let c = self.confidence(p);
        let mut out = [0.0; 8];
        if self.gamma > 0.0 {
            for l in Label::ADVICE {
                out[l.index()] = c * (gammas[l.index()] / self.gamma).min(1.0);
            }
        }
        out
    }
}
