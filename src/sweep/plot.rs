//! sweep.png: one result against one axis, one line per combination of the other axes.
//!
//! plotters draws on its bitmap backend with no font features (no fontconfig or freetype);
//! every label is drawn pixel by pixel from the public-domain 8x8 bitmap font of `font8x8`.
use super::manifest::{json_cell, Manifest, Status, STAGE_FIELDS};
use super::spec::{Axis, Mode};
use crate::error::{GritError, Result};
use crate::post::plot::{text, text_width, ticks};
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const W: u32 = 900;
const H: u32 = 600;
const LEFT: i32 = 100;
const RIGHT: i32 = 30;
const TOP: i32 = 50;
const BOTTOM: i32 = 70;

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

fn draw_err(path: &Path, e: impl std::fmt::Display) -> GritError {
    GritError::io(
        format!("When drawing {}", path.display()),
        std::io::Error::other(e.to_string()),
    )
}

/// Ticks of a log axis, as log10 values in [lo, hi]: decades, or 1-2-5, or 1..9 per decade,
/// whichever first gives three ticks or more.
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let mut best = Vec::new();
    for mantissas in [
        &[1.0][..],
        &[1.0, 2.0, 5.0],
        &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0],
    ] {
        let mut t = Vec::new();
        for d in (lo.floor() as i64)..=(hi.ceil() as i64) {
            for m in mantissas {
                let v = (m * 10f64.powi(d as i32)).log10();
                if v >= lo && v <= hi {
                    t.push(v);
                }
            }
        }
        if t.len() >= 3 {
            return t;
        }
        best = t;
    }
    if best.len() >= 2 {
        best
    } else {
        ticks(lo, hi, 4)
    }
}

/// A tick label: short, in the style of %g.
pub fn label(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if (1e-3..1e5).contains(&a) {
        let s = format!("{x:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        let s = format!("{x:.3e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = m.trim_end_matches('0').trim_end_matches('.');
        format!("{m}e{e}")
    }
}

/// The (x, y) points of the plot, one series per combination of the other axes' values, in
/// the order of the axes' values.
pub fn series(m: &Manifest, x: &str, y: &str) -> Vec<(String, Vec<(f64, f64)>)> {
    // Zipped axes move together: one line. A grid: one line per value of the other axes.
    let others: Vec<&Axis> = match m.mode {
        Mode::Zip => Vec::new(),
        Mode::Grid => m.axes.iter().filter(|a| a.key != x).collect(),
    };
    type Line = (String, Vec<(f64, f64)>);
    // Keyed by the other axes' value indices, so the lines come out in axis order.
    let mut out: BTreeMap<Vec<usize>, Line> = BTreeMap::new();
    for r in m.runs.iter().filter(|r| r.status == Status::Done) {
        let (Some(px), Some(py)) = (
            r.params.get(x).and_then(|v| v.as_f64()),
            r.results.get(y).copied(),
        ) else {
            continue;
        };
        let mut order = Vec::new();
        let mut name = Vec::new();
        for a in &others {
            let v = r.params.get(&a.key);
            order.push(
                a.values
                    .iter()
                    .position(|w| Some(w) == v)
                    .unwrap_or(usize::MAX),
            );
            name.push(format!(
                "{}={}",
                a.key,
                v.map(json_cell).unwrap_or_default()
            ));
        }
        out.entry(order)
            .or_insert_with(|| (name.join(" "), Vec::new()))
            .1
            .push((px, py));
    }
    let mut out: Vec<_> = out.into_values().collect();
    for (_, v) in out.iter_mut() {
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    out
}

/// The default result to plot: `final.porosity` when the finished runs have it, else the
/// first `final.*` result (in summary.json's order) that differs between finished runs, else
/// the first one they have.
pub fn default_y(m: &Manifest) -> String {
    let done: Vec<_> = m.runs.iter().filter(|r| r.status == Status::Done).collect();
    let has = |k: &str| done.iter().any(|r| r.results.contains_key(k));
    if has("final.porosity") || done.is_empty() {
        return "final.porosity".into();
    }
    let keys: Vec<String> = STAGE_FIELDS
        .iter()
        .map(|f| format!("final.{f}"))
        .filter(|k| has(k))
        .collect();
    let varies = |k: &String| {
        let v: Vec<f64> = done
            .iter()
            .filter_map(|r| r.results.get(k).copied())
            .collect();
        v.iter().any(|x| *x != v[0])
    };
    keys.iter()
        .find(|k| varies(k))
        .or(keys.first())
        .cloned()
        .unwrap_or_else(|| "final.porosity".into())
}

/// Draw sweep.png from the manifest: `plot.x` against `plot.y` (default: the first numeric
/// axis against [`default_y`]). None when there is nothing to draw (no finished run has
/// both numbers); a stale plot is then removed.
pub fn plot_manifest(m: &Manifest, path: &Path) -> Result<Option<PathBuf>> {
    let (x, y) = match &m.plot {
        Some(p) => (p.x.clone(), p.y.clone()),
        None => match m
            .axes
            .iter()
            .find(|a| a.values.iter().all(|v| v.is_number()))
        {
            Some(a) => (a.key.clone(), default_y(m)),
            None => return Ok(None),
        },
    };
    let log_x = m.axes.iter().any(|a| a.key == x && a.log);
    let mut data = series(m, &x, &y);
    if log_x {
        for (_, pts) in data.iter_mut() {
            pts.retain(|p| p.0 > 0.0);
            for p in pts.iter_mut() {
                p.0 = p.0.log10();
            }
        }
    }
    data.retain(|(_, v)| !v.is_empty());
    if data.is_empty() {
        let _ = std::fs::remove_file(path);
        return Ok(None);
    }
    draw(&data, &x, &y, log_x, path).map_err(|e| draw_err(path, e))?;
    Ok(Some(path.to_path_buf()))
}

fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if hi > lo {
        let pad = 0.05 * (hi - lo);
        (lo - pad, hi + pad)
    } else {
        let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        (lo - pad, hi + pad)
    }
}

fn draw(
    data: &[(String, Vec<(f64, f64)>)],
    x: &str,
    y: &str,
    log_x: bool,
    path: &Path,
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    let all = data.iter().flat_map(|(_, v)| v);
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for p in all {
        x0 = x0.min(p.0);
        x1 = x1.max(p.0);
        y0 = y0.min(p.1);
        y1 = y1.max(p.1);
    }
    let (x0, x1) = padded(x0, x1);
    let (y0, y1) = padded(y0, y1);

    // The legend sits right of the plot, so that it hides no point.
    let legend = data.len() > 1 || !data[0].0.is_empty();
    let legend_w = if legend {
        data.iter()
            .map(|(k, _)| text_width(k, 1))
            .max()
            .unwrap_or(0)
            .min(260)
            + 40
    } else {
        0
    };
    let root = BitMapBackend::new(path, (W, H)).into_drawing_area();
    root.fill(&WHITE)?;
    let black = RGBColor(0, 0, 0);
    let grey = RGBColor(225, 225, 225);
    let chart = ChartBuilder::on(&root)
        .margin_left(LEFT as u32)
        .margin_right((RIGHT + legend_w) as u32)
        .margin_top(TOP as u32)
        .margin_bottom(BOTTOM as u32)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    let px = |a: f64, b: f64| chart.backend_coord(&(a, b));
    let (left, top) = px(x0, y1);
    let (right, bottom) = px(x1, y0);

    // Grid and ticks.
    let xt: Vec<f64> = if log_x {
        log_ticks(x0, x1)
    } else {
        ticks(x0, x1, 6)
    };
    for t in &xt {
        let (cx, _) = px(*t, y0);
        root.draw(&PathElement::new(vec![(cx, top), (cx, bottom)], grey))?;
        root.draw(&PathElement::new(
            vec![(cx, bottom), (cx, bottom + 6)],
            black,
        ))?;
        let s = if log_x {
            label(10f64.powf(*t))
        } else {
            label(*t)
        };
        text(
            &root,
            cx - text_width(&s, 1) / 2,
            bottom + 10,
            &s,
            1,
            &black,
        );
    }
    for t in ticks(y0, y1, 6) {
        let (_, cy) = px(x0, t);
        root.draw(&PathElement::new(vec![(left, cy), (right, cy)], grey))?;
        root.draw(&PathElement::new(vec![(left - 6, cy), (left, cy)], black))?;
        let s = label(t);
        text(&root, left - 10 - text_width(&s, 1), cy - 4, &s, 1, &black);
    }
    root.draw(&PathElement::new(
        vec![
            (left, top),
            (right, top),
            (right, bottom),
            (left, bottom),
            (left, top),
        ],
        black,
    ))?;

    let mut chart = chart;
    for (k, (_, pts)) in data.iter().enumerate() {
        let c = PALETTE[k % PALETTE.len()];
        chart.draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))?;
        chart.draw_series(pts.iter().map(|p| Circle::new(*p, 4, c.filled())))?;
    }

    // Labels: title with the y quantity, x axis name under the axis, legend at the top right.
    let title = format!("{y} against {x}{}", if log_x { " (log)" } else { "" });
    let scale = if text_width(&title, 2) <= W as i32 - left - 10 {
        2
    } else {
        1
    };
    text(&root, left, 16, &title, scale, &black);
    text(
        &root,
        (left + right) / 2 - text_width(x, 2) / 2,
        bottom + 32,
        x,
        2,
        &black,
    );
    if legend {
        let lx = right + 14;
        for (k, (name, _)) in data.iter().enumerate().take(30) {
            let c = PALETTE[k % PALETTE.len()];
            let ly = top + 4 + 14 * k as i32;
            root.draw(&PathElement::new(
                vec![(lx, ly + 4), (lx + 16, ly + 4)],
                c.stroke_width(2),
            ))?;
            let name: String = name.chars().take(32).collect();
            text(&root, lx + 22, ly, &name, 1, &black);
        }
    }
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod test {
    use super::*;

    #[test]
    fn ticks_are_nice_and_inside() {
        assert_eq!(
            ticks(0.0, 1.0, 5),
            vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]
        );
        let t = ticks(0.27, 0.93, 6);
        assert!(
            t.iter().all(|v| (0.27..=0.93).contains(v)) && t.len() >= 3,
            "{t:?}"
        );
        assert_eq!(label(0.5), "0.5");
        assert_eq!(label(1e6), "1e6");
        assert_eq!(label(1.5e-8), "1.5e-8");
        assert_eq!(label(-3.0), "-3");
    }
}
