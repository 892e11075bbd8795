//! In-domain accuracy against unrelated rejection over the confidence threshold, for the
//! paper's γA and for the N-best confidence (docs/speech.md): the figures and the PNG.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::Serialize;

use super::speech_eval::Report;
use crate::plot::{self, DrawResult};

/// Which confidence a curve thresholds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Which {
    /// λA and γA of the closest pair.
    Paper,
    /// The N-best confidence's label and value (computed for every utterance).
    Nbest,
    /// The channel's label and confidence (the verified rule unless another was chosen).
    Product,
}

impl Which {
    pub fn name(self) -> &'static str {
        match self {
            Which::Paper => "paper γA",
            Which::Nbest => "N-best confidence",
            Which::Product => "product's confidence",
        }
    }
}

/// One threshold θ: the share of in-domain utterances with the right label and a confidence
/// ≥ θ, and the share of unrelated ones below θ.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RocPoint {
    pub threshold: f64,
    pub right: f64,
    pub rejected: f64,
    pub right_count: usize,
    pub rejected_count: usize,
}

/// Thresholds 0, 0.01, …, 1 (and just above 1, where everything is rejected).
pub fn curve(report: &Report, which: Which) -> Vec<RocPoint> {
    let pairs: Vec<(bool, Option<(bool, f64)>)> = report
        .results
        .iter()
        .map(|(_, actual, r)| {
            let got = r.as_ref().map(|r| match which {
                Which::Paper => (Some(r.paper_label) == *actual, r.paper_confidence.value()),
                Which::Nbest => (Some(r.nbest_label) == *actual, r.nbest_confidence.value()),
                Which::Product => (Some(r.label) == *actual, r.confidence.value()),
            });
            (actual.is_some(), got)
        })
        .collect();
    let in_domain = pairs.iter().filter(|p| p.0).count().max(1);
    let ood = pairs.iter().filter(|p| !p.0).count().max(1);
    (0..=101)
        .map(|i| {
            let threshold = i as f64 / 100.0;
            let right_count = pairs
                .iter()
                .filter(|(d, g)| *d && g.is_some_and(|(ok, c)| ok && c >= threshold))
                .count();
            let rejected_count = pairs
                .iter()
                .filter(|(d, g)| !*d && g.is_none_or(|(_, c)| c < threshold))
                .count();
            RocPoint {
                threshold,
                right: right_count as f64 / in_domain as f64,
                rejected: rejected_count as f64 / ood as f64,
                right_count,
                rejected_count,
            }
        })
        .collect()
}

/// The point of a curve at threshold θ (the nearest hundredth).
pub fn at(curve: &[RocPoint], threshold: f64) -> RocPoint {
    let i = ((threshold * 100.0).round().max(0.0) as usize).min(curve.len() - 1);
    curve[i]
}

/// Draws curves (name, points, operating threshold) as a PNG: unrelated accepted on x,
/// in-domain right on y; the operating point of each curve is marked.
pub fn plot(
    path: &Path,
    title: &str,
    curves: &[(String, Vec<RocPoint>, f64)],
) -> Result<(), String> {
    plot::png_file(&Curves { title, curves }, path, (720, 540)).map_err(|e| e.to_string())
}

struct Curves<'a> {
    title: &'a str,
    curves: &'a [(String, Vec<RocPoint>, f64)],
}

impl plot::Figure for Curves<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let mut chart = plot::chart(root, self.title, 20)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0f64..1.0, 0.0f64..1.0)?;
        chart
            .configure_mesh()
            .x_desc("unrelated sentences accepted (1 − rejection)")
            .y_desc("in-domain commands right and accepted")
            .draw()?;
        let colours = [RED, BLUE, GREEN, MAGENTA, CYAN, BLACK];
        for (i, (name, points, operating)) in self.curves.iter().enumerate() {
            let colour = colours[i % colours.len()];
            chart
                .draw_series(LineSeries::new(
                    points.iter().map(|p| (1.0 - p.rejected, p.right)),
                    colour.stroke_width(2),
                ))?
                .label(name.clone())
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            let p = at(points, *operating);
            chart.draw_series([Circle::new((1.0 - p.rejected, p.right), 5, colour.filled())])?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    }
}
