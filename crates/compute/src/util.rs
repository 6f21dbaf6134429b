//! Small wgpu helpers shared by the passes: buffers from slices, read-back, pipelines, dispatch
//! sizes.

use crate::context::{GpuContext, GpuError};
use wgpu::util::DeviceExt;

/// A storage buffer initialised with `data`.
pub(crate) fn storage<T: bytemuck::Pod>(
    ctx: &GpuContext,
    label: &str,
    data: &[T],
    extra: wgpu::BufferUsages,
) -> wgpu::Buffer {
    // wgpu rejects zero-sized bindings: keep at least 16 bytes.
    let bytes: &[u8] = bytemuck::cast_slice(data);
    let contents = if bytes.len() < 16 { &[0u8; 16][..] } else { bytes };
    let mut padded;
    let contents = if contents.len() % 4 != 0 {
        padded = contents.to_vec();
        padded.resize(contents.len().next_multiple_of(4), 0);
        &padded[..]
    } else {
        contents
    };
    ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | extra,
    })
}

/// An uninitialised storage buffer of `size` bytes.
pub(crate) fn storage_empty(ctx: &GpuContext, label: &str, size: u64, extra: wgpu::BufferUsages) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(16).next_multiple_of(4),
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC | extra,
        mapped_at_creation: false,
    })
}

/// Copies `size` bytes of `src` back to the CPU and waits.
pub(crate) fn read_back<T: bytemuck::Pod>(
    ctx: &GpuContext,
    src: &wgpu::Buffer,
    offset: u64,
    count: usize,
) -> Result<Vec<T>, GpuError> {
    ctx.check()?;
    let size = (count * std::mem::size_of::<T>()) as u64;
    if size == 0 {
        return Ok(Vec::new());
    }
    let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    enc.copy_buffer_to_buffer(src, offset, &staging, 0, size);
    ctx.queue.submit([enc.finish()]);
    let data = map_read(ctx, &staging)?;
    let out = bytemuck::cast_slice(&data).to_vec();
    drop(data);
    staging.unmap();
    Ok(out)
}

/// Maps a MAP_READ buffer once the submitted work is done and returns its bytes.
fn map_read(ctx: &GpuContext, staging: &wgpu::Buffer) -> Result<wgpu::BufferView, GpuError> {
    let slice = staging.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    ctx.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| GpuError::Failed(e.to_string()))?;
    rx.recv().map_err(|e| GpuError::Failed(e.to_string()))?.map_err(|e| GpuError::Failed(e.to_string()))?;
    slice.get_mapped_range().map_err(|e| GpuError::Failed(e.to_string()))
}

/// Waits for all submitted work.
pub(crate) fn wait(ctx: &GpuContext) -> Result<(), GpuError> {
    ctx.device.poll(wgpu::PollType::wait_indefinitely()).map(|_| ()).map_err(|e| GpuError::Failed(e.to_string()))
}

/// A compute pipeline from WGSL source and entry point, with its layout inferred from the shader.
pub(crate) fn pipeline(ctx: &GpuContext, label: &str, source: &str, entry: &str) -> wgpu::ComputePipeline {
    let module = ctx.device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(label),
        layout: None,
        module: &module,
        entry_point: Some(entry),
        compilation_options: Default::default(),
        cache: None,
    })
}

/// Workgroup counts (x, y) covering `n` invocations of `size` each, x at most 65535 (the shader
/// folds y back into a linear index as `gid.x + gid.y * nwg.x * size`).
pub(crate) fn groups(n: u32, size: u32) -> (u32, u32) {
    let total = n.div_ceil(size).max(1);
    if total <= 65535 { (total, 1) } else { (65535, total.div_ceil(65535)) }
}

/// A bind group over whole buffers at bindings 0, 1, 2…
pub(crate) fn bind(ctx: &GpuContext, layout: &wgpu::BindGroupLayout, buffers: &[&wgpu::Buffer]) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry> = buffers
        .iter()
        .enumerate()
        .map(|(i, b)| wgpu::BindGroupEntry { binding: i as u32, resource: b.as_entire_binding() })
        .collect();
    ctx.device.create_bind_group(&wgpu::BindGroupDescriptor { label: None, layout, entries: &entries })
}

/// What a binding holds, for explicit bind-group layouts.
#[derive(Clone, Copy)]
pub(crate) enum Slot {
    /// `var<storage, read>`.
    Read,
    /// `var<storage, read_write>`.
    ReadWrite,
    /// `var<uniform>`, bound at a dynamic offset.
    UniformDynamic(u64),
}

/// A compute bind-group layout with one binding per slot, numbered from 0.
pub(crate) fn layout(ctx: &GpuContext, slots: &[Slot]) -> wgpu::BindGroupLayout {
    let entries: Vec<wgpu::BindGroupLayoutEntry> = slots
        .iter()
        .enumerate()
        .map(|(i, s)| wgpu::BindGroupLayoutEntry {
            binding: i as u32,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: match *s {
                Slot::Read | Slot::ReadWrite => wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Storage { read_only: matches!(s, Slot::Read) },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                Slot::UniformDynamic(size) => wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(size),
                },
            },
            count: None,
        })
        .collect();
    ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: None, entries: &entries })
}

/// A compute pipeline over explicit bind-group layouts.
pub(crate) fn pipeline_with(
    ctx: &GpuContext,
    label: &str,
    source: &str,
    entry: &str,
    layouts: &[&wgpu::BindGroupLayout],
) -> wgpu::ComputePipeline {
    let module = ctx.device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let layouts: Vec<Option<&wgpu::BindGroupLayout>> = layouts.iter().map(|l| Some(*l)).collect();
    let pl = ctx.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &layouts,
        immediate_size: 0,
    });
    ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(label),
        layout: Some(&pl),
        module: &module,
        entry_point: Some(entry),
        compilation_options: Default::default(),
        cache: None,
    })
}

/// The RGBA8 pixels of a `size` texture, rows top to bottom without padding.
pub(crate) fn read_back_texture(ctx: &GpuContext, tex: &wgpu::Texture, size: (u32, u32)) -> Result<Vec<u8>, GpuError> {
    ctx.check()?;
    let (w, h) = size;
    // Rows of a texture-to-buffer copy are padded to 256 bytes.
    let row = (w * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("texture readback"),
        size: row as u64 * h as u64,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    enc.copy_texture_to_buffer(
        tex.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &staging,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row), rows_per_image: Some(h) },
        },
        wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
    );
    ctx.queue.submit([enc.finish()]);
    let data = map_read(ctx, &staging)?;
    let mut out = Vec::with_capacity((w * h * 4) as usize);
    for r in 0..h as usize {
        out.extend_from_slice(&data[r * row as usize..r * row as usize + w as usize * 4]);
    }
    drop(data);
    staging.unmap();
    ctx.check()?;
    Ok(out)
}
