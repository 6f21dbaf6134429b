//! The side panel's sections, one struct a file owning its own settings (as egui's demo apps
//! are written): each draws itself with [`Panel::ui`], given what the sections share. The
//! window (`ui::ViewApp`) only lays them out one under the other.

pub mod collisions;
pub mod display;
pub mod meshes;
pub mod neural;
pub mod physics;
pub mod sdf;
pub mod smoothing;
pub mod timing;

use crate::view::camera::Camera;
use crate::view::scene::Scene;

/// What every section may read and change: the scene, the camera, and the window's GPU (for
/// the "on the GPU" choices; `None` without an adapter).
pub struct Shared<'a> {
    /// What is shown and simulated.
    pub scene: &'a mut Scene,
    /// The orbit camera.
    pub camera: &'a mut Camera,
    /// The window's device, shared with the renderer.
    pub gpu: Option<&'a compute::GpuContext>,
}

/// One collapsible section of the side panel.
pub trait Panel {
    /// Its heading.
    fn title(&self) -> &'static str;
    /// Whether it starts open.
    fn open_at_start(&self) -> bool {
        true
    }
    /// Draws it and applies what the user changed.
    fn ui(&mut self, ui: &mut egui::Ui, shared: &mut Shared<'_>);
}

/// The colour of a line saying what is wrong.
pub const ERROR: egui::Color32 = egui::Color32::from_rgb(190, 30, 30);
