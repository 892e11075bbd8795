//! Two recognisers over labelled recordings: each alone, the pair, the oracle bound (a
//! command right when either recogniser has it right and accepted; an unrelated sentence
//! rejected when either rejects it), and the sweep that chose the pair's thresholds
//! ([`crate::speech::pair`]), each re-deciding a report's stored results.

use std::fmt;

use serde::Serialize;

use super::speech_eval::{criterion, share, Report};
use crate::advice::Label;
use crate::speech::pair::{self, Own, PairEvidence, PairParams};

/// Commands right and accepted and unrelated sentences rejected, of each.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Tally {
    pub right: usize,
    pub total: usize,
    pub rejected: usize,
    pub ood_total: usize,
}

impl Tally {
    /// The criterion every speech sweep was chosen by.
    pub fn criterion(&self) -> f64 {
        criterion(self.right, self.total, self.rejected, self.ood_total)
    }

    fn add(&mut self, actual: Option<Label>, taken: Option<Label>) {
        match actual {
            Some(a) => {
                self.total += 1;
                self.right += usize::from(taken == Some(a));
            }
            None => {
                self.ood_total += 1;
                self.rejected += usize::from(taken.is_none());
            }
        }
    }
}

impl fmt::Display for Tally {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "right and accepted {}; unrelated rejected {}",
            share(self.right, self.total),
            share(self.rejected, self.ood_total)
        )
    }
}

/// The label an own decision gives as advice (`None`: rejected).
fn taken(o: &Own) -> Option<Label> {
    o.accepted.then_some(o.label)
}

/// Each recording's label and pair evidence (`None` where the first recogniser failed).
fn evidence(report: &Report) -> impl Iterator<Item = (Option<Label>, Option<&PairEvidence>)> {
    report
        .results
        .iter()
        .map(|(_, l, r)| (*l, r.as_ref().and_then(|r| r.pair.as_deref())))
}

/// The first alone, the second alone, the pair under `params`, the oracle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct PairSummary {
    pub first: Tally,
    pub second: Tally,
    pub pair: Tally,
    pub oracle: Tally,
    /// Recordings the second recogniser failed on (the first decided alone).
    pub second_failed: usize,
}

/// The summary of a report made with two recognisers (`None` without pair evidence).
pub fn summary(report: &Report, params: &PairParams) -> Option<PairSummary> {
    let mut s = PairSummary {
        first: Tally::default(),
        second: Tally::default(),
        pair: Tally::default(),
        oracle: Tally::default(),
        second_failed: 0,
    };
    let mut any = false;
    for (actual, e) in evidence(report) {
        let Some(e) = e else {
            for t in [&mut s.first, &mut s.second, &mut s.pair, &mut s.oracle] {
                t.add(actual, None);
            }
            continue;
        };
        any = true;
        s.second_failed += usize::from(e.second_error.is_some());
        let first = taken(&e.first);
        let second = e.second.as_ref().and_then(taken);
        s.first.add(actual, first);
        s.second.add(actual, second);
        s.pair.add(actual, decided(e, params));
        let oracle = match actual {
            Some(a) if first == Some(a) || second == Some(a) => Some(a),
            Some(_) => first.or(second),
            None => first.and(second),
        };
        s.oracle.add(actual, oracle);
    }
    any.then_some(s)
}

/// The pair's advice for one recording under `params`.
fn decided(e: &PairEvidence, params: &PairParams) -> Option<Label> {
    if e.second_error.is_some() {
        return taken(&e.first);
    }
    let o = pair::decide(&e.first, e.second.as_ref(), params);
    o.accepted.then_some(o.label)
}

/// The thresholds swept: each step from off to loose; strict settings first.
pub fn grid() -> Vec<PairParams> {
    let steps = |from: u32| -> Vec<Option<f64>> {
        std::iter::once(None)
            .chain((from..=10).rev().map(|n| Some(f64::from(n) / 10.0)))
            .collect()
    };
    let mut out = Vec::new();
    for &first_alone in &steps(5) {
        for &second_alone in &steps(5) {
            for &conflict in &steps(5) {
                for &agree_floor in &steps(3) {
                    out.push(PairParams {
                        first_alone,
                        second_alone,
                        conflict,
                        agree_floor,
                    });
                }
            }
        }
    }
    out
}

/// Every setting of [`grid`] with its tally over `report`, best first by the criterion
/// (ties keep the grid's order: stricter first).
pub fn sweep(report: &Report) -> Vec<(PairParams, Tally)> {
    let mut points: Vec<(PairParams, Tally)> = grid()
        .into_iter()
        .map(|p| {
            let mut t = Tally::default();
            for (actual, e) in evidence(report) {
                t.add(actual, e.and_then(|e| decided(e, &p)));
            }
            (p, t)
        })
        .collect();
    points.sort_by(|a, b| b.1.criterion().total_cmp(&a.1.criterion()));
    points
}

/// `0.9`, or `off`.
pub fn threshold_text(t: Option<f64>) -> String {
    t.map_or_else(|| "off".to_string(), |t| format!("{t}"))
}

/// `first_alone:second_alone:conflict:agree_floor`, each a number or `off`.
pub fn params_text(p: &PairParams) -> String {
    [p.first_alone, p.second_alone, p.conflict, p.agree_floor]
        .map(threshold_text)
        .join(":")
}

/// The inverse of [`params_text`].
pub fn parse_params(text: &str) -> Result<PairParams, String> {
    let parts: Vec<&str> = text.split(':').collect();
    let [a, b, c, d] = parts[..] else {
        return Err(format!(
            "`{text}`: four thresholds FIRST_ALONE:SECOND_ALONE:CONFLICT:AGREE_FLOOR, \
             each a number in [0, 1] or `off`"
        ));
    };
    let one = |s: &str| -> Result<Option<f64>, String> {
        if s == "off" {
            return Ok(None);
        }
        match s.parse::<f64>() {
            Ok(v) if (0.0..=1.0).contains(&v) => Ok(Some(v)),
            _ => Err(format!("`{s}` is not a number in [0, 1] or `off`")),
        }
    };
    Ok(PairParams {
        first_alone: one(a)?,
        second_alone: one(b)?,
        conflict: one(c)?,
        agree_floor: one(d)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thresholds_are_written_and_read_back_and_bad_ones_named() {
        let p = PairParams {
            first_alone: Some(0.9),
            second_alone: None,
            conflict: Some(0.5),
            agree_floor: Some(0.3),
        };
        assert_eq!(params_text(&p), "0.9:off:0.5:0.3");
        assert_eq!(parse_params("0.9:off:0.5:0.3"), Ok(p));
        assert_eq!(
            parse_params(&params_text(&PairParams::default())),
            Ok(PairParams::default())
        );
        assert!(parse_params("0.9:off")
            .unwrap_err()
            .contains("four thresholds"));
        assert!(parse_params("0.9:off:2:0.3").unwrap_err().contains("`2`"));
        assert!(parse_params("0.9:x:0.5:0.3").unwrap_err().contains("`x`"));
    }

    #[test]
    fn the_grid_runs_from_off_to_loose_on_every_step() {
        let g = grid();
        assert_eq!(g.len(), 7 * 7 * 7 * 9);
        assert_eq!(g[0].first_alone, None);
        assert!(g.contains(&PairParams::default()));
    }
}
