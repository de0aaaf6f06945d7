//! [`LinePlot`]: (x, y) series drawn as lines into a PNG, on `plotters`' bitmap backend.
//!
//! Text (title, axis labels, tick numbers, legend) is rendered by plotters' `ab_glyph` feature with DejaVu
//! Sans embedded by the `dejavu` crate, not by its default `ttf` feature, which looks fonts up through
//! fontconfig: a machine without system fonts (a fresh CI container) then still draws readable plots, and the
//! crate needs no C libraries.

use super::temp_path;
use crate::error::{ExperimentError, Result};
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Once;

/// Line colours, in series order: the Tableau 10 palette, distinct and readable on white.
const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Registers the embedded font as plotters' `sans-serif` family, once per process.
pub(crate) fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        for style in [FontStyle::Normal, FontStyle::Bold] {
            let bytes = match style {
                FontStyle::Bold => dejavu::sans::bold(),
                _ => dejavu::sans::regular(),
            };
            // The bytes are a valid TrueType font shipped by the `dejavu` crate; failure would be a packaging bug.
            if plotters::style::register_font("sans-serif", style, bytes).is_err() {
                panic!("the font embedded by the dejavu crate failed to load");
            }
        }
    });
}

/// A tick number, short at any scale: `0.25`, `1200`, `2.5e-6`, `3e7` (plotters' default prints `0.0000025`).
fn tick_label(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.2e}");
        // 2.50e-6 -> 2.5e-6, 3.00e7 -> 3e7
        match s.split_once('e') {
            Some((m, e)) => {
                let m = m.trim_end_matches('0').trim_end_matches('.');
                format!("{m}e{e}")
            }
            None => s,
        }
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" {
            "0".into()
        } else {
            s.to_string()
        }
    }
}

/// One named line of a [`LinePlot`].
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend entry; an empty label is left out of the legend.
    pub label: String,
    /// The points, joined in the order given. Points with a non-finite coordinate are skipped.
    pub points: Vec<(f64, f64)>,
}

/// A line plot of one or more (x, y) series with a title and axis labels, written as PNG.
///
/// ```no_run
/// use dem_experiments::prelude::*;
/// let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
/// let m: Vec<f64> = t.iter().map(|t| 88.0 - 3.0 * t).collect();
/// LinePlot::new("Silo discharge", "time (s)", "mass in silo (kg)")
///     .series_xy("DEM", &t, &m)
///     .write_png("target/experiments/silo_2d/mass_vs_time.png")?;
/// # Ok::<(), ExperimentError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct LinePlot {
    /// Title above the plot.
    pub title: String,
    /// Label of the x axis, with its unit: `time (s)`.
    pub x_label: String,
    /// Label of the y axis, with its unit.
    pub y_label: String,
    /// The lines, drawn in order.
    pub series: Vec<Series>,
    /// Image size in pixels, default 800 x 600.
    pub size: (u32, u32),
    /// Axis ranges; `None` (the default) fits the data with 5 % margins.
    pub x_range: Option<(f64, f64)>,
    /// See [`LinePlot::x_range`].
    pub y_range: Option<(f64, f64)>,
}

impl LinePlot {
    /// An empty plot with a title and axis labels.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            size: (800, 600),
            x_range: None,
            y_range: None,
        }
    }

    /// Adds a series of points.
    pub fn series(
        mut self,
        label: impl Into<String>,
        points: impl IntoIterator<Item = (f64, f64)>,
    ) -> Self {
        self.series.push(Series {
            label: label.into(),
            points: points.into_iter().collect(),
        });
        self
    }

    /// Adds a series from x and y slices (the shorter length is used).
    pub fn series_xy(self, label: impl Into<String>, x: &[f64], y: &[f64]) -> Self {
        self.series(label, x.iter().copied().zip(y.iter().copied()))
    }

    /// Sets the image size in pixels.
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.size = (width.max(200), height.max(150));
        self
    }

    /// Fixes the x axis range instead of fitting the data.
    pub fn x_range(mut self, min: f64, max: f64) -> Self {
        self.x_range = Some((min, max));
        self
    }

    /// Fixes the y axis range instead of fitting the data.
    pub fn y_range(mut self, min: f64, max: f64) -> Self {
        self.y_range = Some((min, max));
        self
    }

    fn finite_points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .filter(|(x, y)| x.is_finite() && y.is_finite())
    }

    /// The axis ranges: given, or the data's with 5 % margins; a degenerate range is widened so the axis
    /// still has ticks, and a plot with no finite point gets 0..1.
    fn ranges(&self) -> (Range<f64>, Range<f64>) {
        let mut lo = (f64::INFINITY, f64::INFINITY);
        let mut hi = (f64::NEG_INFINITY, f64::NEG_INFINITY);
        for (x, y) in self.finite_points() {
            lo = (lo.0.min(x), lo.1.min(y));
            hi = (hi.0.max(x), hi.1.max(y));
        }
        let fit = |given: Option<(f64, f64)>, lo: f64, hi: f64| -> Range<f64> {
            if let Some((a, b)) = given.filter(|(a, b)| a.is_finite() && b.is_finite() && a < b) {
                return a..b;
            }
            if !(lo.is_finite() && hi.is_finite()) {
                return 0.0..1.0;
            }
            let span = hi - lo;
            if span > 0.0 {
                (lo - 0.05 * span)..(hi + 0.05 * span)
            } else {
                let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
                (lo - pad)..(hi + pad)
            }
        };
        (fit(self.x_range, lo.0, hi.0), fit(self.y_range, lo.1, hi.1))
    }

    /// Draws the plot into `path` (a `.png`), atomically, creating the directory; returns the path.
    pub fn write_png(&self, path: impl AsRef<Path>) -> Result<PathBuf> {
        let path = path.as_ref().to_path_buf();
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            super::create_dir(parent)?;
        }
        // The bitmap backend picks the image format from the extension, so the temporary name keeps it.
        let tmp = temp_path(&path, true);
        let drawn = self
            .draw(&tmp)
            .and_then(|()| std::fs::rename(&tmp, &path).map_err(|e| e.to_string()));
        drawn.map_err(|reason| {
            let _ = std::fs::remove_file(&tmp);
            ExperimentError::Plot {
                path: path.clone(),
                reason,
            }
        })?;
        Ok(path)
    }

    fn draw(&self, file: &Path) -> std::result::Result<(), String> {
        register_font();
        let (x_range, y_range) = self.ranges();
        let root = BitMapBackend::new(file, self.size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&self.title, ("sans-serif", 24))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(x_range, y_range)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .axis_desc_style(("sans-serif", 17))
            .label_style(("sans-serif", 14))
            .light_line_style(RGBColor(242, 242, 242))
            .x_label_formatter(&|v| tick_label(*v))
            .y_label_formatter(&|v| tick_label(*v))
            .draw()
            .map_err(|e| e.to_string())?;
        let mut any_label = false;
        for (i, s) in self.series.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            let points = s
                .points
                .iter()
                .copied()
                .filter(|(x, y)| x.is_finite() && y.is_finite());
            let drawn = chart
                .draw_series(LineSeries::new(points, colour.stroke_width(2)))
                .map_err(|e| e.to_string())?;
            if !s.label.is_empty() {
                any_label = true;
                drawn.label(s.label.as_str()).legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            }
        }
        if any_label {
            chart
                .configure_series_labels()
                .label_font(("sans-serif", 14))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::test_dir;

    #[test]
    fn writes_a_non_empty_png() {
        let dir = test_dir::fresh("plot");
        let path = dir.join("mass_vs_time.png");
        let t: Vec<f64> = (0..200).map(|i| f64::from(i) * 0.035).collect();
        let dem: Vec<f64> = t
            .iter()
            .map(|t| 88.1 - 4.2 * t + 0.1 * (5.0 * t).sin())
            .collect();
        let exp: Vec<f64> = t.iter().map(|t| 88.1 - 4.0 * t).collect();
        let written = LinePlot::new("Silo discharge, w = 80 mm", "time (s)", "mass in silo (kg)")
            .series_xy("DEM", &t, &dem)
            .series_xy("experiment", &t, &exp)
            .write_png(&path)
            .unwrap();
        assert_eq!(written, path);
        let bytes = std::fs::read(&path).unwrap();
        assert!(bytes.len() > 1000, "{} bytes", bytes.len());
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "temporary file left: {names:?}");
        if let Ok(keep) = std::env::var("DEM_EXPERIMENTS_KEEP_PLOT") {
            std::fs::copy(&path, keep).unwrap();
        }
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick_label(0.0), "0");
        assert_eq!(tick_label(85.0), "85");
        assert_eq!(tick_label(0.25), "0.25");
        assert_eq!(tick_label(2.5e-6), "2.5e-6");
        assert_eq!(tick_label(3e7), "3e7");
        assert_eq!(tick_label(-1e-9), "-1e-9");
        assert_eq!(tick_label(-0.00001 * 0.0), "0");
    }

    #[test]
    fn degenerate_data_still_plots() {
        let dir = test_dir::fresh("plot-degenerate");
        LinePlot::new("empty", "x (m)", "y (m)")
            .write_png(dir.join("empty.png"))
            .unwrap();
        LinePlot::new("flat", "x (m)", "y (m)")
            .series("", [(0.0, 2.0), (1.0, 2.0), (f64::NAN, 1.0)])
            .write_png(dir.join("flat.png"))
            .unwrap();
        let p = LinePlot::new("one point", "x", "y").series("", [(3.0, 0.0)]);
        let (x, y) = p.ranges();
        assert!(x.start < 3.0 && x.end > 3.0 && y.start < 0.0 && y.end > 0.0);
    }
}
