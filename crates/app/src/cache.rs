//! An on-disk cache of baked grids, so `collide` bakes A's SDF once per mesh and grid settings.
//! Key: a hash of the mesh's positions and triangles and of the settings. Location:
//! `$LEVELSETS_CACHE`, else `$XDG_CACHE_HOME/levelsets`, else `~/.cache/levelsets`.

use geometry::Mesh;
use geometry::grid::{GridSpec, SdfGrid};
use geometry::io::write_atomic;
use glam::{UVec3, Vec3};
use std::path::PathBuf;

const MAGIC: &[u8; 8] = b"LSGRID01";

/// The cache folder, if any can be named.
pub fn dir() -> Option<PathBuf> {
    if let Some(d) = std::env::var_os("LEVELSETS_CACHE") {
        return Some(PathBuf::from(d));
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        return Some(PathBuf::from(d).join("levelsets"));
    }
    std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache").join("levelsets"))
}

/// FNV-1a over the mesh and the settings.
pub fn key(mesh: &Mesh, settings: &str) -> String {
    let mut h: u64 = 0xcbf29ce484222325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            h ^= b as u64;
            h = h.wrapping_mul(0x100000001b3);
        }
    };
    for p in &mesh.positions {
        for c in p.to_array() {
            eat(&c.to_le_bytes());
        }
    }
    for t in &mesh.triangles {
        for i in t {
            eat(&i.to_le_bytes());
        }
    }
    eat(settings.as_bytes());
    format!("{h:016x}")
}

/// The cached grid for `key`, if present and readable.
pub fn load(key: &str) -> Option<SdfGrid> {
    let bytes = std::fs::read(dir()?.join(format!("{key}.grid"))).ok()?;
    if bytes.len() < 40 || &bytes[..8] != MAGIC {
        return None;
    }
    let f = |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    let u = |o: usize| u32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    let spec =
        GridSpec { origin: Vec3::new(f(8), f(12), f(16)), spacing: f(20), dims: UVec3::new(u(24), u(28), u(32)) };
    let n = spec.len()?;
    let has_vff = u(36) == 1;
    let want = 40 + n * 4 + if has_vff { n * 12 } else { 0 };
    if bytes.len() != want {
        return None;
    }
    let values = (0..n).map(|i| f(40 + 4 * i)).collect();
    let vff = has_vff.then(|| {
        (0..n).map(|i| Vec3::new(f(40 + 4 * n + 12 * i), f(44 + 4 * n + 12 * i), f(48 + 4 * n + 12 * i))).collect()
    });
    Some(SdfGrid { spec, values, vff })
}

/// Stores a grid (best effort: a cache that cannot be written is skipped silently).
pub fn store(key: &str, grid: &SdfGrid) {
    let Some(d) = dir() else { return };
    if std::fs::create_dir_all(&d).is_err() {
        return;
    }
    let s = &grid.spec;
    let mut b = Vec::with_capacity(40 + grid.values.len() * 16);
    b.extend_from_slice(MAGIC);
    for v in [s.origin.x, s.origin.y, s.origin.z, s.spacing] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    for v in [s.dims.x, s.dims.y, s.dims.z, grid.vff.is_some() as u32] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    for v in &grid.values {
        b.extend_from_slice(&v.to_le_bytes());
    }
    if let Some(vff) = &grid.vff {
        for v in vff {
            for c in v.to_array() {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
    }
    let _ = write_atomic(&d.join(format!("{key}.grid")), &b);
}
