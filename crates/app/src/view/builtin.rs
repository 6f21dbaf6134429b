//! The built-in shapes, compiled into the binary so that the window and `render` work from any
//! folder: armadillo, sphere, cube and suzanne (the repository's assets).

use geometry::Mesh;
use geometry::io::{Format, parse_mesh};

const ARMADILLO: &[u8] = include_bytes!("../../../../assets/armadillo.off");
const SPHERE: &[u8] = include_bytes!("../../../../assets/sphere_642.obj");
const CUBE: &[u8] = include_bytes!("../../../../assets/cube.off");
const SUZANNE: &[u8] = include_bytes!("../../../../assets/suzanne.obj");

/// The built-in sphere's box centre and the largest distance of a vertex from it (to scale it
/// to a radius); `None` for other names.
pub fn builtin_radius(name: &str) -> Option<(glam::Vec3, f32)> {
    static RADIUS: std::sync::OnceLock<Option<(glam::Vec3, f32)>> = std::sync::OnceLock::new();
    if name != "sphere" {
        return None;
    }
    *RADIUS.get_or_init(|| {
        let m = builtin("sphere")?;
        let c = m.bounds().centre();
        Some((c, m.positions.iter().map(|p| p.distance(c)).fold(0.0, f32::max)))
    })
}

/// A built-in shape by name: armadillo, sphere, cube or suzanne.
pub fn builtin(name: &str) -> Option<Mesh> {
    let (bytes, format) = match name {
        "armadillo" => (ARMADILLO, Format::Off),
        "sphere" => (SPHERE, Format::Obj),
        "cube" => (CUBE, Format::Off),
        "suzanne" => (SUZANNE, Format::Obj),
        _ => return None,
    };
    parse_mesh(bytes, format).ok()
}
