//! What a written PNG holds: for the tests that check a plot was drawn, not left blank.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use plotters::style::RGBColor;

/// A PNG that could not be read.
#[derive(Debug, thiserror::Error)]
pub enum PngError {
    /// The file could not be opened.
    #[error("{path}: {source}")]
    Open {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not a PNG this reader decodes.
    #[error("{path}: not a readable PNG: {source}")]
    Decode {
        /// The file.
        path: PathBuf,
        /// Why.
        source: png::DecodingError,
    },
}

/// The size and content of a PNG.
#[derive(Clone, PartialEq)]
pub struct PngFacts {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// How many different colours its pixels have.
    pub colours: usize,
    /// The share of pixels that are not the most common colour (the background).
    pub drawn: f64,
    /// Pixels per colour (red, green, blue; alpha ignored).
    pixels: HashMap<(u8, u8, u8), usize>,
}

impl std::fmt::Debug for PngFacts {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PngFacts")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("colours", &self.colours)
            .field("drawn", &self.drawn)
            .finish()
    }
}

impl PngFacts {
    /// Reads and decodes `path`.
    pub fn read(path: &Path) -> Result<PngFacts, PngError> {
        let file = std::fs::File::open(path)
            .map_err(|source| PngError::Open { path: path.to_path_buf(), source })?;
        let decode = |source| PngError::Decode { path: path.to_path_buf(), source };
        let mut reader =
            png::Decoder::new(std::io::BufReader::new(file)).read_info().map_err(decode)?;
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).map_err(decode)?;
        let bytes = &buf[..info.buffer_size()];
        // plotters writes 8-bit RGB; grey or palette pictures are read as their first
        // channels (good enough to tell a plot from a blank).
        let channels = info.color_type.samples().max(1);
        let mut counts: HashMap<(u8, u8, u8), usize> = HashMap::new();
        for px in bytes.chunks_exact(channels) {
            let at = |k: usize| px.get(k).or(px.first()).copied().unwrap_or(0);
            *counts.entry((at(0), at(1), at(2))).or_default() += 1;
        }
        let pixels = bytes.len() / channels;
        let background = counts.values().copied().max().unwrap_or(0);
        Ok(PngFacts {
            width: info.width,
            height: info.height,
            colours: counts.len(),
            drawn: if pixels == 0 { 0.0 } else { 1.0 - background as f64 / pixels as f64 },
            pixels: counts,
        })
    }

    /// How many pixels have exactly `colour` (a series drawn in it, its legend's mark).
    pub fn pixels_of(&self, colour: RGBColor) -> usize {
        let RGBColor(r, g, b) = colour;
        self.pixels.get(&(r, g, b)).copied().unwrap_or(0)
    }

    /// Whether this looks like a drawn plot of `width` × `height`: axes, text and curves
    /// in several colours over at least 2 % of the picture (a blank or a one-colour fill
    /// fails).
    pub fn is_plot(&self, width: u32, height: u32) -> bool {
        self.width == width && self.height == height && self.colours >= 3 && self.drawn >= 0.02
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::prelude::*;

    fn draw(path: &Path, plot: bool) -> Result<(), Box<dyn std::error::Error>> {
        let root = BitMapBackend::new(path, (200, 100)).into_drawing_area();
        root.fill(&WHITE)?;
        if plot {
            let mut chart = ChartBuilder::on(&root)
                .x_label_area_size(20)
                .y_label_area_size(20)
                .build_cartesian_2d(0.0..1.0, 0.0..1.0)?;
            chart.configure_mesh().draw()?;
            chart.draw_series(LineSeries::new(
                [(0.0, 0.0), (1.0, 1.0)],
                crate::palette::BLUE.stroke_width(3),
            ))?;
        }
        root.present()?;
        Ok(())
    }

    #[test]
    fn a_blank_picture_is_not_a_plot_and_a_drawn_one_is() {
        let dir = std::env::temp_dir().join(format!("plot-style-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (blank, drawn) = (dir.join("blank.png"), dir.join("drawn.png"));
        draw(&blank, false).unwrap();
        draw(&drawn, true).unwrap();
        let b = PngFacts::read(&blank).unwrap();
        assert_eq!((b.width, b.height, b.colours), (200, 100, 1));
        assert!(!b.is_plot(200, 100));
        let d = PngFacts::read(&drawn).unwrap();
        assert!(d.is_plot(200, 100), "{d:?}");
        assert!(d.pixels_of(crate::palette::BLUE) > 50, "{d:?}");
        assert_eq!(b.pixels_of(crate::palette::BLUE), 0);
        assert!(!d.is_plot(201, 100));
        assert!(PngFacts::read(&dir.join("none.png")).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
