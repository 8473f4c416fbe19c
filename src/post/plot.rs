//! PNG line plots with axes, ticks, labels and a legend, without system font libraries:
//! plotters (bitmap backend, line series) draws the lines; the text is drawn pixel by pixel
//! from the public-domain 8x8 bitmap font of the `font8x8` crate.
use crate::error::{GritError, Result};
use plotters::prelude::*;
use std::path::Path;

/// One curve of a plot.
#[derive(Clone, Debug)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    /// Draw a square at each point (for sparse data such as a benchmark table).
    pub markers: bool,
    /// Join the points with a line.
    pub line: bool,
}

impl Series {
    pub fn line(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            points,
            markers: false,
            line: true,
        }
    }
    pub fn with_markers(mut self) -> Self {
        self.markers = true;
        self
    }
    /// Squares at the points, no line (a scatter, such as a stability map).
    pub fn scatter(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            line: false,
            ..Series::line(name, points).with_markers()
        }
    }
}

const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

const W: u32 = 900;
const H: u32 = 600;
const LEFT: i32 = 90;
const RIGHT: i32 = 20;
const TOP: i32 = 50;
const BOTTOM: i32 = 60;

fn err(path: &Path, e: impl std::fmt::Display) -> GritError {
    GritError::io(
        format!("When drawing {}", path.display()),
        std::io::Error::other(e.to_string()),
    )
}

/// Draw `text` with its top-left corner at (x, y), each font pixel `scale` pixels wide.
pub(crate) fn text<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    x: i32,
    y: i32,
    s: &str,
    scale: i32,
    color: &RGBColor,
) {
    for (k, ch) in s.chars().enumerate() {
        let code = ch as usize;
        let glyph = if code < 128 {
            font8x8::legacy::BASIC_LEGACY[code]
        } else {
            [0; 8]
        };
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8 {
                if bits >> col & 1 == 1 {
                    for dy in 0..scale {
                        for dx in 0..scale {
                            let _ = area.draw_pixel(
                                (
                                    x + (k as i32 * 8 + col) * scale + dx,
                                    y + row as i32 * scale + dy,
                                ),
                                color,
                            );
                        }
                    }
                }
            }
        }
    }
}

pub(crate) fn text_width(s: &str, scale: i32) -> i32 {
    s.chars().count() as i32 * 8 * scale
}

/// Tick values: about `n` round numbers (1, 2, 5 x 10^k steps) covering [lo, hi].
pub fn ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if !(hi > lo) || !lo.is_finite() || !hi.is_finite() {
        return vec![lo];
    }
    let raw = (hi - lo) / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    // Integer multiples of the step (no drift from adding it up), exact 0 where it falls.
    let (first, last) = ((lo / step).ceil() as i64, (hi / step + 1e-9).floor() as i64);
    (first..=last).map(|k| k as f64 * step).collect()
}

/// A short label for a tick value.
pub fn tick_label(v: f64, span: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = span.abs().max(v.abs());
    if (1e-2..1e5).contains(&a) {
        let decimals = (-(span / 5.0).log10().floor()).max(0.0) as usize;
        format!("{v:.decimals$}")
    } else {
        let s = format!("{v:.2e}");
        // 1.50e-3 -> 1.5e-3
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = m.trim_end_matches('0').trim_end_matches('.');
        format!("{m}e{e}")
    }
}

/// Write a PNG line plot of `series` to `path`.
pub fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<()> {
    let pts = series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| p.0.is_finite() && p.1.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    if x1 - x0 <= 0.0 {
        x1 = x0 + x0.abs().max(1.0) * 1e-3;
    }
    if y1 - y0 <= 0.0 {
        let d = y0.abs().max(1e-30) * 0.05;
        y0 -= d;
        y1 += d;
    } else {
        let pad = 0.05 * (y1 - y0);
        y1 += pad;
        if y0 != 0.0 {
            y0 -= pad;
        }
    }
    let root = BitMapBackend::new(path, (W, H)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(path, e))?;
    let black = RGBColor(0, 0, 0);
    let grey = RGBColor(220, 220, 220);
    // Plot frame in pixels.
    let (px0, px1, py0, py1) = (LEFT, W as i32 - RIGHT, TOP, H as i32 - BOTTOM);
    let mx = |x: f64| px0 as f64 + (x - x0) / (x1 - x0) * (px1 - px0) as f64;
    let my = |y: f64| py1 as f64 - (y - y0) / (y1 - y0) * (py1 - py0) as f64;
    let xt = ticks(x0, x1, 6);
    let yt = ticks(y0, y1, 6);
    for &t in &xt {
        let x = mx(t) as i32;
        root.draw(&PathElement::new(vec![(x, py0), (x, py1)], grey))
            .map_err(|e| err(path, e))?;
        root.draw(&PathElement::new(vec![(x, py1), (x, py1 + 5)], black))
            .map_err(|e| err(path, e))?;
        let l = tick_label(t, x1 - x0);
        text(&root, x - text_width(&l, 1) / 2, py1 + 9, &l, 1, &black);
    }
    for &t in &yt {
        let y = my(t) as i32;
        root.draw(&PathElement::new(vec![(px0, y), (px1, y)], grey))
            .map_err(|e| err(path, e))?;
        root.draw(&PathElement::new(vec![(px0 - 5, y), (px0, y)], black))
            .map_err(|e| err(path, e))?;
        let l = tick_label(t, y1 - y0);
        text(&root, px0 - 8 - text_width(&l, 1), y - 4, &l, 1, &black);
    }
    root.draw(&PathElement::new(
        vec![(px0, py0), (px1, py0), (px1, py1), (px0, py1), (px0, py0)],
        black,
    ))
    .map_err(|e| err(path, e))?;
    text(
        &root,
        (W as i32 - text_width(title, 2)) / 2,
        12,
        title,
        2,
        &black,
    );
    text(
        &root,
        (px0 + px1 - text_width(x_label, 1)) / 2,
        H as i32 - 24,
        x_label,
        1,
        &black,
    );
    text(&root, 8, py0 - 16, y_label, 1, &black);
    // Curves, clipped to the frame.
    let plot = root
        .clone()
        .shrink((px0, py0), ((px1 - px0) as u32, (py1 - py0) as u32));
    let mut chart = ChartBuilder::on(&plot)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(path, e))?;
    // Legend box, top right inside the frame, over the curves.
    let legend_w = series
        .iter()
        .map(|s| text_width(&s.name, 1))
        .max()
        .unwrap_or(0)
        + 44;
    let legend_h = 14 * series.len() as i32 + 8;
    let mut legend = Vec::new();
    for (k, s) in series.iter().enumerate() {
        let c = PALETTE[k % PALETTE.len()];
        let style = ShapeStyle::from(&c).stroke_width(2);
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        if s.line {
            chart
                .draw_series(LineSeries::new(pts.clone(), style))
                .map_err(|e| err(path, e))?;
        }
        if s.markers {
            for &(x, y) in &pts {
                let (cx, cy) = (mx(x) as i32, my(y) as i32);
                root.draw(&Rectangle::new(
                    [(cx - 3, cy - 3), (cx + 3, cy + 3)],
                    c.filled(),
                ))
                .map_err(|e| err(path, e))?;
            }
        }
        legend.push((k, c, style));
    }
    if !series.is_empty() {
        let (lx0, ly0) = (px1 - 6 - legend_w, py0 + 4);
        root.draw(&Rectangle::new(
            [(lx0, ly0), (lx0 + legend_w, ly0 + legend_h)],
            WHITE.filled(),
        ))
        .map_err(|e| err(path, e))?;
        root.draw(&Rectangle::new(
            [(lx0, ly0), (lx0 + legend_w, ly0 + legend_h)],
            ShapeStyle::from(&grey),
        ))
        .map_err(|e| err(path, e))?;
        for (k, _c, style) in legend {
            let ly = ly0 + 6 + 14 * k as i32;
            let lx = lx0 + 8;
            root.draw(&PathElement::new(
                vec![(lx, ly + 4), (lx + 22, ly + 4)],
                style,
            ))
            .map_err(|e| err(path, e))?;
            text(&root, lx + 30, ly, &series[k].name, 1, &black);
        }
    }
    root.present().map_err(|e| err(path, e))?;
    Ok(())
}
