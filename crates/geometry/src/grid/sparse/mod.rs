//! Narrow-band sparse signed distance grids: the dense grid's samples cut into cubic bricks, only
//! the bricks near the surface stored ([`bake`]), every other brick one sign; lookups and
//! trilinear sampling as on the dense grid, a region made dense, the zero level set
//! ([`SparseGrid::zero_level_set`]) and the `.npz` layout SPEC fixes ([`file`]).
//!
//! Layout: the full grid is a [`GridSpec`] (the one the dense `sdf` makes). Brick c (three brick
//! indices) holds the dense samples c·brick + (i, j, l), 0 ≤ i, j, l < brick, in C order; samples
//! past the grid's dims are padding (the nearest sample's value). `tile_sign` has one entry a
//! brick, bricks along x, y, z in C order: −1 wholly inside, +1 wholly outside, 0 stored.

pub mod bake;
pub mod file;
mod surface;

use super::spec::GridSpec;
use glam::{UVec3, Vec3};

/// The brick edge the bake uses unless told otherwise (OpenVDB's leaf size).
pub const BRICK: u32 = 8;

/// A narrow-band sparse signed distance grid (negative inside).
#[derive(Debug, Clone, PartialEq)]
pub struct SparseGrid {
    /// The full grid the samples belong to.
    pub spec: GridSpec,
    /// Edge of a brick in samples.
    pub brick: u32,
    /// The band's half-width in mesh units: stored samples farther from the surface than this
    /// hold ±band, every stored sample nearer holds the exact signed distance.
    pub band: f32,
    /// Bricks along x, y and z: ⌈dims / brick⌉.
    pub tiles: UVec3,
    /// Per brick, C order: −1 inside, +1 outside, 0 stored.
    pub tile_sign: Vec<i8>,
    /// The stored bricks' indices, in increasing linear order (x slowest).
    pub coords: Vec<UVec3>,
    /// brick³ values per stored brick, in `coords`' order, each brick in C order.
    pub values: Vec<f32>,
    /// Linear brick index of each stored brick (for lookups), `coords`' order.
    keys: Vec<u64>,
}

/// Why the parts of a sparse grid do not make one.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SparseError {
    /// A part's size disagrees with the others.
    #[error("{0}")]
    Shape(String),
}

impl SparseGrid {
    /// The grid from its parts, checking that they agree: `tile_sign` has ⌈dims / brick⌉ entries
    /// of −1, 0 or +1, `coords` are in range, distinct, and exactly the bricks marked 0, and
    /// `values` holds brick³ values each. Coordinates may come in any order (they are sorted).
    pub fn from_parts(
        spec: GridSpec,
        brick: u32,
        band: f32,
        tile_sign: Vec<i8>,
        coords: Vec<UVec3>,
        values: Vec<f32>,
    ) -> Result<SparseGrid, SparseError> {
        let bad = |m: String| Err(SparseError::Shape(m));
        if brick == 0 || brick > 64 {
            return bad(format!("brick must be between 1 and 64, got {brick}"));
        }
        if !(band.is_finite() && band >= 0.0) {
            return bad(format!("band must be a finite number >= 0, got {band}"));
        }
        let tiles = tiles_for(spec.dims, brick);
        let n_tiles = tiles.x as u64 * tiles.y as u64 * tiles.z as u64;
        if tile_sign.len() as u64 != n_tiles {
            return bad(format!("tile_sign has {} entries, the grid has {n_tiles} bricks ({tiles})", tile_sign.len()));
        }
        if let Some(s) = tile_sign.iter().find(|&&s| !(-1..=1).contains(&s)) {
            return bad(format!("tile_sign holds {s}; only -1, 0 and 1 are allowed"));
        }
        let per = (brick as usize).pow(3);
        if values.len() != coords.len() * per {
            return bad(format!(
                "values hold {} numbers, {} bricks of {brick}^3 need {}",
                values.len(),
                coords.len(),
                coords.len() * per
            ));
        }
        if let Some(c) = coords.iter().find(|c| c.cmpge(tiles).any()) {
            return bad(format!("brick {c} lies outside the {tiles} bricks"));
        }
        let key = |c: UVec3| (c.x as u64 * tiles.y as u64 + c.y as u64) * tiles.z as u64 + c.z as u64;
        let mut order: Vec<usize> = (0..coords.len()).collect();
        order.sort_unstable_by_key(|&i| key(coords[i]));
        let keys: Vec<u64> = order.iter().map(|&i| key(coords[i])).collect();
        if keys.windows(2).any(|w| w[0] == w[1]) {
            return bad("a brick is listed twice in coords".into());
        }
        let stored = tile_sign.iter().filter(|&&s| s == 0).count();
        if stored != keys.len() || keys.iter().any(|&k| tile_sign[k as usize] != 0) {
            return bad(format!("coords list {} bricks but tile_sign marks {stored} as stored", keys.len()));
        }
        let sorted = order.windows(2).all(|w| w[0] < w[1]);
        let (coords, values) = if sorted {
            (coords, values)
        } else {
            let c = order.iter().map(|&i| coords[i]).collect();
            let v = order.iter().flat_map(|&i| values[i * per..(i + 1) * per].iter().copied()).collect();
            (c, v)
        };
        Ok(SparseGrid { spec, brick, band, tiles, tile_sign, coords, values, keys })
    }

    /// Number of stored bricks.
    pub fn stored(&self) -> usize {
        self.coords.len()
    }

    /// Linear index of brick `c` (C order over [`SparseGrid::tiles`]).
    #[inline]
    pub fn tile_index(&self, c: UVec3) -> usize {
        (c.x as usize * self.tiles.y as usize + c.y as usize) * self.tiles.z as usize + c.z as usize
    }

    /// The stored brick `c`'s values (brick³, C order), or `None` where it is not stored.
    pub fn brick_values(&self, c: UVec3) -> Option<&[f32]> {
        let k = self.keys.binary_search(&(self.tile_index(c) as u64)).ok()?;
        let per = (self.brick as usize).pow(3);
        Some(&self.values[k * per..(k + 1) * per])
    }

    /// The value of dense sample (i, j, k) (in range): the stored value, or ±band in a brick of
    /// one sign.
    #[inline]
    pub fn value(&self, i: u32, j: u32, k: u32) -> f32 {
        let b = self.brick;
        let c = UVec3::new(i / b, j / b, k / b);
        let s = self.tile_sign[self.tile_index(c)];
        if s != 0 {
            return s as f32 * self.band;
        }
        match self.brick_values(c) {
            Some(v) => v[(((i % b) * b + j % b) * b + k % b) as usize],
            // `from_parts` made every brick marked 0 a stored one.
            None => self.band,
        }
    }

    /// Trilinear φ at `p` (None outside the grid), by the dense grid's rule: the same cell, the
    /// same seven lerps, so in the band the same bits as [`crate::SdfGrid::trilinear`] gives on
    /// the dense bake.
    pub fn sample(&self, p: Vec3) -> Option<f32> {
        let (c, f) = self.cell(p)?;
        Some(lerp7(&self.corners(c.x, c.y, c.z), f).0)
    }

    /// The eight corners of the cell at (i, j, k) (order 000, 001, …, 111 in (di, dj, dk)): one
    /// brick lookup when the cell lies in one brick, as 7 in 8 do.
    #[inline]
    fn corners(&self, i: u32, j: u32, k: u32) -> [f32; 8] {
        let b = self.brick;
        let (li, lj, lk) = (i % b, j % b, k % b);
        if li + 1 < b && lj + 1 < b && lk + 1 < b {
            let c = UVec3::new(i / b, j / b, k / b);
            let s = self.tile_sign[self.tile_index(c)];
            if s != 0 {
                return [s as f32 * self.band; 8];
            }
            if let Some(v) = self.brick_values(c) {
                let at = |di: u32, dj: u32, dk: u32| v[(((li + di) * b + lj + dj) * b + lk + dk) as usize];
                return [
                    at(0, 0, 0),
                    at(0, 0, 1),
                    at(0, 1, 0),
                    at(0, 1, 1),
                    at(1, 0, 0),
                    at(1, 0, 1),
                    at(1, 1, 0),
                    at(1, 1, 1),
                ];
            }
        }
        std::array::from_fn(|n| {
            let n = n as u32;
            self.value(i + (n >> 2), j + ((n >> 1) & 1), k + (n & 1))
        })
    }

    /// The cell of `p`: its lowest sample and the fractions within it (None outside the grid).
    #[inline]
    fn cell(&self, p: Vec3) -> Option<(UVec3, Vec3)> {
        let lk = self.spec.lookup();
        let (base, f) = lk.cell(p.into())?;
        let (ny, nz) = (self.spec.dims.y as usize, self.spec.dims.z as usize);
        Some((UVec3::new((base / (ny * nz)) as u32, ((base / nz) % ny) as u32, (base % nz) as u32), f.into()))
    }

    /// Trilinear φ at `p` and its gradient (per mesh unit) within the cell, None outside the
    /// grid; φ is [`SparseGrid::sample`]'s, bit for bit.
    pub fn sample_gradient(&self, p: Vec3) -> Option<(f32, Vec3)> {
        let (c, f) = self.cell(p)?;
        let v = self.corners(c.x, c.y, c.z);
        let (phi, [c00, c01, c10, c11]) = lerp7(&v, f);
        let l = |a: f32, b: f32, t: f32| a + (b - a) * t;
        let inv = 1.0 / self.spec.spacing;
        let gx = l(c10, c11, f.y) - l(c00, c01, f.y);
        let gy = l(c01 - c00, c11 - c10, f.x);
        let (d00, d01, d10, d11) = (v[1] - v[0], v[3] - v[2], v[5] - v[4], v[7] - v[6]);
        let gz = l(l(d00, d01, f.y), l(d10, d11, f.y), f.x);
        Some((phi, Vec3::new(gx, gy, gz) * inv))
    }

    /// The samples `lo ..= hi` (inclusive, clamped to the grid) as a dense C-order array, with
    /// their dims: φ exact in the band, ±band elsewhere.
    pub fn to_dense(&self, lo: UVec3, hi: UVec3) -> (UVec3, Vec<f32>) {
        let hi = hi.min(self.spec.dims - UVec3::ONE);
        if lo.cmpgt(hi).any() {
            return (UVec3::ZERO, Vec::new());
        }
        let dims = hi - lo + UVec3::ONE;
        let mut out = Vec::with_capacity(dims.x as usize * dims.y as usize * dims.z as usize);
        for i in lo.x..=hi.x {
            for j in lo.y..=hi.y {
                for k in lo.z..=hi.z {
                    out.push(self.value(i, j, k));
                }
            }
        }
        (dims, out)
    }

    /// The layer `index` across `axis` (0 x, 1 y, 2 z) as a dense grid one sample thick, every
    /// `stride`-th sample along the other two axes, with the VFF from φ's gradient (its unit
    /// vector at inside samples, 0 elsewhere): what a slice view draws of a grid too large to
    /// hold densely.
    pub fn layer(&self, axis: usize, index: u32, stride: u32) -> crate::SdfGrid {
        let stride = stride.max(1);
        let d = self.spec.dims.to_array();
        let index = index.min(d[axis] - 1);
        let mut dims = d.map(|n| (n - 1) / stride + 1);
        dims[axis] = 1;
        let mut o = [0u32; 3];
        o[axis] = index;
        let spec = GridSpec {
            origin: self.spec.point(o[0], o[1], o[2]),
            spacing: self.spec.spacing * stride as f32,
            dims: UVec3::from_array(dims),
        };
        let n = dims.iter().map(|&v| v as usize).product();
        let (mut values, mut vff) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for i in 0..dims[0] {
            for j in 0..dims[1] {
                for k in 0..dims[2] {
                    let mut c = [i * stride, j * stride, k * stride];
                    c[axis] = index;
                    let v = self.value(c[0], c[1], c[2]);
                    values.push(v);
                    let p = self.spec.point(c[0], c[1], c[2]);
                    let g = if v < 0.0 {
                        self.sample_gradient(p).map_or(Vec3::ZERO, |(_, g)| g.normalize_or_zero())
                    } else {
                        Vec3::ZERO
                    };
                    vff.push(g);
                }
            }
        }
        crate::SdfGrid { spec, values, vff: Some(vff) }
    }

    /// Bytes the grid holds in memory (and about what its `.npz` takes).
    pub fn bytes(&self) -> usize {
        self.values.len() * 4 + self.coords.len() * 20 + self.tile_sign.len()
    }
}

/// The dense grid's trilinear rule ([`crate::grid::CellLookup::lerp`]'s seven lerps, z then y then
/// x) over corners `v` (order 000, 001, …, 111 in (di, dj, dk)) at fractions `f`, with the four
/// z-lerps it passed through.
#[inline]
fn lerp7(v: &[f32; 8], f: Vec3) -> (f32, [f32; 4]) {
    let l = |a: f32, b: f32, t: f32| a + (b - a) * t;
    let c = [l(v[0], v[1], f.z), l(v[2], v[3], f.z), l(v[4], v[5], f.z), l(v[6], v[7], f.z)];
    (l(l(c[0], c[1], f.y), l(c[2], c[3], f.y), f.x), c)
}

/// Bricks along each axis for `dims` samples: ⌈dims / brick⌉.
pub fn tiles_for(dims: UVec3, brick: u32) -> UVec3 {
    (dims + UVec3::splat(brick - 1)) / brick
}
