//! What the view draws besides the meshes, built on the CPU for the renderer: the meshes'
//! vertices with their colours, the ground grid and axes, the force arrows, the pair's
//! witnesses and contacts, and the slice plane through A's grid with its VFF arrows.

use super::scene::Method;
use super::scene::Scene;
use compute::render::{Arrow, LineVertex, MeshVertex, Overlay};
use geometry::Mesh;
use geometry::smooth::laplacian::{delta_colors, differential_coordinates, norm_quantile};
use glam::Vec3;

/// Per-vertex colours (linear RGBA): A by |δ| when asked, else a warm grey, its vertices
/// inside B dark green; B a cool grey, its vertices inside A light green (the study's
/// colours).
pub fn colours(scene: &Scene) -> (Vec<[f32; 4]>, Vec<[f32; 4]>) {
    const A_BASE: [f32; 4] = [0.82, 0.78, 0.72, 1.0];
    const B_BASE: [f32; 4] = [0.62, 0.68, 0.80, 1.0];
    const LIGHT_GREEN: [f32; 4] = [0.45, 0.95, 0.45, 1.0];
    const DARK_GREEN: [f32; 4] = [0.05, 0.45, 0.10, 1.0];
    let mut a: Vec<[f32; 4]> = match scene.delta_quantile {
        Some(q) => {
            let d = differential_coordinates(&scene.a.positions, &scene.adjacency);
            let scale = norm_quantile(&d, q).max(1e-20);
            delta_colors(&d, scale)
                .iter()
                .map(|c| [c[0] as f32 / 255.0, c[1] as f32 / 255.0, c[2] as f32 / 255.0, 1.0])
                .collect()
        }
        None => vec![A_BASE; scene.a.vertex_count()],
    };
    let mut b = vec![B_BASE; scene.b.vertex_count()];
    let b_in_a = if scene.method == Method::Mesh { &scene.mesh_contact.b_in_a } else { &scene.sdf_contact.b_in_a };
    for &i in b_in_a {
        b[i as usize] = LIGHT_GREEN;
    }
    for &i in &scene.mesh_contact.a_in_b {
        a[i as usize] = DARK_GREEN;
    }
    (a, b)
}

/// The ground grid under A, the axes at its box's corner, and the arrows: per-vertex penalty
/// forces (red, the longest `arrow_scale` of A's diagonal), the total at B's centre (blue), and
/// the VFF on the slice (green) when the scene shows it.
pub fn overlay(scene: &Scene, arrow_scale: f32, show_forces: bool, show_total: bool) -> Overlay {
    let ab = scene.a_original.bounds();
    let mut lines = ground_grid(&ab);
    let diag = ab.diagonal();
    let mut arrows = Vec::new();
    let c = &scene.sdf_contact;
    let largest = c.forces.iter().map(|f| f.length()).fold(0.0f32, f32::max);
    if largest > 0.0 {
        let scale = arrow_scale * diag / largest;
        let width = 0.0025 * diag;
        if show_forces {
            let world = scene.b_world();
            for (&i, f) in c.b_in_a.iter().zip(&c.forces) {
                let p = world[i as usize];
                arrows.push(Arrow {
                    start: p.to_array(),
                    end: (p + *f * scale).to_array(),
                    color: [0.85, 0.15, 0.1, 1.0],
                    width,
                });
            }
        }
        if show_total && c.total.length() > 0.0 {
            let end = c.point + c.total.normalize() * arrow_scale * diag * 2.0;
            arrows.push(Arrow {
                start: c.point.to_array(),
                end: end.to_array(),
                color: [0.1, 0.2, 0.85, 1.0],
                width: 2.5 * width,
            });
        }
    }
    if let (Some(at), true, Some(b)) = (scene.slice, scene.show_vff, &scene.built) {
        arrows.extend(b.sdf.with_slice(at, |g| vff_arrows(g, at)));
    }
    if let Some(r) = scene.pair.as_ref().filter(|_| scene.show_distance) {
        pair_overlay(r, diag, &mut lines, &mut arrows);
    }
    let o = ab.min;
    for (d, col) in
        [(Vec3::X, [0.9, 0.45, 0.45, 1.0]), (Vec3::Y, [0.1, 0.6, 0.1, 1.0]), (Vec3::Z, [0.1, 0.2, 0.8, 1.0])]
    {
        lines.push(LineVertex { position: o.to_array(), color: col });
        lines.push(LineVertex { position: (o + d * 0.25 * diag).to_array(), color: col });
    }
    Overlay { lines, arrows }
}

/// The pair's answer drawn: apart, the witness segment (yellow) between the closest points;
/// crossing, each contact's normal as an arrow of its depth (orange, at least a hundredth of
/// A's diagonal so shallow ones show) and the deepest one wider (magenta).
fn pair_overlay(
    r: &geometry::collide::pair::PairReport,
    diag: f32,
    lines: &mut Vec<LineVertex>,
    arrows: &mut Vec<Arrow>,
) {
    if !r.intersecting {
        let yellow = [0.95, 0.85, 0.1, 1.0];
        lines.push(LineVertex { position: r.closest.a.to_array(), color: yellow });
        lines.push(LineVertex { position: r.closest.b.to_array(), color: yellow });
        return;
    }
    let width = 0.003 * diag;
    for (i, c) in r.contacts.iter().enumerate() {
        let length = c.depth.max(0.01 * diag);
        let deepest = i == 0;
        arrows.push(Arrow {
            start: c.point.to_array(),
            end: (c.point + c.normal * length).to_array(),
            color: if deepest { [0.85, 0.1, 0.85, 1.0] } else { [0.95, 0.5, 0.1, 1.0] },
            width: if deepest { 2.0 * width } else { width },
        });
    }
}

/// The grid samples of a slice as a lattice of unlit triangles coloured by φ.
pub fn slice_plane(g: &geometry::SdfGrid, at: crate::slice::SliceAt) -> (Vec<MeshVertex>, Vec<[u32; 3]>) {
    let (layer, u_ax, v_ax, nu, nv) = slice_axes(g, at);
    let ijk = |u: u32, v: u32| {
        let mut c = [0u32; 3];
        c[at.axis] = layer;
        c[u_ax] = u;
        c[v_ax] = v;
        c
    };
    let (mut max_out, mut max_in) = (1e-30f32, 1e-30f32);
    let mut verts = Vec::with_capacity((nu * nv) as usize);
    for v in 0..nv {
        for u in 0..nu {
            let c = ijk(u, v);
            let x = g.values[g.spec.index(c[0], c[1], c[2])];
            if x >= 0.0 { max_out = max_out.max(x) } else { max_in = max_in.max(-x) }
        }
    }
    for v in 0..nv {
        for u in 0..nu {
            let c = ijk(u, v);
            let x = g.values[g.spec.index(c[0], c[1], c[2])];
            let col = crate::slice::phi_color(x, max_out, max_in).map(|k| k as f32 / 255.0);
            verts.push(MeshVertex {
                position: g.spec.point(c[0], c[1], c[2]).to_array(),
                normal: [0.0; 3],
                color: [col[0], col[1], col[2], 0.85],
            });
        }
    }
    let mut tris = Vec::new();
    for v in 0..nv.saturating_sub(1) {
        for u in 0..nu.saturating_sub(1) {
            let i = v * nu + u;
            tris.push([i, i + 1, i + nu + 1]);
            tris.push([i, i + nu + 1, i + nu]);
        }
    }
    (verts, tris)
}

/// The slice's layer index, its in-plane axes and their sample counts.
fn slice_axes(g: &geometry::SdfGrid, at: crate::slice::SliceAt) -> (u32, usize, usize, u32, u32) {
    let d = g.spec.dims.to_array();
    let layer = ((d[at.axis] - 1) as f32 * at.t).round() as u32;
    let (u_ax, v_ax) = match at.axis {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    };
    (layer, u_ax, v_ax, d[u_ax], d[v_ax])
}

/// The VFF on every few inside samples of the slice, as green arrows of a few samples' length.
fn vff_arrows(g: &geometry::SdfGrid, at: crate::slice::SliceAt) -> Vec<Arrow> {
    let Some(vff) = &g.vff else { return Vec::new() };
    let (layer, u_ax, v_ax, nu, nv) = slice_axes(g, at);
    let step = (nu.max(nv) / 24).max(1);
    let h = g.spec.spacing;
    let mut out = Vec::new();
    for u in (0..nu).step_by(step as usize) {
        for v in (0..nv).step_by(step as usize) {
            let mut c = [0u32; 3];
            c[at.axis] = layer;
            c[u_ax] = u;
            c[v_ax] = v;
            let idx = g.spec.index(c[0], c[1], c[2]);
            if g.values[idx] >= 0.0 {
                continue;
            }
            let p = g.spec.point(c[0], c[1], c[2]);
            let end = p + vff[idx] * (step as f32 * h * 0.8);
            out.push(Arrow {
                start: p.to_array(),
                end: end.to_array(),
                color: [0.1, 0.65, 0.2, 1.0],
                width: 0.12 * h * step as f32,
            });
        }
    }
    out
}

/// A and B's box together, for fitting the camera.
pub fn view_bounds(s: &Scene) -> geometry::Bounds {
    let ab = s.a_original.bounds();
    s.b_world().iter().fold(ab, |b, p| b.grow(*p))
}

/// Area-weighted vertex normals and the given colours.
pub fn mesh_vertices(m: &Mesh, colors: &[[f32; 4]]) -> Vec<MeshVertex> {
    let mut n = vec![Vec3::ZERO; m.vertex_count()];
    for t in 0..m.triangle_count() {
        let [a, b, c] = m.corners(t);
        let f = (b - a).cross(c - a);
        for &i in &m.triangles[t] {
            n[i as usize] += f;
        }
    }
    m.positions
        .iter()
        .zip(&n)
        .zip(colors)
        .map(|((p, n), c)| MeshVertex { position: p.to_array(), normal: n.normalize_or_zero().to_array(), color: *c })
        .collect()
}

/// A ground grid under `b` (at its lowest y), ten cells a side over twice its footprint.
pub fn ground_grid(b: &geometry::Bounds) -> Vec<LineVertex> {
    let c = b.centre();
    let half = b.size().x.max(b.size().z);
    let y = b.min.y;
    let color = [0.55, 0.57, 0.6, 1.0];
    let mut v = Vec::new();
    for k in 0..=10 {
        let t = -half + 2.0 * half * k as f32 / 10.0;
        for (p, q) in [
            (Vec3::new(c.x + t, y, c.z - half), Vec3::new(c.x + t, y, c.z + half)),
            (Vec3::new(c.x - half, y, c.z + t), Vec3::new(c.x + half, y, c.z + t)),
        ] {
            v.push(LineVertex { position: p.to_array(), color });
            v.push(LineVertex { position: q.to_array(), color });
        }
    }
    v
}
