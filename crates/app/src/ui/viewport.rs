//! The 3D view in the window: the mouse and keys on it (orbit, pan, zoom; B dragged, turned and
//! stepped), and the scene drawn by the renderer on eframe's device into a texture egui shows.
//! Meshes are uploaded once and their vertices rewritten only when what they show changes.

use super::panels::collisions::CollisionsPanel;
use super::panels::display::{DisplayPanel, DragMode};
use super::panels::neural::{Neural, recon_offset};
use super::panels::sdf::SliceKey;
use crate::view::builtin::{builtin, builtin_radius};
use crate::view::camera::Camera;
use crate::view::draw::{colours, mesh_vertices, overlay, slice_plane};
use crate::view::scene::{Method, Scene};
use compute::render::{GpuMesh, MeshStyle, Overlay, Renderer};
use glam::{Mat4, Quat, Vec2, Vec3};
use std::time::Instant;

/// What the meshes' uploaded vertices were made from.
#[derive(Debug, Clone, PartialEq)]
struct DrawKey {
    version: u64,
    delta: Option<u32>,
    a_in_b: Vec<u32>,
    b_in_a: Vec<u32>,
}

/// The view's renderer and what it has uploaded.
pub struct Viewport {
    renderer: Option<Renderer>,
    /// The current drag started on B (it moves B whatever the drag mode).
    dragging_b: bool,
    drawn: Option<DrawKey>,
    a_gpu: Option<GpuMesh>,
    /// B's upload and the version of B it holds.
    b_gpu: Option<(u64, GpuMesh)>,
    slice_gpu: Option<(SliceKey, GpuMesh)>,
    recon_gpu: Option<(u64, GpuMesh)>,
    sphere_gpu: Option<(bool, GpuMesh)>,
    texture: Option<(egui::TextureId, (u32, u32))>,
    /// The view's rectangle in physical pixels (recordings are cropped to it).
    pub rect: egui::Rect,
    /// The last render's time, milliseconds.
    pub render_ms: f64,
}

impl Viewport {
    /// The view drawing with `renderer` (`None`: no adapter, the view says so).
    pub fn new(renderer: Option<Renderer>) -> Viewport {
        Viewport {
            renderer,
            dragging_b: false,
            drawn: None,
            a_gpu: None,
            b_gpu: None,
            slice_gpu: None,
            recon_gpu: None,
            sphere_gpu: None,
            texture: None,
            rect: egui::Rect::NOTHING,
            render_ms: 0.0,
        }
    }

    /// The renderer's device (the window's), when there is one.
    pub fn gpu(&self) -> Option<&compute::GpuContext> {
        self.renderer.as_ref().map(|r| r.context())
    }

    /// The view: reads the mouse and keys, then draws the scene as the panels say.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        frame: &mut eframe::Frame,
        scene: &mut Scene,
        camera: &mut Camera,
        look: (&DisplayPanel, &CollisionsPanel),
        neural: &Neural,
    ) {
        let size = ui.available_size();
        let (w, h) = ((size.x * ui.pixels_per_point()) as u32, (size.y * ui.pixels_per_point()) as u32);
        let (w, h) = (w.max(1), h.max(1));
        let (rect, response) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
        self.rect = rect * ui.pixels_per_point();
        self.interact(&response, ui, scene, camera, look.0.drag);
        let Some(rs) = frame.wgpu_render_state() else {
            let painter = ui.painter();
            let text = "no GPU adapter: nothing to draw with";
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                text,
                egui::FontId::default(),
                egui::Color32::DARK_RED,
            );
            return;
        };
        let t0 = Instant::now();
        if !self.draw(scene, camera, look, neural, (w, h)) {
            return;
        }
        let Some(view) = self.renderer.as_ref().and_then(|r| r.color_view()) else { return };
        let mut egui_renderer = rs.renderer.write();
        let id = match self.texture {
            Some((id, _)) => {
                egui_renderer.update_egui_texture_from_wgpu_texture(&rs.device, view, wgpu::FilterMode::Linear, id);
                id
            }
            None => egui_renderer.register_native_texture(&rs.device, view, wgpu::FilterMode::Linear),
        };
        self.texture = Some((id, (w, h)));
        drop(egui_renderer);
        let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
        ui.painter().image(id, rect, uv, egui::Color32::WHITE);
        self.render_ms = t0.elapsed().as_secs_f64() * 1e3;
    }

    /// The ground grid, the axes and the arrows of this frame, as the collisions panel asks.
    pub fn overlay(scene: &Scene, arrows: &CollisionsPanel) -> Overlay {
        overlay(scene, arrows.arrow_scale, arrows.show_forces, arrows.show_total)
    }

    /// Uploads what changed and renders into the renderer's target; false without a renderer.
    fn draw(
        &mut self,
        scene: &Scene,
        camera: &Camera,
        (display, arrows): (&DisplayPanel, &CollisionsPanel),
        neural: &Neural,
        (w, h): (u32, u32),
    ) -> bool {
        let overlay = Self::overlay(scene, arrows);
        let Some(renderer) = self.renderer.as_mut() else { return false };
        match (scene.slice, &scene.built) {
            (Some(at), Some(b)) => {
                let key = SliceKey::new(b, at, false);
                if self.slice_gpu.as_ref().is_none_or(|(k, _)| *k != key) {
                    let (v, t) = b.sdf.with_slice(at, |g| slice_plane(g, at));
                    self.slice_gpu =
                        Some((key, renderer.upload(&v, &t, MeshStyle { unlit: true, ..Default::default() })));
                }
            }
            (None, _) => self.slice_gpu = None,
            _ => {}
        }
        let (flat, wireframe) = (display.flat, display.wireframe);
        let style_a = MeshStyle { flat, wireframe, ..Default::default() };
        let style_b = MeshStyle { model: Mat4::from(scene.pose().forward), flat, wireframe, unlit: false };
        // Vertices (normals, colours) are rewritten only when what they show changed: A's shape,
        // its colouring, the contact lists. Moving B changes only its model matrix.
        let b_in_a = if scene.method == Method::Mesh { &scene.mesh_contact.b_in_a } else { &scene.sdf_contact.b_in_a };
        let key = DrawKey {
            version: scene.version(),
            delta: scene.delta_quantile.map(f32::to_bits),
            a_in_b: scene.mesh_contact.a_in_b.clone(),
            b_in_a: b_in_a.clone(),
        };
        let recolour = self.drawn.as_ref() != Some(&key);
        let b_fresh = self.b_gpu.as_ref().is_some_and(|(v, _)| *v == scene.b_version());
        let (ac, bc) =
            if recolour || self.a_gpu.is_none() || !b_fresh { colours(scene) } else { (Vec::new(), Vec::new()) };
        match &mut self.a_gpu {
            Some(g) => renderer.update(g, recolour.then(|| mesh_vertices(&scene.a, &ac)).as_deref(), style_a),
            None => self.a_gpu = Some(renderer.upload(&mesh_vertices(&scene.a, &ac), &scene.a.triangles, style_a)),
        }
        match &mut self.b_gpu {
            Some((v, g)) if *v == scene.b_version() => {
                renderer.update(g, recolour.then(|| mesh_vertices(&scene.b, &bc)).as_deref(), style_b)
            }
            _ => {
                let g = renderer.upload(&mesh_vertices(&scene.b, &bc), &scene.b.triangles, style_b);
                self.b_gpu = Some((scene.b_version(), g));
            }
        }
        self.drawn = Some(key);
        // The neural SDF: its reconstruction beside A, the trajectory's sphere green or red.
        match neural.recon().filter(|_| neural.show_recon) {
            Some((version, m)) if self.recon_gpu.as_ref().is_none_or(|(v, _)| *v != version) => {
                let colours = vec![[0.70, 0.80, 0.88, 1.0]; m.positions.len()];
                let model = Mat4::from_translation(recon_offset(&scene.a_original));
                let style = MeshStyle { model, flat, ..Default::default() };
                self.recon_gpu = Some((version, renderer.upload(&mesh_vertices(&m, &colours), &m.triangles, style)));
            }
            None => self.recon_gpu = None,
            _ => {}
        }
        match neural.sphere() {
            Some((c, r, hit)) => {
                if self.sphere_gpu.as_ref().is_none_or(|(h, _)| *h != hit)
                    && let Some(unit) = builtin("sphere")
                {
                    let colour = if hit { [0.90, 0.15, 0.12, 1.0] } else { [0.15, 0.75, 0.25, 1.0] };
                    let colours = vec![colour; unit.positions.len()];
                    let g = renderer.upload(&mesh_vertices(&unit, &colours), &unit.triangles, MeshStyle::default());
                    self.sphere_gpu = Some((hit, g));
                }
                if let (Some((_, g)), Some((uc, ur))) = (&mut self.sphere_gpu, builtin_radius("sphere")) {
                    let model =
                        Mat4::from_translation(c) * Mat4::from_scale(Vec3::splat(r / ur)) * Mat4::from_translation(-uc);
                    renderer.update(g, None, MeshStyle { model, ..Default::default() });
                }
            }
            None => self.sphere_gpu = None,
        }
        let meshes: Vec<&GpuMesh> = [
            self.a_gpu.as_ref(),
            self.b_gpu.as_ref().map(|b| &b.1),
            self.slice_gpu.as_ref().map(|s| &s.1),
            self.recon_gpu.as_ref().map(|r| &r.1),
            self.sphere_gpu.as_ref().map(|s| &s.1),
        ]
        .into_iter()
        .flatten()
        .collect();
        let aspect = w as f32 / h as f32;
        renderer.draw((w, h), camera.view_proj(aspect), camera.eye(), &meshes, &overlay);
        true
    }

    /// Mouse and keyboard on the view.
    fn interact(
        &mut self,
        response: &egui::Response,
        ui: &egui::Ui,
        scene: &mut Scene,
        camera: &mut Camera,
        drag: DragMode,
    ) {
        let height = response.rect.height();
        let d = response.drag_delta();
        let delta = Vec2::new(d.x, d.y);
        let (right, up) = camera.right_up();
        let shift = ui.input(|i| i.modifiers.shift);
        let b_centre = scene.b.bounds().centre() + scene.placement.translation;
        // A drag moves B by what keeps its centre under the cursor.
        let upp = camera.units_per_pixel_at(b_centre, height);
        if response.drag_started_by(egui::PointerButton::Primary) {
            self.dragging_b = response.interact_pointer_pos().is_some_and(|p| {
                let r = response.rect;
                let ndc = Vec2::new((p.x - r.left()) / r.width() * 2.0 - 1.0, 1.0 - (p.y - r.top()) / r.height() * 2.0);
                let (o, d) = camera.ray(ndc, r.width() / r.height().max(1.0));
                scene.pick_b(o, d)
            });
            let moving_b = drag == DragMode::MoveB || (self.dragging_b && drag == DragMode::Orbit);
            if moving_b && !shift {
                // B goes to A's depth along its line of sight (it stays where it is on the
                // screen), so that dragging it onto A on the screen brings it to A.
                let to = camera.onto_depth_of(b_centre, scene.a.bounds().centre());
                scene.placement.translation += to - b_centre;
            }
        }
        let forward = (camera.target - camera.eye()).normalize();
        if response.dragged_by(egui::PointerButton::Secondary) || response.dragged_by(egui::PointerButton::Middle) {
            camera.pan(delta, height);
        } else if response.dragged_by(egui::PointerButton::Primary) {
            let mode = if self.dragging_b && drag == DragMode::Orbit { DragMode::MoveB } else { drag };
            match mode {
                DragMode::Orbit => camera.orbit(delta),
                DragMode::MoveB if shift => scene.placement.translation += forward * (-delta.y * upp),
                DragMode::MoveB => scene.placement.translation += (delta.x * right - delta.y * up) * upp,
                DragMode::RotateB => {
                    // About the view's axes: a horizontal drag turns B about the screen's up,
                    // a vertical one about its right, half a degree a pixel.
                    let turn = Quat::from_axis_angle(up, delta.x.to_radians() * 0.5)
                        * Quat::from_axis_angle(right, delta.y.to_radians() * 0.5);
                    scene.placement.rotation = (turn * scene.placement.rotation).normalize();
                }
            }
        }
        if response.hovered() {
            let (scroll, zoom) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
            camera.zoom((-scroll * 0.002).exp() / zoom);
        }
        // The keyboard moves B a step per press (held keys repeat at the system's rate, whatever
        // the frame rate): arrows in the view plane, page up / down along the view axis.
        let step = 0.01 * scene.a_original.bounds().diagonal();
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
        scene.placement.translation += moved * step;
    }
}
