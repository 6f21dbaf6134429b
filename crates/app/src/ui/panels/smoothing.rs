//! The "Smoothing" section: shrink, inflate or Taubin with live λ and μ, play / step / reset,
//! on the CPU or the window's GPU, A coloured by |δ|, and A's volume after each step.

use super::{ERROR, Panel, Shared};
use geometry::smooth::taubin::Mode;

/// The section (its settings are the scene's, which scripts set too).
#[derive(Debug, Default)]
pub struct SmoothingPanel;

impl Panel for SmoothingPanel {
    fn title(&self) -> &'static str {
        "Smoothing"
    }

    fn ui(&mut self, ui: &mut egui::Ui, shared: &mut Shared<'_>) {
        let scene = &mut *shared.scene;
        let sm = &mut scene.smoothing;
        ui.horizontal(|ui| {
            ui.selectable_value(&mut sm.mode, Mode::Shrink, "shrink");
            ui.selectable_value(&mut sm.mode, Mode::Inflate, "inflate");
            ui.selectable_value(&mut sm.mode, Mode::Taubin, "taubin");
        });
        ui.add(egui::Slider::new(&mut sm.lambda, 0.01..=0.99).text("λ"));
        ui.add(egui::Slider::new(&mut sm.mu, 0.01..=0.99).text("μ"));
        let valid = sm.mode.check(sm.lambda, sm.mu);
        if let Err(e) = &valid {
            ui.colored_label(ERROR, e);
        }
        ui.horizontal(|ui| {
            let play = if scene.smoothing.playing { "pause" } else { "play" };
            if ui.add_enabled(valid.is_ok(), egui::Button::new(play)).clicked() {
                scene.smoothing.playing = !scene.smoothing.playing;
            }
            if ui.add_enabled(valid.is_ok(), egui::Button::new("step")).clicked() {
                scene.step_smoothing();
            }
            if ui.button("reset").clicked() {
                scene.smoothing.playing = false;
                scene.reset_smoothing();
            }
        });
        let mut gpu_smooth = scene.gpu_smoother.is_some();
        if ui.add_enabled(shared.gpu.is_some(), egui::Checkbox::new(&mut gpu_smooth, "smooth on the GPU")).changed() {
            scene.set_gpu_smoothing(shared.gpu.filter(|_| gpu_smooth).cloned());
        }
        let mut by_delta = scene.delta_quantile.is_some();
        ui.checkbox(&mut by_delta, "colour A by |δ|");
        let mut q = scene.delta_quantile.unwrap_or(0.95);
        if by_delta {
            ui.add(egui::Slider::new(&mut q, 0.5..=1.0).text("quantile"));
        }
        scene.delta_quantile = by_delta.then_some(q);
        ui.label(format!("iterations {}", scene.iterations));
        let pts: egui_plot::PlotPoints = scene.volumes.iter().enumerate().map(|(i, v)| [i as f64, *v]).collect();
        egui_plot::Plot::new("volume").height(110.0).show(ui, |p| p.line(egui_plot::Line::new("volume", pts)));
    }
}
