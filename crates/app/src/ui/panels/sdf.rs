//! The "SDF" section: A's grid resolution and where it is baked, the background bake's
//! progress, and a slice through the grid (with VFF arrows) shown as a picture.

use super::{Panel, Shared};
use crate::slice::{SliceAt, render_slice};
use crate::view::scene::Built;

/// What a slice's picture and plane were made from (remade when it changes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SliceKey {
    version: u64,
    build_ms: u64,
    axis: usize,
    t: u32,
    vff: bool,
}

impl SliceKey {
    /// The key of slice `at` through `built`'s grid, with or without VFF arrows.
    pub fn new(built: &Built, at: SliceAt, vff: bool) -> SliceKey {
        SliceKey { version: built.version, build_ms: built.ms.to_bits(), axis: at.axis, t: (at.t * 1e4) as u32, vff }
    }
}

/// The section's state: the slice's picture, kept while its key holds.
#[derive(Default)]
pub struct SdfPanel {
    picture: Option<(SliceKey, egui::TextureHandle)>,
}

impl Panel for SdfPanel {
    fn title(&self) -> &'static str {
        "SDF"
    }

    fn ui(&mut self, ui: &mut egui::Ui, shared: &mut Shared<'_>) {
        let scene = &mut *shared.scene;
        let mut sparse = scene.narrow_band.is_some();
        let most = if sparse { 1024 } else { 256 };
        let mut n = scene.samples_x.min(most);
        let r = ui.add(egui::Slider::new(&mut n, 16..=most).text("samples along x"));
        if r.drag_stopped() || (r.changed() && !r.dragged()) {
            scene.samples_x = n;
            scene.grid_changed();
        }
        if ui
            .checkbox(&mut sparse, "narrow band (sparse, exact within 3 samples)")
            .on_hover_text("A sparse grid: up to 1024 samples along x; the force follows φ's gradient")
            .changed()
        {
            scene.narrow_band = sparse.then_some(3.0);
            scene.samples_x = scene.samples_x.min(if sparse { 1024 } else { 256 });
            scene.grid_changed();
        }
        let mut on_gpu = scene.gpu.is_some();
        if ui.add_enabled(shared.gpu.is_some(), egui::Checkbox::new(&mut on_gpu, "bake on the GPU")).changed() {
            scene.gpu = shared.gpu.filter(|_| on_gpu).cloned();
            scene.grid_changed();
        }
        if let Some(b) = &scene.built {
            ui.label(b.sdf.describe());
        }
        if scene.rebuilding() {
            let (done, rows) = &scene.progress;
            let f = done.load(std::sync::atomic::Ordering::Relaxed) as f32 / (*rows).max(1) as f32;
            ui.add(egui::ProgressBar::new(f).text("baking A's SDF in the background"));
        }
        let mut on = scene.slice.is_some();
        ui.checkbox(&mut on, "slice");
        let mut at = scene.slice.unwrap_or(SliceAt { axis: 2, t: 0.5 });
        if on {
            ui.horizontal(|ui| {
                ui.selectable_value(&mut at.axis, 0, "x");
                ui.selectable_value(&mut at.axis, 1, "y");
                ui.selectable_value(&mut at.axis, 2, "z");
                ui.checkbox(&mut scene.show_vff, "VFF arrows");
            });
            ui.add(egui::Slider::new(&mut at.t, 0.0..=1.0).text("position"));
        }
        scene.slice = on.then_some(at);
        let (Some(at), Some(b)) = (scene.slice, &scene.built) else { return };
        let key = SliceKey::new(b, at, scene.show_vff);
        if self.picture.as_ref().is_none_or(|(k, _)| *k != key) {
            let img = b.sdf.with_slice(at, |g| render_slice(g, at, 256));
            let (w, h) = img.dimensions();
            let rgba: Vec<u8> = img.pixels().flat_map(|p| [p[0], p[1], p[2], 255]).collect();
            let color = egui::ColorImage::from_rgba_unmultiplied([w as usize, h as usize], &rgba);
            self.picture = Some((key, ui.ctx().load_texture("slice", color, egui::TextureOptions::LINEAR)));
        }
        if let Some((_, tex)) = &self.picture {
            let size = tex.size_vec2();
            let w = ui.available_width().min(320.0);
            ui.image((tex.id(), egui::vec2(w, w * size.y / size.x.max(1.0))));
        }
    }
}
