//! The sweeps that chose the speech channel's parameters on the tuning recordings: the 1-best
//! rule's thresholds and matching, the verified rule's θρ and spotted check, the N-best rule's
//! costs (docs/speech.md). Each re-decides a report's stored results under other parameters.

use serde::Serialize;

use super::speech_eval::{criterion, evaluate, Report};
use crate::advice::Label;
use crate::speech::manifest::Item;
use crate::speech::{
    ConfidenceParams, Costs, Matching, NbestAgreement, OneBestAgreement, OneBestParams,
    SpeechChannel, SpeechResult, VerifiedAgreement,
};

/// One setting of the 1-best rule and what it gives over a report's results.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct OneBestPoint {
    pub params: OneBestParams,
    /// Commands right and accepted, of `total`.
    pub right: usize,
    pub total: usize,
    /// Unrelated sentences rejected, of `ood_total`.
    pub rejected: usize,
    pub ood_total: usize,
}

impl OneBestPoint {
    /// The criterion the 1-best rule was chosen by ([`criterion`]).
    pub fn criterion(&self) -> f64 {
        criterion(self.right, self.total, self.rejected, self.ood_total)
    }
}

/// The thresholds the 1-best rule is chosen from: γ, margin, avg_logprob, no_speech_prob,
/// each from "off" (no gate) to strict; looser settings first.
pub fn one_best_grid() -> Vec<OneBestParams> {
    // Hundredths, each the same f64 as its decimal literal (γ = 0.6 is often exact).
    let step = |n: i32| f64::from(n) / 100.0;
    let gammas = (45..=95).step_by(5).map(step);
    let margins: Vec<f64> = (0..=40).step_by(5).map(step).collect();
    let logprobs: Vec<Option<f64>> = std::iter::once(None)
        .chain((-150..=-30).step_by(10).map(step).map(Some))
        .collect();
    let no_speech: Vec<Option<f64>> = std::iter::once(None)
        .chain((10..=90).rev().step_by(10).map(step).map(Some))
        .collect();
    let mut grid = Vec::new();
    for g in gammas {
        for &m in &margins {
            for &l in &logprobs {
                for &n in &no_speech {
                    grid.push(OneBestParams {
                        min_gamma: g,
                        min_margin: m,
                        min_logprob: l,
                        max_no_speech: n,
                        matching: Matching::paper(),
                    });
                }
            }
        }
    }
    grid
}

/// What one setting of the 1-best rule gives over a report's 1-best evidence. A recording
/// the recogniser failed on is a command missed or an unrelated sentence rejected, whatever
/// the setting.
fn one_best_point(report: &Report, params: OneBestParams, accept: f64) -> OneBestPoint {
    let mut p = OneBestPoint {
        params,
        right: 0,
        total: 0,
        rejected: 0,
        ood_total: 0,
    };
    (p.right, p.total, p.rejected, p.ood_total) = count(report, |r| {
        r.one_best
            .as_deref()
            .map(|e| (e.label, e.confidence(&params) >= accept))
    });
    p
}

/// Commands right and accepted, commands, unrelated sentences rejected, unrelated sentences
/// over a report's results, by what `decide` makes of each (its label and whether it is
/// accepted; none: no advice). A recording the recogniser failed on is a command missed or
/// an unrelated sentence rejected.
fn count(
    report: &Report,
    decide: impl Fn(&SpeechResult) -> Option<(Label, bool)>,
) -> (usize, usize, usize, usize) {
    let (mut right, mut total, mut rejected, mut ood) = (0, 0, 0, 0);
    for (_, actual, r) in &report.results {
        let got = r.as_ref().and_then(&decide);
        match actual {
            Some(a) => {
                total += 1;
                right += usize::from(got == Some((*a, true)));
            }
            None => {
                ood += 1;
                rejected += usize::from(got.is_none_or(|(_, accepted)| !accepted));
            }
        }
    }
    (right, total, rejected, ood)
}

/// Best first by [`OneBestPoint::criterion`]; ties go to more unrelated sentences rejected,
/// then (a stable sort) to the grid's order.
fn rank(points: &mut [OneBestPoint]) {
    points.sort_by(|a, b| {
        b.criterion()
            .total_cmp(&a.criterion())
            .then(b.rejected.cmp(&a.rejected))
    });
}

/// Every setting of [`one_best_grid`] over the 1-best evidence of a report's results (its
/// matching as the report was made), ranked by [`rank`].
pub fn sweep_one_best(report: &Report, accept: f64) -> Vec<OneBestPoint> {
    let mut points: Vec<OneBestPoint> = one_best_grid()
        .into_iter()
        .map(|params| one_best_point(report, params, accept))
        .collect();
    rank(&mut points);
    points
}

/// The matchings the product's 1-best matching was chosen from, nearest the paper's first:
/// the insertion cost from 4 (a substitution's) down to 1 quarter, and the outside cost from
/// the insertion cost down to 0. The first is the paper's matching.
pub fn matching_grid() -> Vec<Matching> {
    let mut grid = Vec::new();
    for insertion in (1..=4u8).rev() {
        for outside in (0..=insertion).rev() {
            grid.push(Matching::new(insertion, outside));
        }
    }
    grid
}

/// Every matching of [`matching_grid`] with every γ threshold 0.45…0.95 and margin threshold
/// 0…0.60 (steps of 0.05, looser first; Whisper's own scores as `params` has them), over the
/// channel's results on `items`, ranked by [`rank`]: how the product's 1-best matching was
/// chosen, on the tuning set. The channel keeps the parameters it had.
pub fn sweep_matching(
    channel: &mut SpeechChannel,
    items: &[Item],
    params: &ConfidenceParams,
) -> Vec<OneBestPoint> {
    let step = |n: i32| f64::from(n) / 100.0;
    let mut points = Vec::new();
    for matching in matching_grid() {
        let one_best = OneBestParams {
            matching,
            ..params.one_best
        };
        channel.set_params(ConfidenceParams {
            one_best,
            ..*params
        });
        let report = evaluate(channel, items);
        for g in (45..=95).step_by(5).map(step) {
            for m in (0..=60).step_by(5).map(step) {
                let p = OneBestParams {
                    min_gamma: g,
                    min_margin: m,
                    ..one_best
                };
                points.push(one_best_point(&report, p, params.min_confidence));
            }
        }
    }
    channel.set_params(*params);
    rank(&mut points);
    points
}

/// One setting of the verified rule (θρ and the spotted check) and what it gives.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct VerifiedPoint {
    pub ratio_threshold: f64,
    pub agreement: VerifiedAgreement,
    /// Commands right and accepted, of `total`.
    pub right: usize,
    pub total: usize,
    /// Unrelated sentences rejected, of `ood_total`.
    pub rejected: usize,
    pub ood_total: usize,
}

impl VerifiedPoint {
    /// The criterion the verified rule was chosen by ([`criterion`]).
    pub fn criterion(&self) -> f64 {
        criterion(self.right, self.total, self.rejected, self.ood_total)
    }
}

/// The verified rule's settings the product's was chosen from: θρ × the free 1-best's
/// agreement gate × the N-best rule's agreement gate ([`VerifiedAgreement`]), each from off; θρ's
/// alone first.
pub fn verified_grid() -> Vec<(f64, VerifiedAgreement)> {
    let thetas = [
        -0.45, -2.0, -1.5, -1.0, -0.75, -0.25, 0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0,
    ];
    let gates = |below: &[f64], gammas: &[f64], margins: &[f64]| {
        let mut g = vec![None];
        for &ratio_below in below {
            let ratio_below = Some(ratio_below).filter(|d: &f64| d.is_finite());
            for &min_gamma in gammas {
                for &min_margin in margins {
                    g.push(Some(OneBestAgreement {
                        ratio_below,
                        min_gamma,
                        min_margin,
                    }));
                }
            }
        }
        g
    };
    let agrees = gates(
        &[f64::INFINITY, 16.0, 8.0, 4.0, 2.0],
        &[0.5, 0.6, 0.65, 0.7, 0.8, 0.9],
        &[0.0, 0.1, 0.2],
    );
    let mut nbest_agrees = vec![None];
    for ratio_below in [
        None,
        Some(16.0),
        Some(8.0),
        Some(4.0),
        Some(3.0),
        Some(2.0),
        Some(1.0),
        Some(0.0),
    ] {
        for min_confidence in [0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8] {
            nbest_agrees.push(Some(NbestAgreement {
                ratio_below,
                min_confidence,
            }));
        }
    }
    let mut grid = Vec::new();
    for &agree in &agrees {
        for &nbest_agree in &nbest_agrees {
            for &theta in &thetas {
                grid.push((theta, VerifiedAgreement { agree, nbest_agree }));
            }
        }
    }
    grid.sort_by_key(|(_, c)| c.pieces());
    grid
}

/// What one setting of the verified rule gives over a report's verdicts (each with the free
/// 1-best's evidence). A recording without a verdict is a command missed or an unrelated
/// sentence rejected, whatever the setting.
pub fn verified_point(
    report: &Report,
    params: &ConfidenceParams,
    theta: f64,
    agreement: VerifiedAgreement,
) -> VerifiedPoint {
    let p = ConfidenceParams {
        ratio_threshold: theta,
        agreement,
        ..*params
    };
    let mut point = VerifiedPoint {
        ratio_threshold: theta,
        agreement,
        right: 0,
        total: 0,
        rejected: 0,
        ood_total: 0,
    };
    (point.right, point.total, point.rejected, point.ood_total) = count(report, |r| {
        r.verdict
            .as_deref()
            .and_then(|v| v.decision_under(&p))
            .map(|(l, c)| (l, c >= p.min_confidence))
    });
    point
}

/// Every setting of [`verified_grid`] over a report's verdicts, best first by the criterion;
/// ties go to more rejected, then to fewer pieces of evidence, then to θρ nearest the
/// default's, then to the grid's order.
pub fn sweep_verified(report: &Report, params: &ConfidenceParams) -> Vec<VerifiedPoint> {
    let mut points: Vec<VerifiedPoint> = verified_grid()
        .into_iter()
        .map(|(theta, check)| verified_point(report, params, theta, check))
        .collect();
    let base = ConfidenceParams::default().ratio_threshold;
    points.sort_by(|a, b| {
        b.criterion()
            .total_cmp(&a.criterion())
            .then(b.rejected.cmp(&a.rejected))
            .then(a.agreement.pieces().cmp(&b.agreement.pieces()))
            .then(
                (a.ratio_threshold - base)
                    .abs()
                    .total_cmp(&(b.ratio_threshold - base).abs()),
            )
    });
    points
}

/// The N-best rule under every spotting cost of [`matching_grid`] (the Levenshtein distance
/// first) at the acceptance threshold: (costs, right and accepted,
/// commands, rejected, unrelated), best first by the same criterion, ties to more rejected,
/// then nearer Levenshtein. The channel keeps the parameters it had.
pub fn sweep_nbest_costs(
    channel: &mut SpeechChannel,
    items: &[Item],
    params: &ConfidenceParams,
) -> Vec<(Costs, usize, usize, usize, usize)> {
    let mut rows = Vec::new();
    for m in matching_grid() {
        channel.set_params(ConfidenceParams {
            nbest_costs: m.costs,
            ..*params
        });
        let report = evaluate(channel, items);
        let (right, total, rejected, ood) = count(&report, |r| {
            Some((
                r.nbest_label,
                r.nbest_confidence.value() >= params.min_confidence,
            ))
        });
        rows.push((m.costs, right, total, rejected, ood));
    }
    channel.set_params(*params);
    let score = |r: &(Costs, usize, usize, usize, usize)| criterion(r.1, r.2, r.3, r.4);
    rows.sort_by(|a, b| score(b).total_cmp(&score(a)).then(b.3.cmp(&a.3)));
    rows
}
