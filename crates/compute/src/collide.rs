//! Collision on the GPU: B's vertices moved by the placement, φ and the VFF looked up in A's grid,
//! the inside flag and penalty force per vertex, and a workgroup reduction of the total force,
//! the moments and B's moved box (`shaders/collide.wgsl`). The grid lives either in storage
//! buffers or in 3D textures ([`GridStorage`]); both are kept so the bench can compare them.
//! Mirrors `geometry::collide::sdf::SdfCollider`.

use crate::context::{GpuContext, GpuError};
use crate::shaders;
use crate::util::{groups, read_back, storage, storage_empty};
use geometry::collide::force::ForceSum;
use geometry::collide::sdf::SdfContact;
use geometry::grid::Interp;
use geometry::{Bounds, Mesh, Placement, SdfGrid};
use glam::{Vec3, Vec4};
use wgpu::util::DeviceExt;

/// Where the grid lives on the GPU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GridStorage {
    /// φ and the three VFF components in four storage buffers.
    Buffer,
    /// φ in an R32Float and the VFF in an RGBA32Float 3D texture (textureLoad, no filtering).
    Texture,
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Params {
    c0: [f32; 4],
    c1: [f32; 4],
    c2: [f32; 4],
    t: [f32; 4],
    origin: [f32; 3],
    spacing: f32,
    dims: [u32; 3],
    count: u32,
    k: f32,
    interp: u32,
    inv_spacing: f32,
    _pad: u32,
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Partial {
    force: [f32; 4],
    moment: [f32; 4],
    bmin: [f32; 4],
    bmax: [f32; 4],
}

/// Sums over B's vertices from one dispatch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Totals {
    /// Σ F.
    pub force: Vec3,
    /// Σ p × F (about the origin).
    pub moment: Vec3,
    /// Number of vertices with φ < 0.
    pub inside: u32,
    /// B's moved box.
    pub b_world: Bounds,
}

/// A's grid and B's vertices on the GPU.
pub struct GpuCollider {
    ctx: GpuContext,
    pipeline: wgpu::ComputePipeline,
    group: wgpu::BindGroup,
    params: wgpu::Buffer,
    per_vertex: wgpu::Buffer,
    partials: wgpu::Buffer,
    n: u32,
    spec: geometry::GridSpec,
    a_bounds: Bounds,
    b_centre: Vec3,
    b_centroid: Vec3,
    staged: Vec<Vec4>,
}

impl GpuCollider {
    /// Uploads A's grid (with its VFF) as storage buffers, and B's vertices.
    pub fn new(ctx: &GpuContext, grid: &SdfGrid, a_bounds: Bounds, b: &Mesh) -> Result<GpuCollider, GpuError> {
        Self::with_storage(ctx, grid, a_bounds, b, GridStorage::Buffer)
    }

    /// As [`GpuCollider::new`], choosing where the grid lives.
    pub fn with_storage(
        ctx: &GpuContext,
        grid: &SdfGrid,
        a_bounds: Bounds,
        b: &Mesh,
        mode: GridStorage,
    ) -> Result<GpuCollider, GpuError> {
        let vff = grid.vff.as_ref().ok_or_else(|| GpuError::Failed("the grid has no VFF".into()))?;
        let n_samples = grid.values.len() as u64;
        let n = b.vertex_count();
        if n_samples * 4 > ctx.max_binding() || n as u64 * 16 > ctx.max_binding() {
            return Err(GpuError::TooLarge(format!(
                "a grid of {n_samples} samples or {n} vertices exceeds this device's storage binding of {} bytes",
                ctx.max_binding()
            )));
        }
        let none = wgpu::BufferUsages::empty();
        let verts: Vec<Vec4> = b.positions.iter().map(|p| p.extend(1.0)).collect();
        let verts = storage(ctx, "B vertices", &verts, none);
        let per_vertex = storage_empty(ctx, "per vertex", n as u64 * 16, none);
        let n_groups = (n as u32).div_ceil(256).max(1);
        let partials = storage_empty(ctx, "partials", n_groups as u64 * 64, none);
        let params = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("collide params"),
            size: std::mem::size_of::<Params>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let group = match mode {
            GridStorage::Buffer => {
                let comp = |c: usize| -> Vec<f32> { vff.iter().map(|v| v[c]).collect() };
                let bufs = [
                    storage(ctx, "phi", &grid.values, none),
                    storage(ctx, "vff x", &comp(0), none),
                    storage(ctx, "vff y", &comp(1), none),
                    storage(ctx, "vff z", &comp(2), none),
                ];
                let entries = bufs
                    .iter()
                    .enumerate()
                    .map(|(k, b)| wgpu::BindGroupEntry { binding: 4 + k as u32, resource: b.as_entire_binding() });
                Self::group(ctx, &params, &verts, &per_vertex, &partials, "collide_buffer", entries.collect())
            }
            GridStorage::Texture => {
                let d = grid.spec.dims;
                let max3 = ctx.device.limits().max_texture_dimension_3d;
                if d.max_element() > max3 {
                    return Err(GpuError::TooLarge(format!("grid dims {d} exceed the 3D texture limit {max3}")));
                }
                // Texel (x, y, z) = grid (k, j, i), so the C-order data uploads as it is.
                let size = wgpu::Extent3d { width: d.z, height: d.y, depth_or_array_layers: d.x };
                let tex = |label: &str, format: wgpu::TextureFormat, bytes: &[u8]| {
                    let desc = wgpu::TextureDescriptor {
                        label: Some(label),
                        size,
                        mip_level_count: 1,
                        sample_count: 1,
                        dimension: wgpu::TextureDimension::D3,
                        format,
                        usage: wgpu::TextureUsages::TEXTURE_BINDING,
                        view_formats: &[],
                    };
                    ctx.device
                        .create_texture_with_data(&ctx.queue, &desc, wgpu::util::TextureDataOrder::LayerMajor, bytes)
                        .create_view(&Default::default())
                };
                let vff4: Vec<Vec4> = vff.iter().map(|v| v.extend(0.0)).collect();
                let pv = tex("phi", wgpu::TextureFormat::R32Float, bytemuck::cast_slice(&grid.values));
                let vv = tex("vff", wgpu::TextureFormat::Rgba32Float, bytemuck::cast_slice(&vff4));
                let entries = vec![
                    wgpu::BindGroupEntry { binding: 8, resource: wgpu::BindingResource::TextureView(&pv) },
                    wgpu::BindGroupEntry { binding: 9, resource: wgpu::BindingResource::TextureView(&vv) },
                ];
                Self::group(ctx, &params, &verts, &per_vertex, &partials, "collide_texture", entries)
            }
        };
        Ok(Self::finish(ctx, group, params, per_vertex, partials, n, grid, a_bounds, b))
    }

    fn group<'a>(
        ctx: &GpuContext,
        params: &'a wgpu::Buffer,
        verts: &'a wgpu::Buffer,
        per_vertex: &'a wgpu::Buffer,
        partials: &'a wgpu::Buffer,
        entry: &str,
        grid_entries: Vec<wgpu::BindGroupEntry<'a>>,
    ) -> (wgpu::ComputePipeline, wgpu::BindGroup) {
        let pipeline = crate::util::pipeline(ctx, entry, shaders::COLLIDE, entry);
        let layout = pipeline.get_bind_group_layout(0);
        let mut entries = vec![
            wgpu::BindGroupEntry { binding: 0, resource: params.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: verts.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 2, resource: per_vertex.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 3, resource: partials.as_entire_binding() },
        ];
        entries.extend(grid_entries);
        let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(entry),
            layout: &layout,
            entries: &entries,
        });
        (pipeline, group)
    }

    #[allow(clippy::too_many_arguments)]
    fn finish(
        ctx: &GpuContext,
        (pipeline, group): (wgpu::ComputePipeline, wgpu::BindGroup),
        params: wgpu::Buffer,
        per_vertex: wgpu::Buffer,
        partials: wgpu::Buffer,
        n: usize,
        grid: &SdfGrid,
        a_bounds: Bounds,
        b: &Mesh,
    ) -> GpuCollider {
        GpuCollider {
            ctx: ctx.clone(),
            pipeline,
            group,
            params,
            per_vertex,
            partials,
            n: n as u32,
            spec: grid.spec,
            a_bounds,
            b_centre: b.bounds().centre(),
            b_centroid: b.volume_centroid(),
            staged: Vec::new(),
        }
    }

    /// Records and submits one dispatch for `placement`.
    fn dispatch(&self, placement: &Placement, interp: Interp, k: f32) {
        let xf = placement.transform(self.b_centre);
        let m = xf.forward.matrix3;
        let t = xf.forward.translation;
        let s = &self.spec;
        let p = Params {
            c0: Vec3::from(m.x_axis).extend(0.0).to_array(),
            c1: Vec3::from(m.y_axis).extend(0.0).to_array(),
            c2: Vec3::from(m.z_axis).extend(0.0).to_array(),
            t: Vec3::from(t).extend(0.0).to_array(),
            origin: s.origin.to_array(),
            spacing: s.spacing,
            dims: s.dims.to_array(),
            count: self.n,
            k,
            interp: if interp == Interp::Idw { 1 } else { 0 },
            // The CPU's lookup multiplies by this reciprocal (geometry::grid::CellLookup).
            inv_spacing: 1.0 / s.spacing,
            _pad: 0,
        };
        self.ctx.queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&p));
        let mut enc = self.ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.group, &[]);
            let (gx, gy) = groups(self.n, 256);
            pass.dispatch_workgroups(gx, gy, 1);
        }
        self.ctx.queue.submit([enc.finish()]);
    }

    /// One dispatch and the reduced sums only (what a physics step needs).
    pub fn query_totals(&self, placement: &Placement, interp: Interp, k: f32) -> Result<Totals, GpuError> {
        self.dispatch(placement, interp, k);
        let parts: Vec<Partial> = read_back(&self.ctx, &self.partials, 0, (self.n as usize).div_ceil(256).max(1))?;
        let (mut f, mut m, mut inside) = (glam::DVec3::ZERO, glam::DVec3::ZERO, 0.0f64);
        let mut b = Bounds::EMPTY;
        for p in &parts {
            f += Vec3::from_slice(&p.force[..3]).as_dvec3();
            inside += p.force[3] as f64;
            m += Vec3::from_slice(&p.moment[..3]).as_dvec3();
            b = b.grow(Vec3::from_slice(&p.bmin[..3])).grow(Vec3::from_slice(&p.bmax[..3]));
        }
        Ok(Totals { force: f.as_vec3(), moment: m.as_vec3(), inside: inside.round() as u32, b_world: b })
    }

    /// The full answer, as the CPU's `SdfCollider::query` gives it (per-vertex results read back).
    pub fn query(
        &mut self,
        placement: &Placement,
        interp: Interp,
        k: f32,
        out: &mut SdfContact,
    ) -> Result<(), GpuError> {
        let t = self.query_totals(placement, interp, k)?;
        let xf = placement.transform(self.b_centre);
        out.b_in_a.clear();
        out.phi.clear();
        out.forces.clear();
        out.aabb_overlap = t.b_world.overlaps(&self.a_bounds);
        out.point = t.b_world.centre();
        out.centroid = xf.apply(self.b_centroid);
        if out.aabb_overlap {
            self.staged = read_back(&self.ctx, &self.per_vertex, 0, self.n as usize)?;
            for (i, v) in self.staged.iter().enumerate() {
                if v.w < 0.0 {
                    out.b_in_a.push(i as u32);
                    out.phi.push(v.w);
                    out.forces.push(v.truncate());
                }
            }
            out.set_totals(&ForceSum { force: t.force.as_dvec3(), moment: t.moment.as_dvec3() });
        } else {
            out.set_totals(&ForceSum::default());
        }
        Ok(())
    }
}
