//! The "Collisions" section: the method that runs every frame, the penalty's k, which arrows
//! are drawn and how long, what each method found, and the pair's distance, depth and contacts.

use super::{Panel, Shared};
use crate::view::scene::Method;

/// Which force arrows the view draws, and how long.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollisionsPanel {
    /// The per-vertex penalty forces.
    pub show_forces: bool,
    /// The total force at B's centre.
    pub show_total: bool,
    /// The longest arrow as a fraction of A's diagonal.
    pub arrow_scale: f32,
}

impl Default for CollisionsPanel {
    fn default() -> Self {
        CollisionsPanel { show_forces: true, show_total: true, arrow_scale: 0.15 }
    }
}

impl Panel for CollisionsPanel {
    fn title(&self) -> &'static str {
        "Collisions"
    }

    fn ui(&mut self, ui: &mut egui::Ui, shared: &mut Shared<'_>) {
        let s = &mut *shared.scene;
        ui.horizontal(|ui| {
            ui.selectable_value(&mut s.method, Method::Mesh, "mesh");
            ui.selectable_value(&mut s.method, Method::Sdf, "SDF");
            ui.selectable_value(&mut s.method, Method::Both, "both");
        });
        ui.add(egui::Slider::new(&mut s.k, 1e-3..=1e9).logarithmic(true).text("k"));
        ui.checkbox(&mut self.show_forces, "per-vertex forces");
        ui.checkbox(&mut self.show_total, "total force");
        ui.add(egui::Slider::new(&mut self.arrow_scale, 0.01..=1.0).logarithmic(true).text("arrow length"));
        ui.label(format!(
            "mesh: {} ({} of B in A, {} of A in B)",
            if s.mesh_contact.colliding { "colliding" } else { "apart" },
            s.mesh_contact.b_in_a.len(),
            s.mesh_contact.a_in_b.len()
        ));
        ui.label(format!("SDF: {} of B inside, |F| = {:.4}", s.sdf_contact.b_in_a.len(), s.sdf_contact.total.length()));
        if s.colliding() {
            ui.colored_label(egui::Color32::from_rgb(20, 120, 30), "contact");
        }
        ui.checkbox(&mut s.show_distance, "distance (witnesses, depth, contacts)");
        if let Some(r) = &s.pair {
            if r.intersecting {
                ui.label(format!("depth {:.4} ± {:.1e}, {} contacts", r.depth, r.tolerance, r.contacts.len()));
            } else {
                ui.label(format!("distance {:.4}", r.closest.distance));
            }
        }
    }
}
