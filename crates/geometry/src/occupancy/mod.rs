//! A classification grid over a closed mesh's box: every cell is inside, outside, or meets the
//! surface. A point in a surface-free cell is answered by one byte load; a point in a cell the
//! surface passes through by the few triangles in that cell (`local`).
//!
//! Why it is exact: a cell is marked as meeting the surface when any triangle touches its closed
//! box (padded a little against rounding), so an unmarked cell and the face it shares with an
//! unmarked neighbour hold no surface point, and ray parity — constant away from a closed
//! surface — is the same all over a face-connected region of unmarked cells. Each region takes
//! its answer from one parity query at one cell's centre.
//!
//! Open meshes (inside where the winding number w > ½) get the grid too, though w varies off the
//! surface: its gradient is the Biot–Savart field of the mesh's boundary curve (interior edges,
//! traversed both ways, cancel), so |∇w(p)| ≤ Σₑ |eₑ| / (4π dₑ(p)²) over the boundary edges e at
//! distance dₑ. A surface-free cell whose centre's w, minus that bound times the cell's radius,
//! stays clear of ½ by more than the hierarchical evaluation's error is decided whole.

mod clearance;
mod local;

use crate::bvh::MeshBvh;
use crate::grid::truncate;
use crate::mesh::Bounds;
use crate::query::triangle_box::triangle_overlaps_box;
use crate::sign::parity::inside_by_parity;
use crate::sign::winding::{AMBIGUOUS, WindingTree};
use glam::{IVec3, Vec3, Vec3A};
use rayon::prelude::*;
use std::collections::HashMap;

const OUTSIDE: u8 = 0;
const INSIDE: u8 = 1;
/// The surface passes through the cell (or, for winding numbers, the bound cannot decide it).
const SURFACE: u8 = 2;
const UNKNOWN: u8 = 3;
/// A cell's byte: its state in these bits, its [`clearance`] above them.
const STATE: u8 = 3;

/// Most cells of a winding-number grid (each costs one hierarchical evaluation to build).
pub const MAX_WINDING_CELLS: usize = 1 << 18;
/// Most (cell, boundary edge) pairs the winding-number grid's bounds may cost to build.
const MAX_WINDING_WORK: usize = 200_000_000;

/// Cells per triangle the automatic resolution aims at (bounded by [`MIN_CELLS`], [`MAX_CELLS`]).
/// Points near the surface cost a local test, so their number falls with the cell size: on the
/// mesh method's cube_7526-in-armadillo query, 32 → 64 took 37 → 28 µs and, after other
/// changes, 64 → 128 took 22.7 → 19.5 µs, for a build of 0.16 → 0.21 → 0.29 s (both meshes)
/// and about 25 MB more memory at 128 than at 64.
const CELLS_PER_TRIANGLE: usize = 128;
/// Cells along each side of the blocks a winding-number grid decides whole.
const BLOCK: usize = 4;

/// Fewest cells of an automatic grid.
pub const MIN_CELLS: usize = 1 << 15;
/// Most cells of an automatic grid (one byte each: 8 MiB).
pub const MAX_CELLS: usize = 1 << 23;

/// A cell the surface passes through, as [`Occupancy::classify_or_cell`] located it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceCell {
    /// The cell's (i, j, k) as floats.
    index: Vec3A,
    /// Its index in the grid (x fastest).
    cell: u32,
}

/// Inside/outside/surface cells over a closed mesh's box (see the module's comment).
#[derive(Debug, Clone)]
pub struct Occupancy {
    /// The box's corners (SIMD lanes for the per-point test).
    min: Vec3A,
    max: Vec3A,
    /// dims − 1 per axis: the last cell.
    last: IVec3,
    origin: Vec3A,
    /// Cells per unit length along each axis.
    inv_cell: Vec3A,
    /// Cell size along each axis.
    cell: Vec3A,
    dims: [usize; 3],
    /// Per cell: the state (`cell & STATE`) and the clearance (`cell >> 2`).
    cells: Vec<u8>,
    /// The surface cells' triangles and reference answers.
    local: local::Local,
}

impl Occupancy {
    /// The grid for a closed mesh's BVH and box, about `CELLS_PER_TRIANGLE` cells per
    /// triangle with near-cubic cells. Costs one pass over the triangles, one over the cells and
    /// one parity query per connected region of surface-free cells.
    pub fn new(bvh: &MeshBvh, bounds: &Bounds) -> Occupancy {
        let target = (bvh.triangles.len() * CELLS_PER_TRIANGLE).clamp(MIN_CELLS, MAX_CELLS);
        Self::with_cells(bvh, bounds, target)
    }

    /// As [`Occupancy::new`] with about `target` cells.
    pub fn with_cells(bvh: &MeshBvh, bounds: &Bounds, target: usize) -> Occupancy {
        let (mut occ, pairs) = Self::marked(bvh, bounds, target);
        occ.fill(bvh);
        occ.local = local::Local::for_parity(&occ, bvh, pairs);
        occ.add_clearance();
        occ
    }

    /// The grid for a mesh whose inside is w > ½ (any mesh: open, non-manifold, self-crossing),
    /// with `tree` built on `bvh`: about 512 cells per triangle, at most [`MAX_WINDING_CELLS`]
    /// (fine cells leave fewer points near the boundary undecided: on suzanne 4× the cells
    /// halved them). `None` when the mesh's boundary is so long that bounding the cells would
    /// cost more than it saves.
    pub fn for_winding(bvh: &MeshBvh, tree: &WindingTree, bounds: &Bounds) -> Option<Occupancy> {
        Self::for_winding_with_cells(bvh, tree, bounds, MAX_WINDING_CELLS)
    }

    /// As [`Occupancy::for_winding`] with at most `max_cells` cells (each costs about one
    /// hierarchical evaluation to build).
    pub fn for_winding_with_cells(
        bvh: &MeshBvh,
        tree: &WindingTree,
        bounds: &Bounds,
        max_cells: usize,
    ) -> Option<Occupancy> {
        let edges = boundary_edges(bvh);
        let target = (bvh.triangles.len() * 4 * CELLS_PER_TRIANGLE)
            .clamp(MIN_CELLS, max_cells.max(MIN_CELLS))
            .min(MAX_WINDING_WORK / edges.len().max(1));
        if target < MIN_CELLS / 8 {
            return None;
        }
        let (mut occ, pairs) = Self::marked(bvh, bounds, target);
        let radius = occ.radius();
        let [nx, ny, _] = occ.dims;
        let (origin, cell) = (occ.origin, occ.cell);
        let blocks = occ.surface_free_blocks(bvh, tree, &edges);
        let [bx, by, _] = occ.dims.map(|n| n.div_ceil(BLOCK));
        occ.cells.par_iter_mut().enumerate().with_min_len(64).for_each(|(idx, c)| {
            if *c == SURFACE {
                return;
            }
            let (i, j, k) = (idx % nx, (idx / nx) % ny, idx / (nx * ny));
            if let Some(state) = blocks[(k / BLOCK * by + j / BLOCK) * bx + i / BLOCK] {
                *c = state;
                return;
            }
            let centre = origin + (Vec3A::new(i as f32, j as f32, k as f32) + 0.5) * cell;
            *c = SURFACE;
            let slope = winding_slope(&edges, centre, radius);
            let spread = radius * slope + AMBIGUOUS;
            if spread >= 0.5 {
                return;
            }
            if let Some(inside) = clears_half(tree.winding_number(bvh, centre.into()), spread) {
                *c = if inside { INSIDE } else { OUTSIDE };
            }
        });
        occ.local = local::Local::for_winding(&occ, bvh, tree, &edges, pairs);
        occ.add_clearance();
        Some(occ)
    }

    /// Per block of [`BLOCK`]³ cells (x fastest), the state every cell in it has when one
    /// evaluation at its centre decides the whole block: it holds no surface cell (so w is
    /// smooth across it, its cells' padded boxes being clear of every triangle) and w there is
    /// farther from ½ than the slope bound from the boundary edges times the block's radius, plus
    /// the evaluation's error. On a closed mesh the bound is 0 (w is constant off the surface),
    /// so every surface-free block is decided; on an open one, those far from the boundary.
    fn surface_free_blocks(&self, bvh: &MeshBvh, tree: &WindingTree, edges: &[(Vec3A, Vec3A, f32)]) -> Vec<Option<u8>> {
        let [nx, ny, nz] = self.dims;
        let [bx, by, bz] = self.dims.map(|n| n.div_ceil(BLOCK));
        (0..bx * by * bz)
            .into_par_iter()
            .map(|b| {
                let lo = [b % bx, (b / bx) % by, b / (bx * by)].map(|v| v * BLOCK);
                let hi = [(lo[0] + BLOCK).min(nx), (lo[1] + BLOCK).min(ny), (lo[2] + BLOCK).min(nz)];
                for k in lo[2]..hi[2] {
                    for j in lo[1]..hi[1] {
                        let row = (k * ny + j) * nx;
                        if self.cells[row + lo[0]..row + hi[0]].contains(&SURFACE) {
                            return None;
                        }
                    }
                }
                let corner = |v: [usize; 3]| Vec3A::new(v[0] as f32, v[1] as f32, v[2] as f32) * self.cell;
                let (a, z) = (self.origin + corner(lo), self.origin + corner(hi));
                let centre = (a + z) * 0.5;
                // The block's half diagonal with the cells' padding factor (see `radius`).
                let radius = ((z - a) * 0.5025).length();
                let spread = radius * winding_slope(edges, centre, radius) + AMBIGUOUS;
                if spread >= 0.5 {
                    return None;
                }
                clears_half(tree.winding_number(bvh, centre.into()), spread)
                    .map(|inside| if inside { INSIDE } else { OUTSIDE })
            })
            .collect()
    }

    /// Half the cell's diagonal plus the marking's padding: how far from its centre a point the
    /// cell answers for can be.
    fn radius(&self) -> f32 {
        (self.cell * 0.5025).length()
    }

    /// The centre of cell `idx`.
    fn centre(&self, idx: usize) -> Vec3A {
        let [nx, ny, _] = self.dims;
        let (i, j, k) = (idx % nx, (idx / nx) % ny, idx / (nx * ny));
        self.origin + (Vec3A::new(i as f32, j as f32, k as f32) + 0.5) * self.cell
    }

    /// An empty grid of about `target` near-cubic cells over `bounds` with the surface's cells
    /// marked, and the (cell, leaf-order triangle) pairs that marked them.
    fn marked(bvh: &MeshBvh, bounds: &Bounds, target: usize) -> (Occupancy, Vec<(u32, u32)>) {
        let size = bounds.size().max(Vec3::splat(f32::MIN_POSITIVE));
        let side = bounds.cell_side(target).max(size.max_element() / 1024.0);
        let dims = (size / side).ceil().clamp(Vec3::ONE, Vec3::splat(1024.0)).as_uvec3();
        let dims = [dims.x as usize, dims.y as usize, dims.z as usize];
        let cell = size / Vec3::new(dims[0] as f32, dims[1] as f32, dims[2] as f32);
        let mut occ = Occupancy {
            min: bounds.min.into(),
            max: bounds.max.into(),
            last: IVec3::new(dims[0] as i32 - 1, dims[1] as i32 - 1, dims[2] as i32 - 1),
            origin: bounds.min.into(),
            inv_cell: (Vec3::ONE / cell).into(),
            cell: cell.into(),
            dims,
            cells: vec![UNKNOWN; dims[0] * dims[1] * dims[2]],
            local: local::Local::default(),
        };
        let pairs = occ.mark_surface(bvh);
        (occ, pairs)
    }

    /// Cells along x, y and z.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// Fraction of cells the surface passes through.
    pub fn surface_fraction(&self) -> f64 {
        self.cells.iter().filter(|&&c| c & STATE == SURFACE).count() as f64 / self.cells.len() as f64
    }

    /// `Some(inside)` when `p`'s cell holds no surface (outside the box: `Some(false)`), `None`
    /// when the surface passes through it.
    #[inline(always)]
    pub fn classify(&self, p: impl Into<Vec3A>) -> Option<bool> {
        match self.locate(p.into()) {
            None => Some(false),
            Some(c) => Self::answer(self.cells[c]),
        }
    }

    /// Whether `p` is inside, from its cell or, in a cell the surface passes through, from the
    /// cell's triangles and its reference answer; `None` when neither decides (the caller then
    /// asks the whole mesh). `bvh` must be the one the grid was built on.
    #[inline]
    pub fn decide(&self, bvh: &MeshBvh, p: impl Into<Vec3A>) -> Option<bool> {
        let p = p.into();
        match self.classify_or_cell(p) {
            Ok(inside) => Some(inside),
            Err(cell) => self.decide_in(bvh, cell, p),
        }
    }

    /// [`Occupancy::classify`], or the surface cell `p` lies in, to hand to
    /// [`Occupancy::decide_in`] without locating `p` again.
    #[inline(always)]
    pub fn classify_or_cell(&self, p: Vec3A) -> Result<bool, SurfaceCell> {
        let Some((c, index)) = self.locate_index(p) else { return Ok(false) };
        Self::answer(self.cells[c]).ok_or(SurfaceCell { index, cell: c as u32 })
    }

    /// [`Occupancy::decide`] for a point of the surface cell `cell` (from
    /// [`Occupancy::classify_or_cell`] on the same point).
    #[inline]
    pub fn decide_in(&self, bvh: &MeshBvh, cell: SurfaceCell, p: Vec3A) -> Option<bool> {
        // The centre from the cell's indices as floats (as `centre` computes it, without its
        // integer divisions).
        self.local.decide(bvh, cell.cell as usize, self.origin + (cell.index + 0.5) * self.cell, p)
    }

    /// `Some(inside)` when every point of the box `centre ± half` has that answer because the
    /// box misses the grid (outside) or fits in the surface-free block around its centre's cell
    /// (see `clearance`); `None` when this cannot tell.
    #[inline(always)]
    pub fn classify_box(&self, centre: Vec3A, half: Vec3A) -> Option<bool> {
        let (lo, hi) = (centre - half, centre + half);
        if (hi.cmplt(self.min) | lo.cmpgt(self.max)).any() {
            return Some(false);
        }
        if !(centre.cmpge(self.min) & centre.cmple(self.max)).all() {
            return None;
        }
        let ([i, j, k], index) = truncate((centre - self.origin) * self.inv_cell, self.last);
        let cell = self.cells[((k * self.dims[1] as i32 + j) * self.dims[0] as i32 + i) as usize];
        let inside = Self::answer(cell)?;
        // The block spans cells index ± m. The marking's padding keeps the surface a thousandth
        // of a cell clear of it, far more than the rounding in the box or the cell index.
        let m = Vec3A::splat((cell >> 2) as f32);
        let block_lo = self.origin + (index - m) * self.cell;
        let block_hi = self.origin + (index + m + 1.0) * self.cell;
        (lo.cmpge(block_lo) & hi.cmple(block_hi)).all().then_some(inside)
    }

    /// Packs each cell's clearance above its state (once the states are final).
    fn add_clearance(&mut self) {
        let cl = clearance::clearance(self.dims, |c| self.cells[c] & STATE == SURFACE);
        for (c, m) in self.cells.iter_mut().zip(cl) {
            *c |= m << 2;
        }
    }

    #[inline(always)]
    fn answer(cell: u8) -> Option<bool> {
        match cell & STATE {
            OUTSIDE => Some(false),
            INSIDE => Some(true),
            _ => None,
        }
    }

    /// The index of `p`'s cell, `None` outside the box.
    #[inline(always)]
    fn locate(&self, p: Vec3A) -> Option<usize> {
        self.locate_index(p).map(|(c, _)| c)
    }

    /// [`Occupancy::locate`] with the cell's (i, j, k) as floats.
    #[inline(always)]
    fn locate_index(&self, p: Vec3A) -> Option<(usize, Vec3A)> {
        if !(p.cmpge(self.min) & p.cmple(self.max)).all() {
            return None;
        }
        // In the box: q ≥ 0 up to rounding, so truncation is floor; the last cell takes the
        // box's far faces. Packed truncation: lane-by-lane saturating casts cost a third more.
        let q = (p - self.origin) * self.inv_cell;
        let ([i, j, k], index) = truncate(q, self.last);
        Some((((k * self.dims[1] as i32 + j) * self.dims[0] as i32 + i) as usize, index))
    }

    fn index_range(&self, lo: Vec3A, hi: Vec3A) -> [std::ops::RangeInclusive<usize>; 3] {
        let (a, b) = ((lo - self.origin) * self.inv_cell, (hi - self.origin) * self.inv_cell);
        std::array::from_fn(|d| {
            let last = self.dims[d] - 1;
            let from = (a[d].max(0.0) as usize).min(last);
            let to = (b[d].max(0.0) as usize).min(last);
            from..=to
        })
    }

    /// Marks every cell a triangle touches, returning the (cell, triangle) pairs. Each
    /// triangle's box is padded by a thousandth of a cell so rounding in the queries' cell index
    /// never lands a point next to the surface in an unmarked cell.
    fn mark_surface(&mut self, bvh: &MeshBvh) -> Vec<(u32, u32)> {
        let cell = self.cell;
        let mut pairs = Vec::with_capacity(bvh.triangles.len() * 4);
        let pad = cell * 1e-3;
        let half = cell * 0.5 + pad;
        for (ti, t) in bvh.triangles.iter().enumerate() {
            let (lo, hi) = (t.a.min(t.b).min(t.c) - pad, t.a.max(t.b).max(t.c) + pad);
            let [ri, rj, rk] = self.index_range(lo, hi);
            // Small triangles touch every cell of their box; test big ones cell by cell.
            let few = ri.clone().count() * rj.clone().count() * rk.clone().count() <= 8;
            for k in rk {
                for j in rj.clone() {
                    for i in ri.clone() {
                        let centre = self.origin + (Vec3A::new(i as f32, j as f32, k as f32) + 0.5) * cell;
                        if few || triangle_overlaps_box(t.a, t.b, t.c, centre, half) {
                            let c = (k * self.dims[1] + j) * self.dims[0] + i;
                            self.cells[c] = SURFACE;
                            pairs.push((c as u32, ti as u32));
                        }
                    }
                }
            }
        }
        pairs
    }

    /// Gives every face-connected region of unmarked cells the parity answer at one of its cells.
    fn fill(&mut self, bvh: &MeshBvh) {
        let [nx, ny, nz] = self.dims;
        let mut stack = Vec::new();
        for start in 0..self.cells.len() {
            if self.cells[start] != UNKNOWN {
                continue;
            }
            let status = if inside_by_parity(bvh, self.centre(start).into()) { INSIDE } else { OUTSIDE };
            self.cells[start] = status;
            stack.push(start);
            while let Some(c) = stack.pop() {
                let (i, j, k) = (c % nx, (c / nx) % ny, c / (nx * ny));
                let mut visit = |n: usize| {
                    if self.cells[n] == UNKNOWN {
                        self.cells[n] = status;
                        stack.push(n);
                    }
                };
                if i > 0 {
                    visit(c - 1);
                }
                if i + 1 < nx {
                    visit(c + 1);
                }
                if j > 0 {
                    visit(c - nx);
                }
                if j + 1 < ny {
                    visit(c + nx);
                }
                if k > 0 {
                    visit(c - nx * ny);
                }
                if k + 1 < nz {
                    visit(c + nx * ny);
                }
            }
        }
    }
}

/// The edges whose traversals by the triangles do not cancel (boundary, non-manifold or
/// inconsistently oriented ones), as (from, to, net number of traversals), matched by position.
fn boundary_edges(bvh: &MeshBvh) -> Vec<(Vec3A, Vec3A, f32)> {
    type Key = [u32; 3];
    let key = |p: Vec3A| -> Key { p.to_array().map(f32::to_bits) };
    let mut net: HashMap<(Key, Key), (Vec3A, Vec3A, i32)> = HashMap::new();
    for t in &bvh.triangles {
        for (p, q) in [(t.a, t.b), (t.b, t.c), (t.c, t.a)] {
            let (kp, kq) = (key(p), key(q));
            if kp == kq {
                continue;
            }
            let (k, e, s) = if kp < kq { ((kp, kq), (p, q), 1) } else { ((kq, kp), (q, p), -1) };
            net.entry(k).or_insert((e.0, e.1, 0)).2 += s;
        }
    }
    net.into_values().filter(|e| e.2 != 0).map(|(a, b, n)| (a, b, n.unsigned_abs() as f32)).collect()
}

/// `Some(w > ½)` when every value within `spread` of `w` is on the same side of ½.
#[inline]
pub(super) fn clears_half(w: f32, spread: f32) -> Option<bool> {
    if w - spread > 0.5 {
        Some(true)
    } else if w + spread < 0.5 {
        Some(false)
    } else {
        None
    }
}

/// The bound on |∇w| anywhere within `radius` of `centre` from the boundary edges (+∞ when
/// one of them comes that close).
fn winding_slope(edges: &[(Vec3A, Vec3A, f32)], centre: Vec3A, radius: f32) -> f32 {
    let mut slope = 0.0;
    for &(a, b, weight) in edges {
        let d = segment_distance(centre, a, b) - radius;
        if d <= 0.0 {
            return f32::INFINITY;
        }
        slope += weight * (b - a).length() / (4.0 * std::f32::consts::PI * d * d);
    }
    slope
}

/// Distance from `p` to the segment [a, b].
fn segment_distance(p: Vec3A, a: Vec3A, b: Vec3A) -> f32 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared().max(f32::MIN_POSITIVE)).clamp(0.0, 1.0);
    (a + ab * t - p).length()
}
