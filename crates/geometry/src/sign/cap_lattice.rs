//! The cap's winding number w_C on coarse lattices over a grid, for the bake's winding walk:
//! within a large hole's reach w_C stays near n − ½ over much of the grid (in an open teapot w
//! is only a little over ½ anywhere inside), where carrying it from sample to sample by its
//! slope soon stops deciding and it would be evaluated at every other sample. Here it is
//! evaluated at the corners of lattices of every 8th, 4th and 2nd sample, and a sample between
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

use crate::grid::GridSpec;
use crate::sign::cap::Cap;
use crate::sign::winding::{Goal, Winding};
use glam::{UVec3, Vec3A};
use std::sync::OnceLock;

/// Each corner's w_C is refined to within this.
const CORNER_ERR: f64 = 1e-3;

/// The lattices' steps in samples, coarsest first.
const STEPS: [u32; 3] = [8, 4, 2];

/// One lattice: every `step`-th sample along each axis.
struct Level {
    step: u32,
    /// Corners along each axis (the last may lie past the grid: w_C is defined everywhere).
    dims: UVec3,
    corners: Vec<OnceLock<Winding>>,
    /// Per cell: its bounds on |∇w_C| and on the second derivatives (`None`: the cap reaches it).
    cells: Vec<OnceLock<Option<(f64, f64)>>>,
}

/// w_C on the lattices of one grid.
pub struct CapLattice<'a> {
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
        CapLattice { cap, spec, levels, shift }
    }

    /// w_C at sample (i, j, k), certified, from the coarsest lattice whose interval `decides`
    /// (else the finest's); `None` where the cap reaches its cell in every lattice, or outside
    /// the grid.
    pub fn at(&self, i: u32, j: u32, k: u32, decides: &dyn Fn(Winding) -> bool) -> Option<Winding> {
        let s = UVec3::new(i, j, k);
        if s.cmpge(self.spec.dims).any() {
            return None;
        }
        let mut finest = None;
        // The last coarser cell's bounds hold over this level's cell too (it lies inside): tried
        // first, they spare most cells their own.
        let mut outer: Option<(f64, f64)> = None;
        for level in &self.levels {
            // Steps are powers of two.
            let bits = level.step.trailing_zeros();
            let (cell, off) = (s >> bits, s & UVec3::splat(level.step - 1));
            if off == UVec3::ZERO {
                // A corner of this lattice is one of every finer one.
                return Some(self.corner(level, cell));
            }
            if let Some(bounds) = outer {
                let wc = self.interpolate(level, cell, off, bounds);
                if decides(wc) {
                    return Some(wc);
                }
            }
            let Some(bounds) = self.cell(level, cell) else {
                outer = None;
                continue;
            };
            outer = Some(bounds);
            let wc = self.interpolate(level, cell, off, bounds);
            if decides(wc) {
                return Some(wc);
            }
            finest = Some(wc);
        }
        finest
    }

    /// w_C at offset `off` in `level`'s cell `cell`, certified by `(slope, bend)` bounds that
    /// hold over the cell.
    fn interpolate(&self, level: &Level, cell: UVec3, off: UVec3, (slope, bend): (f64, f64)) -> Winding {
        let t = off.as_dvec3() / level.step as f64;
        let h = level.step as f64 * self.spec.spacing as f64 * (1.0 + 1e-6);
        let interp = (t * (1.0 - t)).element_sum() / 2.0 * h * h * bend;
        let (mut w, mut err) = (0.0f64, interp + slope * self.shift);
        // Only the corners of the axes the sample lies between.
        let (wx, wy, wz) = ([1.0 - t.x, t.x], [1.0 - t.y, t.y], [1.0 - t.z, t.z]);
        let reach = off.min(UVec3::ONE);
        for a in 0..=reach.x {
            for b in 0..=reach.y {
                for c in 0..=reach.z {
                    let weight = wx[a as usize] * wy[b as usize] * wz[c as usize];
                    let cw = self.corner(level, cell + UVec3::new(a, b, c));
                    w += weight * cw.w;
                    err += weight * cw.err;
                }
            }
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
