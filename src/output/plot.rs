//! `mpm plot`: load–displacement curves (q/c against settlement) to PNG,
//! with the analytical q/c = pi + 2, drawn with plotters and no Python.

use super::vtk::write_atomic;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};
use std::path::Path;

/// One curve: a legend label and (settlement, q/c) points.
pub struct Curve {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// DejaVu Sans cut down to the labels' characters (assets/FONT-LICENSE).
const FONT: &[u8] = include_bytes!("../../assets/DejaVuSans-subset.ttf");

fn font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // the font is ours and known good: registering cannot fail
        let _ = register_font("sans-serif", FontStyle::Normal, FONT);
        let _ = register_font("sans-serif", FontStyle::Bold, FONT);
    });
}

const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// Draw the curves to `path`; `xmax` zooms the settlement axis.
pub fn plot(curves: &[Curve], title: &str, xmax: Option<f64>, path: &Path) -> std::io::Result<()> {
    font();
    let (w, h) = (900u32, 600u32);
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    let pi2 = std::f64::consts::PI + 2.0;
    let mut x1 = xmax.unwrap_or_else(|| {
        curves
            .iter()
            .flat_map(|c| c.points.iter().map(|p| p.0))
            .fold(0.0, f64::max)
    });
    if !(x1 > 0.0) {
        x1 = 1.0;
    }
    let in_range = |p: &&(f64, f64)| p.0 <= x1 * 1.0001;
    let ymax = curves
        .iter()
        .flat_map(|c| c.points.iter().filter(in_range).map(|p| p.1))
        .fold(pi2, f64::max);
    let y1 = (ymax * 1.1).max(pi2 * 1.15);
    let failed = |e: DrawingAreaErrorKind<_>| std::io::Error::other(e.to_string());
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(failed)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..x1, 0.0..y1)
            .map_err(failed)?;
        chart
            .configure_mesh()
            .x_desc("settlement of the monitored point (m)")
            .y_desc("q/c")
            .label_style(("sans-serif", 14))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(failed)?;
        let grey = RGBColor(90, 90, 90);
        chart
            .draw_series(DashedLineSeries::new(
                [(0.0, pi2), (x1, pi2)],
                8,
                6,
                grey.stroke_width(2),
            ))
            .map_err(failed)?
            .label("pi + 2 (Prandtl, Hill)")
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], grey.stroke_width(2)));
        for (k, curve) in curves.iter().enumerate() {
            let colour = COLOURS[k % COLOURS.len()];
            // from the origin, clipped at the zoom edge
            let mut pts = vec![(0.0, 0.0)];
            for &(x, y) in &curve.points {
                let &(px, py) = pts.last().expect("not empty");
                if px > x1 {
                    break;
                }
                pts.push(if x > x1 {
                    (x1, py + (y - py) * (x1 - px) / (x - px))
                } else {
                    (x, y)
                });
            }
            chart
                .draw_series(LineSeries::new(pts, colour.stroke_width(2)))
                .map_err(failed)?
                .label(curve.label.clone())
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 24, y)], colour.stroke_width(3))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(failed)?;
        root.present().map_err(failed)?;
    }
    write_atomic(path, |out| {
        let mut enc = png::Encoder::new(out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(std::io::Error::other)?;
        writer
            .write_image_data(&rgb)
            .map_err(std::io::Error::other)?;
        writer.finish().map_err(std::io::Error::other)
    })
}

/// A run folder's table that cannot be plotted.
#[derive(Debug, thiserror::Error)]
#[error("{}: {what}", path.display())]
pub struct CurveError {
    pub path: std::path::PathBuf,
    pub what: String,
}

/// The curve of a run folder: its `load_displacement.csv` (load steps only).
pub fn read_curve(dir: &Path) -> Result<Curve, CurveError> {
    let csv = dir.join("load_displacement.csv");
    let fail = |what: String| CurveError {
        path: csv.clone(),
        what,
    };
    let text = std::fs::read_to_string(&csv).map_err(|e| fail(format!("cannot read: {e}")))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or_else(|| fail("empty".into()))?
        .split(',')
        .collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| fail(format!("no column {name}")))
    };
    let (ks, qc, s) = (col("load_step")?, col("q_over_c")?, col("settlement_m")?);
    let mut points = Vec::new();
    for (i, l) in lines.enumerate() {
        let f: Vec<&str> = l.split(',').collect();
        let num = |k: usize| {
            f.get(k)
                .and_then(|v| v.parse::<f64>().ok())
                .ok_or_else(|| fail(format!("line {}: bad number", i + 2)))
        };
        if num(ks)? > 0.0 {
            points.push((num(s)?, num(qc)?));
        }
    }
    let summary = std::fs::read_to_string(dir.join("summary.json")).ok();
    let title = summary
        .and_then(|s| serde_json::from_str::<serde_json::Value>(&s).ok())
        .and_then(|v| v["title"].as_str().map(str::to_string))
        .filter(|t| !t.is_empty());
    let label = title.unwrap_or_else(|| {
        dir.file_name()
            .map_or("run".into(), |n| n.to_string_lossy().to_string())
    });
    Ok(Curve { label, points })
}
