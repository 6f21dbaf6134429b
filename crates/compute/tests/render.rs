//! The 3D view's renderer on whatever adapter exists (lavapipe in CI): what it draws is where it
//! should be, nearer surfaces hide farther ones whatever the order they are drawn in, and arrows
//! and lines show.

mod common;
use common::gpu;
use compute::render::{Arrow, LineVertex, MeshStyle, MeshVertex, Overlay, Renderer};
use glam::{Mat4, Vec3, Vec4};

/// A square of side 2 in the plane z = `z`, one colour, unlit.
fn square(z: f32, color: [f32; 4]) -> (Vec<MeshVertex>, Vec<[u32; 3]>) {
    let v = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(x, y)| MeshVertex {
        position: [x, y, z],
        normal: [0.0; 3],
        color,
    });
    (v.to_vec(), vec![[0, 1, 2], [0, 2, 3]])
}

/// An orthographic-ish view looking down −z from z = 5 (depth 0..1 over z in 5..−5).
fn camera() -> Mat4 {
    Mat4::from_cols(
        Vec4::new(0.5, 0.0, 0.0, 0.0),
        Vec4::new(0.0, 0.5, 0.0, 0.0),
        Vec4::new(0.0, 0.0, -0.1, 0.0),
        Vec4::new(0.0, 0.0, 0.5, 1.0),
    )
}

fn pixel(px: &[u8], w: u32, x: u32, y: u32) -> [u8; 4] {
    let i = ((y * w + x) * 4) as usize;
    [px[i], px[i + 1], px[i + 2], px[i + 3]]
}

#[test]
fn depth_colours_arrows_and_lines() {
    let Some(ctx) = gpu() else { return };
    let mut r = Renderer::new(&ctx, None);
    let unlit = MeshStyle { unlit: true, ..Default::default() };
    let (rv, rt) = square(1.0, [1.0, 0.0, 0.0, 1.0]);
    let (bv, bt) = square(-1.0, [0.0, 0.0, 1.0, 0.85]);
    let near_red = r.upload(&rv, &rt, unlit);
    // The blue square, larger, behind, drawn second: red wins where they overlap.
    let mut far_blue = r.upload(&bv, &bt, MeshStyle { model: Mat4::from_scale(Vec3::splat(1.5)), ..unlit });
    let overlay = Overlay {
        lines: vec![
            LineVertex { position: [-1.9, -1.9, 2.0], color: [0.0, 1.0, 0.0, 1.0] },
            LineVertex { position: [1.9, -1.9, 2.0], color: [0.0, 1.0, 0.0, 1.0] },
        ],
        arrows: vec![Arrow { start: [0.0, 0.0, 3.0], end: [0.0, 1.5, 3.0], color: [1.0, 1.0, 0.0, 1.0], width: 0.05 }],
    };
    let (w, h) = (200, 200);
    r.draw((w, h), camera(), Vec3::new(0.0, 0.0, 5.0), &[&near_red, &far_blue], &overlay);
    let (_, _, px) = r.read_pixels().unwrap();
    assert_eq!(pixel(&px, w, 120, 120), [255, 0, 0, 255], "the near red square over the far blue one");
    let blue = pixel(&px, w, 170, 30);
    assert!(blue[2] > 200 && blue[0] < 60, "blue where only it is: {blue:?}");
    let bg = pixel(&px, w, 2, 2);
    assert!(bg[0] > 200 && bg[1] > 200 && bg[2] > 200, "background {bg:?}");
    // The arrow along +y from the centre (yellow), the line near the bottom (green).
    let arrow = pixel(&px, w, 100, 100 - 30);
    assert!(arrow[0] > 150 && arrow[1] > 150 && arrow[2] < 80, "arrow {arrow:?}");
    let line = (190..200)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| pixel(&px, w, x, y))
        .filter(|p| p[1] > 150 && p[0] < 80)
        .count();
    assert!(line > 100, "{line} pixels of the green line");
    // Drawn in the other order the picture is the same.
    r.update(&mut far_blue, None, MeshStyle { model: Mat4::from_scale(Vec3::splat(1.5)), ..unlit });
    r.draw((w, h), camera(), Vec3::new(0.0, 0.0, 5.0), &[&far_blue, &near_red], &overlay);
    let (_, _, again) = r.read_pixels().unwrap();
    assert_eq!(pixel(&again, w, 120, 120), [255, 0, 0, 255]);
}
