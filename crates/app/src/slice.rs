//! Slice pictures of a signed distance grid in the study's colours: outside cyan to blue, inside
//! red, both darker toward zero, the zero contour in black; optionally VFF arrows on top.

use geometry::SdfGrid;
use image::{Rgb, RgbImage};

/// Which plane and where: axis 0/1/2 and the fraction 0..=1 along it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SliceAt {
    /// 0 = x, 1 = y, 2 = z.
    pub axis: usize,
    /// Position along the axis as a fraction of the grid.
    pub t: f32,
}

impl std::str::FromStr for SliceAt {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (a, t) = s.split_once('=').ok_or_else(|| format!("'{s}': expected AXIS=T, e.g. z=0.5"))?;
        let axis = match a.trim() {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            other => return Err(format!("'{s}': axis '{other}' is not x, y or z")),
        };
        let t: f32 = t.trim().parse().map_err(|_| format!("'{s}': '{t}' is not a number"))?;
        if !(0.0..=1.0).contains(&t) {
            return Err(format!("'{s}': the position must be a fraction in [0, 1]"));
        }
        Ok(SliceAt { axis, t })
    }
}

/// The study's colour of φ = `x` on a slice whose largest distances outside and inside are
/// `max_out` and `max_in`: outside blue near the surface toward cyan far away, inside red, both
/// darker toward zero.
pub fn phi_color(x: f32, max_out: f32, max_in: f32) -> [u8; 3] {
    let c = if x >= 0.0 {
        let t = (x / max_out.max(1e-30)).sqrt().min(1.0);
        let b = 0.35 + 0.65 * t;
        [0.0, 255.0 * t * b, 255.0 * b]
    } else {
        let t = (-x / max_in.max(1e-30)).sqrt().min(1.0);
        let b = 0.35 + 0.65 * t;
        [255.0 * b, 40.0 * t * b, 40.0 * t * b]
    };
    c.map(|c: f32| c.round().clamp(0.0, 255.0) as u8)
}

/// Renders the slice, scaled up so its longer side has at least `min_side` pixels.
pub fn render_slice(grid: &SdfGrid, at: SliceAt, min_side: u32) -> RgbImage {
    let d = grid.spec.dims.to_array();
    let layer = ((d[at.axis] - 1) as f32 * at.t).round() as u32;
    // Image axes: the other two grid axes, the second one pointing up.
    let (u_ax, v_ax) = match at.axis {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    };
    let (nu, nv) = (d[u_ax], d[v_ax]);
    let value = |u: u32, v: u32| -> (f32, usize) {
        let mut ijk = [0u32; 3];
        ijk[at.axis] = layer;
        ijk[u_ax] = u;
        ijk[v_ax] = v;
        let idx = grid.spec.index(ijk[0], ijk[1], ijk[2]);
        (grid.values[idx], idx)
    };
    let (mut max_out, mut max_in) = (1e-30f32, 1e-30f32);
    for u in 0..nu {
        for v in 0..nv {
            let (x, _) = value(u, v);
            if x >= 0.0 { max_out = max_out.max(x) } else { max_in = max_in.max(-x) }
        }
    }
    let scale = (min_side / nu.max(nv)).max(1);
    let (w, h) = (nu * scale, nv * scale);
    let mut img = RgbImage::new(w, h);
    // φ at a pixel, bilinear between the slice's samples (pixel centres map to sample space).
    let at = |px: u32, py: u32| -> f32 {
        let u = ((px as f32 + 0.5) / scale as f32 - 0.5).clamp(0.0, (nu - 1) as f32);
        let v = ((h - 1 - py) as f32 + 0.5) / scale as f32 - 0.5;
        let v = v.clamp(0.0, (nv - 1) as f32);
        let (u0, v0) = ((u.floor() as u32).min(nu.saturating_sub(2)), (v.floor() as u32).min(nv.saturating_sub(2)));
        let (fu, fv) = (u - u0 as f32, v - v0 as f32);
        let (a, b) = (value(u0, v0).0, value(u0 + 1, v0).0);
        let (c, d) = (value(u0, v0 + 1).0, value(u0 + 1, v0 + 1).0);
        (a * (1.0 - fu) + b * fu) * (1.0 - fv) + (c * (1.0 - fu) + d * fu) * fv
    };
    // Half a pixel in mesh units: where |φ| is below it, the pixel is on the zero contour.
    let half_pixel = grid.spec.spacing / scale as f32 * 0.75;
    for py in 0..h {
        for px in 0..w {
            let x = at(px, py);
            let c = if x.abs() < half_pixel { [0, 0, 0] } else { phi_color(x, max_out, max_in) };
            img.put_pixel(px, py, Rgb(c));
        }
    }
    if let Some(vff) = &grid.vff {
        // Arrows at every few inside samples, the VFF projected on the slice plane.
        let step = (nu.max(nv) / 24).max(1);
        let len = (step * scale) as f32 * 0.8;
        for u in (0..nu).step_by(step as usize) {
            for v in (0..nv).step_by(step as usize) {
                let (x, idx) = value(u, v);
                if x >= 0.0 {
                    continue;
                }
                let dv = vff[idx].to_array();
                let (du, dvv) = (dv[u_ax], dv[v_ax]);
                let (x0, y0) = ((u * scale + scale / 2) as f32, ((nv - 1 - v) * scale + scale / 2) as f32);
                arrow(&mut img, x0, y0, x0 + du * len, y0 - dvv * len, [255, 255, 255]);
            }
        }
    }
    img
}

fn put(img: &mut RgbImage, x: i64, y: i64, c: [u8; 3]) {
    if x >= 0 && y >= 0 && (x as u32) < img.width() && (y as u32) < img.height() {
        img.put_pixel(x as u32, y as u32, Rgb(c));
    }
}

/// A line from (x0, y0) to (x1, y1) with a small head at the end.
pub fn arrow(img: &mut RgbImage, x0: f32, y0: f32, x1: f32, y1: f32, c: [u8; 3]) {
    line(img, x0, y0, x1, y1, c);
    let (dx, dy) = (x1 - x0, y1 - y0);
    let l = (dx * dx + dy * dy).sqrt();
    if l < 2.0 {
        return;
    }
    let (ux, uy) = (dx / l, dy / l);
    let hl = (l * 0.35).min(8.0);
    for s in [-1.0f32, 1.0] {
        let (hx, hy) = (-ux * 0.866 - s * uy * 0.5, -uy * 0.866 + s * ux * 0.5);
        line(img, x1, y1, x1 + hx * hl, y1 + hy * hl, c);
    }
}

fn line(img: &mut RgbImage, x0: f32, y0: f32, x1: f32, y1: f32, c: [u8; 3]) {
    let n = ((x1 - x0).abs().max((y1 - y0).abs()).ceil() as usize).max(1);
    for s in 0..=n {
        let t = s as f32 / n as f32;
        put(img, (x0 + (x1 - x0) * t).round() as i64, (y0 + (y1 - y0) * t).round() as i64, c);
    }
}
