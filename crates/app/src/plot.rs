//! A loss plot as a PNG: each term against the step on a log scale, drawn straight into pixels
//! (the image crate has no text, so decades are marked by grid lines, labelled in the caller's
//! help text: total white, sdf red, inter green, normal blue, eikonal yellow).

use image::{Rgb, RgbImage};
use neural::train::LogRow;

/// One curve: which value of a log row, and its colour.
type Series = (fn(&LogRow) -> f64, [u8; 3]);

/// Draws the log's terms, `width × height` pixels.
pub fn loss_plot(log: &[LogRow], width: u32, height: u32) -> RgbImage {
    let mut img = RgbImage::from_pixel(width, height, Rgb([24, 24, 28]));
    let series: [Series; 5] = [
        (|r| r.terms.sdf, [230, 80, 80]),
        (|r| r.terms.inter, [90, 200, 90]),
        (|r| r.terms.normal, [90, 140, 240]),
        (|r| r.terms.eikonal, [230, 210, 70]),
        (|r| r.terms.total(), [240, 240, 240]),
    ];
    if log.is_empty() {
        return img;
    }
    let vals = log.iter().flat_map(|r| series.iter().map(move |(f, _)| f(r))).filter(|v| *v > 0.0 && v.is_finite());
    let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return img;
    }
    let (lo, hi) = (lo.log10().floor(), hi.log10().ceil().max(lo.log10().floor() + 1.0));
    let (w, h) = (width as f64 - 1.0, height as f64 - 1.0);
    let y_of = |v: f64| h - (v.max(1e-30).log10() - lo) / (hi - lo) * h;
    for d in (lo as i32)..=(hi as i32) {
        let y = y_of(10f64.powi(d)).round().clamp(0.0, h) as u32;
        for x in 0..width {
            img.put_pixel(x, y, Rgb([60, 60, 66]));
        }
    }
    let n = log.len().max(2) as f64 - 1.0;
    for (f, c) in series {
        let mut prev: Option<(f64, f64)> = None;
        for (i, r) in log.iter().enumerate() {
            let p = (i as f64 / n * w, y_of(f(r)));
            if let Some(q) = prev {
                line(&mut img, q, p, Rgb(c));
            }
            prev = Some(p);
        }
    }
    img
}

fn line(img: &mut RgbImage, a: (f64, f64), b: (f64, f64), c: Rgb<u8>) {
    let steps = ((b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil() as usize).max(1);
    for s in 0..=steps {
        let t = s as f64 / steps as f64;
        let (x, y) = (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
        if x >= 0.0 && y >= 0.0 && (x as u32) < img.width() && (y as u32) < img.height() {
            img.put_pixel(x as u32, y as u32, c);
        }
    }
}
