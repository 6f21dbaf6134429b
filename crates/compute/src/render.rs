//! The 3D view, drawn with wgpu into an offscreen colour and depth target: lit meshes with
//! per-vertex colours (smooth or flat normals, optional wireframe overlay), lines (a ground grid,
//! axes), and instanced 3D arrows (per-vertex forces, the total force, the VFF). The window shows
//! the colour target as an egui image; `levelsets render` and the tests read it back. Pipelines
//! and layouts are made once ([`Renderer::new`]); a frame writes buffers and records one pass.

use crate::context::{GpuContext, GpuError};
use crate::util::read_back_texture;
use glam::{Mat4, Vec3, Vec4};
use wgpu::util::DeviceExt;

/// The colour target's format: egui treats it as gamma-encoded, as the picture files are.
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// One vertex of a drawn mesh.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MeshVertex {
    /// Position in the mesh's frame.
    pub position: [f32; 3],
    /// Normal (any length; zero draws unlit).
    pub normal: [f32; 3],
    /// Linear RGBA in 0..1.
    pub color: [f32; 4],
}

/// One vertex of a line.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct LineVertex {
    /// World position.
    pub position: [f32; 3],
    /// RGBA in 0..1.
    pub color: [f32; 4],
}

/// One arrow: from `start` to `end` (world units), `width` the shaft's radius.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Arrow {
    /// Tail.
    pub start: [f32; 3],
    /// Tip.
    pub end: [f32; 3],
    /// RGBA in 0..1.
    pub color: [f32; 4],
    /// Shaft radius; the head is four times as long and 2.5 times as wide.
    pub width: f32,
}

/// How one mesh is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshStyle {
    /// Mesh frame → world.
    pub model: Mat4,
    /// Face normals from the surface itself instead of the vertex normals.
    pub flat: bool,
    /// Colours as they are, without lighting.
    pub unlit: bool,
    /// Draw the triangles' edges over the surface.
    pub wireframe: bool,
}

impl Default for MeshStyle {
    fn default() -> Self {
        MeshStyle { model: Mat4::IDENTITY, flat: false, unlit: false, wireframe: false }
    }
}

/// A mesh uploaded for drawing: vertices rewritten in place when they change (smoothing, new
/// colours), triangles fixed.
pub struct GpuMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    edges: wgpu::Buffer,
    index_count: u32,
    edge_count: u32,
    vertex_count: usize,
    object: wgpu::Buffer,
    bind: wgpu::BindGroup,
    edge_object: wgpu::Buffer,
    edge_bind: wgpu::BindGroup,
    style: MeshStyle,
}

/// The camera as the shaders see it.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct CameraUniform {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    light: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct ObjectUniform {
    model: [[f32; 4]; 4],
    flags: [f32; 4],
}

/// What a frame shows besides the meshes.
#[derive(Debug, Clone, Default)]
pub struct Overlay {
    /// Line segments, two vertices each (a ground grid, axes).
    pub lines: Vec<LineVertex>,
    /// Arrows.
    pub arrows: Vec<Arrow>,
}

/// Pipelines, layouts, the unit arrow and the targets of one size.
pub struct Renderer {
    ctx: GpuContext,
    mesh_pipeline: wgpu::RenderPipeline,
    line_pipeline: wgpu::RenderPipeline,
    wire_pipeline: wgpu::RenderPipeline,
    arrow_pipeline: wgpu::RenderPipeline,
    object_layout: wgpu::BindGroupLayout,
    camera: wgpu::Buffer,
    camera_bind: wgpu::BindGroup,
    arrow_mesh: (wgpu::Buffer, wgpu::Buffer, u32),
    arrow_object: wgpu::BindGroup,
    samples: u32,
    targets: Option<Targets>,
    /// Background colour (linear RGBA).
    pub clear: [f64; 4],
}

struct Targets {
    size: (u32, u32),
    /// The resolved (single-sample) colour the caller shows or reads.
    color: wgpu::Texture,
    color_view: wgpu::TextureView,
    msaa_view: Option<wgpu::TextureView>,
    depth_view: wgpu::TextureView,
}

impl Renderer {
    /// Builds the pipelines on `ctx`'s device, with 4× multisampling where the adapter allows
    /// it for the colour format and is a real GPU (a software rasterizer would spend most of a
    /// frame on it); `adapter` may be `None`: no multisampling.
    pub fn new(ctx: &GpuContext, adapter: Option<&wgpu::Adapter>) -> Renderer {
        let device = &ctx.device;
        let samples = match adapter {
            Some(a)
                if a.get_info().device_type != wgpu::DeviceType::Cpu
                    && a.get_texture_format_features(COLOR_FORMAT).flags.sample_count_supported(4) =>
            {
                4
            }
            _ => 1,
        };
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("render"),
            source: wgpu::ShaderSource::Wgsl(crate::shaders::RENDER.into()),
        });
        let uniform_layout = |label| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(label),
                entries: &[wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                }],
            })
        };
        let camera_layout = uniform_layout("camera");
        let object_layout = uniform_layout("object");
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("render"),
            bind_group_layouts: &[Some(&camera_layout), Some(&object_layout)],
            immediate_size: 0,
        });
        let mesh_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4];
        let line_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4];
        // A mesh's own vertices read as lines: position at 0, colour at 24.
        let wire_attrs = [
            wgpu::VertexAttribute { format: wgpu::VertexFormat::Float32x3, offset: 0, shader_location: 0 },
            wgpu::VertexAttribute { format: wgpu::VertexFormat::Float32x4, offset: 24, shader_location: 1 },
        ];
        let arrow_base = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
        let arrow_inst = wgpu::vertex_attr_array![2 => Float32x3, 3 => Float32x3, 4 => Float32x4, 5 => Float32];
        let mesh_layout = [Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<MeshVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &mesh_attrs,
        })];
        let line_layout = [Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<LineVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &line_attrs,
        })];
        let wire_layout = [Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<MeshVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &wire_attrs,
        })];
        let arrow_layout = [
            Some(wgpu::VertexBufferLayout {
                array_stride: 24,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &arrow_base,
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Arrow>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &arrow_inst,
            }),
        ];
        let pipeline = |label, vs, fs, buffers: &[Option<wgpu::VertexBufferLayout>], topology, bias: i32| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(vs),
                    buffers,
                    compilation_options: Default::default(),
                },
                primitive: wgpu::PrimitiveState { topology, cull_mode: None, ..Default::default() },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::LessEqual),
                    stencil: Default::default(),
                    bias: wgpu::DepthBiasState { constant: bias, slope_scale: bias as f32 * 0.5, clamp: 0.0 },
                }),
                multisample: wgpu::MultisampleState { count: samples, ..Default::default() },
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(fs),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: COLOR_FORMAT,
                        blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                    compilation_options: Default::default(),
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        // Surfaces are pushed back a little so the wireframe and lines on them win the depth test.
        let mesh_pipeline =
            pipeline("meshes", "mesh_vs", "mesh_fs", &mesh_layout, wgpu::PrimitiveTopology::TriangleList, 2);
        let line_pipeline = pipeline("lines", "line_vs", "line_fs", &line_layout, wgpu::PrimitiveTopology::LineList, 0);
        let wire_pipeline =
            pipeline("wireframe", "wire_vs", "line_fs", &wire_layout, wgpu::PrimitiveTopology::LineList, 0);
        let arrow_pipeline =
            pipeline("arrows", "arrow_vs", "mesh_fs", &arrow_layout, wgpu::PrimitiveTopology::TriangleList, 0);
        let camera = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("camera"),
            size: std::mem::size_of::<CameraUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let camera_bind = bind(device, &camera_layout, &camera);
        let (av, ai) = unit_arrow();
        let arrow_mesh = (
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("arrow vertices"),
                contents: bytemuck::cast_slice(&av),
                usage: wgpu::BufferUsages::VERTEX,
            }),
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("arrow indices"),
                contents: bytemuck::cast_slice(&ai),
                usage: wgpu::BufferUsages::INDEX,
            }),
            ai.len() as u32,
        );
        let arrow_uniform = object_uniform(&MeshStyle::default(), 1.0, false);
        let arrow_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("arrow object"),
            contents: bytemuck::bytes_of(&arrow_uniform),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let arrow_object = bind(device, &object_layout, &arrow_buf);
        Renderer {
            ctx: ctx.clone(),
            mesh_pipeline,
            line_pipeline,
            wire_pipeline,
            arrow_pipeline,
            object_layout,
            camera,
            camera_bind,
            arrow_mesh,
            arrow_object,
            samples,
            targets: None,
            clear: [0.96, 0.965, 0.975, 1.0],
        }
    }

    /// The device the renderer draws with.
    pub fn context(&self) -> &GpuContext {
        &self.ctx
    }

    /// Whether frames are multisampled (4×) on this adapter.
    pub fn multisampled(&self) -> bool {
        self.samples > 1
    }

    /// Uploads a mesh: `vertices` (positions, normals, colours) and `triangles` over them.
    pub fn upload(&self, vertices: &[MeshVertex], triangles: &[[u32; 3]], style: MeshStyle) -> GpuMesh {
        let device = &self.ctx.device;
        let edges: Vec<u32> = triangles.iter().flat_map(|t| [t[0], t[1], t[1], t[2], t[2], t[0]]).collect();
        let init = |label, contents: &[u8], usage| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage })
        };
        let vertices_buf = init(
            "mesh vertices",
            bytemuck::cast_slice(vertices),
            wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        );
        let indices = init("mesh indices", bytemuck::cast_slice(triangles), wgpu::BufferUsages::INDEX);
        let edges_buf = init("mesh edges", bytemuck::cast_slice(&edges), wgpu::BufferUsages::INDEX);
        let uniform = |u: ObjectUniform| {
            init("mesh object", bytemuck::bytes_of(&u), wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST)
        };
        let object = uniform(object_uniform(&style, 1.0, false));
        let edge_object = uniform(object_uniform(&style, 0.25, true));
        GpuMesh {
            bind: bind(device, &self.object_layout, &object),
            edge_bind: bind(device, &self.object_layout, &edge_object),
            vertices: vertices_buf,
            indices,
            edges: edges_buf,
            index_count: triangles.len() as u32 * 3,
            edge_count: edges.len() as u32,
            vertex_count: vertices.len(),
            object,
            edge_object,
            style,
        }
    }

    /// Rewrites a mesh's vertices (the same count) and its style.
    pub fn update(&self, mesh: &mut GpuMesh, vertices: Option<&[MeshVertex]>, style: MeshStyle) {
        if let Some(v) = vertices {
            assert_eq!(v.len(), mesh.vertex_count, "the same vertices, moved or recoloured");
            self.ctx.queue.write_buffer(&mesh.vertices, 0, bytemuck::cast_slice(v));
        }
        if style != mesh.style {
            self.ctx.queue.write_buffer(&mesh.object, 0, bytemuck::bytes_of(&object_uniform(&style, 1.0, false)));
            self.ctx.queue.write_buffer(&mesh.edge_object, 0, bytemuck::bytes_of(&object_uniform(&style, 0.25, true)));
            mesh.style = style;
        }
    }

    /// Draws `meshes` and `overlay` seen through `view_proj` from `eye` into the targets of
    /// `size` (made anew when the size changes), and returns the resolved colour texture.
    pub fn draw(
        &mut self,
        size: (u32, u32),
        view_proj: Mat4,
        eye: Vec3,
        meshes: &[&GpuMesh],
        overlay: &Overlay,
    ) -> &wgpu::Texture {
        let size = (size.0.max(1), size.1.max(1));
        if self.targets.as_ref().is_none_or(|t| t.size != size) {
            self.targets = Some(self.make_targets(size));
        }
        let device = &self.ctx.device;
        let queue = &self.ctx.queue;
        let light = (Vec3::new(0.4, 0.9, 0.6) + (eye.normalize_or_zero() * 0.6)).normalize_or(Vec3::Y);
        let cam = CameraUniform {
            view_proj: view_proj.to_cols_array_2d(),
            eye: eye.extend(1.0).to_array(),
            light: light.extend(0.0).to_array(),
        };
        queue.write_buffer(&self.camera, 0, bytemuck::bytes_of(&cam));
        let lines = (!overlay.lines.is_empty()).then(|| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("lines"),
                contents: bytemuck::cast_slice(&overlay.lines),
                usage: wgpu::BufferUsages::VERTEX,
            })
        });
        let arrows = (!overlay.arrows.is_empty()).then(|| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("arrows"),
                contents: bytemuck::cast_slice(&overlay.arrows),
                usage: wgpu::BufferUsages::VERTEX,
            })
        });
        let t = self.targets.as_ref().expect("made above");
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("view") });
        {
            let (view, resolve) = match &t.msaa_view {
                Some(m) => (m, Some(&t.color_view)),
                None => (&t.color_view, None),
            };
            let [r, g, b, a] = self.clear;
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("view"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target: resolve,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &t.depth_view,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, &self.camera_bind, &[]);
            pass.set_pipeline(&self.mesh_pipeline);
            for m in meshes {
                pass.set_bind_group(1, &m.bind, &[]);
                pass.set_vertex_buffer(0, m.vertices.slice(..));
                pass.set_index_buffer(m.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..m.index_count, 0, 0..1);
            }
            if let Some(a) = &arrows {
                pass.set_pipeline(&self.arrow_pipeline);
                pass.set_bind_group(1, &self.arrow_object, &[]);
                pass.set_vertex_buffer(0, self.arrow_mesh.0.slice(..));
                pass.set_vertex_buffer(1, a.slice(..));
                pass.set_index_buffer(self.arrow_mesh.1.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..self.arrow_mesh.2, 0, 0..overlay.arrows.len() as u32);
            }
            pass.set_pipeline(&self.wire_pipeline);
            for m in meshes.iter().filter(|m| m.style.wireframe) {
                pass.set_bind_group(1, &m.edge_bind, &[]);
                pass.set_vertex_buffer(0, m.vertices.slice(..));
                pass.set_index_buffer(m.edges.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..m.edge_count, 0, 0..1);
            }
            if let Some(l) = &lines {
                pass.set_pipeline(&self.line_pipeline);
                pass.set_bind_group(1, &self.arrow_object, &[]);
                pass.set_vertex_buffer(0, l.slice(..));
                pass.draw(0..overlay.lines.len() as u32, 0..1);
            }
        }
        queue.submit([enc.finish()]);
        &self.targets.as_ref().expect("made above").color
    }

    /// The last frame's pixels, RGBA8 rows top to bottom.
    pub fn read_pixels(&self) -> Result<(u32, u32, Vec<u8>), GpuError> {
        let t = self.targets.as_ref().ok_or_else(|| GpuError::Failed("nothing drawn yet".into()))?;
        let px = read_back_texture(&self.ctx, &t.color, t.size)?;
        Ok((t.size.0, t.size.1, px))
    }

    /// The resolved colour target's view (for registering it with egui).
    pub fn color_view(&self) -> Option<&wgpu::TextureView> {
        self.targets.as_ref().map(|t| &t.color_view)
    }

    fn make_targets(&self, size: (u32, u32)) -> Targets {
        let device = &self.ctx.device;
        let extent = wgpu::Extent3d { width: size.0, height: size.1, depth_or_array_layers: 1 };
        let tex = |label, format, samples, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: extent,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let color = tex(
            "view colour",
            COLOR_FORMAT,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
        );
        let msaa_view = (self.samples > 1).then(|| {
            tex("view colour (msaa)", COLOR_FORMAT, self.samples, wgpu::TextureUsages::RENDER_ATTACHMENT)
                .create_view(&Default::default())
        });
        let depth = tex("view depth", DEPTH_FORMAT, self.samples, wgpu::TextureUsages::RENDER_ATTACHMENT);
        Targets {
            size,
            color_view: color.create_view(&Default::default()),
            color,
            msaa_view,
            depth_view: depth.create_view(&Default::default()),
        }
    }
}

fn bind(device: &wgpu::Device, layout: &wgpu::BindGroupLayout, buf: &wgpu::Buffer) -> wgpu::BindGroup {
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout,
        entries: &[wgpu::BindGroupEntry { binding: 0, resource: buf.as_entire_binding() }],
    })
}

fn object_uniform(style: &MeshStyle, brightness: f32, unlit: bool) -> ObjectUniform {
    ObjectUniform {
        model: style.model.to_cols_array_2d(),
        flags: [style.flat as u32 as f32, (style.unlit || unlit) as u32 as f32, brightness, 0.0],
    }
}

/// The unit arrow: a 12-sided shaft of radius 1 along +z from 0 to 1 (the vertex shader stretches
/// it to the arrow's length less the head) and a cone of radius 2.5 from z = 1 to z = 2 (the
/// head), with outward normals: 24-byte vertices (position, normal).
fn unit_arrow() -> (Vec<[f32; 6]>, Vec<u32>) {
    const SIDES: u32 = 12;
    let mut v = Vec::new();
    let mut idx = Vec::new();
    let ring = |k: u32| {
        let a = k as f32 / SIDES as f32 * std::f32::consts::TAU;
        (a.cos(), a.sin())
    };
    // Shaft: two rings.
    for k in 0..SIDES {
        let (c, s) = ring(k);
        v.push([c, s, 0.0, c, s, 0.0]);
        v.push([c, s, 1.0, c, s, 0.0]);
    }
    for k in 0..SIDES {
        let (a, b) = (2 * k, 2 * ((k + 1) % SIDES));
        idx.extend([a, b, a + 1, b, b + 1, a + 1]);
    }
    // Tail cap.
    let centre = v.len() as u32;
    v.push([0.0, 0.0, 0.0, 0.0, 0.0, -1.0]);
    for k in 0..SIDES {
        idx.extend([centre, 2 * ((k + 1) % SIDES), 2 * k]);
    }
    // Head: base ring (facing back), cone ring, tip.
    let base = v.len() as u32;
    let r = 2.5f32;
    let slope = Vec4::new(1.0, 1.0, r, 0.0).normalize();
    for k in 0..SIDES {
        let (c, s) = ring(k);
        v.push([r * c, r * s, 1.0, 0.0, 0.0, -1.0]);
        v.push([r * c, r * s, 1.0, c * slope.x, s * slope.y, slope.z]);
    }
    let tip = v.len() as u32;
    v.push([0.0, 0.0, 2.0, 0.0, 0.0, 1.0]);
    let base_centre = v.len() as u32;
    v.push([0.0, 0.0, 1.0, 0.0, 0.0, -1.0]);
    for k in 0..SIDES {
        let (a, b) = (base + 2 * k, base + 2 * ((k + 1) % SIDES));
        idx.extend([base_centre, b, a]);
        idx.extend([a + 1, b + 1, tip]);
    }
    (v, idx)
}
