//! An on-disk cache of baked grids, so `collide` bakes A's SDF once per mesh and grid settings.
//!
//! Key: a hash of the mesh's positions and triangles and of the settings. Location:
//! `$LEVELSETS_CACHE`, else `$XDG_CACHE_HOME/levelsets`, else `~/.cache/levelsets`. Bounded:
//! after each store the least recently used grids (by modification time, refreshed on every
//! hit) are removed until the folder holds at most `$LEVELSETS_CACHE_MAX` (a size such as
//! `512M`; default 2 GiB). Every file ends with a CRC-32 of the rest: a file that is truncated,
//! corrupt or of another format is never trusted, but removed and rebuilt.

use crate::memory::parse_bytes;
use geometry::Mesh;
use geometry::grid::{GridSpec, SdfGrid};
use glam::{UVec3, Vec3};
use std::path::{Path, PathBuf};
use std::time::SystemTime;

const MAGIC: &[u8; 8] = b"LSGRID02";
/// Magic, origin, spacing, dims and the VFF flag.
const HEADER: usize = 40;
/// The default bound on the cache folder's size.
pub const DEFAULT_MAX_BYTES: u64 = 2 << 30;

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

/// The bound on the folder's size: `$LEVELSETS_CACHE_MAX`, else [`DEFAULT_MAX_BYTES`]. An
/// unreadable value is an error the caller reports.
pub fn max_bytes() -> Result<u64, String> {
    match std::env::var("LEVELSETS_CACHE_MAX") {
        Ok(s) => parse_bytes(&s).map_err(|e| format!("LEVELSETS_CACHE_MAX: {e}")),
        Err(_) => Ok(DEFAULT_MAX_BYTES),
    }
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

/// The grid stored under `key` in the cache folder, saying on stderr (unless `quiet`) when a
/// corrupt file was found and is being rebuilt.
pub fn load(key: &str, quiet: bool) -> Option<SdfGrid> {
    match load_from(&dir()?, key) {
        Lookup::Hit(g) => Some(g),
        Lookup::Miss => None,
        Lookup::Corrupt(path) => {
            if !quiet {
                eprintln!("cache: {} failed its checksum; rebuilding it", path.display());
            }
            None
        }
    }
}

/// Stores `grid` under `key` in the cache folder, bounded by `max_bytes` ([`max_bytes`]).
pub fn store(key: &str, grid: &SdfGrid, max_bytes: u64) {
    if let Some(d) = dir() {
        store_in(&d, key, grid, max_bytes);
    }
}

/// What a look-up found.
#[derive(Debug)]
pub enum Lookup {
    /// A sound grid.
    Hit(SdfGrid),
    /// No grid under that key.
    Miss,
    /// A file was there but failed its check (removed; the caller rebuilds and may say so).
    Corrupt(PathBuf),
}

/// The grid stored under `key` in `dir`. A hit refreshes the file's time (least recently used
/// goes first); a file that fails its checks is removed.
pub fn load_from(dir: &Path, key: &str) -> Lookup {
    let path = dir.join(format!("{key}.grid"));
    let Ok(bytes) = std::fs::read(&path) else { return Lookup::Miss };
    match decode(&bytes) {
        Some(grid) => {
            if let Ok(f) = std::fs::File::options().append(true).open(&path) {
                let _ = f.set_modified(SystemTime::now());
            }
            Lookup::Hit(grid)
        }
        None => {
            let _ = std::fs::remove_file(&path);
            Lookup::Corrupt(path)
        }
    }
}

/// Stores `grid` under `key` in `dir`, then trims the folder to `max_bytes` (best effort: a
/// cache that cannot be written is skipped). The file goes through a temporary file and a
/// rename, so a reader never sees half of it.
pub fn store_in(dir: &Path, key: &str, grid: &SdfGrid, max_bytes: u64) {
    if std::fs::create_dir_all(dir).is_err() {
        return;
    }
    let bytes = encode(grid);
    if bytes.len() as u64 > max_bytes {
        return;
    }
    if crate::output::write_output(&dir.join(format!("{key}.grid")), &bytes).is_ok() {
        trim(dir, max_bytes);
    }
}

/// Removes the least recently used `.grid` files of `dir` until the rest take at most
/// `max_bytes`.
fn trim(dir: &Path, max_bytes: u64) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let mut files: Vec<(SystemTime, u64, PathBuf)> = entries
        .flatten()
        .filter(|e| e.path().extension().is_some_and(|x| x == "grid"))
        .filter_map(|e| {
            let m = e.metadata().ok()?;
            Some((m.modified().unwrap_or(SystemTime::UNIX_EPOCH), m.len(), e.path()))
        })
        .collect();
    let mut total: u64 = files.iter().map(|f| f.1).sum();
    files.sort();
    for (_, len, path) in files {
        if total <= max_bytes {
            break;
        }
        if std::fs::remove_file(&path).is_ok() {
            total -= len;
        }
    }
}

/// The file's bytes: header, φ, the VFF when present, then the CRC-32 of all before it.
fn encode(grid: &SdfGrid) -> Vec<u8> {
    let s = &grid.spec;
    let mut b = Vec::with_capacity(HEADER + grid.values.len() * 16 + 4);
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
    let crc = crc32fast::hash(&b);
    b.extend_from_slice(&crc.to_le_bytes());
    b
}

/// The grid in `bytes`, or `None` unless the magic, the sizes and the checksum all agree.
fn decode(bytes: &[u8]) -> Option<SdfGrid> {
    if bytes.len() < HEADER + 4 || &bytes[..8] != MAGIC {
        return None;
    }
    let (body, crc) = bytes.split_at(bytes.len() - 4);
    if crc32fast::hash(body).to_le_bytes() != crc {
        return None;
    }
    let f = |o: usize| f32::from_le_bytes([body[o], body[o + 1], body[o + 2], body[o + 3]]);
    let u = |o: usize| u32::from_le_bytes([body[o], body[o + 1], body[o + 2], body[o + 3]]);
    let spec =
        GridSpec { origin: Vec3::new(f(8), f(12), f(16)), spacing: f(20), dims: UVec3::new(u(24), u(28), u(32)) };
    let n = spec.len()?;
    let has_vff = match u(36) {
        0 => false,
        1 => true,
        _ => return None,
    };
    let want = n.checked_mul(if has_vff { 16 } else { 4 })?.checked_add(HEADER)?;
    if body.len() != want {
        return None;
    }
    let values = (0..n).map(|i| f(HEADER + 4 * i)).collect();
    let at = HEADER + 4 * n;
    let vff =
        has_vff.then(|| (0..n).map(|i| Vec3::new(f(at + 12 * i), f(at + 4 + 12 * i), f(at + 8 + 12 * i))).collect());
    Some(SdfGrid { spec, values, vff })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: u32, vff: bool) -> SdfGrid {
        let spec = GridSpec { origin: Vec3::new(-1.0, 0.5, 2.0), spacing: 0.25, dims: UVec3::new(n, n + 1, n + 2) };
        let len = spec.len().unwrap();
        let values = (0..len).map(|i| i as f32 * 0.5 - 3.0).collect();
        SdfGrid { spec, values, vff: vff.then(|| (0..len).map(|i| Vec3::splat(i as f32)).collect()) }
    }

    #[test]
    fn round_trip_and_every_corruption_is_caught() {
        for vff in [false, true] {
            let g = grid(5, vff);
            let bytes = encode(&g);
            assert_eq!(decode(&bytes), Some(g.clone()));
            // Truncated anywhere, one bit flipped anywhere, or a byte added: never trusted.
            for cut in [0, 7, 8, HEADER, bytes.len() / 2, bytes.len() - 1] {
                assert_eq!(decode(&bytes[..cut]), None, "truncated at {cut}");
            }
            for at in (0..bytes.len()).step_by(7) {
                let mut b = bytes.clone();
                b[at] ^= 1 << (at % 8);
                assert_eq!(decode(&b), None, "bit flipped in byte {at}");
            }
            let mut longer = bytes.clone();
            longer.push(0);
            assert_eq!(decode(&longer), None);
        }
    }

    #[test]
    fn corrupt_files_are_removed_and_reported() {
        let d = tempfile::tempdir().unwrap();
        store_in(d.path(), "k", &grid(4, true), DEFAULT_MAX_BYTES);
        assert!(matches!(load_from(d.path(), "k"), Lookup::Hit(_)));
        let path = d.path().join("k.grid");
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 10]).unwrap();
        assert!(matches!(load_from(d.path(), "k"), Lookup::Corrupt(_)));
        assert!(!path.exists(), "a corrupt file is removed");
        assert!(matches!(load_from(d.path(), "k"), Lookup::Miss));
    }

    #[test]
    fn the_least_recently_used_go_first_under_the_bound() {
        let d = tempfile::tempdir().unwrap();
        let one = encode(&grid(6, false)).len() as u64;
        let set_age = |k: &str, secs: u64| {
            let f = std::fs::File::options().append(true).open(d.path().join(format!("{k}.grid"))).unwrap();
            f.set_modified(SystemTime::UNIX_EPOCH + std::time::Duration::from_secs(secs)).unwrap();
        };
        for (k, age) in [("a", 100), ("b", 200), ("c", 300)] {
            store_in(d.path(), k, &grid(6, false), 10 * one);
            set_age(k, age);
        }
        // A hit makes "a" the most recent; storing "d" under a bound of three drops "b".
        assert!(matches!(load_from(d.path(), "a"), Lookup::Hit(_)));
        store_in(d.path(), "d", &grid(6, false), 3 * one);
        let left: Vec<bool> =
            ["a", "b", "c", "d"].iter().map(|k| d.path().join(format!("{k}.grid")).exists()).collect();
        assert_eq!(left, [true, false, true, true]);
        // A grid larger than the whole bound is not stored at all.
        store_in(d.path(), "e", &grid(6, false), one / 2);
        assert!(!d.path().join("e.grid").exists());
    }
}
