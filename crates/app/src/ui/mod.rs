//! `levelsets view [A] [B]`: the real-time window (eframe + egui on wgpu). A and B drawn lit and
//! depth-tested with per-vertex colours, orbit / pan / zoom, B moved with the mouse; every frame
//! the collision methods run, colliding vertices are highlighted and the penalty forces drawn as
//! 3D arrows; A can be smoothed frame by frame while its distance structures are rebuilt in the
//! background; a physics mode lets the penalty push B. `--script` drives it for demos and tests.

pub mod script;
pub mod siren_panel;

use crate::view::builtin::{builtin, builtin_radius};
use crate::view::camera::Camera;
use crate::view::draw::{mesh_vertices, overlay, slice_plane, view_bounds};
use crate::view::physics::Push;
use crate::view::scene::{Method, Scene};
use anyhow::{Result, anyhow};
use compute::render::{GpuMesh, MeshStyle, Overlay, Renderer};
use geometry::Mesh;
use geometry::io::read_mesh;
use geometry::smooth::taubin::Mode;
use glam::{Mat4, Vec2, Vec3};
use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// `view`'s arguments.
#[derive(clap::Args, Default)]
pub struct Args {
    /// Mesh A, the one that stays (default: the Stanford Armadillo, built in).
    pub mesh_a: Option<PathBuf>,
    /// Mesh B, the one that moves (default: a sphere, built in).
    pub mesh_b: Option<PathBuf>,
    /// A script of commands run one a frame (see `ui::script`): moves, waits, screenshots.
    #[arg(long)]
    pub script: Option<PathBuf>,
    /// Run this many frames, then (with --screenshot) take a picture of the window.
    #[arg(long)]
    pub frames: Option<u32>,
    /// Where the picture of the window goes (.png).
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
    /// Close the window when the script or the frames are done.
    #[arg(long)]
    pub exit: bool,
}

/// Opens the window and runs until it is closed (or the script says exit).
pub fn run(a: Args) -> Result<()> {
    let load = |p: &Option<PathBuf>, default: &str| -> Result<Mesh> {
        match p {
            Some(p) => Ok(read_mesh(p)?),
            None => builtin(default).ok_or_else(|| anyhow!("the built-in {default} does not parse")),
        }
    };
    let (mesh_a, mesh_b) = (load(&a.mesh_a, "armadillo")?, load(&a.mesh_b, "sphere")?);
    let mut script = match &a.script {
        Some(p) => script::Script::parse(&std::fs::read_to_string(p).map_err(|e| anyhow!("{}: {e}", p.display()))?)
            .map_err(|e| anyhow!("{}: {e}", p.display()))?,
        None => script::Script::default(),
    };
    if let Some(n) = a.frames {
        script.push(script::Step::Wait(n));
    }
    if let Some(p) = &a.screenshot {
        crate::output::check_extension(p, &["png"], "the screenshot")?;
        script.push(script::Step::Screenshot(p.clone()));
    }
    if a.exit {
        script.push(script::Step::Exit);
    }
    let options = eframe::NativeOptions {
        renderer: eframe::Renderer::Wgpu,
        viewport: egui::ViewportBuilder::default().with_inner_size([1280.0, 800.0]).with_title("levelsets"),
        ..Default::default()
    };
    let failed: Arc<Mutex<Option<String>>> = Arc::default();
    let failed_in = failed.clone();
    eframe::run_native(
        "levelsets",
        options,
        Box::new(move |cc| Ok(Box::new(ViewApp::new(cc, Scene::new(mesh_a, mesh_b), script, failed_in)))),
    )
    .map_err(|e| anyhow!("the window could not open: {e}"))?;
    match failed.lock().ok().and_then(|f| f.clone()) {
        Some(e) => Err(anyhow!(e)),
        None => Ok(()),
    }
}

/// How a drag in the view is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DragMode {
    /// Turn the camera (right button: pan; wheel or pinch: zoom).
    Orbit,
    /// Move B in the view plane (shift: along the view direction).
    MoveB,
    /// Turn B about the view axes.
    RotateB,
}

/// The window's state: the scene, the camera, the GPU resources and the panels' settings.
pub struct ViewApp {
    /// What is shown and simulated.
    pub scene: Scene,
    /// The orbit camera.
    pub camera: Camera,
    /// What a left drag does.
    pub drag: DragMode,
    /// Draw face normals.
    pub flat: bool,
    /// Draw the triangles' edges.
    pub wireframe: bool,
    /// Draw the per-vertex penalty forces.
    pub show_forces: bool,
    /// Draw the total force at B's centre.
    pub show_total: bool,
    /// Arrows' length as a fraction of A's diagonal for the largest force.
    pub arrow_scale: f32,
    /// The current drag started on B (it moves B whatever the drag mode).
    dragging_b: bool,
    renderer: Option<Renderer>,
    /// What the uploaded vertices show (they are rewritten when it changes).
    drawn: Option<DrawKey>,
    slice_tex: Option<(SliceKey, egui::TextureHandle)>,
    slice_gpu: Option<(SliceKey, GpuMesh)>,
    a_gpu: Option<GpuMesh>,
    b_gpu: Option<(GpuMesh, usize)>,
    texture: Option<(egui::TextureId, (u32, u32))>,
    frame_ms: VecDeque<f64>,
    render_ms: f64,
    last: Instant,
    script: script::Script,
    shot: Arc<Mutex<Option<Arc<egui::ColorImage>>>>,
    waiting_shot: Option<PathBuf>,
    recording: Option<(u32, PathBuf, Vec<image::RgbaImage>)>,
    /// The 3D view's rectangle in physical pixels (to crop recordings to it).
    view_rect: egui::Rect,
    failed: Arc<Mutex<Option<String>>>,
    load_path: String,
    message: Option<String>,
    frames: u64,
    /// The neural-SDF panel.
    pub neural: siren_panel::Neural,
    recon_gpu: Option<(u64, GpuMesh)>,
    sphere_gpu: Option<(bool, GpuMesh)>,
}

impl ViewApp {
    /// The app on eframe's wgpu device (the renderer shares it); without one (no adapter) the
    /// panels still work and the view says why it is empty.
    pub fn new(
        cc: &eframe::CreationContext<'_>,
        scene: Scene,
        script: script::Script,
        failed: Arc<Mutex<Option<String>>>,
    ) -> ViewApp {
        let mut scene = scene;
        let renderer = cc.wgpu_render_state.as_ref().map(|rs| {
            let ctx = compute::GpuContext::from_device(rs.device.clone(), rs.queue.clone(), rs.adapter.get_info());
            // The window's device bakes A's grid when it is a real GPU (software adapters are
            // slower than the CPU bake, as for `--backend auto`).
            if rs.adapter.get_info().device_type != wgpu::DeviceType::Cpu {
                scene.gpu = Some(ctx.clone());
                scene.rebuild();
            }
            Renderer::new(&ctx, Some(&rs.adapter))
        });
        let camera = Camera::fit(&view_bounds(&scene), 0.5, 0.35, 1.6);
        ViewApp {
            scene,
            camera,
            drag: DragMode::Orbit,
            flat: false,
            wireframe: false,
            show_forces: true,
            show_total: true,
            arrow_scale: 0.15,
            dragging_b: false,
            renderer,
            drawn: None,
            slice_tex: None,
            slice_gpu: None,
            a_gpu: None,
            b_gpu: None,
            texture: None,
            frame_ms: VecDeque::new(),
            render_ms: 0.0,
            last: Instant::now(),
            script,
            shot: Arc::default(),
            waiting_shot: None,
            recording: None,
            view_rect: egui::Rect::NOTHING,
            failed,
            load_path: String::new(),
            message: None,
            frames: 0,
            neural: siren_panel::Neural::default(),
            recon_gpu: None,
            sphere_gpu: None,
        }
    }

    /// Frames drawn so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    fn side_panel(&mut self, ui: &mut egui::Ui) {
        ui.heading("levelsets");
        egui::ScrollArea::vertical().show(ui, |ui| {
            egui::CollapsingHeader::new("Meshes").default_open(true).show(ui, |ui| {
                let s = &self.scene;
                let topo = geometry::Topology::of(&s.a);
                ui.label(format!(
                    "A: {} vertices, {} faces, {}, genus {}, volume {:.4}",
                    s.a.vertex_count(),
                    s.a.triangle_count(),
                    if topo.closed { "closed" } else { "open" },
                    topo.genus.map_or("n/a".into(), |g| g.to_string()),
                    s.a.signed_volume()
                ));
                ui.label(format!("B: {} vertices, {} faces", s.b.vertex_count(), s.b.triangle_count()));
                ui.horizontal(|ui| {
                    ui.label("B:");
                    for name in ["sphere", "cube", "suzanne"] {
                        if ui.button(name).clicked()
                            && let Some(m) = builtin(name)
                        {
                            self.scene.set_b(m);
                            self.b_gpu = None;
                        }
                    }
                });
                ui.horizontal(|ui| {
                    ui.label("file:");
                    ui.text_edit_singleline(&mut self.load_path);
                    if ui.button("load as B").clicked() {
                        self.load_b(PathBuf::from(self.load_path.trim()));
                    }
                });
                ui.label("(or drop an OBJ, OFF, PLY or STL file on the window)");
                if let Some(m) = &self.message {
                    ui.colored_label(egui::Color32::from_rgb(190, 30, 30), m);
                }
            });
            egui::CollapsingHeader::new("View").default_open(true).show(ui, |ui| {
                ui.horizontal(|ui| {
                    ui.selectable_value(&mut self.drag, DragMode::Orbit, "orbit");
                    ui.selectable_value(&mut self.drag, DragMode::MoveB, "move B");
                    ui.selectable_value(&mut self.drag, DragMode::RotateB, "rotate B");
                });
                ui.checkbox(&mut self.flat, "flat shading");
                ui.checkbox(&mut self.wireframe, "wireframe");
                if ui.button("fit to view").clicked() {
                    self.camera = Camera::fit(&view_bounds(&self.scene), self.camera.yaw, self.camera.pitch, 1.6);
                }
            });
            egui::CollapsingHeader::new("Smoothing").default_open(true).show(ui, |ui| {
                let sm = &mut self.scene.smoothing;
                ui.horizontal(|ui| {
                    ui.selectable_value(&mut sm.mode, Mode::Shrink, "shrink");
                    ui.selectable_value(&mut sm.mode, Mode::Inflate, "inflate");
                    ui.selectable_value(&mut sm.mode, Mode::Taubin, "taubin");
                });
                ui.add(egui::Slider::new(&mut sm.lambda, 0.01..=0.99).text("λ"));
                ui.add(egui::Slider::new(&mut sm.mu, 0.01..=0.99).text("μ"));
                if let Err(e) = sm.mode.check(sm.lambda, sm.mu) {
                    ui.colored_label(egui::Color32::from_rgb(190, 30, 30), e);
                }
                let valid = sm.mode.check(sm.lambda, sm.mu).is_ok();
                ui.horizontal(|ui| {
                    let play = if self.scene.smoothing.playing { "pause" } else { "play" };
                    if ui.add_enabled(valid, egui::Button::new(play)).clicked() {
                        self.scene.smoothing.playing = !self.scene.smoothing.playing;
                    }
                    if ui.add_enabled(valid, egui::Button::new("step")).clicked() {
                        self.scene.step_smoothing();
                    }
                    if ui.button("reset").clicked() {
                        self.scene.smoothing.playing = false;
                        self.scene.reset_smoothing();
                    }
                });
                let mut gpu_smooth = self.scene.gpu_smoother.is_some();
                if ui
                    .add_enabled(self.renderer.is_some(), egui::Checkbox::new(&mut gpu_smooth, "smooth on the GPU"))
                    .changed()
                {
                    let ctx = gpu_smooth.then(|| self.renderer.as_ref().map(|r| r.context().clone())).flatten();
                    self.scene.set_gpu_smoothing(ctx);
                }
                let mut by_delta = self.scene.delta_quantile.is_some();
                ui.checkbox(&mut by_delta, "colour A by |δ|");
                let mut q = self.scene.delta_quantile.unwrap_or(0.95);
                if by_delta {
                    ui.add(egui::Slider::new(&mut q, 0.5..=1.0).text("quantile"));
                }
                self.scene.delta_quantile = by_delta.then_some(q);
                ui.label(format!("iterations {}", self.scene.iterations));
                let pts: egui_plot::PlotPoints =
                    self.scene.volumes.iter().enumerate().map(|(i, v)| [i as f64, *v]).collect();
                egui_plot::Plot::new("volume").height(110.0).show(ui, |p| p.line(egui_plot::Line::new("volume", pts)));
            });
            egui::CollapsingHeader::new("SDF").default_open(true).show(ui, |ui| self.sdf_panel(ui));
            egui::CollapsingHeader::new("Collisions").default_open(true).show(ui, |ui| {
                ui.horizontal(|ui| {
                    ui.selectable_value(&mut self.scene.method, Method::Mesh, "mesh");
                    ui.selectable_value(&mut self.scene.method, Method::Sdf, "SDF");
                    ui.selectable_value(&mut self.scene.method, Method::Both, "both");
                });
                ui.add(egui::Slider::new(&mut self.scene.k, 1e-3..=1e9).logarithmic(true).text("k"));
                ui.checkbox(&mut self.show_forces, "per-vertex forces");
                ui.checkbox(&mut self.show_total, "total force");
                ui.add(egui::Slider::new(&mut self.arrow_scale, 0.01..=1.0).logarithmic(true).text("arrow length"));
                let s = &self.scene;
                ui.label(format!(
                    "mesh: {} ({} of B in A, {} of A in B)",
                    if s.mesh_contact.colliding { "colliding" } else { "apart" },
                    s.mesh_contact.b_in_a.len(),
                    s.mesh_contact.a_in_b.len()
                ));
                ui.label(format!(
                    "SDF: {} of B inside, |F| = {:.4}",
                    s.sdf_contact.b_in_a.len(),
                    s.sdf_contact.total.length()
                ));
                if s.colliding() {
                    ui.colored_label(egui::Color32::from_rgb(20, 120, 30), "contact");
                }
                ui.checkbox(&mut self.scene.show_distance, "distance (witnesses, depth, contacts)");
                if let Some(r) = &self.scene.pair {
                    if r.intersecting {
                        ui.label(format!("depth {:.4} ± {:.1e}, {} contacts", r.depth, r.tolerance, r.contacts.len()));
                    } else {
                        ui.label(format!("distance {:.4}", r.closest.distance));
                    }
                }
                let mut physics = self.scene.physics.is_some();
                if ui.checkbox(&mut physics, "physics (B pushed by A)").changed() {
                    self.scene.set_physics(physics);
                }
                ui.horizontal(|ui| {
                    ui.label("push by");
                    ui.selectable_value(&mut self.scene.push, Push::Penalty, "penalty");
                    ui.selectable_value(&mut self.scene.push, Push::Contacts, "contacts");
                });
                ui.checkbox(&mut self.scene.gravity, "gravity");
                if let Some(b) = &self.scene.physics {
                    ui.label(format!("energy {:.4}", b.energy()));
                }
                if ui.add_enabled(self.scene.physics.is_some(), egui::Button::new("throw B at A")).clicked() {
                    self.scene.throw_at_a();
                }
            });
            egui::CollapsingHeader::new("Neural SDF").default_open(false).show(ui, |ui| {
                self.neural.ui(ui, &self.scene.a);
            });
            egui::CollapsingHeader::new("Timing").default_open(true).show(ui, |ui| {
                let t = self.scene.timings;
                let frame = self.frame_ms.back().copied().unwrap_or(0.0);
                ui.label(format!("frame {frame:.2} ms  render {:.2} ms  ({} frames)", self.render_ms, self.frames()));
                ui.label(format!("mesh {:.3} ms  SDF {:.3} ms  smoothing {:.3} ms", t.mesh, t.sdf, t.smooth));
                if self.scene.pair.is_some() {
                    ui.label(format!("distance, depth and contacts {:.3} ms", t.distance));
                }
                let rebuilding = if self.scene.rebuilding() {
                    " (rebuilding…)"
                } else if self.scene.built.as_ref().is_some_and(|b| b.version != self.scene.version()) {
                    " (stale)"
                } else {
                    ""
                };
                ui.label(format!("A's SDF and BVH rebuilt in {:.0} ms{rebuilding}", t.rebuild));
                let pts: egui_plot::PlotPoints =
                    self.frame_ms.iter().enumerate().map(|(i, v)| [i as f64, *v]).collect();
                egui_plot::Plot::new("frames").height(90.0).show(ui, |p| p.line(egui_plot::Line::new("frame ms", pts)));
            });
        });
    }

    fn sdf_panel(&mut self, ui: &mut egui::Ui) {
        let mut n = self.scene.samples_x;
        let r = ui.add(egui::Slider::new(&mut n, 16..=256).text("samples along x"));
        if r.drag_stopped() || (r.changed() && !r.dragged()) {
            self.scene.samples_x = n;
            self.scene.grid_changed();
        }
        let mut on_gpu = self.scene.gpu.is_some();
        let can_gpu = self.renderer.is_some();
        if ui.add_enabled(can_gpu, egui::Checkbox::new(&mut on_gpu, "bake on the GPU")).changed() {
            self.scene.gpu = if on_gpu { self.renderer.as_ref().map(|r| r.context().clone()) } else { None };
            self.scene.grid_changed();
        }
        if self.scene.rebuilding() {
            let (done, rows) = &self.scene.progress;
            let f = done.load(std::sync::atomic::Ordering::Relaxed) as f32 / (*rows).max(1) as f32;
            ui.add(egui::ProgressBar::new(f).text("baking A's SDF in the background"));
        }
        let mut on = self.scene.slice.is_some();
        ui.checkbox(&mut on, "slice");
        let mut at = self.scene.slice.unwrap_or(crate::slice::SliceAt { axis: 2, t: 0.5 });
        if on {
            ui.horizontal(|ui| {
                ui.selectable_value(&mut at.axis, 0, "x");
                ui.selectable_value(&mut at.axis, 1, "y");
                ui.selectable_value(&mut at.axis, 2, "z");
                ui.checkbox(&mut self.scene.show_vff, "VFF arrows");
            });
            ui.add(egui::Slider::new(&mut at.t, 0.0..=1.0).text("position"));
        }
        self.scene.slice = on.then_some(at);
        if let (Some(at), Some(b)) = (self.scene.slice, &self.scene.built) {
            let key = SliceKey::new(b.version, b.ms, at, self.scene.show_vff);
            if self.slice_tex.as_ref().is_none_or(|(k, _)| *k != key) {
                let img = crate::slice::render_slice(b.sdf.grid(), at, 256);
                let (w, h) = img.dimensions();
                let rgba: Vec<u8> = img.pixels().flat_map(|p| [p[0], p[1], p[2], 255]).collect();
                let color = egui::ColorImage::from_rgba_unmultiplied([w as usize, h as usize], &rgba);
                let tex = ui.ctx().load_texture("slice", color, egui::TextureOptions::LINEAR);
                self.slice_tex = Some((key, tex));
            }
            if let Some((_, tex)) = &self.slice_tex {
                let size = tex.size_vec2();
                let w = ui.available_width().min(320.0);
                ui.image((tex.id(), egui::vec2(w, w * size.y / size.x.max(1.0))));
            }
        }
    }

    fn load_b(&mut self, path: PathBuf) {
        match read_mesh(&path) {
            Ok(m) => {
                self.scene.set_b(m);
                self.b_gpu = None;
                self.message = None;
            }
            Err(e) => self.message = Some(e.to_string()),
        }
    }

    /// Mouse and keyboard on the view.
    fn interact(&mut self, response: &egui::Response, ui: &egui::Ui) {
        let height = response.rect.height();
        let d = response.drag_delta();
        let delta = Vec2::new(d.x, d.y);
        let (right, up) = self.camera.right_up();
        let shift = ui.input(|i| i.modifiers.shift);
        let b_centre = self.scene.b.bounds().centre() + self.scene.placement.translation;
        // A drag moves B by what keeps its centre under the cursor.
        let upp = self.camera.units_per_pixel_at(b_centre, height);
        if response.drag_started_by(egui::PointerButton::Primary) {
            self.dragging_b = response.interact_pointer_pos().is_some_and(|p| {
                let r = response.rect;
                let ndc = Vec2::new((p.x - r.left()) / r.width() * 2.0 - 1.0, 1.0 - (p.y - r.top()) / r.height() * 2.0);
                let (o, d) = self.camera.ray(ndc, r.width() / r.height().max(1.0));
                self.scene.pick_b(o, d)
            });
            let moving_b = self.drag == DragMode::MoveB || (self.dragging_b && self.drag == DragMode::Orbit);
            if moving_b && !shift {
                // B goes to A's depth along its line of sight (it stays where it is on the
                // screen), so that dragging it onto A on the screen brings it to A.
                let to = self.camera.onto_depth_of(b_centre, self.scene.a.bounds().centre());
                self.scene.placement.translation += to - b_centre;
            }
        }
        if response.dragged_by(egui::PointerButton::Secondary) || response.dragged_by(egui::PointerButton::Middle) {
            self.camera.pan(delta, height);
        } else if response.dragged_by(egui::PointerButton::Primary) {
            let mode = if self.dragging_b && self.drag == DragMode::Orbit { DragMode::MoveB } else { self.drag };
            match mode {
                DragMode::Orbit => self.camera.orbit(delta),
                DragMode::MoveB if shift => {
                    let forward = (self.camera.target - self.camera.eye()).normalize();
                    self.scene.placement.translation += forward * (-delta.y * upp);
                }
                DragMode::MoveB => self.scene.placement.translation += (delta.x * right - delta.y * up) * upp,
                DragMode::RotateB => {
                    self.scene.placement.rotation_deg += Vec3::new(delta.y, delta.x, 0.0) * 0.5;
                }
            }
        }
        if response.hovered() {
            let (scroll, zoom) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
            self.camera.zoom((-scroll * 0.002).exp() / zoom);
        }
        // The keyboard moves B a step per press (held keys repeat at the system's rate, whatever
        // the frame rate): arrows in the view plane, page up / down along the view axis.
        let step = 0.01 * self.scene.a_original.bounds().diagonal();
        let forward = (self.camera.target - self.camera.eye()).normalize();
        let moved = ui.input(|i| {
            [
                (egui::Key::ArrowLeft, -right),
                (egui::Key::ArrowRight, right),
                (egui::Key::ArrowUp, up),
                (egui::Key::ArrowDown, -up),
                (egui::Key::PageUp, forward),
                (egui::Key::PageDown, -forward),
            ]
            .into_iter()
            .map(|(key, dir)| dir * i.num_presses(key) as f32)
            .sum::<Vec3>()
        });
        self.scene.placement.translation += moved * step;
    }

    /// Draws the scene into the renderer's target and shows it.
    fn view(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let size = ui.available_size();
        let (w, h) = ((size.x * ui.pixels_per_point()) as u32, (size.y * ui.pixels_per_point()) as u32);
        let (rect, response) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
        self.view_rect = rect * ui.pixels_per_point();
        self.interact(&response, ui);
        let Some(rs) = frame.wgpu_render_state() else {
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "no GPU adapter: nothing to draw with",
                egui::FontId::default(),
                egui::Color32::DARK_RED,
            );
            return;
        };
        let t0 = Instant::now();
        let overlay = self.overlay();
        let slice_key = match (self.scene.slice, &self.scene.built) {
            (Some(at), Some(b)) => Some(SliceKey::new(b.version, b.ms, at, false)),
            _ => None,
        };
        let Some(renderer) = self.renderer.as_mut() else { return };
        match (slice_key, &self.scene.built) {
            (Some(key), Some(b)) if self.slice_gpu.as_ref().is_none_or(|(k, _)| *k != key) => {
                let (v, t) = slice_plane(b.sdf.grid(), self.scene.slice.expect("a key has a slice"));
                let style = MeshStyle { unlit: true, ..Default::default() };
                self.slice_gpu = Some((key, renderer.upload(&v, &t, style)));
            }
            (None, _) => self.slice_gpu = None,
            _ => {}
        }
        let style_a = MeshStyle { flat: self.flat, wireframe: self.wireframe, ..Default::default() };
        let b_model = Mat4::from(self.scene.placement.transform(self.scene.b.bounds().centre()).forward);
        let style_b = MeshStyle { model: b_model, flat: self.flat, wireframe: self.wireframe, unlit: false };
        // Vertices (normals, colours) are rewritten only when what they show changed: A's shape,
        // its colouring, the contact lists. Moving B changes only its model matrix.
        let s = &self.scene;
        let b_in_a = if s.method == Method::Mesh { &s.mesh_contact.b_in_a } else { &s.sdf_contact.b_in_a };
        let key = DrawKey {
            version: s.version(),
            delta: s.delta_quantile.map(f32::to_bits),
            a_in_b: s.mesh_contact.a_in_b.clone(),
            b_in_a: b_in_a.clone(),
            b_vertices: s.b.vertex_count(),
        };
        let changed = self.drawn.as_ref() != Some(&key);
        let colours = changed.then(|| self.scene.colors());
        let b_id = self.scene.b.vertex_count();
        match (&mut self.a_gpu, &colours) {
            (Some(g), Some((ac, _))) => renderer.update(g, Some(&mesh_vertices(&self.scene.a, ac)), style_a),
            (Some(g), None) => renderer.update(g, None, style_a),
            (None, _) => {
                let (ac, _) = self.scene.colors();
                self.a_gpu =
                    Some(renderer.upload(&mesh_vertices(&self.scene.a, &ac), &self.scene.a.triangles, style_a));
            }
        }
        match (&mut self.b_gpu, &colours) {
            (Some((g, n)), Some((_, bc))) if *n == b_id => {
                renderer.update(g, Some(&mesh_vertices(&self.scene.b, bc)), style_b)
            }
            (Some((g, n)), None) if *n == b_id => renderer.update(g, None, style_b),
            _ => {
                let (_, bc) = self.scene.colors();
                self.b_gpu =
                    Some((renderer.upload(&mesh_vertices(&self.scene.b, &bc), &self.scene.b.triangles, style_b), b_id));
            }
        }
        self.drawn = Some(key);
        // The neural SDF: its reconstruction beside A, the trajectory's sphere green or red.
        match self.neural.recon().filter(|_| self.neural.show_recon) {
            Some((version, m)) if self.recon_gpu.as_ref().is_none_or(|(v, _)| *v != version) => {
                let colours = vec![[0.70, 0.80, 0.88, 1.0]; m.positions.len()];
                let model = Mat4::from_translation(siren_panel::recon_offset(&self.scene.a_original));
                let style = MeshStyle { model, flat: self.flat, ..Default::default() };
                self.recon_gpu = Some((version, renderer.upload(&mesh_vertices(&m, &colours), &m.triangles, style)));
            }
            None => self.recon_gpu = None,
            _ => {}
        }
        match self.neural.sphere() {
            Some((c, r, hit)) => {
                if self.sphere_gpu.as_ref().is_none_or(|(h, _)| *h != hit)
                    && let Some(unit) = builtin("sphere")
                {
                    let colour = if hit { [0.90, 0.15, 0.12, 1.0] } else { [0.15, 0.75, 0.25, 1.0] };
                    let colours = vec![colour; unit.positions.len()];
                    self.sphere_gpu = Some((
                        hit,
                        renderer.upload(&mesh_vertices(&unit, &colours), &unit.triangles, MeshStyle::default()),
                    ));
                }
                if let (Some((_, g)), Some(unit)) = (&mut self.sphere_gpu, builtin_radius("sphere")) {
                    let (uc, ur) = unit;
                    let model = Mat4::from_translation(c)
                        * Mat4::from_scale(glam::Vec3::splat(r / ur))
                        * Mat4::from_translation(-uc);
                    renderer.update(g, None, MeshStyle { model, ..Default::default() });
                }
            }
            None => self.sphere_gpu = None,
        }
        let aspect = w.max(1) as f32 / h.max(1) as f32;
        let meshes: Vec<&GpuMesh> = [
            self.a_gpu.as_ref(),
            self.b_gpu.as_ref().map(|b| &b.0),
            self.slice_gpu.as_ref().map(|s| &s.1),
            self.recon_gpu.as_ref().map(|r| &r.1),
            self.sphere_gpu.as_ref().map(|s| &s.1),
        ]
        .into_iter()
        .flatten()
        .collect();
        renderer.draw((w.max(1), h.max(1)), self.camera.view_proj(aspect), self.camera.eye(), &meshes, &overlay);
        let Some(view) = renderer.color_view() else { return };
        let mut egui_renderer = rs.renderer.write();
        let id = match self.texture {
            Some((id, s)) if s == (w.max(1), h.max(1)) => {
                egui_renderer.update_egui_texture_from_wgpu_texture(&rs.device, view, wgpu::FilterMode::Linear, id);
                id
            }
            Some((id, _)) => {
                egui_renderer.update_egui_texture_from_wgpu_texture(&rs.device, view, wgpu::FilterMode::Linear, id);
                self.texture = Some((id, (w.max(1), h.max(1))));
                id
            }
            None => {
                let id = egui_renderer.register_native_texture(&rs.device, view, wgpu::FilterMode::Linear);
                self.texture = Some((id, (w.max(1), h.max(1))));
                id
            }
        };
        drop(egui_renderer);
        ui.painter().image(
            id,
            rect,
            egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
            egui::Color32::WHITE,
        );
        self.render_ms = t0.elapsed().as_secs_f64() * 1e3;
    }

    /// The ground grid, the axes and the arrows of this frame.
    pub fn overlay(&self) -> Overlay {
        overlay(&self.scene, self.arrow_scale, self.show_forces, self.show_total)
    }

    fn run_script(&mut self, ctx: &egui::Context) {
        if let Some((total, path, frames)) = &mut self.recording {
            if let Some(img) = self.shot.lock().ok().and_then(|mut s| s.take()) {
                frames.push(crop_half(&img, self.view_rect));
            }
            if frames.len() as u32 >= *total {
                if let Err(e) = save_gif(path, frames) {
                    *self.failed.lock().unwrap() = Some(e.to_string());
                    ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                }
                self.recording = None;
            } else {
                let slot = self.shot.clone();
                ctx.request_screenshot(move |img| {
                    if let Ok(mut s) = slot.lock() {
                        *s = Some(img);
                    }
                });
                ctx.request_repaint();
                return;
            }
        }
        if let Some(path) = &self.waiting_shot {
            let img = self.shot.lock().ok().and_then(|mut s| s.take());
            match img {
                Some(img) => {
                    if let Err(e) = save_png(path, &img) {
                        *self.failed.lock().unwrap() = Some(e.to_string());
                        ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                    }
                    self.waiting_shot = None;
                }
                None => {
                    ctx.request_repaint();
                    return;
                }
            }
        }
        while let Some(step) = self.script.next_step() {
            match step {
                script::Step::Wait(n) => {
                    if n > 1 {
                        self.script.push_front(script::Step::Wait(n - 1));
                    }
                    break;
                }
                script::Step::Screenshot(p) => {
                    let slot = self.shot.clone();
                    ctx.request_screenshot(move |img| {
                        if let Ok(mut s) = slot.lock() {
                            *s = Some(img);
                        }
                    });
                    self.waiting_shot = Some(p);
                    break;
                }
                script::Step::Record(n, p) => {
                    self.recording = Some((n, p, Vec::new()));
                    ctx.request_repaint();
                    break;
                }
                script::Step::Exit => {
                    let mut f: Vec<f64> = self.frame_ms.iter().copied().collect();
                    f.sort_by(f64::total_cmp);
                    let median = f.get(f.len() / 2).copied().unwrap_or(0.0);
                    let t = self.scene.timings;
                    eprintln!(
                        "view: {} frames, median frame {median:.2} ms, last render {:.2} ms, mesh {:.3} ms, SDF {:.3} ms, rebuild {:.0} ms",
                        self.frames, self.render_ms, t.mesh, t.sdf, t.rebuild
                    );
                    ctx.send_viewport_cmd(egui::ViewportCommand::Close)
                }
                script::Step::Model(p) => self.neural.load(&p),
                script::Step::Train(secs) => {
                    self.neural.seconds = secs;
                    self.neural.train(&self.scene.a);
                }
                script::Step::Trajectory(Some(p)) => self.neural.load_trajectory(&p),
                script::Step::Trajectory(None) => self.neural.default_trajectory(&self.scene.a),
                script::Step::Mode(m) => self.neural.mode = m,
                script::Step::Samples(k) => self.neural.samples = k,
                script::Step::Show(i) => self.neural.at = i as f32,
                script::Step::Play(on) => self.neural.playing = on,
                other => script::apply(&other, &mut self.scene),
            }
        }
        if !self.script.is_empty() {
            ctx.request_repaint();
        }
    }
}

impl eframe::App for ViewApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let now = Instant::now();
        let dt = now.duration_since(self.last).as_secs_f32();
        self.last = now;
        self.frame_ms.push_back(dt as f64 * 1e3);
        if self.frame_ms.len() > 240 {
            self.frame_ms.pop_front();
        }
        let ctx = ui.ctx().clone();
        self.run_script(&ctx);
        let dropped = ctx.input(|i| i.raw.dropped_files.first().map(|f| f.path().to_path_buf()));
        if let Some(p) = dropped {
            self.load_b(p);
        }
        self.scene.update(dt);
        self.neural.update(dt);
        egui::Panel::left("controls").default_size(340.0).show(ui, |ui| self.side_panel(ui));
        egui::CentralPanel::default().show(ui, |ui| self.view(ui, frame));
        self.frames += 1;
        // Live: collisions, smoothing and physics change every frame.
        ctx.request_repaint();
    }
}

/// What the meshes' uploaded vertices were made from.
#[derive(Debug, Clone, PartialEq)]
struct DrawKey {
    version: u64,
    delta: Option<u32>,
    a_in_b: Vec<u32>,
    b_in_a: Vec<u32>,
    b_vertices: usize,
}

/// What a slice's picture and plane were made from (remade when it changes).
#[derive(Debug, Clone, Copy, PartialEq)]
struct SliceKey {
    version: u64,
    build_ms: u64,
    axis: usize,
    t: u32,
    vff: bool,
}

impl SliceKey {
    fn new(version: u64, build_ms: f64, at: crate::slice::SliceAt, vff: bool) -> SliceKey {
        SliceKey { version, build_ms: build_ms.to_bits(), axis: at.axis, t: (at.t * 1e4) as u32, vff }
    }
}

fn save_png(path: &std::path::Path, img: &egui::ColorImage) -> Result<()> {
    let [w, h] = img.size;
    let rgba: Vec<u8> = img.pixels.iter().flat_map(|c| c.to_array()).collect();
    let buf = image::RgbaImage::from_raw(w as u32, h as u32, rgba)
        .ok_or_else(|| anyhow!("a screenshot of the wrong size"))?;
    let mut bytes = Vec::new();
    buf.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)?;
    crate::output::write_output(path, &bytes)
}

/// The part of a window picture inside `rect` (physical pixels), at half size.
fn crop_half(img: &egui::ColorImage, rect: egui::Rect) -> image::RgbaImage {
    let [w, h] = img.size;
    let rgba: Vec<u8> = img.pixels.iter().flat_map(|c| c.to_array()).collect();
    let full = image::RgbaImage::from_raw(w as u32, h as u32, rgba).unwrap_or_default();
    let (x0, y0) = (rect.left().max(0.0) as u32, rect.top().max(0.0) as u32);
    let (x1, y1) = ((rect.right() as u32).min(w as u32), (rect.bottom() as u32).min(h as u32));
    if x1 <= x0 + 2 || y1 <= y0 + 2 {
        return full;
    }
    let view = image::imageops::crop_imm(&full, x0, y0, x1 - x0, y1 - y0).to_image();
    image::imageops::resize(&view, (x1 - x0) / 2, (y1 - y0) / 2, image::imageops::FilterType::Triangle)
}

fn save_gif(path: &std::path::Path, frames: &[image::RgbaImage]) -> Result<()> {
    let mut bytes = Vec::new();
    {
        let mut enc = image::codecs::gif::GifEncoder::new_with_speed(&mut bytes, 10);
        enc.set_repeat(image::codecs::gif::Repeat::Infinite)?;
        for f in frames {
            let delay = image::Delay::from_numer_denom_ms(50, 1);
            enc.encode_frame(image::Frame::from_parts(f.clone(), 0, 0, delay))?;
        }
    }
    crate::output::write_output(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use egui_kittest::kittest::Queryable;

    fn gpu_or_skip() -> bool {
        if compute::GpuContext::new().is_ok() {
            return true;
        }
        assert!(
            !std::env::var("LEVELSETS_REQUIRE_GPU").is_ok_and(|v| v == "1"),
            "LEVELSETS_REQUIRE_GPU=1 but no adapter"
        );
        eprintln!("SKIPPED: no GPU adapter");
        false
    }

    fn red(img: &image::RgbaImage) -> usize {
        img.pixels().filter(|p| p[0] > 150 && p[1] < 70 && p[2] < 70).count()
    }

    /// The whole app headless (egui_kittest on the wgpu adapter): widgets found by their labels
    /// drive the scene, a drag in the view turns the camera, and the frames show B's arrows only
    /// while it touches A.
    #[test]
    fn the_panels_drive_the_scene_and_the_view_shows_contact() {
        if !gpu_or_skip() {
            return;
        }
        let mut h = egui_kittest::Harness::builder().with_size(egui::vec2(1100.0, 760.0)).wgpu().build_eframe(|cc| {
            let scene = Scene::new(builtin("cube").unwrap(), builtin("sphere").unwrap());
            ViewApp::new(cc, scene, script::Script::default(), Arc::default())
        });
        h.state_mut().scene.wait_rebuild();
        h.run_steps(2);
        let apart = h.render().unwrap();
        assert!(red(&apart) < 20, "no arrows while apart");
        // B into the cube's corner: contact, forces, arrows.
        {
            let s = &mut h.state_mut().scene;
            s.placement.translation = Vec3::splat(0.9) - s.b.bounds().centre();
        }
        h.run_steps(2);
        assert!(h.state().scene.colliding());
        let touching = h.render().unwrap();
        assert!(red(&touching) > 100, "{} arrow pixels while touching", red(&touching));
        let first = touching.get_pixel(touching.width() * 2 / 3, touching.height() / 2);
        assert!(touching.pixels().filter(|p| *p != first).count() > touching.len() / 40, "a non-uniform view");
        // A tap of an arrow key moves B by one step, however many frames follow.
        let before = h.state().scene.placement.translation;
        h.key_press(egui::Key::ArrowRight);
        h.run_steps(3);
        let step = 0.01 * h.state().scene.a_original.bounds().diagonal();
        let moved = (h.state().scene.placement.translation - before).length();
        assert!((moved - step).abs() < 1e-3 * step, "moved {moved}, a step is {step}");
        // The k slider and the physics checkbox, found by their labels.
        h.get_by_role_and_label(egui::accesskit::Role::Slider, "k").set_value_accesskit(5.0);
        h.run_steps(1);
        assert_eq!(h.state().scene.k, 5.0);
        h.get_by_label("physics (B pushed by A)").click_accesskit();
        h.run_steps(1);
        assert!(h.state().scene.physics.is_some());
        h.get_by_label("shrink").click_accesskit();
        h.run_steps(1);
        h.get_by_label("step").click_accesskit();
        h.run_steps(1);
        assert_eq!((h.state().scene.smoothing.mode, h.state().scene.iterations), (Mode::Shrink, 1));
        // A drag in the middle of the view (not on B) turns the camera.
        let yaw = h.state().camera.yaw;
        let centre = egui::pos2(760.0, 120.0);
        h.drag_at(centre);
        h.run_steps(1);
        h.hover_at(centre + egui::vec2(120.0, 0.0));
        h.run_steps(1);
        h.drop_at(centre + egui::vec2(120.0, 0.0));
        h.run_steps(1);
        assert!((h.state().camera.yaw - yaw).abs() > 0.1, "orbited: {yaw} -> {}", h.state().camera.yaw);
    }
}
