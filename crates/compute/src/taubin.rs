//! Taubin iterations on the GPU: the CSR one-ring in storage buffers, positions ping-ponging
//! between two buffers, up to [`PASSES_PER_SUBMIT`] passes recorded into one submission.
//! Mirrors `geometry::smooth::taubin` (tests hold it to the CPU result).

use crate::context::{GpuContext, GpuError};
use crate::shaders;
use crate::util::{Slot, bind, groups, layout, pipeline_with, read_back, storage, storage_empty, wait};
use geometry::Adjacency;
use geometry::smooth::taubin::{Mode, Schedule};
use glam::{Vec3, Vec4};

/// Passes recorded per submission (each a dispatch with its own λ or −μ).
pub const PASSES_PER_SUBMIT: usize = 256;
/// Uniform offset alignment every device supports.
const PARAM_STRIDE: u64 = 256;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct PassParams {
    factor: f32,
    count: u32,
    _pad: [u32; 2],
}

/// A mesh's positions and one-ring on the GPU, ready to smooth. Built once; `run` and `step`
/// allocate nothing.
pub struct GpuSmoother {
    ctx: GpuContext,
    pipeline: wgpu::ComputePipeline,
    /// `groups[0]` reads A writes B, `groups[1]` reads B writes A.
    groups: [wgpu::BindGroup; 2],
    params: wgpu::Buffer,
    params_group: wgpu::BindGroup,
    pos: [wgpu::Buffer; 2],
    /// Index of the buffer holding the current positions.
    cur: usize,
    n: u32,
    staged: Vec<u8>,
}

impl GpuSmoother {
    /// Uploads positions (as vec4) and the adjacency.
    pub fn new(ctx: &GpuContext, positions: &[Vec3], adj: &Adjacency) -> Result<GpuSmoother, GpuError> {
        let n = positions.len();
        if adj.len() != n {
            return Err(GpuError::Failed("adjacency and positions disagree on the vertex count".into()));
        }
        let bytes = (n as u64) * 16;
        if bytes > ctx.max_binding() || adj.neighbors.len() as u64 * 4 > ctx.max_binding() {
            return Err(GpuError::TooLarge(format!(
                "{n} vertices exceed this device's storage binding of {} bytes",
                ctx.max_binding()
            )));
        }
        let g0 = layout(ctx, &[Slot::Read, Slot::Read, Slot::Read, Slot::ReadWrite]);
        let g1 = layout(ctx, &[Slot::UniformDynamic(16)]);
        let pipeline = pipeline_with(ctx, "taubin", shaders::TAUBIN, "laplacian_pass", &[&g0, &g1]);
        let v4: Vec<Vec4> = positions.iter().map(|p| p.extend(0.0)).collect();
        let a = storage(ctx, "pos a", &v4, wgpu::BufferUsages::COPY_SRC);
        let b = storage_empty(ctx, "pos b", bytes, wgpu::BufferUsages::empty());
        let offsets = storage(ctx, "offsets", &adj.offsets, wgpu::BufferUsages::empty());
        let neighbors = storage(ctx, "neighbors", &adj.neighbors, wgpu::BufferUsages::empty());
        let groups = [bind(ctx, &g0, &[&offsets, &neighbors, &a, &b]), bind(ctx, &g0, &[&offsets, &neighbors, &b, &a])];
        let params = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("taubin params"),
            size: PARAM_STRIDE * PASSES_PER_SUBMIT as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let params_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &g1,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &params,
                    offset: 0,
                    size: wgpu::BufferSize::new(16),
                }),
            }],
        });
        Ok(GpuSmoother {
            ctx: ctx.clone(),
            pipeline,
            groups,
            params,
            params_group,
            pos: [a, b],
            cur: 0,
            n: n as u32,
            staged: vec![0; (PARAM_STRIDE as usize) * PASSES_PER_SUBMIT],
        })
    }

    /// Records and submits the passes with the given factors (λ shrinks, −μ inflates).
    fn passes(&mut self, factors: &[f32]) {
        for chunk in factors.chunks(PASSES_PER_SUBMIT) {
            for (k, &f) in chunk.iter().enumerate() {
                let p = PassParams { factor: f, count: self.n, _pad: [0; 2] };
                let at = k * PARAM_STRIDE as usize;
                self.staged[at..at + 16].copy_from_slice(bytemuck::bytes_of(&p));
            }
            self.ctx.queue.write_buffer(&self.params, 0, &self.staged[..chunk.len() * PARAM_STRIDE as usize]);
            let mut enc = self.ctx.device.create_command_encoder(&Default::default());
            {
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_pipeline(&self.pipeline);
                let (gx, gy) = groups(self.n, 256);
                for k in 0..chunk.len() {
                    pass.set_bind_group(0, &self.groups[self.cur], &[]);
                    pass.set_bind_group(1, &self.params_group, &[(k as u64 * PARAM_STRIDE) as u32]);
                    pass.dispatch_workgroups(gx, gy, 1);
                    self.cur ^= 1;
                }
            }
            self.ctx.queue.submit([enc.finish()]);
        }
    }

    /// One iteration of `mode` (see `geometry::smooth::taubin`), submitted without waiting.
    pub fn step(&mut self, mode: Mode, lambda: f32, mu: f32) {
        match mode {
            Mode::Shrink => self.passes(&[lambda]),
            Mode::Inflate => self.passes(&[-mu, lambda]),
            Mode::Taubin => self.passes(&[lambda, -mu]),
        }
    }

    /// `iterations` iterations with λ from the schedule, many passes per submission.
    pub fn run(&mut self, mode: Mode, schedule: &Schedule, mu: f32, iterations: usize) {
        let mut factors = Vec::with_capacity(PASSES_PER_SUBMIT);
        for it in 0..iterations {
            let l = schedule.lambda_at(it);
            match mode {
                Mode::Shrink => factors.push(l),
                Mode::Inflate => factors.extend([-mu, l]),
                Mode::Taubin => factors.extend([l, -mu]),
            }
            if factors.len() >= PASSES_PER_SUBMIT {
                self.passes(&factors);
                factors.clear();
            }
        }
        self.passes(&factors);
    }

    /// Waits for the submitted passes.
    pub fn finish(&self) -> Result<(), GpuError> {
        wait(&self.ctx)
    }

    /// The buffer holding the current positions (vec4 per vertex), e.g. for rendering.
    pub fn positions_buffer(&self) -> &wgpu::Buffer {
        &self.pos[self.cur]
    }

    /// Copies the current positions back.
    pub fn read_positions(&self) -> Result<Vec<Vec3>, GpuError> {
        let v: Vec<Vec4> = read_back(&self.ctx, &self.pos[self.cur], 0, self.n as usize)?;
        Ok(v.into_iter().map(|p| p.truncate()).collect())
    }
}
