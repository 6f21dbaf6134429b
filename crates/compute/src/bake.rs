//! SDF baking on the GPU: the BVH and triangles in storage buffers, one invocation per sample
//! (`shaders/bake.wgsl`), grids larger than one storage binding baked in slabs of whole rows.
//! Mirrors `geometry::grid::bake::bake`; tests hold it to the CPU within 1e-5 of the box diagonal.

use crate::context::{GpuContext, GpuError};
use crate::shaders;
use crate::util::{bind, groups, read_back, storage, storage_empty};
use geometry::distance::record::PointRecord;
use geometry::sign::SignMethod;
use geometry::{GridSpec, MeshDistance, SdfGrid};
use glam::{Vec3, Vec4};

use crate::shaders::BAKE_STACK as STACK;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct GpuNode {
    min: [f32; 3],
    prim_count: u32,
    max: [f32; 3],
    first_index: u32,
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Params {
    origin: [f32; 3],
    spacing: f32,
    dims: [u32; 3],
    sign_mode: u32,
    first_row: u32,
    sample_count: u32,
    with_vff: u32,
    _pad: u32,
    box_min: [f32; 3],
    /// The mesh's largest |coordinate| (the closest-point search's rounding slack).
    extent: f32,
    box_max: [f32; 3],
    _pad2: f32,
}

/// A mesh's BVH uploaded once, ready to bake any grid and to answer point queries.
pub struct GpuBaker {
    ctx: GpuContext,
    pipeline: wgpu::ComputePipeline,
    /// The point-query entry of the same shader, compiled when first asked for.
    query_pipeline: std::sync::OnceLock<wgpu::ComputePipeline>,
    nodes: wgpu::Buffer,
    tris: wgpu::Buffer,
    wind: wgpu::Buffer,
    sign_mode: u32,
    bounds: geometry::Bounds,
    extent: f32,
    binding_limit: u64,
}

impl GpuBaker {
    /// Uploads the BVH nodes, the leaf-order triangles and (winding method) the dipole data.
    pub fn new(ctx: &GpuContext, md: &MeshDistance) -> Result<GpuBaker, GpuError> {
        if md.bvh.max_depth > STACK {
            return Err(GpuError::TooLarge(format!(
                "BVH depth {} exceeds the shader's stack of {STACK}",
                md.bvh.max_depth
            )));
        }
        let nodes: Vec<GpuNode> = md
            .bvh
            .bvh
            .nodes
            .iter()
            .map(|n| GpuNode {
                min: n.aabb.min.to_array(),
                prim_count: n.prim_count,
                max: n.aabb.max.to_array(),
                first_index: n.first_index,
            })
            .collect();
        let tris: Vec<Vec4> =
            md.bvh.triangles.iter().flat_map(|t| [t.a, t.b, t.c].map(|v| Vec3::from(v).extend(0.0))).collect();
        let wind: Vec<Vec4> = match md.winding_tree() {
            Some(w) => w
                .node_data()
                .flat_map(|e| {
                    [
                        e.normal.extend(e.far2),
                        e.center.extend(e.radius),
                        e.moment[0].extend(e.area),
                        e.moment[1].extend(0.0),
                        e.moment[2].extend(e.inertia),
                    ]
                })
                .collect(),
            None => vec![Vec4::ZERO; 5],
        };
        for (what, bytes) in [("BVH nodes", nodes.len() * 32), ("triangles", tris.len() * 16)] {
            if bytes as u64 > ctx.max_binding() {
                return Err(GpuError::TooLarge(format!(
                    "{what} take {bytes} bytes, over this device's storage binding of {}",
                    ctx.max_binding()
                )));
            }
        }
        let none = wgpu::BufferUsages::empty();
        Ok(GpuBaker {
            pipeline: crate::util::pipeline(ctx, "bake", &shaders::bake(), "bake"),
            query_pipeline: std::sync::OnceLock::new(),
            nodes: storage(ctx, "bvh nodes", &nodes, none),
            tris: storage(ctx, "triangles", &tris, none),
            wind: storage(ctx, "winding", &wind, none),
            sign_mode: if md.sign == SignMethod::Winding { 1 } else { 0 },
            bounds: md.bounds,
            extent: md.bvh.extent,
            binding_limit: ctx.max_binding(),
            ctx: ctx.clone(),
        })
    }

    /// Caps the bytes of one output binding (below the device's own limit), so tests can force
    /// the slab path on small grids.
    pub fn with_binding_limit(mut self, bytes: u64) -> GpuBaker {
        self.binding_limit = bytes.min(self.ctx.max_binding()).max(4);
        self
    }

    /// Bakes φ (and the VFF) on `spec`, slab by slab, and reads it back.
    pub fn bake(&self, spec: GridSpec, with_vff: bool) -> Result<SdfGrid, GpuError> {
        let n = spec.len().ok_or_else(|| GpuError::TooLarge("grid too large".into()))?;
        let nz = spec.dims.z as usize;
        let rows = spec.dims.x as usize * spec.dims.y as usize;
        let per_sample = if with_vff { 16 } else { 4 };
        // Whole rows per slab, as many as one binding (and 2^31 invocations) allows.
        let max_rows = ((self.binding_limit / per_sample) as usize / nz).clamp(1, (1usize << 31) / nz.max(1));
        let slab_rows = max_rows.min(rows);
        let slab_samples = slab_rows * nz;
        let values_buf = storage_empty(&self.ctx, "values", (slab_samples * 4) as u64, wgpu::BufferUsages::empty());
        let vff_buf = storage_empty(
            &self.ctx,
            "vff",
            if with_vff { (slab_samples * 16) as u64 } else { 16 },
            wgpu::BufferUsages::empty(),
        );
        let params_buf = self.ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("bake params"),
            size: std::mem::size_of::<Params>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let layout = self.pipeline.get_bind_group_layout(0);
        let group =
            bind(&self.ctx, &layout, &[&self.nodes, &self.tris, &self.wind, &params_buf, &values_buf, &vff_buf]);
        let mut values = Vec::with_capacity(n);
        let mut vff = if with_vff { Vec::with_capacity(n) } else { Vec::new() };
        let mut row = 0;
        while row < rows {
            let count = slab_rows.min(rows - row);
            let samples = count * nz;
            let p = Params {
                origin: spec.origin.to_array(),
                spacing: spec.spacing,
                dims: spec.dims.to_array(),
                sign_mode: self.sign_mode,
                first_row: row as u32,
                sample_count: samples as u32,
                with_vff: with_vff as u32,
                _pad: 0,
                box_min: self.bounds.min.to_array(),
                extent: self.extent,
                box_max: self.bounds.max.to_array(),
                _pad2: 0.0,
            };
            self.ctx.queue.write_buffer(&params_buf, 0, bytemuck::bytes_of(&p));
            let mut enc = self.ctx.device.create_command_encoder(&Default::default());
            {
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_pipeline(&self.pipeline);
                pass.set_bind_group(0, &group, &[]);
                let (gx, gy) = groups(samples as u32, 64);
                pass.dispatch_workgroups(gx, gy, 1);
            }
            self.ctx.queue.submit([enc.finish()]);
            values.extend(read_back::<f32>(&self.ctx, &values_buf, 0, samples)?);
            if with_vff {
                vff.extend(read_back::<Vec4>(&self.ctx, &vff_buf, 0, samples)?.into_iter().map(|v| v.truncate()));
            }
            row += count;
        }
        Ok(SdfGrid { spec, values, vff: with_vff.then_some(vff) })
    }

    /// φ and the nearest triangle at each point: the exact signed distance by the bake's search
    /// and sign rule, and the leaf-order index of the triangle it found (see
    /// [`MeshDistance::record_at_leaf`]), in slabs of one storage binding.
    pub fn query_points(&self, points: &[Vec3]) -> Result<Vec<(f32, u32)>, GpuError> {
        let mut out = Vec::with_capacity(points.len());
        if points.is_empty() {
            return Ok(out);
        }
        let pipeline =
            self.query_pipeline.get_or_init(|| crate::util::pipeline(&self.ctx, "query", &shaders::bake(), "query"));
        // 16 bytes a point in, 16 + 4 out; slabs under one binding and 2^31 invocations.
        let slab = ((self.binding_limit / 16) as usize).clamp(1, 1 << 31).min(points.len());
        let values_buf = storage_empty(&self.ctx, "query values", (slab * 4) as u64, wgpu::BufferUsages::empty());
        let points_buf = storage_empty(&self.ctx, "query points", (slab * 16) as u64, wgpu::BufferUsages::COPY_DST);
        let params_buf = self.ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("query params"),
            size: std::mem::size_of::<Params>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let layout = pipeline.get_bind_group_layout(0);
        let group =
            bind(&self.ctx, &layout, &[&self.nodes, &self.tris, &self.wind, &params_buf, &values_buf, &points_buf]);
        for chunk in points.chunks(slab) {
            let n = chunk.len();
            let p = Params {
                origin: [0.0; 3],
                spacing: 0.0,
                dims: [0; 3],
                sign_mode: self.sign_mode,
                first_row: 0,
                sample_count: n as u32,
                with_vff: 0,
                _pad: 0,
                box_min: self.bounds.min.to_array(),
                extent: self.extent,
                box_max: self.bounds.max.to_array(),
                _pad2: 0.0,
            };
            let padded: Vec<Vec4> = chunk.iter().map(|v| v.extend(0.0)).collect();
            self.ctx.queue.write_buffer(&params_buf, 0, bytemuck::bytes_of(&p));
            self.ctx.queue.write_buffer(&points_buf, 0, bytemuck::cast_slice(&padded));
            let mut enc = self.ctx.device.create_command_encoder(&Default::default());
            {
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, &group, &[]);
                let (gx, gy) = groups(n as u32, 64);
                pass.dispatch_workgroups(gx, gy, 1);
            }
            self.ctx.queue.submit([enc.finish()]);
            let phi = read_back::<f32>(&self.ctx, &values_buf, 0, n)?;
            let found = read_back::<Vec4>(&self.ctx, &points_buf, 0, n)?;
            out.extend(phi.into_iter().zip(found).map(|(d, v)| (d, v.w.to_bits())));
        }
        Ok(out)
    }

    /// The per-point records of `points` on the GPU into `out`: φ and the triangle from
    /// [`GpuBaker::query_points`], the rest on the CPU from that triangle
    /// ([`MeshDistance::record_at_leaf`]); `md` is the structure this baker was made from.
    /// Non-finite points get [`PointRecord::NONE`].
    pub fn records(&self, md: &MeshDistance, points: &[Vec3], out: &mut [PointRecord]) -> Result<(), GpuError> {
        assert_eq!(points.len(), out.len(), "one output per point");
        // Non-finite points never reach the shader (its search would not end well).
        let safe: Vec<Vec3> = points.iter().map(|p| if p.is_finite() { *p } else { Vec3::ZERO }).collect();
        let found = self.query_points(&safe)?;
        use rayon::prelude::*;
        out.par_iter_mut().zip(points).zip(found).for_each(|((o, p), (d, leaf))| {
            *o = if p.is_finite() { md.record_at_leaf(*p, leaf, d) } else { PointRecord::NONE };
        });
        Ok(())
    }
}
