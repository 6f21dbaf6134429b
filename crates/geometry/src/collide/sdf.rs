//! The SDF method: every vertex of B inside A's grid looks up φ (trilinear or the seed's
//! inverse-distance weights over the cell's 8 corners); φ < 0 means contact. The penalty force
//! uses the VFF interpolated the same way.

use super::broad_phase_with;
use crate::corner_table::CornerTable;
use crate::force::{ForceSum, penalty};
use crate::grid::{Interp, SdfGrid};
use crate::mesh::{Bounds, Mesh};
use crate::placement::{Placement, RigidTransform};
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
    /// Where the total is applied: the centre of B's moved box (the seed's choice).
    pub point: Vec3,
    /// B's moved volume centroid (an alternative point of application).
    pub centroid: Vec3,
    /// Torque about `centroid`.
    pub torque_about_centroid: Vec3,
}

/// A vertex found inside: φ and where in the grid it was looked up.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Hit {
    pub(crate) vertex: u32,
    pub(crate) phi: f32,
    pub(crate) base: usize,
    pub(crate) f: Vec3A,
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
    xf: RigidTransform,
    /// Scratch: the vertices found inside, with their cells.
    hits: Vec<Hit>,
    /// φ with each cell's corners together (the per-vertex pass reads it alone).
    table: CornerTable,
    /// B's vertices for the AVX2 pass, when the CPU has it (eight vertices a step).
    #[cfg(target_arch = "x86_64")]
    soa: Option<crate::corner_table::avx2::Soa>,
}

impl SdfCollider {
    /// Takes A's baked grid (it must carry the VFF), A's box and B.
    pub fn new(grid: SdfGrid, a_bounds: Bounds, b: &Mesh) -> SdfCollider {
        assert!(grid.vff.is_some(), "the SDF collider needs a grid baked with its VFF");
        let b_local: Vec<Vec3A> = b.positions.iter().map(|p| Vec3A::from(*p)).collect();
        let table = CornerTable::new(&grid.spec, &grid.values);
        SdfCollider {
            a_bounds,
            #[cfg(target_arch = "x86_64")]
            soa: crate::corner_table::avx2::usable(&table).then(|| crate::corner_table::avx2::Soa::new(&b_local)),
            b_local,
            b_centre: b.bounds().center(),
            b_centroid: b.volume_centroid(),
            xf: Placement::default().transform(Vec3::ZERO),
            hits: Vec::with_capacity(b.vertex_count()),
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

    /// The per-vertex pass on eight vertices a step, where the CPU allows (AVX2): the broad
    /// phase and the number of hits written to `hits`, or `None` to take the scalar pass.
    #[inline]
    fn fast_pass(&mut self, xf: &RigidTransform) -> Option<(super::BroadPhase, usize)> {
        #[cfg(target_arch = "x86_64")]
        if let Some(soa) = &self.soa {
            // SAFETY: `soa` exists only when `avx2::usable` found AVX2 on this CPU (see `new`).
            let (lo, hi, count) =
                unsafe { crate::corner_table::avx2::pass(&self.table, &xf.forward, soa, &mut self.hits) };
            let b_world = Bounds { min: lo.into(), max: hi.into() };
            return Some((super::BroadPhase { overlap: b_world.overlaps(&self.a_bounds), b_world }, count));
        }
        let _ = xf; // unused where there is no SIMD pass
        None
    }

    /// Tests B placed by `placement`, with interpolation `interp` and elasticity `k`.
    pub fn query(&mut self, placement: &Placement, interp: Interp, k: f32, out: &mut SdfContact) {
        let xf = placement.transform(self.b_centre);
        self.xf = xf;
        out.b_in_a.clear();
        out.phi.clear();
        out.forces.clear();
        let mut sum = ForceSum::default();
        let fast = if interp == Interp::Trilinear {
            self.hits.resize(self.b_local.len(), Hit::default());
            self.fast_pass(&xf)
        } else {
            None
        };
        // The VFF exists: checked in `new`.
        let vff = self.grid.vff.as_deref().unwrap_or(&[]);
        let bp = match interp {
            // Trilinear φ in the broad phase's own pass over B: B's vertices are read once.
            Interp::Trilinear => {
                let (table, lk) = (&self.table, *self.table.lookup());
                let (bp, count) = match fast {
                    Some(done) => done,
                    None => {
                        let (hits, mut count) = (&mut self.hits, 0);
                        let bp = broad_phase_with(&self.b_local, &xf, &self.a_bounds, |i, p| {
                            let Some((base, f)) = lk.cell(p) else { return };
                            let phi = table.lerp(base, f);
                            // Written always, kept when inside: no branch on φ's sign, which
                            // follows no pattern along B's vertex order and mispredicted often.
                            hits[count] = Hit { vertex: i, phi, base, f };
                            count += (phi < 0.0) as usize;
                        });
                        (bp, count)
                    }
                };
                let hits = &self.hits;
                // The VFF only where it is needed: most lookups touch φ alone.
                for h in &hits[..count] {
                    let f = penalty(h.phi, lk.lerp_vec3(vff, h.base, h.f), k);
                    out.b_in_a.push(h.vertex);
                    out.phi.push(h.phi);
                    out.forces.push(f);
                    sum.add(xf.forward.transform_point3a(self.b_local[h.vertex as usize]).into(), f);
                }
                bp
            }
            Interp::Idw => broad_phase_with(&self.b_local, &xf, &self.a_bounds, |_, _| {}),
        };
        out.aabb_overlap = bp.overlap;
        out.point = bp.b_world.center();
        out.centroid = xf.apply(self.b_centroid);
        if !bp.overlap {
            // No contact without overlapping boxes, whatever φ interpolates to near A's box.
            out.b_in_a.clear();
            out.phi.clear();
            out.forces.clear();
            sum = ForceSum::default();
        } else {
            match interp {
                Interp::Trilinear => {}
                Interp::Idw => {
                    for (i, p) in self.b_local.iter().map(|p| Vec3::from(xf.forward.transform_point3a(*p))).enumerate()
                    {
                        let Some((idx, w)) = self.grid.weights(p, interp) else { continue };
                        let phi: f32 = (0..8).map(|c| w[c] * self.grid.values[idx[c]]).sum();
                        if phi < 0.0 {
                            let v: Vec3 = (0..8).map(|c| w[c] * vff[idx[c]]).sum();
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
        let (total, torque) = sum.about(out.point);
        let (_, torque_c) = sum.about(out.centroid);
        out.total = total;
        out.torque = torque;
        out.torque_about_centroid = torque_c;
    }
}
