//! What every figure of the program shares: a white canvas drawn once per backend, written as
//! SVG and PNG (or PNG alone) atomically, so an interrupted run never leaves half a picture, and
//! a chart with the house caption and margins.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

/// Drawing a figure or writing its file failed.
#[derive(Debug, thiserror::Error)]
#[error("cannot draw {path}: {message}")]
pub struct PlotError {
    pub path: PathBuf,
    pub message: String,
}

/// What a drawing function returns: plotters' errors differ by backend, so they travel boxed.
pub type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// A figure that can be drawn on any plotters backend (SVG and bitmap alike).
pub trait Figure {
    /// Draws the figure on a white canvas of the figure's size.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static;
}

/// Writes `STEM.svg` and `STEM.png` of `figure` at `size` pixels; returns both paths.
pub fn svg_and_png(
    figure: &impl Figure,
    stem: &Path,
    size: (u32, u32),
) -> Result<Vec<PathBuf>, PlotError> {
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    if let Some(dir) = stem.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| fail(dir, e))?;
    }
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        canvas(figure, &root).map_err(|e| fail(&svg, e))?;
    }
    crate::io::write_atomic(&svg, text.as_bytes()).map_err(|e| fail(&svg, e))?;
    png_file(figure, &png, size)?;
    Ok(vec![svg, png])
}

/// Writes `figure` as the PNG `path` at `size` pixels.
pub fn png_file(figure: &impl Figure, path: &Path, size: (u32, u32)) -> Result<(), PlotError> {
    // The bitmap backend writes its own file: draw into a temporary beside it, then rename.
    let name = path
        .file_name()
        .map_or("figure.png".into(), |n| n.to_string_lossy().into_owned());
    let tmp = path.with_file_name(format!(".{name}.tmp{}.png", std::process::id()));
    let drawn = {
        let root = BitMapBackend::new(&tmp, size).into_drawing_area();
        canvas(figure, &root)
    };
    drawn
        .and_then(|()| std::fs::rename(&tmp, path).map_err(Into::into))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            fail(path, e)
        })
}

/// A chart builder with the house caption (sans-serif at `font` points) and margin.
pub fn chart<'a, 'b, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, Shift>,
    title: &str,
    font: u32,
) -> ChartBuilder<'a, 'b, DB> {
    let mut builder = ChartBuilder::on(root);
    builder.caption(title, ("sans-serif", font)).margin(12);
    builder
}

fn canvas<DB: DrawingBackend>(figure: &impl Figure, root: &DrawingArea<DB, Shift>) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    figure.draw(root)?;
    root.present()?;
    Ok(())
}

fn fail(path: &Path, e: impl std::fmt::Display) -> PlotError {
    PlotError {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Square;

    impl Figure for Square {
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
        where
            DB::ErrorType: 'static,
        {
            let mut c = chart(root, "a square", 20).build_cartesian_2d(0.0..1.0, 0.0..1.0)?;
            c.draw_series([Rectangle::new([(0.2, 0.2), (0.8, 0.8)], BLUE.filled())])?;
            Ok(())
        }
    }

    #[test]
    fn a_figure_is_written_as_svg_and_png_and_no_temporary_is_left() {
        let dir = tempfile::tempdir().unwrap();
        let paths = svg_and_png(&Square, &dir.path().join("sub/fig"), (200, 150)).unwrap();
        let svg = std::fs::read_to_string(&paths[0]).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("a square"), "{svg}");
        let png = std::fs::read(&paths[1]).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let left: Vec<_> = std::fs::read_dir(dir.path().join("sub")).unwrap().collect();
        assert_eq!(left.len(), 2, "only the two figures: {left:?}");
    }

    #[test]
    fn a_figure_that_cannot_be_written_names_its_file() {
        let dir = tempfile::tempdir().unwrap();
        let blocked = dir.path().join("file");
        std::fs::write(&blocked, "x").unwrap();
        let e = png_file(&Square, &blocked.join("fig.png"), (200, 150)).unwrap_err();
        assert!(e.to_string().contains("fig.png"), "{e}");
    }
}
