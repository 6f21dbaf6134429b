//! SIREN on the GPU: batched queries and training steps, the same algorithm as `neural::pass`
//! and `neural::train` (forward, ∇ₓf, the hand-derived second-order adjoint, the loss with the
//! robust sign term, Adam) as a sequence of small WGSL kernels (`shaders/siren.wgsl`) over one storage arena.
//! Tests hold it to the CPU: values, gradients and a step.
//!
//! The arena holds the parameters, their gradient, Adam's moments, a whole batch's inputs and
//! outputs, and one block of rows' activations; a batch runs block by block inside one
//! submission, each dispatch reading its offsets from a uniform record.

use crate::context::{GpuContext, GpuError};
use crate::util::{Slot, groups, layout, read_back, storage_empty, wait};
use neural::adam::Adam;
use neural::train::Batch;
use neural::{LossTerms, LossWeights, Siren, SirenConfig};

/// Rows per block of activations.
pub const BLOCK_ROWS: usize = 2048;
/// Uniform offset alignment every device supports.
const OP_STRIDE: usize = 256;

#[repr(C)]
#[derive(Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
struct Op {
    m: u32,
    n: u32,
    k: u32,
    acc: u32,
    a: u32,
    a_rs: u32,
    a_cs: u32,
    b: u32,
    b_rs: u32,
    b_cs: u32,
    c: u32,
    d: u32,
    e: u32,
    count: u32,
    _p: [u32; 2],
    f: [f32; 8],
}

#[derive(Clone, Copy, PartialEq, Eq)]
#[repr(usize)]
enum Kernel {
    Gemm,
    Sine,
    Broadcast,
    Hadamard,
    GradientAdjoint,
    ForwardAdjoint,
    ColumnSum,
    Output,
    OutputAdjoint,
    Outer,
    Loss,
    Adam,
    Zero,
}

const ENTRIES: [&str; 13] = [
    "gemm",
    "sine",
    "broadcast",
    "hadamard",
    "gradient_adjoint",
    "forward_adjoint",
    "column_sum",
    "output",
    "output_adjoint",
    "outer",
    "loss",
    "adam",
    "zero",
];

/// Where everything lives in the arena, in floats.
#[derive(Clone, Debug)]
struct Layout {
    params: u32,
    grads: u32,
    m: u32,
    v: u32,
    x: u32,
    normals: u32,
    flags: u32,
    f: u32,
    terms: u32,
    fbar: u32,
    g0: u32,
    t: u32,
    h: Vec<u32>,
    s: Vec<u32>,
    g: Vec<u32>,
    a: Vec<u32>,
    total: u64,
}

impl Layout {
    fn new(c: &SirenConfig, capacity: usize) -> Layout {
        let mut at = 0u64;
        let mut take = |n: usize| {
            let o = at;
            at += n as u64;
            o as u32
        };
        let p = c.parameters();
        let (params, grads, m, v) = (take(p), take(p), take(p), take(p));
        let (x, normals, flags, f, terms) =
            (take(3 * capacity), take(3 * capacity), take(capacity), take(capacity), take(5 * capacity));
        let (fbar, g0, t) = (take(BLOCK_ROWS), take(3 * BLOCK_ROWS), take(BLOCK_ROWS * c.width));
        let (mut h, mut s, mut g, mut a) = (vec![0], vec![0], vec![g0], vec![0]);
        for _ in 0..c.layers {
            h.push(take(BLOCK_ROWS * c.width));
            s.push(take(BLOCK_ROWS * c.width));
            g.push(take(BLOCK_ROWS * c.width));
            a.push(take(BLOCK_ROWS * c.width));
        }
        Layout { params, grads, m, v, x, normals, flags, f, terms, fbar, g0, t, h, s, g, a, total: at }
    }
}

/// A SIREN's parameters, gradient and Adam state on the GPU, for queries and training.
pub struct GpuSiren {
    ctx: GpuContext,
    config: SirenConfig,
    capacity: usize,
    lay: Layout,
    arena: wgpu::Buffer,
    arena_group: wgpu::BindGroup,
    ops: wgpu::Buffer,
    ops_group: wgpu::BindGroup,
    ops_capacity: usize,
    op_layout: wgpu::BindGroupLayout,
    pipelines: Vec<wgpu::ComputePipeline>,
    program: Vec<(Kernel, Op, (u32, u32))>,
    /// Adam's settings and step count (the moments live on the GPU).
    pub adam: Adam,
    /// The loss weights.
    pub weights: LossWeights,
}

impl GpuSiren {
    /// Uploads `net` (with zero Adam moments at learning rate `lr`) for batches or query chunks of
    /// up to `capacity` points.
    pub fn new(ctx: &GpuContext, net: &Siren, capacity: usize, lr: f32) -> Result<GpuSiren, GpuError> {
        let c = net.config;
        let capacity = capacity.max(1);
        let lay = Layout::new(&c, capacity);
        let bytes = lay.total * 4;
        if bytes > ctx.max_binding() || lay.total >= u32::MAX as u64 {
            return Err(GpuError::TooLarge(format!(
                "a width-{} network with {capacity} points per batch needs {bytes} bytes, this device binds {}",
                c.width,
                ctx.max_binding()
            )));
        }
        let arena = storage_empty(ctx, "siren arena", bytes, wgpu::BufferUsages::empty());
        let g0 = layout(ctx, &[Slot::ReadWrite]);
        let g1 = layout(ctx, &[Slot::UniformDynamic(std::mem::size_of::<Op>() as u64)]);
        let arena_group = crate::util::bind(ctx, &g0, &[&arena]);
        let module = ctx.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("siren"),
            source: wgpu::ShaderSource::Wgsl(crate::shaders::siren().into()),
        });
        let pl = ctx.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("siren"),
            bind_group_layouts: &[Some(&g0), Some(&g1)],
            immediate_size: 0,
        });
        let pipelines = ENTRIES
            .iter()
            .map(|e| {
                ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(e),
                    layout: Some(&pl),
                    module: &module,
                    entry_point: Some(e),
                    compilation_options: Default::default(),
                    cache: None,
                })
            })
            .collect();
        let ops_capacity = 64;
        let (ops, ops_group) = Self::op_buffer(ctx, &g1, ops_capacity);
        let mut s = GpuSiren {
            ctx: ctx.clone(),
            config: c,
            capacity,
            lay,
            arena,
            arena_group,
            ops,
            ops_group,
            ops_capacity,
            op_layout: g1,
            pipelines,
            program: Vec::new(),
            adam: Adam::new(0, lr),
            weights: LossWeights::default(),
        };
        s.set_params(&net.params);
        s.set_adam(&Adam::new(net.params.len(), lr));
        ctx.check()?;
        Ok(s)
    }

    fn op_buffer(ctx: &GpuContext, layout: &wgpu::BindGroupLayout, n: usize) -> (wgpu::Buffer, wgpu::BindGroup) {
        let buf = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("siren ops"),
            size: (OP_STRIDE * n) as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &buf,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<Op>() as u64),
                }),
            }],
        });
        (buf, group)
    }

    /// The architecture.
    pub fn config(&self) -> SirenConfig {
        self.config
    }

    /// Points per batch or query chunk at most.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    fn write(&self, at: u32, data: &[f32]) {
        if !data.is_empty() {
            self.ctx.queue.write_buffer(&self.arena, at as u64 * 4, bytemuck::cast_slice(data));
        }
    }

    /// Replaces the parameters.
    pub fn set_params(&mut self, params: &[f32]) {
        assert_eq!(params.len(), self.config.parameters());
        self.write(self.lay.params, params);
    }

    /// Replaces Adam's state (moments uploaded, settings and step count kept here).
    pub fn set_adam(&mut self, adam: &Adam) {
        assert_eq!(adam.m.len(), self.config.parameters());
        self.write(self.lay.m, &adam.m);
        self.write(self.lay.v, &adam.v);
        self.adam = Adam { m: Vec::new(), v: Vec::new(), ..adam.clone() };
    }

    /// The parameters, read back.
    pub fn params(&self) -> Result<Vec<f32>, GpuError> {
        read_back(&self.ctx, &self.arena, self.lay.params as u64 * 4, self.config.parameters())
    }

    /// Adam's state, read back.
    pub fn adam_state(&self) -> Result<Adam, GpuError> {
        let p = self.config.parameters();
        let m = read_back(&self.ctx, &self.arena, self.lay.m as u64 * 4, p)?;
        let v = read_back(&self.ctx, &self.arena, self.lay.v as u64 * 4, p)?;
        Ok(Adam { m, v, ..self.adam.clone() })
    }

    /// The gradient of the last [`GpuSiren::loss_gradient`] or step, read back.
    pub fn gradient(&self) -> Result<Vec<f32>, GpuError> {
        read_back(&self.ctx, &self.arena, self.lay.grads as u64 * 4, self.config.parameters())
    }

    fn push(&mut self, k: Kernel, op: Op) {
        let wg = match k {
            Kernel::Gemm => (op.n.div_ceil(16), op.m.div_ceil(16)),
            Kernel::ColumnSum | Kernel::OutputAdjoint => ((op.n + 1).div_ceil(256), 1),
            Kernel::Output | Kernel::Loss => groups(op.m, 256),
            _ => groups(op.count, 256),
        };
        self.program.push((k, op, wg));
    }

    /// C (m × n at c) = [C +] A·B with A's (i, k) at a + i·a_rs + k·a_cs and B's (k, j) at
    /// b + k·b_rs + j·b_cs.
    #[allow(clippy::too_many_arguments)]
    fn gemm(
        &mut self,
        c: u32,
        m: usize,
        n: usize,
        k: usize,
        a: (u32, usize, usize),
        b: (u32, usize, usize),
        acc: bool,
    ) {
        let op = Op {
            m: m as u32,
            n: n as u32,
            k: k as u32,
            acc: acc as u32,
            a: a.0,
            a_rs: a.1 as u32,
            a_cs: a.2 as u32,
            b: b.0,
            b_rs: b.1 as u32,
            b_cs: b.2 as u32,
            c,
            ..Op::default()
        };
        self.push(Kernel::Gemm, op);
    }

    fn weights_of(&self, l: usize) -> (u32, u32) {
        let (n_in, n_out) = self.config.shape(l);
        let w = self.lay.params + self.config.offset(l) as u32;
        (w, w + (n_in * n_out) as u32)
    }

    fn grads_of(&self, l: usize) -> (u32, u32) {
        let (n_in, n_out) = self.config.shape(l);
        let w = self.lay.grads + self.config.offset(l) as u32;
        (w, w + (n_in * n_out) as u32)
    }

    /// Forward pass of rows `start..start + rows` of the inputs, f into the outputs.
    fn record_forward(&mut self, start: usize, rows: usize) {
        let c = self.config;
        let x = self.lay.x + 3 * start as u32;
        for l in 1..=c.layers {
            let (n_in, n_out) = c.shape(l - 1);
            let (w, b) = self.weights_of(l - 1);
            let prev = if l == 1 { x } else { self.lay.h[l - 1] };
            let h = self.lay.h[l];
            self.gemm(h, rows, n_out, n_in, (prev, n_in, 1), (w, 1, n_in), false);
            let count = (rows * n_out) as u32;
            self.push(
                Kernel::Sine,
                Op {
                    count,
                    n: n_out as u32,
                    c: h,
                    d: self.lay.s[l],
                    a: b,
                    f: [c.omega0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                    ..Op::default()
                },
            );
        }
        let (wo, _) = self.weights_of(c.layers);
        let op = Op {
            m: rows as u32,
            n: c.width as u32,
            a: self.lay.h[c.layers],
            b: wo,
            c: self.lay.f + start as u32,
            ..Op::default()
        };
        self.push(Kernel::Output, op);
    }

    fn record_loss_gradient(&mut self, start: usize, rows: usize, batch: usize) {
        let c = self.config;
        let lay = self.lay.clone();
        let w0 = c.omega0;
        self.record_forward(start, rows);
        // ∇ₓf.
        let (wo, _) = self.weights_of(c.layers);
        self.push(
            Kernel::Broadcast,
            Op { count: (rows * c.width) as u32, n: c.width as u32, c: lay.g[c.layers], a: wo, ..Op::default() },
        );
        for l in (1..=c.layers).rev() {
            let (n_in, n_out) = c.shape(l - 1);
            let (w, _) = self.weights_of(l - 1);
            self.push(
                Kernel::Hadamard,
                Op { count: (rows * n_out) as u32, c: lay.a[l], a: lay.g[l], b: lay.s[l], ..Op::default() },
            );
            self.gemm(lay.g[l - 1], rows, n_in, n_out, (lay.a[l], n_out, 1), (w, n_in, 1), false);
        }
        // The loss and its derivatives in f and ∇f.
        let wt = self.weights;
        let op = Op {
            m: rows as u32,
            a: lay.f + start as u32,
            c: lay.g0,
            b: lay.normals + 3 * start as u32,
            d: lay.flags + start as u32,
            e: lay.fbar,
            k: lay.terms + 5 * start as u32,
            f: [wt.sdf, wt.inter, wt.inter_alpha, wt.normal, wt.eikonal, 1.0 / batch as f32, wt.sign, 0.0],
            ..Op::default()
        };
        self.push(Kernel::Loss, op);
        // The gradient pass's adjoint, upwards.
        for l in 1..=c.layers {
            let (n_in, n_out) = c.shape(l - 1);
            let (w, _) = self.weights_of(l - 1);
            let (gw, _) = self.grads_of(l - 1);
            self.gemm(lay.t, rows, n_out, n_in, (lay.g[l - 1], n_in, 1), (w, 1, n_in), false);
            self.gemm(gw, n_out, n_in, rows, (lay.a[l], 1, n_out), (lay.g[l - 1], n_in, 1), true);
            let op = Op {
                count: (rows * n_out) as u32,
                c: lay.g[l],
                d: lay.a[l],
                a: lay.t,
                b: lay.s[l],
                e: lay.h[l],
                f: [w0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                ..Op::default()
            };
            self.push(Kernel::GradientAdjoint, op);
        }
        let (gwo, _) = self.grads_of(c.layers);
        let n = c.width as u32;
        self.push(
            Kernel::OutputAdjoint,
            Op { m: rows as u32, n, a: lay.g[c.layers], b: lay.h[c.layers], d: lay.fbar, c: gwo, ..Op::default() },
        );
        self.push(Kernel::Outer, Op { count: rows as u32 * n, n, c: lay.t, a: lay.fbar, b: wo, ..Op::default() });
        // The forward pass's adjoint, downwards.
        for l in (1..=c.layers).rev() {
            let (n_in, n_out) = c.shape(l - 1);
            let (w, _) = self.weights_of(l - 1);
            let (gw, gb) = self.grads_of(l - 1);
            let count = (rows * n_out) as u32;
            self.push(Kernel::ForwardAdjoint, Op { count, c: lay.a[l], a: lay.t, b: lay.s[l], ..Op::default() });
            self.push(Kernel::ColumnSum, Op { m: rows as u32, n: n_out as u32, a: lay.a[l], c: gb, ..Op::default() });
            let prev = if l == 1 { lay.x + 3 * start as u32 } else { lay.h[l - 1] };
            self.gemm(gw, n_out, n_in, rows, (lay.a[l], 1, n_out), (prev, n_in, 1), true);
            if l > 1 {
                self.gemm(lay.t, rows, n_in, n_out, (lay.a[l], n_out, 1), (w, n_in, 1), false);
            }
        }
    }

    fn submit(&mut self) -> Result<(), GpuError> {
        let n = self.program.len();
        if n > self.ops_capacity {
            self.ops_capacity = n.next_power_of_two();
            let (b, g) = Self::op_buffer(&self.ctx, &self.op_layout, self.ops_capacity);
            self.ops = b;
            self.ops_group = g;
        }
        let mut staged = vec![0u8; n * OP_STRIDE];
        for (i, (_, op, _)) in self.program.iter().enumerate() {
            staged[i * OP_STRIDE..i * OP_STRIDE + std::mem::size_of::<Op>()].copy_from_slice(bytemuck::bytes_of(op));
        }
        if n > 0 {
            self.ctx.queue.write_buffer(&self.ops, 0, &staged);
        }
        let mut enc = self.ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_bind_group(0, &self.arena_group, &[]);
            for (i, (k, _, (gx, gy))) in self.program.iter().enumerate() {
                pass.set_pipeline(&self.pipelines[*k as usize]);
                pass.set_bind_group(1, &self.ops_group, &[(i * OP_STRIDE) as u32]);
                pass.dispatch_workgroups(*gx, *gy, 1);
            }
        }
        self.ctx.queue.submit([enc.finish()]);
        self.program.clear();
        self.ctx.check()
    }

    /// f at points given in the network's frame (flat x, y, z), in chunks of the capacity.
    pub fn query(&mut self, points: &[f32]) -> Result<Vec<f32>, GpuError> {
        let mut out = Vec::with_capacity(points.len() / 3);
        for chunk in points.chunks(3 * self.capacity) {
            let n = chunk.len() / 3;
            self.write(self.lay.x, chunk);
            for start in (0..n).step_by(BLOCK_ROWS) {
                self.record_forward(start, BLOCK_ROWS.min(n - start));
            }
            self.submit()?;
            out.extend(read_back::<f32>(&self.ctx, &self.arena, self.lay.f as u64 * 4, n)?);
        }
        Ok(out)
    }

    /// The loss terms of `batch` and their gradient (kept on the GPU; [`GpuSiren::gradient`]).
    pub fn loss_gradient(&mut self, batch: &Batch) -> Result<LossTerms, GpuError> {
        self.record_batch(batch)?;
        self.submit()?;
        self.terms(batch.surface.len())
    }

    fn record_batch(&mut self, batch: &Batch) -> Result<(), GpuError> {
        let n = batch.surface.len();
        if n > self.capacity {
            return Err(GpuError::TooLarge(format!("a batch of {n} points, capacity {}", self.capacity)));
        }
        // The loss kernel's flags: 2 on the surface, else the known sign.
        let flags: Vec<f32> =
            batch.surface.iter().zip(&batch.signs).map(|(&on, &s)| if on { 2.0 } else { s }).collect();
        self.write(self.lay.x, &batch.points);
        self.write(self.lay.normals, &batch.normals);
        self.write(self.lay.flags, &flags);
        let p = self.config.parameters() as u32;
        self.push(Kernel::Zero, Op { count: p, c: self.lay.grads, ..Op::default() });
        for start in (0..n).step_by(BLOCK_ROWS) {
            self.record_loss_gradient(start, BLOCK_ROWS.min(n - start), n);
        }
        Ok(())
    }

    fn terms(&self, n: usize) -> Result<LossTerms, GpuError> {
        let t: Vec<f32> = read_back(&self.ctx, &self.arena, self.lay.terms as u64 * 4, 5 * n)?;
        let mut s = LossTerms::default();
        for r in t.chunks_exact(5) {
            s.sdf += r[0] as f64;
            s.inter += r[1] as f64;
            s.normal += r[2] as f64;
            s.eikonal += r[3] as f64;
            s.sign += r[4] as f64;
        }
        Ok(s)
    }

    /// One Adam step on `batch`; returns its loss terms before the step.
    pub fn step(&mut self, batch: &Batch) -> Result<LossTerms, GpuError> {
        self.record_batch(batch)?;
        let f = self.adam.advance().kernel_constants();
        let lay = &self.lay;
        let op = Op {
            count: self.config.parameters() as u32,
            a: lay.params,
            b: lay.grads,
            c: lay.m,
            d: lay.v,
            f,
            ..Op::default()
        };
        self.push(Kernel::Adam, op);
        self.submit()?;
        self.terms(batch.surface.len())
    }

    /// Waits for submitted work.
    pub fn finish(&self) -> Result<(), GpuError> {
        wait(&self.ctx)
    }
}
