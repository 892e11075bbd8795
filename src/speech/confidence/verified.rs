//! The verified rule (the product's): the domain search's sentence, verified against the open
//! vocabulary by their acoustic likelihood ratio ρ, with the agreement of the open vocabulary's
//! spotted 1-best and of its N-best list as second evidence (docs/speech.md).

use serde::{Deserialize, Serialize};

use super::one_best::{OneBestEvidence, OneBestParams, ONE_BEST_SCALES};
use super::{logistic, ConfidenceParams};
use crate::advice::Label;
use crate::speech::lexicon::Lexicon;
use crate::speech::recognizer::{DomainDecode, Hypothesis};

/// One use of the free search's spotted 1-best by the verified rule: the 1-best rule with
/// these thresholds must accept it, and ρ must be at most `ratio_below` under θρ
/// (`None`: no bound on ρ).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OneBestAgreement {
    pub ratio_below: Option<f64>,
    pub min_gamma: f64,
    pub min_margin: f64,
}

impl OneBestAgreement {
    /// c = min(σ((ρ − (θρ − d))/S), the 1-best rule's confidence of `free` at these
    /// thresholds).
    fn confidence(&self, ratio: f64, free: &OneBestEvidence, params: &ConfidenceParams) -> f64 {
        let p = OneBestParams {
            min_gamma: self.min_gamma,
            min_margin: self.min_margin,
            ..params.one_best
        };
        let by_ratio = self.ratio_below.map_or(1.0, |below| {
            logistic((ratio - (params.ratio_threshold - below)) / params.ratio_scale)
        });
        by_ratio.min(free.confidence(&p))
    }
}

/// How the verified rule uses the open vocabulary's 1-best (its text spotted against the
/// templates, [`Matching::evidence`]) and N-best list next to the likelihood ratio ρ
/// (docs/speech.md).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct VerifiedAgreement {
    /// Agreement: when the free 1-best's class is the grammar's, the 1-best rule accepting
    /// it (with ρ not too low) accepts the grammar's label even when ρ < θρ.
    pub agree: Option<OneBestAgreement>,
    /// Agreement of the N-best rule: its label the grammar's with c(λ) ≥ the gate's
    /// threshold (and ρ not too low) accepts the grammar's label even when ρ < θρ.
    #[serde(default)]
    pub nbest_agree: Option<NbestAgreement>,
}

/// The N-best rule's agreement: c(λ) at least `min_confidence`, ρ at least θρ − `ratio_below`
/// (`None`: no bound on ρ).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NbestAgreement {
    pub ratio_below: Option<f64>,
    pub min_confidence: f64,
}

impl Default for VerifiedAgreement {
    fn default() -> Self {
        // Chosen with θρ on the whole tuning set (`speech-eval --manifest
        // recordings/speech/tune-all.tsv --sweep-verified`, docs/speech.md): 205/266 commands
        // right and accepted, 54/60 unrelated rejected (θρ = −0.45 alone: 221 and 48).
        VerifiedAgreement {
            agree: Some(OneBestAgreement {
                ratio_below: Some(4.0),
                min_gamma: 0.5,
                min_margin: 0.1,
            }),
            nbest_agree: Some(NbestAgreement {
                ratio_below: Some(2.0),
                min_confidence: 0.4,
            }),
        }
    }
}

impl VerifiedAgreement {
    /// The check that leaves the likelihood ratio alone.
    pub const OFF: VerifiedAgreement = VerifiedAgreement {
        agree: None,
        nbest_agree: None,
    };

    /// How many pieces of evidence it adds to ρ.
    pub fn pieces(&self) -> usize {
        usize::from(self.agree.is_some()) + usize::from(self.nbest_agree.is_some())
    }
}

/// What the domain search says of an utterance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Verdict {
    /// The grammar search's best complete command sentence (empty when it reached none).
    pub sentence: String,
    /// Its advice class.
    pub label: Option<Label>,
    /// ρ: the per-frame acoustic log-likelihood ratio of the grammar's best path over the
    /// open vocabulary's ([`DomainDecode::ratio`]).
    pub ratio: f64,
    /// How far (path score) the best sentence of another class is behind the best sentence;
    /// none when the grammar's list holds one class only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin: Option<f64>,
    /// The open vocabulary's 1-best, spotted against the templates (the 1-best rule's
    /// evidence), when the verified rule looked at it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub free: Option<OneBestEvidence>,
    /// The N-best rule's c(λ) of the grammar's class, and whether its label is the grammar's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nbest_support: Option<(f64, bool)>,
    /// The class and confidence the verified rule settles on: the grammar's label; none
    /// without a sentence.
    #[serde(skip)]
    pub decision: Option<(Label, f64)>,
    /// The verified confidence of every class (indexed by `Label::index`).
    #[serde(skip)]
    pub scores: [f64; 8],
    /// exp((s_l − s_1)/T) of every class's best grammar sentence (0 for a class not in the
    /// grammar's list).
    #[serde(skip)]
    lattice: [f64; 8],
}

impl Verdict {
    /// The verdict on a domain search's result: its best hypothesis, when it is a whole
    /// command sentence, gives the label, and c = 1 / (1 + exp(−(ρ − θρ) / S)) the
    /// confidence, or 0 when a sentence of another class has a better lattice score than the
    /// decoder's best (negative margin: the search is not sure of the class). Another class's
    /// score is c weighed down by how far its best sentence's path score s_l is behind
    /// (exp((s_l − s_1) / T), as in the N-best weights).
    pub fn new(domain: &DomainDecode, lexicon: &Lexicon, params: &ConfidenceParams) -> Verdict {
        let ratio = domain.ratio();
        let label_of = |text: &str| {
            lexicon
                .commands
                .iter()
                .find(|s| s.text == text)
                .map(|s| s.label)
        };
        // The best hypothesis must itself be a sentence: a string of garbage words (or a
        // path that never reached the end of a sentence) gives no label.
        let first_is_sentence = domain
            .nbest
            .first()
            .is_some_and(|h| label_of(&h.text).is_some());
        let sentences: Vec<(&Hypothesis, Label)> = domain
            .nbest
            .iter()
            .filter_map(|h| label_of(&h.text).map(|l| (h, l)))
            .filter(|_| first_is_sentence)
            .collect();
        let top = sentences.first().and_then(|(h, _)| h.score).unwrap_or(0.0);
        let margin = sentences.first().and_then(|(_, first)| {
            let other = sentences.iter().find(|(_, l)| l != first)?;
            Some(top - other.0.score.unwrap_or(top))
        });
        let mut lattice = [0.0f64; 8];
        for (h, l) in &sentences {
            let behind = (h.score.unwrap_or(top) - top).min(0.0);
            let w = (behind / params.temperature).exp();
            lattice[l.index()] = lattice[l.index()].max(w);
        }
        let mut v = Verdict {
            sentence: sentences
                .first()
                .map(|(h, _)| h.text.clone())
                .unwrap_or_default(),
            label: sentences.first().map(|(_, l)| *l),
            ratio,
            margin,
            free: None,
            nbest_support: None,
            decision: None,
            scores: [0.0; 8],
            lattice,
        };
        v.decide(params);
        v
    }

    /// The same verdict with the open vocabulary's 1-best spotted against the templates
    /// (`free`) as second evidence ([`VerifiedAgreement`]). The N-best rule's label and c(l) are
    /// `nbest`.
    pub fn checked(
        mut self,
        free: OneBestEvidence,
        nbest: (Label, &[f64; 8]),
        p: &ConfidenceParams,
    ) -> Self {
        self.free = Some(free);
        self.nbest_support = self.label.map(|l| (nbest.1[l.index()], nbest.0 == l));
        self.decide(p);
        self
    }

    /// The grammar's label with c = σ((ρ − θρ)/S), or 0 when a sentence of another class
    /// has a better lattice score than the decoder's best (negative margin: the search is
    /// not sure of the class); then the agreement of the spotted 1-best and of the N-best
    /// rule ([`VerifiedAgreement`], each only when set). Another class's score is c weighed down
    /// by how far its best sentence's path score s_l is behind (exp((s_l − s_1)/T), as in
    /// the N-best weights).
    fn decide(&mut self, p: &ConfidenceParams) {
        self.decision = self.decision_under(p);
        let c = self.decision.map_or(0.0, |(_, c)| c);
        self.scores = self.lattice.map(|w| c * w);
    }

    /// The class and confidence under other parameters ([`Verdict::decide`]).
    pub fn decision_under(&self, p: &ConfidenceParams) -> Option<(Label, f64)> {
        let agreement = &p.agreement;
        let mut c = match (self.label, self.margin) {
            (None, _) => 0.0,
            (Some(_), Some(m)) if m < 0.0 => 0.0,
            (Some(_), _) => logistic((self.ratio - p.ratio_threshold) / p.ratio_scale),
        };
        let free = self.free.as_ref();
        if let (Some(gate), Some((support, true))) = (agreement.nbest_agree, self.nbest_support) {
            let by_ratio = gate.ratio_below.map_or(1.0, |below| {
                logistic((self.ratio - (p.ratio_threshold - below)) / p.ratio_scale)
            });
            let by_list = logistic((support - gate.min_confidence) / ONE_BEST_SCALES[0]);
            c = c.max(by_ratio.min(by_list));
        }
        if let (Some(gate), Some(f), Some(l)) = (agreement.agree, free, self.label) {
            if f.label == l {
                c = c.max(gate.confidence(self.ratio, f, p));
            }
        }
        self.label.map(|l| (l, c))
    }
}
