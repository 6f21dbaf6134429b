//! The "Neural SDF" section: train a SIREN on A's surface (or load a MODEL), watch its
//! losses live, see its marching-cubes reconstruction beside A, and play a sphere trajectory
//! coloured by its contact state (sampled, exact or swept). Training and reconstruction run on
//! background threads; the panel only polls what they publish.

use geometry::Mesh;
use glam::Vec3;
use neural::field::NeuralField;
use neural::train::LogRow;
use neural::trajectory::{Mode, Step, Test, run, swept_bounds};
use neural::{NormalizedCloud, Siren, SirenConfig, TrainOptions, Trainer};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// Grid samples along x of the reconstruction shown.
const RECON_SAMPLES: u32 = 64;
/// Steps between published snapshots while training.
const SNAPSHOT_EVERY: u64 = 100;

/// What the background threads publish.
#[derive(Default)]
struct Shared {
    log: Vec<LogRow>,
    field: Option<Arc<NeuralField>>,
    recon: Option<Arc<Mesh>>,
    version: u64,
    running: bool,
}

/// The panel's state.
pub struct Neural {
    shared: Arc<Mutex<Shared>>,
    stop: Arc<AtomicBool>,
    /// Units per layer of a new fit.
    pub width: usize,
    /// Seconds a fit runs at most.
    pub seconds: f32,
    /// The model file path typed in.
    pub model_path: String,
    /// The trajectory file path typed in.
    pub traj_path: String,
    /// The trajectory: radius and centres.
    pub trajectory: Option<(f32, Vec<Vec3>)>,
    /// The contact test.
    pub mode: Mode,
    /// K for `sampled`.
    pub samples: usize,
    /// Results of the test for the current field and trajectory.
    pub steps: Option<(u64, Mode, usize, Vec<Step>)>,
    /// The step shown (fractional while playing).
    pub at: f32,
    /// Whether the trajectory plays.
    pub playing: bool,
    /// Whether the reconstruction is drawn beside A.
    pub show_recon: bool,
    /// A line to show under the panel.
    pub message: Option<String>,
    lipschitz: f32,
}

impl Default for Neural {
    fn default() -> Self {
        Neural {
            shared: Arc::default(),
            stop: Arc::new(AtomicBool::new(false)),
            width: 64,
            seconds: 60.0,
            model_path: String::new(),
            traj_path: String::new(),
            trajectory: None,
            mode: Mode::Exact,
            samples: 16,
            steps: None,
            at: 0.0,
            playing: false,
            show_recon: true,
            message: None,
            lipschitz: 1.0,
        }
    }
}

fn publish(shared: &Mutex<Shared>, f: impl FnOnce(&mut Shared)) {
    if let Ok(mut s) = shared.lock() {
        f(&mut s);
    }
}

fn reconstruct(field: &NeuralField) -> Option<Arc<Mesh>> {
    neural::quality::reconstruct(field, RECON_SAMPLES)
        .ok()
        .map(|(m, _)| Arc::new(m))
        .filter(|m| !m.triangles.is_empty())
}

impl Neural {
    /// Whether a fit is running.
    pub fn training(&self) -> bool {
        self.shared.lock().is_ok_and(|s| s.running)
    }

    /// The current field, if any.
    pub fn field(&self) -> Option<Arc<NeuralField>> {
        self.shared.lock().ok().and_then(|s| s.field.clone())
    }

    /// The reconstruction and its version (it changes with every snapshot).
    pub fn recon(&self) -> Option<(u64, Arc<Mesh>)> {
        self.shared.lock().ok().and_then(|s| s.recon.clone().map(|r| (s.version, r)))
    }

    /// The loss log so far.
    #[cfg(test)]
    pub fn log_len(&self) -> usize {
        self.shared.lock().map_or(0, |s| s.log.len())
    }

    /// Starts fitting a SIREN to 50k samples of `mesh`'s surface in the background.
    pub fn train(&mut self, mesh: &Mesh) {
        if self.training() {
            return;
        }
        let cloud = geometry::mesh::sample::sample_surface(mesh, 50_000, 0);
        let cloud = match NormalizedCloud::new(&cloud) {
            Ok(c) => c,
            Err(e) => {
                self.message = Some(format!("cannot train: {e}"));
                return;
            }
        };
        self.stop.store(false, Ordering::Relaxed);
        publish(&self.shared, |s| {
            *s = Shared { running: true, version: s.version, ..Default::default() };
        });
        let (shared, stop) = (self.shared.clone(), self.stop.clone());
        let (width, seconds) = (self.width, self.seconds as f64);
        std::thread::spawn(move || {
            let net = Siren::new(SirenConfig { width, ..SirenConfig::default() }, 0);
            let mut t = Trainer::new(net, cloud, TrainOptions::default());
            let t0 = std::time::Instant::now();
            loop {
                let done = stop.load(Ordering::Relaxed) || t0.elapsed().as_secs_f64() >= seconds;
                if !done {
                    let terms = t.step();
                    let row = LogRow { step: t.steps(), seconds: t0.elapsed().as_secs_f64(), terms };
                    publish(&shared, |s| s.log.push(row));
                }
                if done || t.steps().is_multiple_of(SNAPSHOT_EVERY) {
                    let field = Arc::new(NeuralField { net: t.net.clone(), normalization: t.cloud.normalization });
                    let recon = reconstruct(&field);
                    publish(&shared, |s| {
                        s.field = Some(field);
                        s.recon = recon;
                        s.version += 1;
                        s.running = !done;
                    });
                }
                if done {
                    break;
                }
            }
        });
    }

    /// Stops a running fit (its last snapshot stays).
    pub fn stop(&self) {
        self.stop.store(true, Ordering::Relaxed);
    }

    /// Loads a MODEL file and reconstructs it in the background.
    pub fn load(&mut self, path: &std::path::Path) {
        match crate::output::load_model(path) {
            Ok(m) => {
                self.stop();
                let field = Arc::new(NeuralField { net: m.net, normalization: m.header.normalization });
                let shared = self.shared.clone();
                publish(&shared, |s| {
                    s.field = Some(field.clone());
                    s.recon = None;
                    s.log.clear();
                    s.version += 1;
                });
                std::thread::spawn(move || {
                    let recon = reconstruct(&field);
                    publish(&shared, |s| s.recon = recon);
                });
                self.message = None;
            }
            Err(e) => self.message = Some(format!("{e:#}")),
        }
    }

    /// Loads a trajectory file.
    pub fn load_trajectory(&mut self, path: &std::path::Path) {
        match geometry::io::read_file(path)
            .and_then(|b| geometry::io::parse_trajectory(&b).map_err(|e| e.in_file(path)))
        {
            Ok(t) => {
                self.trajectory = Some(t);
                self.steps = None;
                self.at = 0.0;
                self.message = None;
            }
            Err(e) => self.message = Some(e.to_string()),
        }
    }

    /// A default trajectory: a sphere of a tenth of A's largest side crossing A's box along x
    /// through its centre, 60 steps.
    pub fn default_trajectory(&mut self, a: &Mesh) {
        let b = a.bounds();
        let (c, s) = (b.centre(), b.size());
        let r = 0.1 * s.max_element();
        let centres = (0..60).map(|i| c + Vec3::new((i as f32 / 59.0 - 0.5) * (s.x + 4.0 * r), 0.0, 0.0)).collect();
        self.trajectory = Some((r, centres));
        self.steps = None;
        self.at = 0.0;
    }

    /// Advances the animation and (re)runs the test when the field, trajectory or mode changed.
    pub fn update(&mut self, dt: f32) {
        let version = self.shared.lock().map_or(0, |s| s.version);
        let (Some(field), Some((r, centres))) = (self.field(), &self.trajectory) else { return };
        let stale =
            self.steps.as_ref().is_none_or(|(v, m, k, _)| *v != version || *m != self.mode || *k != self.samples);
        if stale {
            if self.mode != Mode::Sampled {
                self.lipschitz = field.lipschitz_estimate(&swept_bounds(*r, centres), centres);
            }
            let test = Test { mode: self.mode, samples: self.samples, seed: 0, lipschitz: self.lipschitz };
            self.steps = Some((version, self.mode, self.samples, run(field.as_ref(), *r, centres, &test)));
        }
        if self.playing && !centres.is_empty() {
            self.at = (self.at + dt * 10.0) % centres.len() as f32;
        }
    }

    /// The sphere to draw: centre, radius, colliding.
    pub fn sphere(&self) -> Option<(Vec3, f32, bool)> {
        let (r, centres) = self.trajectory.as_ref()?;
        let i = (self.at as usize).min(centres.len().checked_sub(1)?);
        let colliding = self.steps.as_ref().and_then(|(_, _, _, s)| s.get(i)).is_some_and(|s| s.colliding);
        Some((centres[i], *r, colliding))
    }

    /// The section's widgets, training on `a`.
    fn widgets(&mut self, ui: &mut egui::Ui, a: &Mesh) {
        let running = self.training();
        ui.horizontal(|ui| {
            ui.add_enabled(!running, egui::Slider::new(&mut self.width, 16..=256).text("width"));
        });
        ui.add_enabled(!running, egui::Slider::new(&mut self.seconds, 5.0..=600.0).logarithmic(true).text("seconds"));
        ui.horizontal(|ui| {
            if ui.add_enabled(!running, egui::Button::new("train on A")).clicked() {
                self.train(a);
            }
            if ui.add_enabled(running, egui::Button::new("stop")).clicked() {
                self.stop();
            }
        });
        ui.horizontal(|ui| {
            ui.text_edit_singleline(&mut self.model_path);
            if ui.button("load model").clicked() {
                let p = std::path::PathBuf::from(self.model_path.trim());
                self.load(&p);
            }
        });
        let (log, field) = match self.shared.lock() {
            Ok(s) => (s.log.clone(), s.field.clone()),
            Err(_) => (Vec::new(), None),
        };
        if let Some(last) = log.last() {
            ui.label(format!(
                "step {} ({:.1} steps/s): loss {:.3} [sdf {:.3} inter {:.3} normal {:.3} eikonal {:.3}]",
                last.step,
                last.step as f64 / last.seconds.max(1e-9),
                last.terms.total(),
                last.terms.sdf,
                last.terms.inter,
                last.terms.normal,
                last.terms.eikonal
            ));
            let series = |name: &'static str, f: fn(&LogRow) -> f64| {
                let pts: egui_plot::PlotPoints = log.iter().map(|r| [r.step as f64, f(r).max(1e-12).log10()]).collect();
                egui_plot::Line::new(name, pts)
            };
            egui_plot::Plot::new("siren loss").height(120.0).legend(egui_plot::Legend::default()).show(ui, |p| {
                p.line(series("total", |r| r.terms.total()));
                p.line(series("sdf", |r| r.terms.sdf));
                p.line(series("inter", |r| r.terms.inter));
                p.line(series("normal", |r| r.terms.normal));
                p.line(series("eikonal", |r| r.terms.eikonal));
            });
        }
        if let Some(f) = &field {
            ui.label(format!(
                "model: width {}, {} layers, ω0 {}",
                f.net.config.width, f.net.config.layers, f.net.config.omega0
            ));
            ui.checkbox(&mut self.show_recon, "reconstruction beside A");
        }
        ui.separator();
        ui.horizontal(|ui| {
            ui.text_edit_singleline(&mut self.traj_path);
            if ui.button("load trajectory").clicked() {
                let p = std::path::PathBuf::from(self.traj_path.trim());
                self.load_trajectory(&p);
            }
        });
        if ui.button("sweep a sphere across A").clicked() {
            self.default_trajectory(a);
        }
        ui.horizontal(|ui| {
            ui.selectable_value(&mut self.mode, Mode::Sampled, "sampled");
            ui.selectable_value(&mut self.mode, Mode::Exact, "exact");
            ui.selectable_value(&mut self.mode, Mode::Swept, "swept");
        });
        if self.mode == Mode::Sampled {
            ui.add(egui::Slider::new(&mut self.samples, 1..=256).logarithmic(true).text("K"));
        }
        if let Some((_, centres)) = &self.trajectory {
            let n = centres.len();
            ui.horizontal(|ui| {
                ui.checkbox(&mut self.playing, "play");
                let mut i = self.at as usize;
                if ui.add(egui::Slider::new(&mut i, 0..=n.saturating_sub(1)).text("step")).changed() {
                    self.at = i as f32;
                }
            });
            if let Some((_, _, _, steps)) = &self.steps {
                let hits = steps.iter().filter(|s| s.colliding).count();
                let l = if self.mode == Mode::Sampled {
                    String::new()
                } else {
                    format!(", Lipschitz estimate {:.3}", self.lipschitz)
                };
                ui.label(format!("{hits} of {n} steps colliding ({}{l})", self.mode));
            }
            if let Some((_, _, c)) = self.sphere() {
                let (text, colour) = if c {
                    ("sphere: contact", egui::Color32::from_rgb(190, 30, 30))
                } else {
                    ("sphere: clear", egui::Color32::from_rgb(20, 120, 30))
                };
                ui.colored_label(colour, text);
            }
        }
        if let Some(m) = &self.message {
            ui.colored_label(egui::Color32::DARK_RED, m);
        }
    }
}

impl super::Panel for Neural {
    fn title(&self) -> &'static str {
        "Neural SDF"
    }

    fn open_at_start(&self) -> bool {
        false
    }

    fn ui(&mut self, ui: &mut egui::Ui, shared: &mut super::Shared<'_>) {
        self.widgets(ui, &shared.scene.a);
    }
}

/// Where the reconstruction is drawn: beside A along A's thinnest axis, a fifth of A's extent
/// along it apart (so a long shape is not pushed out of the view).
pub fn recon_offset(a: &Mesh) -> Vec3 {
    let s = a.bounds().size();
    let axis = if s.x <= s.y && s.x <= s.z {
        Vec3::X
    } else if s.y <= s.z {
        Vec3::Y
    } else {
        Vec3::Z
    };
    -1.2 * axis * s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn asset(name: &str) -> std::path::PathBuf {
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets").join(name)
    }

    fn wait_for(mut done: impl FnMut() -> bool) {
        let t = std::time::Instant::now();
        while !done() {
            assert!(t.elapsed().as_secs() < 120, "timed out");
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
    }

    #[test]
    fn a_loaded_model_reconstructs_and_colours_the_horn_sweep_like_the_cli() {
        let mut n = Neural::default();
        n.load(&asset("models/triceratops_w128.siren"));
        assert!(n.message.is_none(), "{:?}", n.message);
        wait_for(|| n.recon().is_some());
        let (_, recon) = n.recon().unwrap();
        assert!(recon.triangles.len() > 1000);
        n.load_trajectory(&asset("trajectories/triceratops_horn.txt"));
        for mode in [Mode::Sampled, Mode::Exact] {
            n.mode = mode;
            n.update(0.0);
            let (_, m, _, steps) = n.steps.as_ref().unwrap();
            assert_eq!((*m, steps.len()), (mode, 81));
            // The CLI's answer on the same model (tests/siren.rs checks the file against the mesh).
            let field = n.field().unwrap();
            let (r, c) = n.trajectory.clone().unwrap();
            let l = field.lipschitz_estimate(&swept_bounds(r, &c), &c);
            let cli = run(field.as_ref(), r, &c, &Test { mode, samples: 16, seed: 0, lipschitz: l });
            assert_eq!(steps, &cli);
        }
        // The step shown follows `at`, and playing moves it on.
        n.at = 26.0;
        let (c, r, _) = n.sphere().unwrap();
        assert_eq!((c, r), (n.trajectory.as_ref().unwrap().1[26], 0.5));
        n.playing = true;
        n.update(0.5);
        assert!(n.at > 26.0);
        // A bad file is a message, not a panic.
        n.load(&asset("triceratops.off"));
        assert!(n.message.as_deref().unwrap_or("").contains("triceratops.off"));
    }

    #[test]
    fn training_on_a_mesh_publishes_losses_and_a_field_and_stops() {
        let mut n = Neural { width: 16, seconds: 60.0, ..Neural::default() };
        let mesh = geometry::io::read_mesh(&asset("sphere_642.obj")).unwrap();
        n.train(&mesh);
        assert!(n.training());
        wait_for(|| n.log_len() > 2 * SNAPSHOT_EVERY as usize && n.field().is_some());
        n.stop();
        wait_for(|| !n.training());
        assert!(n.field().is_some() && n.log_len() > 0);
    }
}
