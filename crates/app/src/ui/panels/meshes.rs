//! The "Meshes" section: what A and B are, B replaced by a built-in shape or a file (typed or
//! dropped on the window), and why a file did not load.

use super::{ERROR, Panel, Shared};
use crate::view::builtin::builtin;
use crate::view::scene::Scene;
use std::path::Path;

/// The section's state: the path typed in and the last load's error.
#[derive(Debug, Default)]
pub struct MeshesPanel {
    /// The file path typed in.
    pub path: String,
    /// Why the last file did not load.
    pub message: Option<String>,
}

impl MeshesPanel {
    /// Reads `path` as B (the error, naming the file, is shown in the section).
    pub fn load_b(&mut self, scene: &mut Scene, path: &Path) {
        match crate::output::load_mesh(path, crate::output::Input::default(), true) {
            Ok(m) => {
                scene.set_b(m);
                self.message = None;
            }
            Err(e) => self.message = Some(format!("{e:#}")),
        }
    }
}

impl Panel for MeshesPanel {
    fn title(&self) -> &'static str {
        "Meshes"
    }

    fn ui(&mut self, ui: &mut egui::Ui, shared: &mut Shared<'_>) {
        let s = &mut *shared.scene;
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
                    s.set_b(m);
                }
            }
        });
        ui.horizontal(|ui| {
            ui.label("file:");
            ui.text_edit_singleline(&mut self.path);
            if ui.button("load as B").clicked() {
                let path = std::path::PathBuf::from(self.path.trim());
                self.load_b(s, &path);
            }
        });
        ui.label("(or drop an OBJ, OFF, PLY or STL file on the window)");
        if let Some(m) = &self.message {
            ui.colored_label(ERROR, m);
        }
    }
}
