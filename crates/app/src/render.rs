//! A small software rasterizer for headless pictures: orthographic view, z-buffer, Gouraud
//! shading from area-weighted vertex normals, per-vertex colours, 2× supersampling.

use geometry::Mesh;
use glam::{Mat3, Vec3};
use image::{Rgb, RgbImage};

/// How to look at the mesh.
#[derive(Debug, Clone, Copy)]
pub struct View {
    /// Rotation about the vertical axis, degrees.
    pub yaw: f32,
    /// Rotation about the horizontal axis, degrees.
    pub pitch: f32,
    /// Output size in pixels.
    pub width: u32,
    /// Output size in pixels.
    pub height: u32,
}

/// Renders `mesh` with one colour per vertex (`colors`, or light grey) on a white background.
pub fn render(mesh: &Mesh, colors: Option<&[[u8; 3]]>, view: View) -> RgbImage {
    let ss = 2u32;
    let (w, h) = (view.width * ss, view.height * ss);
    let rot = Mat3::from_rotation_x(view.pitch.to_radians()) * Mat3::from_rotation_y(view.yaw.to_radians());
    let b = mesh.bounds();
    let c = b.centre();
    let pts: Vec<Vec3> = mesh.positions.iter().map(|p| rot * (*p - c)).collect();
    let ext = pts.iter().fold(Vec3::ZERO, |m, p| m.max(p.abs()));
    let scale = 0.92 * (w as f32 / (2.0 * ext.x.max(1e-30))).min(h as f32 / (2.0 * ext.y.max(1e-30)));
    let screen: Vec<Vec3> =
        pts.iter().map(|p| Vec3::new(w as f32 * 0.5 + p.x * scale, h as f32 * 0.5 - p.y * scale, p.z)).collect();
    let mut normals = vec![Vec3::ZERO; pts.len()];
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| pts[i as usize]);
        let n = (b - a).cross(c - a);
        for &i in t {
            normals[i as usize] += n;
        }
    }
    let light = Vec3::new(-0.4, 0.5, 1.0).normalize();
    let shade: Vec<Vec3> = normals
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let base = colors.map_or(Vec3::splat(200.0), |c| Vec3::new(c[i][0] as f32, c[i][1] as f32, c[i][2] as f32));
            // Two-sided lighting so open meshes show their insides.
            let d = n.normalize_or_zero().dot(light).abs();
            base * (0.25 + 0.75 * d)
        })
        .collect();
    let mut depth = vec![f32::NEG_INFINITY; (w * h) as usize];
    let mut color = vec![Vec3::splat(255.0); (w * h) as usize];
    for t in &mesh.triangles {
        let [i0, i1, i2] = t.map(|i| i as usize);
        let (p0, p1, p2) = (screen[i0], screen[i1], screen[i2]);
        let area = (p1.x - p0.x) * (p2.y - p0.y) - (p1.y - p0.y) * (p2.x - p0.x);
        if area.abs() < 1e-12 {
            continue;
        }
        let (x0, x1) = (
            p0.x.min(p1.x).min(p2.x).floor().max(0.0) as u32,
            p0.x.max(p1.x).max(p2.x).ceil().min(w as f32 - 1.0) as u32,
        );
        let (y0, y1) = (
            p0.y.min(p1.y).min(p2.y).floor().max(0.0) as u32,
            p0.y.max(p1.y).max(p2.y).ceil().min(h as f32 - 1.0) as u32,
        );
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
                let w0 = ((p1.x - px) * (p2.y - py) - (p1.y - py) * (p2.x - px)) / area;
                let w1 = ((p2.x - px) * (p0.y - py) - (p2.y - py) * (p0.x - px)) / area;
                let w2 = 1.0 - w0 - w1;
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                let z = w0 * p0.z + w1 * p1.z + w2 * p2.z;
                let k = (y * w + x) as usize;
                if z > depth[k] {
                    depth[k] = z;
                    color[k] = shade[i0] * w0 + shade[i1] * w1 + shade[i2] * w2;
                }
            }
        }
    }
    let mut img = RgbImage::new(view.width, view.height);
    for y in 0..view.height {
        for x in 0..view.width {
            let mut acc = Vec3::ZERO;
            for dy in 0..ss {
                for dx in 0..ss {
                    acc += color[((y * ss + dy) * w + x * ss + dx) as usize];
                }
            }
            let a = acc / (ss * ss) as f32;
            img.put_pixel(x, y, Rgb([a.x, a.y, a.z].map(|c| c.round().clamp(0.0, 255.0) as u8)));
        }
    }
    img
}
