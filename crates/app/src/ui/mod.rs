//! `levelsets view [A] [B]`: the real-time window (eframe + egui on wgpu). A and B drawn lit and
//! depth-tested with per-vertex colours, orbit / pan / zoom, B moved with the mouse; every frame
//! the collision methods run, colliding vertices are highlighted and the penalty forces drawn as
//! 3D arrows; A can be smoothed frame by frame while its distance structures are rebuilt in the
//! background; a physics mode lets the penalty push B. `--script` drives it for demos and tests.

pub mod capture;
pub mod panels;
pub mod script;
pub mod viewport;

use crate::view::builtin::builtin;
use crate::view::camera::Camera;
use crate::view::draw::view_bounds;
use crate::view::scene::Scene;
use anyhow::{Result, anyhow};
use capture::Capture;
use compute::render::Renderer;
use geometry::Mesh;
use panels::collisions::CollisionsPanel;
use panels::display::DisplayPanel;
use panels::meshes::MeshesPanel;
use panels::neural::Neural;
use panels::physics::PhysicsPanel;
use panels::sdf::SdfPanel;
use panels::smoothing::SmoothingPanel;
use panels::timing::TimingPanel;
use panels::{Panel, Shared};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Instant;
use viewport::Viewport;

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
            // A mesh file, or a scene file's placed instances as one mesh.
            Some(p) => crate::output::load_mesh(p, crate::output::Input::default(), true),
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

/// The window: the scene and the camera, the side panel's sections, the 3D view, the script
/// and its pictures. It only composes them; each owns its own state.
pub struct ViewApp {
    /// What is shown and simulated.
    pub scene: Scene,
    /// The orbit camera.
    pub camera: Camera,
    /// A and B, B replaced.
    pub meshes: MeshesPanel,
    /// Drag mode and shading.
    pub display: DisplayPanel,
    /// Smoothing of A.
    pub smoothing: SmoothingPanel,
    /// A's grid and its slice.
    pub sdf: SdfPanel,
    /// The collision methods and their arrows.
    pub collisions: CollisionsPanel,
    /// The physics mode.
    pub physics: PhysicsPanel,
    /// The neural SDF.
    pub neural: Neural,
    /// Frame and stage times.
    pub timing: TimingPanel,
    viewport: Viewport,
    capture: Capture,
    script: script::Script,
    failed: Arc<Mutex<Option<String>>>,
    last: Instant,
}

impl ViewApp {
    /// The app on eframe's wgpu device (the renderer shares it); without one (no adapter) the
    /// panels still work and the view says why it is empty. An error the script meets (a file
    /// it cannot write) is left in `failed` and closes the window.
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
            meshes: MeshesPanel::default(),
            display: DisplayPanel::default(),
            smoothing: SmoothingPanel,
            sdf: SdfPanel::default(),
            collisions: CollisionsPanel::default(),
            physics: PhysicsPanel,
            neural: Neural::default(),
            timing: TimingPanel::default(),
            viewport: Viewport::new(renderer),
            capture: Capture::default(),
            script,
            failed,
            last: Instant::now(),
        }
    }

    /// The side panel: every section, one under the other.
    fn side_panel(&mut self, ui: &mut egui::Ui) {
        ui.heading("levelsets");
        let gpu = self.viewport.gpu().cloned();
        let mut shared = Shared { scene: &mut self.scene, camera: &mut self.camera, gpu: gpu.as_ref() };
        let sections: [&mut dyn Panel; 8] = [
            &mut self.meshes,
            &mut self.display,
            &mut self.smoothing,
            &mut self.sdf,
            &mut self.collisions,
            &mut self.physics,
            &mut self.neural,
            &mut self.timing,
        ];
        egui::ScrollArea::vertical().show(ui, |ui| {
            for p in sections {
                egui::CollapsingHeader::new(p.title())
                    .default_open(p.open_at_start())
                    .show(ui, |ui| p.ui(ui, &mut shared));
            }
        });
    }

    /// The script's commands of this frame, after the pictures being taken are done.
    fn run_script(&mut self, ctx: &egui::Context) {
        match self.capture.poll(ctx, self.viewport.rect) {
            Ok(true) => return,
            Ok(false) => {}
            Err(e) => return self.fail(ctx, e),
        }
        match self.script.run(&mut self.scene, &mut self.neural) {
            script::Flow::Done => return,
            script::Flow::Wait => {}
            script::Flow::Screenshot(p) => self.capture.screenshot(ctx, p),
            script::Flow::Record(n, p) => self.capture.record(ctx, n, p),
            script::Flow::Exit => {
                let t = self.scene.timings;
                eprintln!(
                    "view: {} frames, median frame {:.2} ms, last render {:.2} ms, mesh {:.3} ms, SDF {:.3} ms, rebuild {:.0} ms",
                    self.timing.frames,
                    self.timing.median_ms(),
                    self.timing.render_ms,
                    t.mesh,
                    t.sdf,
                    t.rebuild
                );
                ctx.send_viewport_cmd(egui::ViewportCommand::Close)
            }
        }
        ctx.request_repaint();
    }

    fn fail(&mut self, ctx: &egui::Context, e: anyhow::Error) {
        if let Ok(mut f) = self.failed.lock() {
            *f = Some(e.to_string());
        }
        ctx.send_viewport_cmd(egui::ViewportCommand::Close);
    }
}

impl eframe::App for ViewApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let now = Instant::now();
        let dt = now.duration_since(self.last).as_secs_f32();
        self.last = now;
        self.timing.frame(dt);
        let ctx = ui.ctx().clone();
        self.run_script(&ctx);
        if let Some(p) = ctx.input(|i| i.raw.dropped_files.first().map(|f| f.path().to_path_buf())) {
            self.meshes.load_b(&mut self.scene, &p);
        }
        self.scene.update(dt);
        self.neural.update(dt);
        egui::Panel::left("controls").default_size(340.0).show(ui, |ui| self.side_panel(ui));
        egui::CentralPanel::default().show(ui, |ui| {
            let look = (&self.display, &self.collisions);
            self.viewport.ui(ui, frame, &mut self.scene, &mut self.camera, look, &self.neural);
        });
        self.timing.render_ms = self.viewport.render_ms;
        self.timing.frames += 1;
        // Live: collisions, smoothing and physics change every frame.
        ctx.request_repaint();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use egui_kittest::kittest::Queryable;
    use geometry::smooth::taubin::Mode;
    use glam::Vec3;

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
        // Physics off and B put behind the camera: physics steps by the wall clock, so where it
        // had pushed B by now varies from run to run, and a drag that starts on B moves it.
        h.get_by_label("physics (B pushed by A)").click_accesskit();
        h.run_steps(1);
        assert!(h.state().scene.physics.is_none());
        {
            let app = h.state_mut();
            let behind = app.camera.eye() + (app.camera.eye() - app.camera.target).normalize() * 10.0;
            let s = &mut app.scene;
            s.placement.translation += behind - (s.b.bounds().centre() + s.placement.translation);
        }
        h.run_steps(1);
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
