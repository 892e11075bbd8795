//! The evidence of one utterance, computed once, and the rules that judge it: each rule (the
//! paper's γA, the N-best rule, the 1-best rule, the product's verified rule) is a plain
//! function of that evidence.

use crate::advice::{Confidence, Label};

use super::confidence::{self, ConfidenceParams, ConfidenceRule, OneBestEvidence, Verdict};
use super::docks::{Costs, Docks, DocksMatch, HypothesisMatch};
use super::lexicon::Lexicon;
use super::recognizer::{DomainDecode, Hypothesis};

/// What DOCKS and the domain search make of an utterance's N-best list: at most two DOCKS
/// searches over the list with the paper's Levenshtein costs and the N-best rule's, and one
/// over the first hypothesis with the 1-best rule's costs when a rule needs it.
#[derive(Clone, Debug)]
pub struct Evidence {
    /// The paper's closest (hypothesis, sentence) pair, λA and γA.
    pub paper: DocksMatch,
    /// Every hypothesis with its own closest sentence (the screen's panel shows them).
    pub matches: Vec<HypothesisMatch>,
    /// The N-best rule's c(l) of every class (indexed by `Label::index`).
    pub nbest_scores: [f64; 8],
    /// The first hypothesis's γ of every class under the 1-best rule's matching, and its
    /// 1-best evidence; only when a rule looks at it.
    pub one_best: Option<([f64; 8], OneBestEvidence)>,
    /// The domain search's verdict, checked against the open vocabulary's evidence.
    pub verdict: Option<Verdict>,
}

/// What a rule decides of an utterance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision {
    pub label: Label,
    pub confidence: Confidence,
    /// The rule's score of every class (indexed by `Label::index`).
    pub scores: [f64; 8],
    /// False when the utterance gives no advice.
    pub accepted: bool,
}

impl Evidence {
    /// The evidence of a deduplicated, non-empty N-best list (`None` for an empty one).
    /// `one_best` says whether a rule will look at the 1-best evidence (always when there is
    /// a domain search to check).
    pub fn gather(
        docks: &Docks,
        lexicon: &Lexicon,
        nbest: &[Hypothesis],
        domain: Option<&DomainDecode>,
        one_best: bool,
        params: &ConfidenceParams,
    ) -> Option<Evidence> {
        let texts: Vec<&str> = nbest.iter().map(|h| h.text.as_str()).collect();
        let phones: Vec<_> = texts.iter().map(|t| lexicon.phonemes(t)).collect();
        let (paper, each, matches) = docks
            .analyse_each(&texts, &phones)
            .filter(|_| !nbest.is_empty())?;
        // The N-best rule's γ of every hypothesis under its own costs (the paper's: DOCKS's own).
        let spotted_each;
        let nbest_each = if params.nbest_costs == Costs::LEVENSHTEIN {
            &each
        } else {
            spotted_each = docks
                .analyse_with(&params.nbest_costs, &texts, &phones)
                .expect("a non-empty list has a match")
                .1;
            &spotted_each
        };
        let nbest_scores = confidence::pooled(&confidence::weights(nbest, params), nbest_each);
        // The 1-best rule's evidence under its own matching (the paper's: DOCKS's own).
        let one_best = (one_best || domain.is_some()).then(|| {
            if params.one_best.matching == confidence::Matching::paper() {
                (
                    each[0],
                    OneBestEvidence::new(&each[0], paper.label, &nbest[0]),
                )
            } else {
                params
                    .one_best
                    .matching
                    .evidence(docks, &nbest[0], &phones[0])
                    .expect("a non-empty list has a match")
            }
        });
        let mut evidence = Evidence {
            paper,
            matches,
            nbest_scores,
            one_best,
            verdict: None,
        };
        evidence.verdict = domain.map(|d| {
            let free = evidence.one_best.expect("gathered with a domain search").1;
            let nbest = nbest_rule(&evidence, params);
            Verdict::new(d, lexicon, params).checked(free, (nbest.label, &nbest.scores), params)
        });
        Some(evidence)
    }
}

/// The paper's rule: λA and γA of the closest pair; never rejects.
pub fn paper_rule(e: &Evidence) -> Decision {
    Decision {
        label: e.paper.label,
        confidence: e.paper.confidence,
        scores: e.paper.scores,
        accepted: true,
    }
}

/// The N-best rule: argmax c(l) (ties to the paper's label, then to the first class), c(λ),
/// rejected below the acceptance threshold.
pub fn nbest_rule(e: &Evidence, params: &ConfidenceParams) -> Decision {
    let c = e.nbest_scores;
    let label = Label::ADVICE.into_iter().fold(e.paper.label, |best, l| {
        if c[l.index()] > c[best.index()] {
            l
        } else {
            best
        }
    });
    let confidence = Confidence::clamped(c[label.index()]);
    Decision {
        label,
        confidence,
        scores: c,
        accepted: confidence.value() >= params.accept,
    }
}

/// The 1-best rule over the first hypothesis's evidence (gathered for it).
pub fn one_best_rule(e: &Evidence, params: &ConfidenceParams) -> Decision {
    let (gammas, one_best) = e.one_best.expect("gathered for the 1-best rule");
    let p = &params.one_best;
    let confidence = Confidence::clamped(one_best.confidence(p));
    Decision {
        label: one_best.label,
        confidence,
        scores: one_best.scores(&gammas, p),
        accepted: confidence.value() >= params.accept,
    }
}

/// The product's verified rule over the domain search's verdict: without a whole command
/// sentence, nothing to verify and no advice.
pub fn verified_rule(e: &Evidence, verdict: &Verdict, params: &ConfidenceParams) -> Decision {
    match verdict.decision {
        Some((label, c)) => {
            let confidence = Confidence::clamped(c);
            Decision {
                label,
                confidence,
                scores: verdict.scores,
                accepted: confidence.value() >= params.accept,
            }
        }
        None => Decision {
            label: e.paper.label,
            confidence: Confidence::ZERO,
            scores: [0.0; 8],
            accepted: false,
        },
    }
}

/// The rule that decides: the verified rule falls back to the 1-best rule for a single
/// hypothesis and to the N-best rule for a list when there is no domain search.
pub fn effective_rule(rule: ConfidenceRule, e: &Evidence, hypotheses: usize) -> ConfidenceRule {
    match (rule, &e.verdict) {
        (ConfidenceRule::Verified, None) if hypotheses == 1 => ConfidenceRule::OneBest,
        (ConfidenceRule::Verified, None) => ConfidenceRule::Nbest,
        (rule, _) => rule,
    }
}

/// The decision of `rule` (as [`effective_rule`] gives it).
pub fn decide(rule: ConfidenceRule, e: &Evidence, params: &ConfidenceParams) -> Decision {
    match (rule, &e.verdict) {
        (ConfidenceRule::Paper, _) => paper_rule(e),
        (ConfidenceRule::OneBest, _) => one_best_rule(e, params),
        (ConfidenceRule::Verified, Some(v)) => verified_rule(e, v, params),
        _ => nbest_rule(e, params),
    }
}
