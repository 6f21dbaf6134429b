//! The cells of an occupancy grid: where they are, how a point finds its cell, and each cell's
//! byte (its state and its clearance).
//!
//! Cells are indexed x fastest: cell (i, j, k) is `(k·ny + j)·nx + i` ([`cell_index`]).

use crate::simd::truncate::truncate;
use glam::{IVec3, Vec3A};

pub(super) const OUTSIDE: u8 = 0;
pub(super) const INSIDE: u8 = 1;
/// The surface passes through the cell (or, for winding numbers, the bound cannot decide it).
pub(super) const SURFACE: u8 = 2;
pub(super) const UNKNOWN: u8 = 3;
/// A cell's byte: its state in these bits, its [`clearance`] above them.
pub(super) const STATE: u8 = 3;

/// The grid's cells over a box.
#[derive(Debug, Clone, Default)]
pub(super) struct Cells {
    /// The box's corners (SIMD lanes for the per-point test).
    pub(super) min: Vec3A,
    pub(super) max: Vec3A,
    /// dims − 1 per axis: the last cell.
    pub(super) last: IVec3,
    pub(super) origin: Vec3A,
    /// Cells per unit length along each axis.
    pub(super) inv_cell: Vec3A,
    /// Cell size along each axis.
    pub(super) cell: Vec3A,
    pub(super) dims: [usize; 3],
    /// Per cell: the state (`cell & STATE`) and the clearance (`cell >> 2`).
    pub(super) cells: Vec<u8>,
}

impl Cells {
    /// Half the cell's diagonal plus the marking's padding: how far from its centre a point the
    /// cell answers for can be.
    pub(super) fn radius(&self) -> f32 {
        (self.cell * 0.5025).length()
    }

    /// The centre of cell `idx`.
    pub(super) fn centre(&self, idx: usize) -> Vec3A {
        let (i, j, k) = self.ijk(idx);
        self.origin + (Vec3A::new(i as f32, j as f32, k as f32) + 0.5) * self.cell
    }

    /// The (i, j, k) of linear cell index `idx` (see [`cell_index`]).
    #[inline(always)]
    pub(super) fn ijk(&self, idx: usize) -> (usize, usize, usize) {
        cell_ijk(self.dims, idx)
    }

    #[inline(always)]
    pub(super) fn answer(cell: u8) -> Option<bool> {
        match cell & STATE {
            OUTSIDE => Some(false),
            INSIDE => Some(true),
            _ => None,
        }
    }

    /// The index of `p`'s cell, `None` outside the box.
    #[inline(always)]
    pub(super) fn locate(&self, p: Vec3A) -> Option<usize> {
        self.locate_index(p).map(|(c, _)| c)
    }

    /// [`Cells::locate`] with the cell's (i, j, k) as floats.
    #[inline(always)]
    pub(super) fn locate_index(&self, p: Vec3A) -> Option<(usize, Vec3A)> {
        if !(p.cmpge(self.min) & p.cmple(self.max)).all() {
            return None;
        }
        // In the box: q ≥ 0 up to rounding, so truncation is floor; the last cell takes the
        // box's far faces. Packed truncation: lane-by-lane saturating casts cost a third more.
        let q = (p - self.origin) * self.inv_cell;
        let ([i, j, k], index) = truncate(q, self.last);
        Some((cell_index(self.dims, i as usize, j as usize, k as usize), index))
    }
}

/// The linear index of cell (i, j, k) in a grid of `dims` cells: x fastest, `(k·ny + j)·nx + i`.
#[inline(always)]
pub(super) fn cell_index(dims: [usize; 3], i: usize, j: usize, k: usize) -> usize {
    (k * dims[1] + j) * dims[0] + i
}

/// The (i, j, k) of linear cell index `idx` ([`cell_index`]'s inverse).
#[inline(always)]
pub(super) fn cell_ijk(dims: [usize; 3], idx: usize) -> (usize, usize, usize) {
    (idx % dims[0], (idx / dims[0]) % dims[1], idx / (dims[0] * dims[1]))
}
