//! Building the grid: the surface's cells marked by triangle–box tests, the regions between
//! them filled from one answer each (parity) or decided by the winding number's slope bound, the
//! surface cells' local data, and the clearances.

use super::cells::{Cells, INSIDE, OUTSIDE, STATE, SURFACE, UNKNOWN, cell_ijk, cell_index};
use super::{BLOCK, CELLS_PER_TRIANGLE, MAX_CELLS, MAX_WINDING_CELLS, MIN_CELLS, Occupancy, clearance, local};
use crate::bvh::MeshBvh;
use crate::mesh::Bounds;
use crate::query::triangle_box::triangle_overlaps_box;
use crate::sign::boundary::BoundaryTree;
use crate::sign::parity::inside_by_parity;
use crate::sign::winding::{Goal, Winding, WindingTree};
use glam::{IVec3, Vec3, Vec3A};
use rayon::prelude::*;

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
        occ.local = local::Local::for_parity(&occ.grid, bvh, pairs);
        occ.add_clearance();
        occ
    }

    /// The grid for a mesh whose inside is w > ½ (any mesh: open, non-manifold, self-crossing),
    /// with `tree` and `boundary` built on `bvh`: about 512 cells per triangle, at most
    /// [`MAX_WINDING_CELLS`] (fine cells leave fewer points near the boundary undecided).
    pub fn for_winding(bvh: &MeshBvh, tree: &WindingTree, boundary: &BoundaryTree, bounds: &Bounds) -> Occupancy {
        Self::for_winding_with_cells(bvh, tree, boundary, bounds, MAX_WINDING_CELLS)
    }

    /// As [`Occupancy::for_winding`] with at most `max_cells` cells (each costs about one
    /// hierarchical evaluation to build).
    pub fn for_winding_with_cells(
        bvh: &MeshBvh,
        tree: &WindingTree,
        boundary: &BoundaryTree,
        bounds: &Bounds,
        max_cells: usize,
    ) -> Occupancy {
        let target = (bvh.triangles.len() * 4 * CELLS_PER_TRIANGLE).clamp(MIN_CELLS, max_cells.max(MIN_CELLS));
        let (mut occ, pairs) = Self::marked(bvh, bounds, target);
        let radius = occ.grid.radius();
        let dims = occ.grid.dims;
        let (origin, cell) = (occ.grid.origin, occ.grid.cell);
        let blocks = occ.surface_free_blocks(bvh, tree, boundary);
        let [bx, by, _] = occ.grid.dims.map(|n| n.div_ceil(BLOCK));
        occ.grid.cells.par_iter_mut().enumerate().with_min_len(64).for_each(|(idx, c)| {
            if *c == SURFACE {
                return;
            }
            let (i, j, k) = cell_ijk(dims, idx);
            if let Some(state) = blocks[(k / BLOCK * by + j / BLOCK) * bx + i / BLOCK] {
                *c = state;
                return;
            }
            let centre = origin + (Vec3A::new(i as f32, j as f32, k as f32) + 0.5) * cell;
            *c = SURFACE;
            if let Some(inside) = decide_ball(bvh, tree, boundary, centre, radius) {
                *c = if inside { INSIDE } else { OUTSIDE };
            }
        });
        occ.local = local::Local::for_winding(&occ.grid, bvh, tree, boundary, pairs);
        occ.add_clearance();
        occ
    }

    /// Per block of [`BLOCK`]³ cells (x fastest), the state every cell in it has when one
    /// evaluation at its centre decides the whole block: it holds no surface cell (so w is
    /// smooth across it, its cells' padded boxes being clear of every triangle) and w there is
    /// farther from ½ than the slope bound from the boundary edges times the block's radius, plus
    /// the evaluation's certified error. On a closed mesh the bound is 0 (w is constant off the
    /// surface), so every surface-free block is decided; on an open one, those far from the
    /// boundary.
    fn surface_free_blocks(&self, bvh: &MeshBvh, tree: &WindingTree, boundary: &BoundaryTree) -> Vec<Option<u8>> {
        let [nx, ny, nz] = self.grid.dims;
        let [bx, by, bz] = self.grid.dims.map(|n| n.div_ceil(BLOCK));
        (0..bx * by * bz)
            .into_par_iter()
            .map(|b| {
                let lo = [b % bx, (b / bx) % by, b / (bx * by)].map(|v| v * BLOCK);
                let hi = [(lo[0] + BLOCK).min(nx), (lo[1] + BLOCK).min(ny), (lo[2] + BLOCK).min(nz)];
                for k in lo[2]..hi[2] {
                    for j in lo[1]..hi[1] {
                        let row = (k * ny + j) * nx;
                        if self.grid.cells[row + lo[0]..row + hi[0]].contains(&SURFACE) {
                            return None;
                        }
                    }
                }
                let corner = |v: [usize; 3]| Vec3A::new(v[0] as f32, v[1] as f32, v[2] as f32) * self.grid.cell;
                let (a, z) = (self.grid.origin + corner(lo), self.grid.origin + corner(hi));
                // The block's half diagonal with the cells' padding factor (see `radius`).
                let radius = ((z - a) * 0.5025).length();
                decide_ball(bvh, tree, boundary, (a + z) * 0.5, radius)
                    .map(|inside| if inside { INSIDE } else { OUTSIDE })
            })
            .collect()
    }

    /// An empty grid of about `target` near-cubic cells over `bounds` with the surface's cells
    /// marked, and the (cell, leaf-order triangle) pairs that marked them.
    fn marked(bvh: &MeshBvh, bounds: &Bounds, target: usize) -> (Occupancy, Vec<(u32, u32)>) {
        let size = bounds.size().max(Vec3::splat(f32::MIN_POSITIVE));
        let side = bounds.cell_side(target).max(size.max_element() / 1024.0);
        let dims = (size / side).ceil().clamp(Vec3::ONE, Vec3::splat(1024.0)).as_uvec3();
        let dims = [dims.x as usize, dims.y as usize, dims.z as usize];
        let cell = size / Vec3::new(dims[0] as f32, dims[1] as f32, dims[2] as f32);
        let grid = Cells {
            min: bounds.min.into(),
            max: bounds.max.into(),
            last: IVec3::new(dims[0] as i32 - 1, dims[1] as i32 - 1, dims[2] as i32 - 1),
            origin: bounds.min.into(),
            inv_cell: (Vec3::ONE / cell).into(),
            cell: cell.into(),
            dims,
            cells: vec![UNKNOWN; dims[0] * dims[1] * dims[2]],
        };
        let mut occ = Occupancy { grid, local: local::Local::default() };
        let pairs = occ.mark_surface(bvh);
        (occ, pairs)
    }

    /// Packs each cell's clearance above its state (once the states are final).
    fn add_clearance(&mut self) {
        let cl = clearance::clearance(self.grid.dims, |c| self.grid.cells[c] & STATE == SURFACE);
        for (c, m) in self.grid.cells.iter_mut().zip(cl) {
            *c |= m << 2;
        }
    }

    /// The cells a box [lo, hi] overlaps along each axis (clamped to the grid).
    fn index_range(&self, lo: Vec3A, hi: Vec3A) -> [std::ops::RangeInclusive<usize>; 3] {
        let (a, b) = ((lo - self.grid.origin) * self.grid.inv_cell, (hi - self.grid.origin) * self.grid.inv_cell);
        std::array::from_fn(|d| {
            let last = self.grid.dims[d] - 1;
            let from = (a[d].max(0.0) as usize).min(last);
            let to = (b[d].max(0.0) as usize).min(last);
            from..=to
        })
    }

    /// Marks every cell a triangle touches, returning the (cell, triangle) pairs. Each
    /// triangle's box is padded by a thousandth of a cell so rounding in the queries' cell index
    /// never lands a point next to the surface in an unmarked cell.
    fn mark_surface(&mut self, bvh: &MeshBvh) -> Vec<(u32, u32)> {
        let cell = self.grid.cell;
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
                        let centre = self.grid.origin + (Vec3A::new(i as f32, j as f32, k as f32) + 0.5) * cell;
                        if few || triangle_overlaps_box(t.a, t.b, t.c, centre, half) {
                            let c = cell_index(self.grid.dims, i, j, k);
                            self.grid.cells[c] = SURFACE;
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
        let [nx, ny, nz] = self.grid.dims;
        let mut stack = Vec::new();
        for start in 0..self.grid.cells.len() {
            if self.grid.cells[start] != UNKNOWN {
                continue;
            }
            let status = if inside_by_parity(bvh, self.grid.centre(start).into()) { INSIDE } else { OUTSIDE };
            self.grid.cells[start] = status;
            stack.push(start);
            while let Some(c) = stack.pop() {
                let (i, j, k) = cell_ijk(self.grid.dims, c);
                let mut visit = |n: usize| {
                    if self.grid.cells[n] == UNKNOWN {
                        self.grid.cells[n] = status;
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

/// `Some(w > ½)` for every point within `radius` of `centre`, a ball the surface does not reach,
/// when w's certified value at the centre, widened by the slope bound times the radius, misses ½.
fn decide_ball(bvh: &MeshBvh, tree: &WindingTree, boundary: &BoundaryTree, centre: Vec3A, radius: f32) -> Option<bool> {
    // A slope of 0.5 / radius or more leaves nothing to decide with (and the bound stops short
    // of its whole sum there: only a smaller value is a bound).
    let limit = 0.5 / radius;
    let slope = boundary.slope(centre, radius, limit, usize::MAX);
    if slope >= limit {
        return None;
    }
    let spread = radius * slope;
    let w = tree.certified_at(bvh, centre.into(), Goal::decide(0.5).with_margin(spread as f64));
    Winding { w: w.w, err: w.err + spread as f64 }.decides()
}
