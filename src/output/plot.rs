//! `mpm plot`: load–displacement curves (q/c against settlement) to PNG,
//! with the analytical q/c = pi + 2, and no Python.

use super::vtk::write_atomic;
use embedded_graphics::mono_font::MonoTextStyle;
use embedded_graphics::mono_font::ascii::{FONT_7X13, FONT_9X15_BOLD};
use embedded_graphics::pixelcolor::Rgb888;
use embedded_graphics::prelude::*;
use embedded_graphics::primitives::{Line, PrimitiveStyle, PrimitiveStyleBuilder, Rectangle};
use embedded_graphics::text::{Alignment, Text};
use std::convert::Infallible;
use std::path::Path;

/// One curve: a legend label and (settlement, q/c) points.
pub struct Curve {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

struct Canvas {
    w: u32,
    h: u32,
    rgb: Vec<u8>,
}

impl OriginDimensions for Canvas {
    fn size(&self) -> Size {
        Size::new(self.w, self.h)
    }
}

impl DrawTarget for Canvas {
    type Color = Rgb888;
    type Error = Infallible;
    fn draw_iter<I: IntoIterator<Item = Pixel<Rgb888>>>(
        &mut self,
        pixels: I,
    ) -> Result<(), Infallible> {
        for Pixel(p, c) in pixels {
            if p.x >= 0 && p.y >= 0 && (p.x as u32) < self.w && (p.y as u32) < self.h {
                let k = 3 * (p.y as usize * self.w as usize + p.x as usize);
                self.rgb[k..k + 3].copy_from_slice(&[c.r(), c.g(), c.b()]);
            }
        }
        Ok(())
    }
}

const COLOURS: [Rgb888; 8] = [
    Rgb888::new(31, 119, 180),
    Rgb888::new(214, 39, 40),
    Rgb888::new(44, 160, 44),
    Rgb888::new(255, 127, 14),
    Rgb888::new(148, 103, 189),
    Rgb888::new(140, 86, 75),
    Rgb888::new(227, 119, 194),
    Rgb888::new(23, 190, 207),
];

/// A step of 1, 2 or 5 times a power of ten giving about `n` ticks.
fn nice_step(range: f64, n: f64) -> f64 {
    let raw = range / n;
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * p)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * p)
}

fn label(v: f64, step: f64) -> String {
    let digits = (-step.log10().floor()).max(0.0) as usize;
    format!("{v:.digits$}")
}

/// Draw the curves to `path`; `xmax` zooms the settlement axis.
pub fn plot(curves: &[Curve], title: &str, xmax: Option<f64>, path: &Path) -> std::io::Result<()> {
    let (w, h) = (900u32, 600u32);
    let mut c = Canvas {
        w,
        h,
        rgb: vec![255; (w * h * 3) as usize],
    };
    let (left, right, top, bottom) = (80i32, 30i32, 50i32, 60i32);
    let (pw, ph) = (w as i32 - left - right, h as i32 - top - bottom);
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
    let sx = |x: f64| left + ((x / x1) * pw as f64).round() as i32;
    let sy = |y: f64| top + ph - ((y / y1) * ph as f64).round() as i32;
    let black = Rgb888::BLACK;
    let grey = Rgb888::new(220, 220, 220);
    let text = MonoTextStyle::new(&FONT_7X13, black);
    let (xs, ys) = (nice_step(x1, 8.0), nice_step(y1, 8.0));
    let mut t = 0.0;
    while t <= x1 * 1.0001 {
        let _ = Line::new(Point::new(sx(t), top), Point::new(sx(t), top + ph))
            .into_styled(PrimitiveStyle::with_stroke(grey, 1))
            .draw(&mut c);
        let _ = Text::with_alignment(
            &label(t, xs),
            Point::new(sx(t), top + ph + 18),
            text,
            Alignment::Center,
        )
        .draw(&mut c);
        t += xs;
    }
    let mut t = 0.0;
    while t <= y1 * 1.0001 {
        let _ = Line::new(Point::new(left, sy(t)), Point::new(left + pw, sy(t)))
            .into_styled(PrimitiveStyle::with_stroke(grey, 1))
            .draw(&mut c);
        let _ = Text::with_alignment(
            &label(t, ys),
            Point::new(left - 8, sy(t) + 4),
            text,
            Alignment::Right,
        )
        .draw(&mut c);
        t += ys;
    }
    let frame = PrimitiveStyleBuilder::new()
        .stroke_color(black)
        .stroke_width(1)
        .build();
    let _ = Rectangle::new(Point::new(left, top), Size::new(pw as u32, ph as u32))
        .into_styled(frame)
        .draw(&mut c);
    // the analytical collapse pressure
    let dash = Rgb888::new(90, 90, 90);
    let mut x = left;
    while x < left + pw {
        let _ = Line::new(
            Point::new(x, sy(pi2)),
            Point::new((x + 8).min(left + pw), sy(pi2)),
        )
        .into_styled(PrimitiveStyle::with_stroke(dash, 2))
        .draw(&mut c);
        x += 14;
    }
    let _ = Text::with_alignment(
        "pi + 2 (Prandtl, Hill)",
        Point::new(left + pw - 6, sy(pi2) - 6),
        MonoTextStyle::new(&FONT_7X13, dash),
        Alignment::Right,
    )
    .draw(&mut c);
    for (k, curve) in curves.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        let style = PrimitiveStyle::with_stroke(colour, 2);
        let mut prev: Option<(f64, f64)> = Some((0.0, 0.0));
        for &(x, y) in &curve.points {
            if let Some((px, py)) = prev
                && px <= x1
            {
                // clip the segment at the zoom edge
                let (cx, cy) = if x > x1 {
                    (x1, py + (y - py) * (x1 - px) / (x - px))
                } else {
                    (x, y)
                };
                let _ = Line::new(Point::new(sx(px), sy(py)), Point::new(sx(cx), sy(cy)))
                    .into_styled(style)
                    .draw(&mut c);
            }
            prev = Some((x, y));
        }
        // legend at the lower right, clear of the curves' plateaus
        let longest = curves.iter().map(|c| c.label.len()).max().unwrap_or(0) as i32;
        let ly = top + ph - 14 - 18 * (curves.len() as i32 - 1 - k as i32);
        let lx = (left + pw - 44 - 7 * longest).max(left + 8);
        let _ = Line::new(Point::new(lx, ly - 4), Point::new(lx + 24, ly - 4))
            .into_styled(PrimitiveStyle::with_stroke(colour, 3))
            .draw(&mut c);
        let _ = Text::new(&curve.label, Point::new(lx + 32, ly), text).draw(&mut c);
    }
    let bold = MonoTextStyle::new(&FONT_9X15_BOLD, black);
    let _ = Text::with_alignment(title, Point::new(w as i32 / 2, 28), bold, Alignment::Center)
        .draw(&mut c);
    let _ = Text::with_alignment(
        "settlement of the monitored point (m)",
        Point::new(left + pw / 2, h as i32 - 18),
        text,
        Alignment::Center,
    )
    .draw(&mut c);
    let _ = Text::new("q/c", Point::new(12, top - 10), bold).draw(&mut c);
    write_atomic(path, |out| {
        let mut enc = png::Encoder::new(out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(std::io::Error::other)?;
        writer
            .write_image_data(&c.rgb)
            .map_err(std::io::Error::other)?;
        writer.finish().map_err(std::io::Error::other)
    })
}

/// The curve of a run folder: its `load_displacement.csv` (load steps only).
pub fn read_curve(dir: &Path) -> Result<Curve, String> {
    let csv = dir.join("load_displacement.csv");
    let text = std::fs::read_to_string(&csv)
        .map_err(|e| format!("{}: cannot read: {e}", csv.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or(format!("{}: empty", csv.display()))?
        .split(',')
        .collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or(format!("{}: no column {name}", csv.display()))
    };
    let (ks, qc, s) = (col("load_step")?, col("q_over_c")?, col("settlement_m")?);
    let mut points = Vec::new();
    for (i, l) in lines.enumerate() {
        let f: Vec<&str> = l.split(',').collect();
        let num = |k: usize| {
            f.get(k).and_then(|v| v.parse::<f64>().ok()).ok_or(format!(
                "{}: line {}: bad number",
                csv.display(),
                i + 2
            ))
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
