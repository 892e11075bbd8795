//! The evidence of one utterance, computed once, and the rules that judge it: each rule (the
//! paper's γA, the N-best rule, the 1-best rule, the product's verified rule, the
//! heard-word-for-word rule over the product's) is a plain function of that evidence.

use crate::advice::{Confidence, Label};

use super::confidence::{self, ConfidenceParams, ConfidenceRule, OneBestEvidence, Verdict};
use super::docks::{Analysis, Costs, Docks, DocksMatch, HypothesisMatch, Query};
use super::heard::{Heard, HeardSentence};
use super::lexicon::Lexicon;
use super::recognizer::{DomainDecode, Hypothesis};

/// What DOCKS and the domain search make of an utterance's N-best list, from one DOCKS search:
/// the list under the paper's Levenshtein costs and under the N-best rule's, and the first
/// hypothesis under the 1-best rule's costs when a rule needs it.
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
    /// The first of the list's first hypotheses (as many as the heard-word-for-word rule
    /// reads) that is a command sentence word for word, fillers around it aside.
    pub heard: Option<HeardSentence>,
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
        heard: &Heard,
        lexicon: &Lexicon,
        nbest: &[Hypothesis],
        domain: Option<&DomainDecode>,
        one_best: bool,
        params: &ConfidenceParams,
    ) -> Option<Evidence> {
        if nbest.is_empty() {
            return None;
        }
        let texts: Vec<&str> = nbest.iter().map(|h| h.text.as_str()).collect();
        let phones: Vec<_> = texts.iter().map(|t| lexicon.phonemes(t)).collect();
        // One DOCKS search for every list a rule looks at: the paper's (which also gives every
        // hypothesis's own match), the N-best rule's under its costs and the first
        // hypothesis under the 1-best rule's, each only when its costs are not the paper's.
        let query = |costs, n, own_matches| Query {
            costs,
            texts: &texts[..n],
            phones: &phones[..n],
            own_matches,
        };
        let mut queries = vec![query(Costs::LEVENSHTEIN, nbest.len(), true)];
        let spot_nbest = params.nbest_costs != Costs::LEVENSHTEIN;
        if spot_nbest {
            queries.push(query(params.nbest_costs, nbest.len(), false));
        }
        let want_one_best = one_best || domain.is_some();
        let matching = params.one_best.matching;
        let spot_one_best = want_one_best && matching != confidence::Matching::paper();
        if spot_one_best {
            queries.push(query(matching.costs, 1, false));
        }
        // With no command sentences nothing matches (`None`); else every non-empty list does.
        let mut lists = docks.analyse_lists(&queries).into_iter().flatten();
        let Analysis {
            best: paper,
            each,
            matches,
        } = lists.next()?;
        // The N-best rule's γ of every hypothesis under its own costs (the paper's: DOCKS's own).
        let spotted = spot_nbest.then(|| {
            lists
                .next()
                .expect("searched under the N-best rule's costs")
                .each
        });
        let nbest_each = spotted.as_ref().unwrap_or(&each);
        let nbest_scores = confidence::pooled(&confidence::weights(nbest, params), nbest_each);
        // The 1-best rule's evidence under its own matching (the paper's: DOCKS's own).
        let one_best = match (want_one_best, spot_one_best) {
            (false, _) => None,
            (true, false) => Some((
                each[0],
                OneBestEvidence::new(&each[0], paper.label, &nbest[0]),
            )),
            (true, true) => {
                let a = lists
                    .next()
                    .expect("searched under the 1-best rule's costs");
                Some((
                    a.each[0],
                    OneBestEvidence::new(&a.each[0], a.best.label, &nbest[0]),
                ))
            }
        };
        let mut evidence = Evidence {
            paper,
            matches,
            nbest_scores,
            one_best,
            verdict: None,
            heard: params
                .heard_word_for_word
                .and_then(|k| nbest.iter().take(k).find_map(|h| heard.sentence(&h.text))),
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
        accepted: confidence.value() >= params.min_confidence,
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
        accepted: confidence.value() >= params.min_confidence,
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
                accepted: confidence.value() >= params.min_confidence,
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

/// The heard-word-for-word rule over the product's decision `d`: a hypothesis that is a
/// command sentence word for word (fillers around it aside) gives that sentence's label, at
/// the confidence its own words give it (γ = 1: the sentence itself), whatever `d` said;
/// without one, `d`. The other classes keep `d`'s scores.
pub fn heard_rule(e: &Evidence, d: Decision) -> Decision {
    match &e.heard {
        None => d,
        Some(h) => {
            let mut scores = d.scores;
            scores[h.label.index()] = 1.0;
            Decision {
                label: h.label,
                confidence: Confidence::ONE,
                scores,
                accepted: true,
            }
        }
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
