//! The "View" section: what a drag in the view does, flat shading, the wireframe, and the
//! camera fitted to A and B.

use super::{Panel, Shared};
use crate::view::camera::Camera;
use crate::view::draw::view_bounds;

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

/// How the meshes are drawn and what a drag does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisplayPanel {
    /// What a left drag does.
    pub drag: DragMode,
    /// Face normals instead of vertex normals.
    pub flat: bool,
    /// The triangles' edges drawn.
    pub wireframe: bool,
}

impl Default for DisplayPanel {
    fn default() -> Self {
        DisplayPanel { drag: DragMode::Orbit, flat: false, wireframe: false }
    }
}

impl Panel for DisplayPanel {
    fn title(&self) -> &'static str {
        "View"
    }

    fn ui(&mut self, ui: &mut egui::Ui, shared: &mut Shared<'_>) {
        ui.horizontal(|ui| {
            ui.selectable_value(&mut self.drag, DragMode::Orbit, "orbit");
            ui.selectable_value(&mut self.drag, DragMode::MoveB, "move B");
            ui.selectable_value(&mut self.drag, DragMode::RotateB, "rotate B");
        });
        ui.checkbox(&mut self.flat, "flat shading");
        ui.checkbox(&mut self.wireframe, "wireframe");
        if ui.button("fit to view").clicked() {
            let c = &*shared.camera;
            *shared.camera = Camera::fit(&view_bounds(shared.scene), c.yaw, c.pitch, 1.6);
        }
    }
}
