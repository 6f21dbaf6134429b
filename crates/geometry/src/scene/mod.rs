//! Scenes: several meshes, each placed by one or more instances (a [`Placement`] as `collide`
//! places B), under a two-level hierarchy: each mesh's own BVH in its own frame, and a small
//! tree over the instances' world boxes ([`top`]). Moving an instance recomputes its world box
//! and refits the top tree; no mesh's tree is touched.
//!
//! A point's answer is the nearest instance's record (its distance in world units, its closest
//! point, triangle, barycentrics and normal in the world, `mesh` the instance's index), signed
//! negative when the point is inside any instance: with closed instances that is the signed
//! distance of their union wherever the nearest surface is not buried inside another solid,
//! and it is what one mesh made of all the placed triangles gives with winding-number signs
//! ([`Scene::flatten`]).

pub mod file;
mod top;

use crate::collide::placement::{Placement, SimilarityTransform};
use crate::distance::MeshDistance;
use crate::distance::record::{BLOCK, PointRecord};
use crate::mesh::Mesh;
use glam::{Vec3, Vec3A};
use rayon::prelude::*;
use top::TopTree;

/// Records of one mesh's points in its own frame: `(mesh, points, out)` (the CPU's
/// [`MeshDistance::records`], or another device's search).
pub type PerMesh<'a> = dyn Fn(u32, &[Vec3], &mut [PointRecord]) + Sync + 'a;

/// A block's candidates: (instance, point, squared box distance) for each, and each point's
/// first-round instance (instance, point).
type Candidates = (Vec<(u32, u32, f32)>, Vec<(u32, u32)>);

/// One placed copy of a mesh.
#[derive(Debug, Clone, Copy)]
pub struct Instance {
    /// Index of its mesh in the scene.
    pub mesh: u32,
    /// Where it is: scaled about the mesh's box centre, rotated about it, translated.
    pub placement: Placement,
    xf: SimilarityTransform,
    /// Whether the placement is the identity: points are then queried as given, so a scene of
    /// one unmoved mesh answers the mesh's own bits.
    identity: bool,
}

/// Meshes prepared for queries and their instances.
#[derive(Default)]
pub struct Scene {
    meshes: Vec<MeshDistance>,
    instances: Vec<Instance>,
    top: TopTree,
    /// Each instance's world box, as the top tree holds it.
    boxes: Vec<(Vec3A, Vec3A)>,
    /// Each instance's world boxes of its tree's top subtrees (up to sixteen): a tighter lower
    /// bound on the distance to its surface than the whole box.
    parts: Vec<Vec<(Vec3A, Vec3A)>>,
}

impl Scene {
    /// An empty scene.
    pub fn new() -> Scene {
        Scene::default()
    }

    /// Adds a prepared mesh (not yet placed anywhere); returns its index.
    pub fn add_mesh(&mut self, mesh: MeshDistance) -> u32 {
        self.meshes.push(mesh);
        (self.meshes.len() - 1) as u32
    }

    /// Places mesh `mesh` by `placement`; returns the instance's index (what records name).
    /// The top tree is rebuilt (instances are few; their meshes' trees are untouched).
    ///
    /// # Panics
    /// When `mesh` is not a mesh of the scene.
    pub fn add_instance(&mut self, mesh: u32, placement: Placement) -> u32 {
        assert!((mesh as usize) < self.meshes.len(), "mesh {mesh} is not in the scene");
        let inst = self.instance(mesh, placement);
        self.instances.push(inst);
        (self.boxes, self.parts) = (self.world_boxes(), self.part_boxes());
        self.top = TopTree::build(&self.boxes);
        (self.instances.len() - 1) as u32
    }

    /// Moves instance `i`: its world box is recomputed and the top tree refit (nothing else).
    ///
    /// # Panics
    /// When `i` is not an instance of the scene.
    pub fn set_placement(&mut self, i: u32, placement: Placement) {
        let mesh = self.instances[i as usize].mesh;
        self.instances[i as usize] = self.instance(mesh, placement);
        (self.boxes, self.parts) = (self.world_boxes(), self.part_boxes());
        self.top.refit(&self.boxes);
    }

    /// Moves mesh `mesh`'s vertices ([`MeshDistance::refit`]: the same triangles) and refits
    /// the top tree over its instances' new boxes.
    pub fn refit_mesh(
        &mut self,
        mesh: u32,
        moved: &Mesh,
    ) -> Result<crate::bvh::refit::RefitReport, crate::bvh::refit::RefitError> {
        let r = self.meshes[mesh as usize].refit(moved)?;
        for i in 0..self.instances.len() {
            if self.instances[i].mesh == mesh {
                self.instances[i] = self.instance(mesh, self.instances[i].placement);
            }
        }
        (self.boxes, self.parts) = (self.world_boxes(), self.part_boxes());
        self.top.refit(&self.boxes);
        Ok(r)
    }

    /// The prepared meshes.
    pub fn meshes(&self) -> &[MeshDistance] {
        &self.meshes
    }

    /// The instances, in the order they were added.
    pub fn instances(&self) -> &[Instance] {
        &self.instances
    }

    fn instance(&self, mesh: u32, placement: Placement) -> Instance {
        let centre = self.meshes[mesh as usize].bounds.centre();
        Instance { mesh, placement, xf: placement.transform(centre), identity: placement == Placement::default() }
    }

    /// Every instance's world boxes of its tree's top subtrees: the four-wide root's children,
    /// an inner child replaced by its own children.
    fn part_boxes(&self) -> Vec<Vec<(Vec3A, Vec3A)>> {
        use crate::bvh::wide4::LEAF_BIT;
        self.instances
            .iter()
            .zip(&self.world_boxes())
            .map(|(inst, whole)| {
                let wide = &self.meshes[inst.mesh as usize].bvh.wide;
                if wide.root & LEAF_BIT != 0 || wide.nodes.is_empty() {
                    return vec![*whole];
                }
                let lane = |n: &crate::bvh::wide4::Node4, l: usize| {
                    let lo = Vec3A::new(n.min[0][l], n.min[1][l], n.min[2][l]);
                    let hi = Vec3A::new(n.max[0][l], n.max[1][l], n.max[2][l]);
                    if inst.identity { (lo, hi) } else { inst.xf.box_to_world(lo, hi) }
                };
                let root = &wide.nodes[wide.root as usize];
                let mut out = Vec::with_capacity(16);
                for l in (0..4).filter(|&l| root.child[l] != u32::MAX) {
                    let c = root.child[l];
                    if c & LEAF_BIT != 0 {
                        out.push(lane(root, l));
                    } else {
                        let n = &wide.nodes[c as usize];
                        out.extend((0..4).filter(|&m| n.child[m] != u32::MAX).map(|m| lane(n, m)));
                    }
                }
                out
            })
            .collect()
    }

    /// Every instance's world box (min, max).
    fn world_boxes(&self) -> Vec<(Vec3A, Vec3A)> {
        self.instances
            .iter()
            .map(|inst| {
                let b = &self.meshes[inst.mesh as usize].bounds;
                let (lo, hi) = (Vec3A::from(b.min), Vec3A::from(b.max));
                if inst.identity { (lo, hi) } else { inst.xf.box_to_world(lo, hi) }
            })
            .collect()
    }

    /// The record of every point of `points` into `out` (the same length): see the module's
    /// notes. Exact: each instance's distance is its mesh's exact distance times the scale.
    /// Blocks of [`BLOCK`] input points are answered independently (the same answers however
    /// the input is cut into whole blocks), in parallel. Non-finite points and an empty scene
    /// give [`PointRecord::NONE`].
    ///
    /// # Panics
    /// When `out` and `points` differ in length.
    pub fn records(&self, points: &[Vec3], out: &mut [PointRecord]) {
        self.records_with(points, out, &|m, p, o| self.meshes[m as usize].records(p, o));
    }

    /// [`Scene::records`] with each mesh's records made by `per_mesh(mesh, points, out)` (points
    /// in the mesh's frame; another device's search, for one): the instances' candidates,
    /// frames and the nearest are chosen as [`Scene::records`] chooses them.
    ///
    /// # Panics
    /// When `out` and `points` differ in length.
    pub fn records_with(&self, points: &[Vec3], out: &mut [PointRecord], per_mesh: &PerMesh<'_>) {
        assert_eq!(points.len(), out.len(), "one output per point");
        if self.instances.is_empty() {
            out.fill(PointRecord::NONE);
            return;
        }
        if let [only] = self.instances.as_slice()
            && only.identity
        {
            // One unmoved mesh: its own records, its own bits.
            return per_mesh(only.mesh, points, out);
        }
        out.par_chunks_mut(BLOCK)
            .zip(points.par_chunks(BLOCK))
            .for_each(|(out, points)| self.block(points, out, per_mesh));
    }

    /// One block, in two rounds of batches (each instance's points at once): first every
    /// point against the instance whose box is nearest (the least farthest corner among boxes
    /// that hold it), then against the other candidates whose box is no farther than that
    /// first answer, keeping the nearest; every instance whose box holds the point is asked, so
    /// the sign is "inside any".
    fn block(&self, points: &[Vec3], out: &mut [PointRecord], per_mesh: &PerMesh<'_>) {
        // (instance, point, squared box distance) for every candidate, and the first round's
        // pick per point: found in parallel a slice at a time, concatenated in point order.
        let parts: Vec<Candidates> = points
            .par_chunks(4096)
            .enumerate()
            .map(|(c, slice)| {
                let (mut cands, mut first) = (Vec::with_capacity(2 * slice.len()), Vec::with_capacity(slice.len()));
                let (mut found, mut stack) = (Vec::new(), Vec::new());
                for (j, p) in slice.iter().enumerate() {
                    if !p.is_finite() {
                        continue;
                    }
                    let (k, p) = ((c * 4096 + j) as u32, Vec3A::from(*p));
                    self.top.candidates(p, &mut stack, &mut found);
                    let mut pick = (f32::INFINITY, f32::INFINITY, u32::MAX);
                    let gap = |(lo, hi): (Vec3A, Vec3A)| (lo - p).max(p - hi).max(Vec3A::ZERO).length_squared();
                    for &i in &found {
                        let (lo, hi) = self.boxes[i as usize];
                        let far = (p - lo).abs().max((hi - p).abs()).length_squared();
                        // The surface's lower bound from the subtrees' boxes; an instance whose
                        // whole box holds the point is asked in any case (for the sign).
                        let near = self.parts[i as usize].iter().map(|&b| gap(b)).fold(f32::INFINITY, f32::min);
                        let holds = gap((lo, hi)) == 0.0;
                        if (near, far, i) < pick {
                            pick = (near, far, i);
                        }
                        cands.push((i, k, if holds { 0.0 } else { near }));
                    }
                    if pick.2 != u32::MAX {
                        first.push((pick.2, k));
                    }
                }
                (cands, first)
            })
            .collect();
        let cands: Vec<(u32, u32, f32)> = parts.iter().flat_map(|p| p.0.iter().copied()).collect();
        let mut first: Vec<(u32, u32)> = parts.iter().flat_map(|p| p.1.iter().copied()).collect();
        out.fill(PointRecord::NONE);
        let mut inside = vec![false; points.len()];
        let mut batch = Batch::default();
        first.par_sort_unstable();
        self.round(&first, points, out, &mut inside, &mut batch, per_mesh);
        // The second round: candidates not yet asked whose box is within the first answer.
        let mut second: Vec<(u32, u32)> = cands
            .par_iter()
            .filter(|&&(i, k, near)| {
                let o = &out[k as usize];
                // A few ulps over, against the box distance's rounding.
                i != o.mesh && near <= o.distance * o.distance * (1.0 + 1e-5)
            })
            .map(|&(i, k, _)| (i, k))
            .collect();
        second.par_sort_unstable();
        self.round(&second, points, out, &mut inside, &mut batch, per_mesh);
        for (o, inside) in out.iter_mut().zip(inside) {
            if o.mesh != u32::MAX && o.distance != 0.0 {
                o.distance = if inside { -o.distance.abs() } else { o.distance.abs() };
            }
        }
    }

    /// One round: the (instance, point) pairs, sorted by instance, answered an instance at a time
    /// and merged into `out` (the nearer wins; at a tie the lower instance).
    fn round(
        &self,
        pairs: &[(u32, u32)],
        points: &[Vec3],
        out: &mut [PointRecord],
        inside: &mut [bool],
        batch: &mut Batch,
        per_mesh: &PerMesh<'_>,
    ) {
        for group in pairs.chunk_by(|a, b| a.0 == b.0) {
            let inst = &self.instances[group[0].0 as usize];
            batch.local.clear();
            batch.local.extend(group.iter().map(|&(_, k)| {
                let p = points[k as usize];
                if inst.identity { p } else { inst.xf.unapply(p) }
            }));
            batch.recs.clear();
            batch.recs.resize(batch.local.len(), PointRecord::NONE);
            per_mesh(inst.mesh, &batch.local, &mut batch.recs);
            for (&(i, k), r) in group.iter().zip(&batch.recs) {
                let r = if inst.identity { *r } else { to_world(r, &inst.xf) };
                let (o, k) = (&mut out[k as usize], k as usize);
                inside[k] |= r.distance < 0.0;
                let (d, best) = (r.distance.abs(), o.distance.abs());
                if o.mesh == u32::MAX || d < best || (d == best && i < o.mesh) {
                    *o = PointRecord { mesh: i, ..r };
                }
            }
        }
    }

    /// One mesh of every instance's placed triangles (in instance order; vertices placed as the
    /// queries place them): what `sdf`, `collide` and the window take for a scene.
    pub fn flatten(meshes: &[Mesh], instances: &[(u32, Placement)]) -> Mesh {
        let mut out = Mesh { positions: Vec::new(), triangles: Vec::new() };
        for &(m, placement) in instances {
            let mesh = &meshes[m as usize];
            let base = out.positions.len() as u32;
            let xf = placement.transform(mesh.bounds().centre());
            let identity = placement == Placement::default();
            out.positions.extend(mesh.positions.iter().map(|&p| if identity { p } else { xf.apply(p) }));
            out.triangles.extend(mesh.triangles.iter().map(|t| t.map(|v| v + base)));
        }
        out
    }
}

/// A round's buffers: an instance's points in its frame and their records.
#[derive(Default)]
struct Batch {
    local: Vec<Vec3>,
    recs: Vec<PointRecord>,
}

/// A record in an instance's frame taken to the world.
fn to_world(r: &PointRecord, xf: &SimilarityTransform) -> PointRecord {
    PointRecord {
        distance: r.distance * xf.scale,
        point: xf.apply(r.point),
        normal: (xf.forward.matrix3 * Vec3A::from(r.normal)).normalize_or_zero().into(),
        ..*r
    }
}
