//! The SDF method: every vertex of B inside A's grid looks up φ (trilinear or the study's
//! inverse-distance weights over the cell's 8 corners); φ < 0 means contact. The penalty force
//! uses the VFF interpolated the same way.

use super::broad_phase_with;
use crate::baseline::idw::weighted_sum;
use crate::collide::force::{ForceSum, penalty};
use crate::collide::placement::{Placement, SimilarityTransform};
use crate::grid::corner_table::CornerTable;
use crate::grid::{Interp, SdfGrid};
use crate::mesh::{Bounds, Mesh};
use glam::{Vec3, Vec3A};

/// What the SDF method found, and the penalty force on B.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SdfContact {
    /// Whether A's box and B's moved box overlap (nothing else is computed when not).
    pub aabb_overlap: bool,
    /// Indices of B's vertices with φ < 0.
    pub b_in_a: Vec<u32>,
    /// φ at each of those vertices (same order).
    pub phi: Vec<f32>,
    /// The penalty force on each of those vertices (same order).
    pub forces: Vec<Vec3>,
    /// The sum of the forces.
    pub total: Vec3,
    /// Torque of the forces about `point`.
    pub torque: Vec3,
    /// Where the total is applied: the centre of B's moved box (the study's choice).
    pub point: Vec3,
    /// B's moved volume centroid (an alternative point of application).
    pub centroid: Vec3,
    /// Torque about `centroid`.
    pub torque_about_centroid: Vec3,
}

/// A vertex found inside: φ, where it was moved to and the force there.
#[derive(Debug, Clone, Copy, Default)]
struct Hit {
    phi: f32,
    p: Vec3A,
    force: Vec3A,
}

/// A's grid and VFF with B's vertices, ready for per-frame queries without allocation.
pub struct SdfCollider {
    grid: SdfGrid,
    a_bounds: Bounds,
    /// B's vertices in its frame, 16-byte aligned (one load each in the per-vertex loop).
    b_local: Vec<Vec3A>,
    b_centre: Vec3,
    b_centroid: Vec3,
    /// The last query's placement (B's world positions are computed from it on demand).
    xf: SimilarityTransform,
    /// Scratch, one entry per vertex: what the pass found at the vertices inside, and one bit
    /// per vertex saying which (the SIMD pass finds them in its own order; the bits give them
    /// back ascending without a sort).
    hits: Vec<Hit>,
    hit_bits: Vec<u64>,
    /// Scratch: the inside vertices' moved positions, in order (for the force's sum).
    hit_points: Vec<Vec3A>,
    /// φ with each cell's corners together (the per-vertex pass reads it alone).
    table: CornerTable,
    /// B's vertices for the AVX2 pass, when the CPU has it (eight vertices a step).
    #[cfg(target_arch = "x86_64")]
    soa: Option<crate::grid::corner_table::avx2::Soa>,
}

impl SdfCollider {
    /// Moves B by `xf`, boxes it and finds the vertices with trilinear φ < 0 with their forces
    /// (`hits`, `hit_bits`): eight vertices a step where the CPU allows (AVX2), else one by one.
    fn trilinear_pass(&mut self, xf: &SimilarityTransform, k: f32) -> super::BroadPhase {
        self.hit_bits.fill(0);
        let (table, lk) = (&self.table, *self.table.lookup());
        // The VFF exists: checked in `new`.
        let vff = self.grid.vff.as_deref().unwrap_or(&[]);
        let (hits, bits) = (&mut self.hits, &mut self.hit_bits);
        // The VFF only where it is needed: most lookups touch φ alone.
        let mut found = |v: u32, phi: f32, base: usize, f: Vec3A, p: Vec3A| {
            let force = penalty(phi, lk.lerp_vec3(vff, base, f), k).into();
            hits[v as usize] = Hit { phi, p, force };
            bits[v as usize / 64] |= 1 << (v % 64);
        };
        #[cfg(target_arch = "x86_64")]
        if let Some(soa) = &self.soa {
            // SAFETY: `soa` exists only when `avx2::usable` found AVX2 on this CPU (see `new`).
            let (lo, hi) = unsafe { crate::grid::corner_table::avx2::pass(table, &xf.forward, soa, found) };
            let b_world = Bounds { min: lo.into(), max: hi.into() };
            return super::BroadPhase { overlap: b_world.overlaps(&self.a_bounds), b_world };
        }
        // Trilinear φ in the broad phase's own pass over B: B's vertices are read once.
        broad_phase_with(&self.b_local, xf, &self.a_bounds, |i, p| {
            let Some((base, f)) = lk.cell(p) else { return };
            let phi = table.lerp(base, f);
            if phi < 0.0 {
                found(i, phi, base, f, p);
            }
        })
    }

    /// Takes A's baked grid (it must carry the VFF), A's box and B.
    pub fn new(grid: SdfGrid, a_bounds: Bounds, b: &Mesh) -> SdfCollider {
        assert!(grid.vff.is_some(), "the SDF collider needs a grid baked with its VFF");
        let b_local: Vec<Vec3A> = b.positions.iter().map(|p| Vec3A::from(*p)).collect();
        let table = CornerTable::new(&grid.spec, &grid.values);
        SdfCollider {
            a_bounds,
            #[cfg(target_arch = "x86_64")]
            soa: crate::grid::corner_table::avx2::usable(&table)
                .then(|| crate::grid::corner_table::avx2::Soa::new(&b_local)),
            b_local,
            b_centre: b.bounds().centre(),
            b_centroid: b.volume_centroid(),
            xf: Placement::default().transform(Vec3::ZERO),
            hits: vec![Hit::default(); b.vertex_count()],
            hit_bits: vec![0; b.vertex_count().div_ceil(64)],
            hit_points: Vec::with_capacity(b.vertex_count()),
            table,
            grid,
        }
    }

    /// The same collider on the portable per-vertex pass only (the reference the SIMD pass is
    /// tested against; both give the same bits).
    pub fn without_simd(mut self) -> SdfCollider {
        #[cfg(target_arch = "x86_64")]
        {
            self.soa = None;
        }
        self
    }

    /// Whether queries take the SIMD pass (x86-64 with AVX2).
    pub fn uses_simd(&self) -> bool {
        #[cfg(target_arch = "x86_64")]
        return self.soa.is_some();
        #[cfg(not(target_arch = "x86_64"))]
        false
    }

    /// A's grid.
    pub fn grid(&self) -> &SdfGrid {
        &self.grid
    }

    /// B's vertices in world coordinates after the last query.
    pub fn b_world(&self) -> impl ExactSizeIterator<Item = Vec3> + '_ {
        self.b_local.iter().map(|p| self.xf.forward.transform_point3a(*p).into())
    }

    /// Tests B placed by `placement`, with interpolation `interp` and elasticity `k`.
    pub fn query(&mut self, placement: &Placement, interp: Interp, k: f32, out: &mut SdfContact) {
        let xf = placement.transform(self.b_centre);
        self.xf = xf;
        out.clear_hits();
        let mut sum = ForceSum::default();
        let bp = match interp {
            Interp::Trilinear => {
                let bp = self.trilinear_pass(&xf, k);
                // The hits in ascending vertex order.
                self.hit_points.clear();
                for (w, &bits) in self.hit_bits.iter().enumerate() {
                    let mut bits = bits;
                    while bits != 0 {
                        let v = w * 64 + bits.trailing_zeros() as usize;
                        let h = &self.hits[v];
                        out.b_in_a.push(v as u32);
                        out.phi.push(h.phi);
                        out.forces.push(h.force.into());
                        self.hit_points.push(h.p);
                        bits &= bits - 1;
                    }
                }
                sum.add_all(&self.hit_points, &out.forces);
                bp
            }
            Interp::Idw => broad_phase_with(&self.b_local, &xf, &self.a_bounds, |_, _| {}),
        };
        out.aabb_overlap = bp.overlap;
        out.point = bp.b_world.centre();
        out.centroid = xf.apply(self.b_centroid);
        if !bp.overlap {
            // No contact without overlapping boxes, whatever φ interpolates to near A's box.
            out.clear_hits();
            sum = ForceSum::default();
        } else {
            match interp {
                Interp::Trilinear => {}
                Interp::Idw => {
                    let vff = self.grid.vff.as_deref().unwrap_or(&[]);
                    for (i, p) in self.b_local.iter().map(|p| Vec3::from(xf.forward.transform_point3a(*p))).enumerate()
                    {
                        let Some((idx, w)) = self.grid.idw_weights(p) else { continue };
                        let phi = weighted_sum(&idx, &w, &self.grid.values);
                        if phi < 0.0 {
                            let v = weighted_sum(&idx, &w, vff);
                            let f = penalty(phi, v, k);
                            out.b_in_a.push(i as u32);
                            out.phi.push(phi);
                            out.forces.push(f);
                            sum.add(p, f);
                        }
                    }
                }
            }
        }
        out.set_totals(&sum);
    }
}

impl SdfContact {
    /// Empties the per-vertex lists (keeping their capacity: queries allocate nothing once warm).
    pub(crate) fn clear_hits(&mut self) {
        self.b_in_a.clear();
        self.phi.clear();
        self.forces.clear();
    }

    /// Sets the total force and the torques about `point` and `centroid` (set first) from the
    /// sums ΣF and Σ p × F: Σ (p − c) × F = Σ p × F − c × ΣF, in f64. The CPU and GPU
    /// colliders both end here.
    pub fn set_totals(&mut self, sum: &ForceSum) {
        let (total, torque) = sum.about(self.point);
        let (_, torque_c) = sum.about(self.centroid);
        self.total = total;
        self.torque = torque;
        self.torque_about_centroid = torque_c;
    }
}
