//! [`CirclePlot`]: panels of circles drawn to scale (equal axes), for pictures of particles and clumps.

use super::temp_path;
use crate::error::{ExperimentError, Result};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

const COLOURS: [RGBColor; 7] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(0, 0, 0),
];

/// One panel: circles `(x, y, radius, colour index)` in data units (m), a title and text lines under it.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct CirclePanel {
    /// Title of the panel.
    pub title: String,
    /// Circles: centre x, centre y, radius (m), colour index (cycled over seven colours: six hues, then black, index 6, for outlines).
    pub circles: Vec<(f64, f64, f64, usize)>,
    /// Lines of text written in the panel's upper left corner.
    pub notes: Vec<String>,
}

/// Panels side by side, each with equal axes fitted to its circles, written as a PNG.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CirclePlot {
    /// The panels, left to right.
    pub panels: Vec<CirclePanel>,
    /// Pixel size of one panel (default 500 x 500 when zero).
    pub panel_size: (u32, u32),
}

impl CirclePlot {
    /// Draws into `path` (a `.png`) atomically; returns the path.
    pub fn write_png(&self, path: impl AsRef<Path>) -> Result<PathBuf> {
        let path = path.as_ref().to_path_buf();
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            super::create_dir(parent)?;
        }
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
        super::plot::register_font();
        let (pw, ph) = if self.panel_size.0 == 0 {
            (500, 500)
        } else {
            self.panel_size
        };
        let n = self.panels.len().max(1) as u32;
        let root = BitMapBackend::new(file, (pw * n, ph)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let areas = root.split_evenly((1, n as usize));
        for (panel, area) in self.panels.iter().zip(areas) {
            let (mut lo, mut hi) = (
                (f64::INFINITY, f64::INFINITY),
                (f64::NEG_INFINITY, f64::NEG_INFINITY),
            );
            for &(x, y, r, _) in &panel.circles {
                lo = (lo.0.min(x - r), lo.1.min(y - r));
                hi = (hi.0.max(x + r), hi.1.max(y + r));
            }
            if !lo.0.is_finite() {
                lo = (0.0, 0.0);
                hi = (1.0, 1.0);
            }
            // equal axes: the larger span on both, centred, with 30 % room for the notes
            let span = (hi.0 - lo.0).max(hi.1 - lo.1) * 1.3;
            let (cx, cy) = (0.5 * (lo.0 + hi.0), 0.5 * (lo.1 + hi.1) + 0.1 * span);
            let xr = (cx - 0.5 * span)..(cx + 0.5 * span);
            let yr = (cy - 0.5 * span)..(cy + 0.5 * span);
            let mut chart = ChartBuilder::on(&area)
                .caption(&panel.title, ("sans-serif", 20))
                .margin(10)
                .x_label_area_size(30)
                .y_label_area_size(50)
                .build_cartesian_2d(xr, yr)
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .label_style(("sans-serif", 11))
                .light_line_style(RGBColor(242, 242, 242))
                .draw()
                .map_err(|e| e.to_string())?;
            let px_per_m = chart.plotting_area().dim_in_pixel().0 as f64 / span;
            chart
                .draw_series(panel.circles.iter().map(|&(x, y, r, c)| {
                    let colour = COLOURS[c % COLOURS.len()];
                    Circle::new(
                        (x, y),
                        ((r * px_per_m).round() as i32).max(1),
                        colour.mix(0.45).filled(),
                    )
                }))
                .map_err(|e| e.to_string())?;
            chart
                .draw_series(panel.circles.iter().map(|&(x, y, r, c)| {
                    let colour = COLOURS[c % COLOURS.len()];
                    Circle::new(
                        (x, y),
                        ((r * px_per_m).round() as i32).max(1),
                        colour.stroke_width(1),
                    )
                }))
                .map_err(|e| e.to_string())?;
            for (k, line) in panel.notes.iter().enumerate() {
                area.draw(&Text::new(
                    line.clone(),
                    (65, 40 + 16 * k as i32),
                    ("sans-serif", 13),
                ))
                .map_err(|e| e.to_string())?;
            }
        }
        root.present().map_err(|e| e.to_string())
    }
}
