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
//! surface: a surface-free cell whose centre's w, minus the bound on w's slope
//! ([`crate::sign::boundary`]) times the cell's radius, stays clear of ½ by more than the
//! evaluation's certified error is decided whole.
//!
//! Cells are indexed x fastest: cell (i, j, k) is `(k·ny + j)·nx + i` (`cell_index`), unlike
//! the SDF grids' samples (C order, z fastest, as NumPy holds them).

mod build;
mod cells;
mod clearance;
mod clip;
mod local;

use crate::bvh::MeshBvh;
use crate::simd::truncate::truncate;
use cells::{Cells, STATE, SURFACE, cell_index};
use glam::Vec3A;

/// Most cells of a winding-number grid (each costs one hierarchical evaluation to build).
pub const MAX_WINDING_CELLS: usize = 1 << 18;

/// Cells per triangle the automatic resolution aims at (bounded by [`MIN_CELLS`], [`MAX_CELLS`]).
/// Points near the surface cost a local test, so their number falls with the cell size; the
/// price is build time and one byte a cell (the trade measured is in the benchmark report).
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

/// What a point's cell tells, as [`Occupancy::classify_or_cell`] finds it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CellAnswer {
    /// A cell free of the surface (or no cell: outside the box) decides: inside or not.
    Decided(bool),
    /// A cell the surface passes through: ask [`Occupancy::decide_in`] with it.
    Surface(SurfaceCell),
}

/// Inside/outside/surface cells over a closed mesh's box (see the module's comment).
#[derive(Debug, Clone)]
pub struct Occupancy {
    /// The cells and their answers.
    grid: Cells,
    /// The surface cells' triangles and reference answers.
    local: local::Local,
}

impl Occupancy {
    /// Cells along x, y and z.
    pub fn dims(&self) -> [usize; 3] {
        self.grid.dims
    }

    /// Fraction of cells the surface passes through.
    pub fn surface_fraction(&self) -> f64 {
        self.grid.cells.iter().filter(|&&c| c & STATE == SURFACE).count() as f64 / self.grid.cells.len() as f64
    }

    /// `Some(inside)` when `p`'s cell holds no surface (outside the box: `Some(false)`), `None`
    /// when the surface passes through it.
    #[inline(always)]
    pub fn classify(&self, p: impl Into<Vec3A>) -> Option<bool> {
        match self.grid.locate(p.into()) {
            None => Some(false),
            Some(c) => Cells::answer(self.grid.cells[c]),
        }
    }

    /// Whether `p` is inside, from its cell or, in a cell the surface passes through, from the
    /// cell's triangles and its reference answer; `None` when neither decides (the caller then
    /// asks the whole mesh). `bvh` must be the one the grid was built on.
    #[inline]
    pub fn decide(&self, bvh: &MeshBvh, p: impl Into<Vec3A>) -> Option<bool> {
        let p = p.into();
        match self.classify_or_cell(p) {
            CellAnswer::Decided(inside) => Some(inside),
            CellAnswer::Surface(cell) => self.decide_in(bvh, cell, p),
        }
    }

    /// [`Occupancy::classify`], or the surface cell `p` lies in, to hand to
    /// [`Occupancy::decide_in`] without locating `p` again.
    #[inline(always)]
    pub fn classify_or_cell(&self, p: Vec3A) -> CellAnswer {
        let Some((c, index)) = self.grid.locate_index(p) else { return CellAnswer::Decided(false) };
        match Cells::answer(self.grid.cells[c]) {
            Some(inside) => CellAnswer::Decided(inside),
            None => CellAnswer::Surface(SurfaceCell { index, cell: c as u32 }),
        }
    }

    /// [`Occupancy::decide`] for a point of the surface cell `cell` (from
    /// [`Occupancy::classify_or_cell`] on the same point).
    #[inline]
    pub fn decide_in(&self, bvh: &MeshBvh, cell: SurfaceCell, p: Vec3A) -> Option<bool> {
        // The centre from the cell's indices as floats (as `centre` computes it, without its
        // integer divisions).
        self.local.decide(bvh, cell.cell as usize, self.grid.origin + (cell.index + 0.5) * self.grid.cell, p)
    }

    /// `Some(inside)` when every point of the box `centre ± half` has that answer because the
    /// box misses the grid (outside) or fits in the surface-free block around its centre's cell
    /// (see `clearance`); `None` when this cannot tell.
    #[inline(always)]
    pub fn classify_box(&self, centre: Vec3A, half: Vec3A) -> Option<bool> {
        let (lo, hi) = (centre - half, centre + half);
        if (hi.cmplt(self.grid.min) | lo.cmpgt(self.grid.max)).any() {
            return Some(false);
        }
        if !(centre.cmpge(self.grid.min) & centre.cmple(self.grid.max)).all() {
            return None;
        }
        let ([i, j, k], index) = truncate((centre - self.grid.origin) * self.grid.inv_cell, self.grid.last);
        let cell = self.grid.cells[cell_index(self.grid.dims, i as usize, j as usize, k as usize)];
        let inside = Cells::answer(cell)?;
        // The block spans cells index ± m. The marking's padding keeps the surface a thousandth
        // of a cell clear of it, far more than the rounding in the box or the cell index.
        let m = Vec3A::splat((cell >> 2) as f32);
        let block_lo = self.grid.origin + (index - m) * self.grid.cell;
        let block_hi = self.grid.origin + (index + m + 1.0) * self.grid.cell;
        (lo.cmpge(block_lo) & hi.cmple(block_hi)).all().then_some(inside)
    }
}
