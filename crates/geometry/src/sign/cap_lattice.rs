//! The cap's winding number w_C on coarse lattices over a grid, for the bake's winding walk:
//! within a large hole's reach w_C stays near n − ½ over much of the grid (in an open teapot w
//! is only a little over ½ anywhere inside), where carrying it from sample to sample by its
//! slope soon stops deciding and it would be evaluated at every other sample. Here it is
//! evaluated at the corners of lattices of every 8th and 4th sample, and a sample between
//! corners takes their trilinear interpolation, certified: off the cap w_C is smooth, and linear
//! interpolation at fraction t of a cell of side H errs by at most t(1 − t)/2 · H² times the
//! largest second derivative along that axis ([`Cap::bends`] bounds it over the cell), which
//! adds up over the axes interpolated, plus the corners' own errors. The coarsest lattice whose
//! interval decides the sample serves; a cell the cap reaches serves nothing, and samples no
//! lattice decides go on as before.
//!
//! Corners and cells are evaluated when first asked for, by whichever thread asks (each once),
//! so the lattices cost only where the walk needs them; every value is a function of its
//! corner alone, whatever the order or the thread count.
//!
//! Arbitrary points (the per-point queries' Morton-sorted batches) use the same lattices over a
//! virtual grid of their box whose samples are their mean spacing apart
//! ([`CapLattice::over_points`]): a point takes its cell's interpolation at its fractional
//! position, certified by the same bound.

use crate::grid::GridSpec;
use crate::mesh::Bounds;
use crate::sign::cap::Cap;
use crate::sign::winding::{Goal, Winding};
use glam::{DVec3, UVec3, Vec3, Vec3A};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

/// Each corner's w_C is refined to within this.
const CORNER_ERR: f64 = 1e-3;

/// The lattices' steps in samples, coarsest first.
const STEPS: [u32; 2] = [8, 4];

/// The most samples along an axis of a points' virtual grid (its finest lattice has a quarter as
/// many corners): finer lattices than that would cost more memory than their corners save.
const MAX_POINT_SAMPLES: f32 = 128.0;

/// One lattice: every `step`-th sample along each axis.
struct Level {
    step: u32,
    /// Corners along each axis (the last may lie past the grid: w_C is defined everywhere).
    dims: UVec3,
    corners: Vec<OnceLock<Winding>>,
    /// Per cell: its bounds on |∇w_C| and on the second derivatives (`None`: the cap reaches it).
    cells: Vec<OnceLock<Option<(f64, f64)>>>,
}

/// One thread's copy of the cells its last lattice call read, one a level: consecutive samples
/// and Morton-sorted points mostly share them, and reading a cell's corners and bounds here
/// costs a fraction of finding them in the shared lattice. Given to another lattice, it starts
/// afresh.
#[derive(Debug, Default, Clone)]
pub struct LatticeCache {
    /// The [`CapLattice::id`] of the lattice the cells are from (0: none).
    lattice: u64,
    cells: [Kept; STEPS.len()],
}

/// A cell's corners and bounds as far as they were read: corner (a, b, c) at 4a + 2b + c,
/// read where bit 4a + 2b + c of `read` is set (else it holds 0).
#[derive(Debug, Clone, Copy)]
struct Kept {
    cell: Option<UVec3>,
    corners: [Winding; 8],
    read: u8,
    bounds: Option<Option<(f64, f64)>>,
}

impl Default for Kept {
    fn default() -> Kept {
        Kept { cell: None, corners: [Winding { w: 0.0, err: 0.0 }; 8], read: 0, bounds: None }
    }
}

/// The corners an interpolation reads, by the axes it lies between (bit 2: x, 1: y, 0: z):
/// those whose offsets are 0 on every other axis.
const WANTED: [u8; 8] = {
    let mut w = [0u8; 8];
    let mut r = 0;
    while r < 8 {
        let mut c = 0;
        while c < 8 {
            if c & !r == 0 {
                w[r] |= 1 << c;
            }
            c += 1;
        }
        r += 1;
    }
    w
};

/// Numbers lattices for their caches (0 is none).
static LATTICES: AtomicU64 = AtomicU64::new(1);

/// w_C on the lattices of one grid.
pub struct CapLattice<'a> {
    /// This lattice's number, unique in the process.
    id: u64,
    cap: &'a Cap,
    spec: GridSpec,
    levels: Vec<Level>,
    /// How far rounding may put a sample from the affine mean of its corners: a few units in
    /// the last place of the largest coordinate of any lattice point.
    shift: f64,
}

impl<'a> CapLattice<'a> {
    /// The lattices over `spec`'s samples, nothing evaluated yet.
    pub fn new(cap: &'a Cap, spec: GridSpec) -> CapLattice<'a> {
        let levels = STEPS
            .iter()
            .map(|&step| {
                let dims = (spec.dims + UVec3::splat(step - 1)) / step + UVec3::ONE;
                let n = (dims.x * dims.y * dims.z) as usize;
                let cells = ((dims.x - 1) * (dims.y - 1) * (dims.z - 1)) as usize;
                Level {
                    step,
                    dims,
                    corners: (0..n).map(|_| OnceLock::new()).collect(),
                    cells: (0..cells).map(|_| OnceLock::new()).collect(),
                }
            })
            .collect();
        let far = spec.point(spec.dims.x + 8, spec.dims.y + 8, spec.dims.z + 8);
        let near = spec.point(0, 0, 0);
        let largest = Vec3A::from(far).abs().max(Vec3A::from(near).abs()).max_element() as f64;
        let shift = 8.0 * f32::EPSILON as f64 * largest * 3f64.sqrt();
        CapLattice { id: LATTICES.fetch_add(1, Ordering::Relaxed), cap, spec, levels, shift }
    }

    /// The lattices for about `count` points in `bounds`, nothing evaluated yet: over a virtual
    /// grid of `bounds` whose samples are the points' mean spacing apart (no more than
    /// [`MAX_POINT_SAMPLES`] along any axis), for [`CapLattice::at_point`]. `None` for a box
    /// that is empty or not finite.
    pub fn over_points(cap: &'a Cap, bounds: &Bounds, count: usize) -> Option<CapLattice<'a>> {
        let size = bounds.size();
        if !(size.is_finite() && size.cmpge(Vec3::ZERO).all()) {
            return None;
        }
        let h = bounds.cell_side(count).max(size.max_element() / MAX_POINT_SAMPLES);
        let dims = (size / h).ceil().as_uvec3() + UVec3::ONE;
        Some(CapLattice::new(cap, GridSpec { origin: bounds.min, spacing: h, dims: dims.max(UVec3::splat(2)) }))
    }

    /// w_C at `p`, certified, from the coarsest lattice whose interval `decides` (else the
    /// finest's), interpolated at p's place in its cells; `None` where the cap reaches p's cell
    /// in every lattice, or outside the virtual grid. `near` keeps the cells of the last call
    /// (one per thread, for this lattice only).
    pub fn at_point(&self, p: Vec3A, near: &mut LatticeCache, decides: &dyn Fn(Winding) -> bool) -> Option<Winding> {
        let u = (p.as_dvec3() - self.spec.origin.as_dvec3()) / self.spec.spacing as f64;
        let last = (self.spec.dims - UVec3::ONE).as_dvec3();
        if !(u.cmpge(DVec3::ZERO).all() && u.cmple(last).all()) {
            return None;
        }
        self.first_deciding(near, decides, |level| {
            let v = u / level.step as f64;
            // v ≥ 0: truncation is the floor.
            let cell = v.as_uvec3().min(level.dims - UVec3::splat(2));
            let t = (v - cell.as_dvec3()).clamp(DVec3::ZERO, DVec3::ONE);
            (cell, t, UVec3::new((t.x > 0.0) as u32, (t.y > 0.0) as u32, (t.z > 0.0) as u32))
        })
    }

    /// w_C at sample (i, j, k), certified, from the coarsest lattice whose interval `decides`
    /// (else the finest's); `None` where the cap reaches its cell in every lattice, or outside
    /// the grid. `near` keeps the cells of the last call (one per thread, for this lattice only).
    pub fn at(
        &self,
        i: u32,
        j: u32,
        k: u32,
        near: &mut LatticeCache,
        decides: &dyn Fn(Winding) -> bool,
    ) -> Option<Winding> {
        let s = UVec3::new(i, j, k);
        if s.cmpge(self.spec.dims).any() {
            return None;
        }
        self.first_deciding(near, decides, |level| {
            // Steps are powers of two.
            let bits = level.step.trailing_zeros();
            let (cell, off) = (s >> bits, s & UVec3::splat(level.step - 1));
            (cell, off.as_dvec3() / level.step as f64, off.min(UVec3::ONE))
        })
    }

    /// The coarsest level's interpolation that `decides`, else the finest's; `place(level)` is
    /// the point's cell in `level`, its fraction of the way across it on each axis, and which
    /// axes it lies between corners on (0 or 1 each).
    fn first_deciding(
        &self,
        near: &mut LatticeCache,
        decides: &dyn Fn(Winding) -> bool,
        place: impl Fn(&Level) -> (UVec3, DVec3, UVec3),
    ) -> Option<Winding> {
        if near.lattice != self.id {
            *near = LatticeCache { lattice: self.id, ..LatticeCache::default() };
        }
        let mut finest = None;
        // The last coarser cell's bounds hold over this level's cell too (it lies inside): tried
        // first, they spare most cells their own.
        let mut outer: Option<(f64, f64)> = None;
        for (level, kept) in self.levels.iter().zip(&mut near.cells) {
            let (cell, t, reach) = place(level);
            if reach == UVec3::ZERO {
                // A corner of this lattice is one of every finer one.
                return Some(self.corner(level, cell));
            }
            if kept.cell != Some(cell) {
                *kept = Kept { cell: Some(cell), ..Kept::default() };
            }
            if let Some(bounds) = outer {
                let wc = self.interpolate(level, kept, t, reach, bounds);
                if decides(wc) {
                    return Some(wc);
                }
            }
            let own = *kept.bounds.get_or_insert_with(|| self.cell(level, cell));
            let Some(bounds) = own else {
                outer = None;
                continue;
            };
            outer = Some(bounds);
            let wc = self.interpolate(level, kept, t, reach, bounds);
            if decides(wc) {
                return Some(wc);
            }
            finest = Some(wc);
        }
        finest
    }

    /// w_C at fraction `t` of the way across `level`'s cell `kept.cell` (`reach`: the axes it is
    /// not on a corner plane of), certified by `(slope, bend)` bounds that hold over the cell;
    /// the corners read into `kept` once.
    fn interpolate(
        &self,
        level: &Level,
        kept: &mut Kept,
        t: DVec3,
        reach: UVec3,
        (slope, bend): (f64, f64),
    ) -> Winding {
        // Only the corners of the axes the sample lies between are read: the others' weights
        // are exactly 0 (t = 0 on those axes), and an unread corner holds 0.
        let wanted = WANTED[(reach.x * 4 + reach.y * 2 + reach.z) as usize];
        if kept.read & wanted != wanted {
            let cell = kept.cell.expect("a kept cell");
            for c in 0..8 {
                if wanted & !kept.read & (1 << c) != 0 {
                    kept.corners[c] =
                        self.corner(level, cell + UVec3::new(c as u32 >> 2, (c as u32 >> 1) & 1, c as u32 & 1));
                }
            }
            kept.read |= wanted;
        }
        let h = level.step as f64 * self.spec.spacing as f64 * (1.0 + 1e-6);
        let interp = (t * (1.0 - t)).element_sum() / 2.0 * h * h * bend;
        let (mut w, mut err) = (0.0f64, interp + slope * self.shift);
        let (wx, wy, wz) = ([1.0 - t.x, t.x], [1.0 - t.y, t.y], [1.0 - t.z, t.z]);
        for (c, cw) in kept.corners.iter().enumerate() {
            let weight = wx[c >> 2] * wy[(c >> 1) & 1] * wz[c & 1];
            w += weight * cw.w;
            err += weight * cw.err;
        }
        let err = (err + 1e-12 * (w.abs() + 1.0)) * (1.0 + 1e-9);
        Winding { w, err: if err.is_nan() { f64::INFINITY } else { err } }
    }

    /// The grid point of `level`'s corner `c` (sample `c · step`).
    fn point(&self, level: &Level, c: UVec3) -> Vec3A {
        let s = c * level.step;
        self.spec.point(s.x, s.y, s.z).into()
    }

    fn corner(&self, level: &Level, c: UVec3) -> Winding {
        let at = ((c.x * level.dims.y + c.y) * level.dims.z + c.z) as usize;
        *level.corners[at].get_or_init(|| self.cap.winding(self.point(level, c), Goal::within(CORNER_ERR)))
    }

    fn cell(&self, level: &Level, c: UVec3) -> Option<(f64, f64)> {
        let d = level.dims - UVec3::ONE;
        let at = ((c.x * d.y + c.y) * d.z + c.z) as usize;
        *level.cells[at].get_or_init(|| self.cap.bends(self.point(level, c), self.point(level, c + UVec3::ONE)))
    }
}
