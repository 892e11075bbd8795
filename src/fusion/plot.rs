//! Heat maps of the integrated confidence over (γA, γV), like the paper's Fig. 6: the model and
//! the neuron for both cases of eq. 4, and the neuron's absolute error.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;

use super::model::{model_confidence, Case};
use super::neuron::FusionNeuron;
pub use crate::plot::PlotError;
use crate::plot::{self, DrawResult, Figure};

/// Cells per side of each heat map (the errors themselves are measured on the 100×100 grid).
pub const CELLS: usize = 50;

/// Largest error shown on the error row's colour scale (larger errors saturate).
const ERROR_SCALE: f64 = 0.04;

/// Writes `STEM.svg` and `STEM.png` (e.g. `out/fusion/fig6`); returns both paths.
pub fn heat_maps(neuron: &FusionNeuron, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    plot::svg_and_png(&HeatMaps(neuron), stem, (1100, 1400))
}

struct HeatMaps<'a>(&'a FusionNeuron);

impl Figure for HeatMaps<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        draw(root, self.0)
    }
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, neuron: &FusionNeuron) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let training = *neuron.training();
    let title = format!(
        "Integrated confidence γI (paper Fig. 6): model and quadratic neuron (K = {}, δ = {})",
        training.encoding.harmonics, training.delta
    );
    let root = root.titled(&title, ("sans-serif", 22))?;
    let rows = root.split_evenly((3, 1));
    let case_name = |case: Case| match case {
        Case::Agree => "same labels",
        Case::Differ => "different labels",
    };
    for (r, row) in rows.iter().enumerate() {
        let (panels, bar) = row.split_horizontally(row.dim_in_pixel().0 - 110);
        let halves = panels.split_evenly((1, 2));
        let (max, what) = if r == 2 {
            (ERROR_SCALE, "|neuron − model|")
        } else {
            (1.0, if r == 0 { "model" } else { "neuron" })
        };
        for (half, case) in halves.iter().zip(Case::ALL) {
            let value = |a: f64, v: f64| match r {
                0 => model_confidence(case, a, v),
                1 => neuron.confidence(case, a, v),
                _ => (neuron.confidence(case, a, v) - model_confidence(case, a, v)).abs(),
            };
            let caption = if r == 2 {
                let e = neuron.errors(case, 100);
                format!(
                    "{what}, {}: mean {:.4}, max {:.4}",
                    case_name(case),
                    e.mean,
                    e.max
                )
            } else {
                format!("{what}, {}", case_name(case))
            };
            panel(half, &caption, max, value)?;
        }
        colour_bar(&bar, max)?;
    }
    Ok(())
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    caption: &str,
    max: f64,
    value: impl Fn(f64, f64) -> f64,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(44)
        .build_cartesian_2d(0.0..1.0f64, 0.0..1.0f64)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("γA (speech)")
        .y_desc("γV (gesture)")
        .x_labels(6)
        .y_labels(6)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .draw()?;
    let step = 1.0 / CELLS as f64;
    chart.draw_series((0..CELLS).flat_map(|i| {
        let value = &value;
        (0..CELLS).map(move |j| {
            let (a, v) = ((i as f64 + 0.5) * step, (j as f64 + 0.5) * step);
            let colour = ViridisRGB::get_color_normalized(value(a, v).min(max), 0.0, max);
            Rectangle::new(
                [
                    (i as f64 * step, j as f64 * step),
                    ((i + 1) as f64 * step, (j + 1) as f64 * step),
                ],
                colour.filled(),
            )
        })
    }))?;
    Ok(())
}

fn colour_bar<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, max: f64) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .margin_top(40)
        .margin_bottom(44)
        .margin_right(10)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..1.0f64, 0.0..max)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(6)
        .label_style(("sans-serif", 14))
        .draw()?;
    let steps = 100;
    chart.draw_series((0..steps).map(|i| {
        let lo = max * i as f64 / steps as f64;
        let hi = max * (i + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, lo), (1.0, hi)],
            ViridisRGB::get_color_normalized(lo, 0.0, max).filled(),
        )
    }))?;
    Ok(())
}
