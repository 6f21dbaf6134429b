//! The "Timing" section: the last frame's time and the 3D view's render, each stage of the
//! frame's queries, A's last background rebuild, and the recent frame times as a plot.

use super::{Panel, Shared};
use std::collections::VecDeque;

/// Frame times kept for the plot and the exit summary.
const KEPT: usize = 240;

/// The frames' times, as the window measured them.
#[derive(Debug, Default)]
pub struct TimingPanel {
    /// The last frames' times, milliseconds, oldest first.
    pub frame_ms: VecDeque<f64>,
    /// The last 3D view's render, milliseconds.
    pub render_ms: f64,
    /// Frames drawn so far.
    pub frames: u64,
}

impl TimingPanel {
    /// Counts a frame that took `dt` seconds since the last.
    pub fn frame(&mut self, dt: f32) {
        self.frame_ms.push_back(dt as f64 * 1e3);
        if self.frame_ms.len() > KEPT {
            self.frame_ms.pop_front();
        }
    }

    /// The median of the kept frame times, milliseconds (0 before any).
    pub fn median_ms(&self) -> f64 {
        let mut f: Vec<f64> = self.frame_ms.iter().copied().collect();
        f.sort_by(f64::total_cmp);
        f.get(f.len() / 2).copied().unwrap_or(0.0)
    }
}

impl Panel for TimingPanel {
    fn title(&self) -> &'static str {
        "Timing"
    }

    fn ui(&mut self, ui: &mut egui::Ui, shared: &mut Shared<'_>) {
        let s = &*shared.scene;
        let t = s.timings;
        let frame = self.frame_ms.back().copied().unwrap_or(0.0);
        ui.label(format!("frame {frame:.2} ms  render {:.2} ms  ({} frames)", self.render_ms, self.frames));
        ui.label(format!("mesh {:.3} ms  SDF {:.3} ms  smoothing {:.3} ms", t.mesh, t.sdf, t.smooth));
        if s.pair.is_some() {
            ui.label(format!("distance, depth and contacts {:.3} ms", t.distance));
        }
        let rebuilding = if s.rebuilding() {
            " (rebuilding…)"
        } else if s.built.as_ref().is_some_and(|b| b.version != s.version()) {
            " (stale)"
        } else {
            ""
        };
        ui.label(format!("A's SDF and BVH rebuilt in {:.0} ms{rebuilding}", t.rebuild));
        if s.built.as_ref().is_some_and(|b| b.mesh_version == s.version() && b.version != s.version()) {
            ui.label(format!("mesh method follows A: trees refit in {:.2} ms", t.refit));
        }
        let pts: egui_plot::PlotPoints = self.frame_ms.iter().enumerate().map(|(i, v)| [i as f64, *v]).collect();
        egui_plot::Plot::new("frames").height(90.0).show(ui, |p| p.line(egui_plot::Line::new("frame ms", pts)));
    }
}
