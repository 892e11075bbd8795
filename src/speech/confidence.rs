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

use super::docks::{Costs, Docks};
use super::lexicon::{Lexicon, Phone};
use super::recognizer::{DomainDecode, Hypothesis};
use crate::advice::Label;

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
    /// (avg_logprob, no_speech_prob) must all pass their thresholds ([`OneBestParams`]).
    OneBest,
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
    /// against the templates under the 1-best rule's matching ([`SpottedCheck`]).
    pub check: SpottedCheck,
    /// The N-best rule's edit costs for every hypothesis's γ (the paper's Levenshtein
    /// distance, or spotting costs).
    pub nbest_costs: Costs,
}

/// One use of the free search's spotted 1-best by the verified rule: the 1-best rule with
/// these thresholds must accept it, and ρ must be at most `ratio_below` under θρ
/// (∞: no bound on ρ).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gate {
    pub ratio_below: f64,
    pub min_gamma: f64,
    pub min_margin: f64,
}

impl Gate {
    /// c = min(σ((ρ − (θρ − d))/S), the 1-best rule's confidence of `free` at these
    /// thresholds).
    fn confidence(&self, ratio: f64, free: &OneBestEvidence, params: &NbestParams) -> f64 {
        let p = OneBestParams {
            min_gamma: self.min_gamma,
            min_margin: self.min_margin,
            ..params.one_best
        };
        let floor = params.ratio_threshold - self.ratio_below;
        let by_ratio = if floor.is_finite() {
            logistic((ratio - floor) / params.ratio_scale)
        } else {
            1.0
        };
        by_ratio.min(free.confidence(&p))
    }
}

/// How the verified rule uses the open vocabulary's 1-best (its text spotted against the
/// templates, [`Matching::evidence`]) and N-best list next to the likelihood ratio ρ
/// (docs/speech.md).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpottedCheck {
    /// Agreement: when the free 1-best's class is the grammar's, the 1-best rule accepting
    /// it (with ρ not too low) accepts the grammar's label even when ρ < θρ.
    pub agree: Option<Gate>,
    /// Agreement of the N-best rule: its label the grammar's with c(λ) ≥ the gate's
    /// threshold (and ρ not too low) accepts the grammar's label even when ρ < θρ.
    #[serde(default)]
    pub nbest_agree: Option<NbestGate>,
}

/// The N-best rule's agreement: c(λ) at least `min_confidence`, ρ at least θρ − `ratio_below`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NbestGate {
    pub ratio_below: f64,
    pub min_confidence: f64,
}

impl Default for SpottedCheck {
    fn default() -> Self {
        // Chosen with θρ on the whole tuning set (`speech-eval --manifest
        // recordings/speech/tune-all.tsv --sweep-verified`, docs/speech.md): 205/266 commands
        // right and accepted, 54/60 unrelated rejected (θρ = −0.45 alone: 221 and 48).
        SpottedCheck {
            agree: Some(Gate {
                ratio_below: 4.0,
                min_gamma: 0.5,
                min_margin: 0.1,
            }),
            nbest_agree: Some(NbestGate {
                ratio_below: 2.0,
                min_confidence: 0.4,
            }),
        }
    }
}

impl SpottedCheck {
    /// The check that leaves the likelihood ratio alone.
    pub const OFF: SpottedCheck = SpottedCheck {
        agree: None,
        nbest_agree: None,
    };

    /// How many pieces of evidence it adds to ρ.
    pub fn pieces(&self) -> usize {
        usize::from(self.agree.is_some()) + usize::from(self.nbest_agree.is_some())
    }
}

fn logistic(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

/// The thresholds of the 1-best rule (chosen on the tuning set only, docs/speech.md).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OneBestParams {
    /// γ of the best class at least this…
    pub min_gamma: f64,
    /// …at least this far above the second-best class's γ…
    pub min_margin: f64,
    /// …the recogniser's mean token log-probability at least this (when it gives one)…
    pub min_logprob: f64,
    /// …and its no-speech probability at most this (when it gives one).
    pub max_no_speech: f64,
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
            min_logprob: f64::NEG_INFINITY,
            max_no_speech: 1.0,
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
const ONE_BEST_SCALES: [f64; 4] = [0.05, 0.05, 0.1, 0.05];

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
        if let Some(x) = self.avg_logprob.filter(|_| p.min_logprob.is_finite()) {
            c = c.min(logistic(x, p.min_logprob, sl));
        }
        if let Some(x) = self.no_speech_prob.filter(|_| p.max_no_speech < 1.0) {
            c = c.min(logistic(p.max_no_speech, x, sn));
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

impl Default for NbestParams {
    fn default() -> Self {
        NbestParams {
            temperature: 400.0,
            rank_decay: 0.5,
            accept: 0.5,
            ratio_threshold: 3.0,
            live_ratio_threshold: 5.75,
            ratio_scale: 4.0,
            one_best: OneBestParams::default(),
            check: SpottedCheck::default(),
            nbest_costs: Costs::quarters(3, 3),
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
    pub fn new(domain: &DomainDecode, lexicon: &Lexicon, params: &NbestParams) -> Verdict {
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
    /// (`free`) as second evidence ([`SpottedCheck`]). The N-best rule's label and c(l) are
    /// `nbest`.
    pub fn checked(
        mut self,
        free: OneBestEvidence,
        nbest: (Label, &[f64; 8]),
        p: &NbestParams,
    ) -> Self {
        self.free = Some(free);
        self.nbest_support = self.label.map(|l| (nbest.1[l.index()], nbest.0 == l));
        self.decide(p);
        self
    }

    /// The grammar's label with c = σ((ρ − θρ)/S), or 0 when a sentence of another class
    /// has a better lattice score than the decoder's best (negative margin: the search is
    /// not sure of the class); then the agreement of the spotted 1-best and of the N-best
    /// rule ([`SpottedCheck`], each only when set). Another class's score is c weighed down
    /// by how far its best sentence's path score s_l is behind (exp((s_l − s_1)/T), as in
    /// the N-best weights).
    fn decide(&mut self, p: &NbestParams) {
        self.decision = self.decision_under(p);
        let c = self.decision.map_or(0.0, |(_, c)| c);
        self.scores = self.lattice.map(|w| c * w);
    }

    /// The class and confidence under other parameters ([`Verdict::decide`]).
    pub fn decision_under(&self, p: &NbestParams) -> Option<(Label, f64)> {
        let check = &p.check;
        let mut c = match (self.label, self.margin) {
            (None, _) => 0.0,
            (Some(_), Some(m)) if m < 0.0 => 0.0,
            (Some(_), _) => logistic((self.ratio - p.ratio_threshold) / p.ratio_scale),
        };
        let free = self.free.as_ref();
        if let (Some(gate), Some((support, true))) = (check.nbest_agree, self.nbest_support) {
            let floor = p.ratio_threshold - gate.ratio_below;
            let by_ratio = if floor.is_finite() {
                logistic((self.ratio - floor) / p.ratio_scale)
            } else {
                1.0
            };
            let by_list = logistic((support - gate.min_confidence) / ONE_BEST_SCALES[0]);
            c = c.max(by_ratio.min(by_list));
        }
        if let (Some(gate), Some(f), Some(l)) = (check.agree, free, self.label) {
            if f.label == l {
                c = c.max(gate.confidence(self.ratio, f, p));
            }
        }
        self.label.map(|l| (l, c))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn whispered(lp: Option<f64>, ns: Option<f64>) -> Hypothesis {
        Hypothesis {
            avg_logprob: lp,
            no_speech_prob: ns,
            ..Hypothesis::new("x", None)
        }
    }

    #[test]
    fn the_one_best_rule_accepts_only_when_every_piece_of_evidence_passes() {
        let p = OneBestParams {
            min_gamma: 0.6,
            min_margin: 0.1,
            min_logprob: -1.0,
            max_no_speech: 0.4,
            matching: Matching::paper(),
        };
        let mut g = [0.0; 8];
        g[Label::Get.index()] = 0.8;
        g[Label::Drop.index()] = 0.65;
        let e = OneBestEvidence::new(&g, Label::GoLeft, &whispered(Some(-0.5), Some(0.1)));
        assert_eq!(e.label, Label::Get);
        assert!((e.gamma - 0.8).abs() < 1e-12 && (e.margin - 0.15).abs() < 1e-12);
        let c = e.confidence(&p);
        assert!(c > 0.5, "{c}");
        // The weakest piece decides: the margin, 0.05 above its threshold of 0.1.
        let margin = 1.0 / (1.0 + (-(0.15 - 0.1) / 0.05f64).exp());
        assert!((c - margin).abs() < 1e-9, "{c} {margin}");
        let s = e.scores(&g, &p);
        assert!((s[Label::Get.index()] - c).abs() < 1e-12);
        assert!((s[Label::Drop.index()] - c * 0.65 / 0.8).abs() < 1e-12);
        // Each gate alone rejects: a close second class, an unsure text, likely no speech.
        g[Label::Drop.index()] = 0.75;
        let close = OneBestEvidence::new(&g, Label::GoLeft, &whispered(Some(-0.5), Some(0.1)));
        assert!(close.confidence(&p) < 0.5);
        g[Label::Drop.index()] = 0.0;
        for (lp, ns) in [(-1.2, 0.1), (-0.5, 0.6)] {
            let e = OneBestEvidence::new(&g, Label::GoLeft, &whispered(Some(lp), Some(ns)));
            assert!(e.confidence(&p) < 0.5, "{lp} {ns}");
        }
        // A recogniser without scores: only γ and the margin count.
        let e = OneBestEvidence::new(&g, Label::GoLeft, &whispered(None, None));
        assert!(e.confidence(&p) > 0.5);
        // At exactly a threshold it is ½, accepted; nothing alike at all is 0.
        let at = OneBestParams {
            min_gamma: 0.8,
            ..OneBestParams::default()
        };
        assert_eq!(e.confidence(&at), 0.5);
        let none = OneBestEvidence::new(&[0.0; 8], Label::GoLeft, &whispered(None, None));
        assert_eq!((none.label, none.confidence(&p)), (Label::GoLeft, 0.0));
    }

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

    fn domain(nbest: &[(&str, f64)], acoustic: f64, open: f64) -> DomainDecode {
        DomainDecode {
            nbest: nbest
                .iter()
                .map(|(t, s)| Hypothesis::new(*t, Some(*s)))
                .collect(),
            acoustic,
            frames: 100,
            open_acoustic: open,
            open_frames: 100,
        }
    }

    #[test]
    fn the_verdict_takes_the_grammar_label_and_the_likelihood_ratio() {
        let lex = Lexicon::bundled();
        let p = NbestParams::default();
        // The grammar's path fits 5 units a frame better than the free one: ρ = 5 > θρ.
        let v = Verdict::new(
            &domain(
                &[("go left", -4000.0), ("go right", -4400.0)],
                -2500.0,
                -3000.0,
            ),
            lex,
            &p,
        );
        assert_eq!(v.label, Some(Label::GoLeft));
        assert_eq!(
            (v.sentence.as_str(), v.ratio, v.margin),
            ("go left", 5.0, Some(400.0))
        );
        let c = 1.0 / (1.0 + ((p.ratio_threshold - 5.0) / p.ratio_scale).exp());
        assert!(c > 0.5);
        assert!((v.scores[Label::GoLeft.index()] - c).abs() < 1e-12);
        // The other class, 400 score units behind: e⁻¹ times less.
        let other = v.scores[Label::GoRight.index()];
        assert!((other - c * (-1.0f64).exp()).abs() < 1e-12, "{other}");
        // Unrelated speech: the command path is 8 units a frame worse than the free one.
        let v = Verdict::new(&domain(&[("go left", -4000.0)], -3800.0, -3000.0), lex, &p);
        assert_eq!(v.ratio, -8.0);
        let c = 1.0 / (1.0 + ((-8.0 - p.ratio_threshold) / -p.ratio_scale).exp());
        assert!(c < 0.5 && (v.scores[Label::GoLeft.index()] - c).abs() < 1e-12);
        // θρ itself is the point of ½ (100 frames each).
        let at = -3000.0 + 100.0 * p.ratio_threshold;
        let v = Verdict::new(&domain(&[("stop", -4000.0)], at, -3000.0), lex, &p);
        assert!((v.scores[Label::Abort.index()] - 0.5).abs() < 1e-12);
    }

    #[test]
    fn the_free_searchs_agreement_accepts_a_grammar_label_the_ratio_alone_rejects() {
        let lex = Lexicon::bundled();
        let p = NbestParams::default();
        let (agree, list) = (p.check.agree.unwrap(), p.check.nbest_agree.unwrap());
        // ρ one unit a frame under θρ: rejected on the ratio alone.
        let ratio = p.ratio_threshold - 1.0;
        let d = domain(&[("go left", -4000.0)], -3000.0 + 100.0 * ratio, -3000.0);
        let off = NbestParams {
            check: SpottedCheck::OFF,
            ..p
        };
        let plain = Verdict::new(&d, lex, &off);
        assert!(plain.decision.unwrap().1 < 0.5);
        let mut gammas = [0.0; 8];
        gammas[Label::GoLeft.index()] = 0.9;
        let free = OneBestEvidence::new(&gammas, Label::GoLeft, &whispered(None, None));
        let mut c = [0.0; 8];
        c[Label::GoLeft.index()] = list.min_confidence + 0.2;
        // The N-best rule agrees (its label, c above its gate): accepted.
        let v = Verdict::new(&d, lex, &p).checked(free, (Label::GoLeft, &c), &p);
        let (label, conf) = v.decision.unwrap();
        assert!(label == Label::GoLeft && conf > 0.5, "{v:?}");
        assert_eq!(v.nbest_support, Some((c[Label::GoLeft.index()], true)));
        // The same with the check off: the ratio decides alone.
        let v = Verdict::new(&d, lex, &off).checked(free, (Label::GoLeft, &c), &off);
        assert!(v.decision.unwrap().1 < 0.5);
        // Neither list agrees (the free 1-best and the N-best hear another class): rejected.
        let mut other = [0.0; 8];
        other[Label::Get.index()] = 0.9;
        let heard = OneBestEvidence::new(&other, Label::Get, &whispered(None, None));
        let v = Verdict::new(&d, lex, &p).checked(heard, (Label::Get, &other), &p);
        assert!(v.decision.unwrap().1 < 0.5 && v.decision.unwrap().0 == Label::GoLeft);
        // ρ far below θρ: neither gate's bound on ρ lets it through.
        let far = p.ratio_threshold - agree.ratio_below.max(list.ratio_below) - 8.0;
        let d = domain(&[("go left", -4000.0)], -3000.0 + 100.0 * far, -3000.0);
        let v = Verdict::new(&d, lex, &p).checked(free, (Label::GoLeft, &c), &p);
        assert!(v.decision.unwrap().1 < 0.5, "{v:?}");
    }

    #[test]
    fn no_whole_sentence_or_a_better_other_class_gives_no_confidence() {
        let lex = Lexicon::bundled();
        let p = NbestParams::default();
        // The best path stopped inside a sentence: no label at all.
        let v = Verdict::new(
            &domain(
                &[("go to the", -4000.0), ("go left", -4100.0)],
                -3000.0,
                -3000.0,
            ),
            lex,
            &p,
        );
        assert_eq!((v.label, v.scores), (None, [0.0; 8]));
        // The decoder's best is "go left", but the lattice scores "go right" higher.
        let v = Verdict::new(
            &domain(
                &[("go left", -4100.0), ("go right", -4000.0)],
                -3000.0,
                -3000.0,
            ),
            lex,
            &p,
        );
        assert_eq!(v.label, Some(Label::GoLeft));
        assert_eq!(v.margin, Some(-100.0));
        assert_eq!(v.scores[Label::GoLeft.index()], 0.0);
    }
}
