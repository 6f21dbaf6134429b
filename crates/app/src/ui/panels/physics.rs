//! The "Physics" section: B as a rigid body pushed by A (the SDF penalty or the meshes'
//! contacts), gravity, its energy, and B thrown at A.

use super::{Panel, Shared};
use crate::view::physics::Push;

/// The section (the body and its settings are the scene's, which scripts set too).
#[derive(Debug, Default)]
pub struct PhysicsPanel;

impl Panel for PhysicsPanel {
    fn title(&self) -> &'static str {
        "Physics"
    }

    fn ui(&mut self, ui: &mut egui::Ui, shared: &mut Shared<'_>) {
        let s = &mut *shared.scene;
        let mut on = s.physics.is_some();
        if ui.checkbox(&mut on, "physics (B pushed by A)").changed() {
            s.set_physics(on);
        }
        ui.horizontal(|ui| {
            ui.label("push by");
            ui.selectable_value(&mut s.push, Push::Penalty, "penalty");
            ui.selectable_value(&mut s.push, Push::Contacts, "contacts");
        });
        ui.checkbox(&mut s.gravity, "gravity");
        if let Some(b) = &s.physics {
            ui.label(format!("energy {:.4}", b.energy()));
        }
        if ui.add_enabled(s.physics.is_some(), egui::Button::new("throw B at A")).clicked() {
            s.throw_at_a();
        }
    }
}
