//! What the window shows and runs, without the window: A and B, B's placement, smoothing of A
//! frame by frame, A's SDF and distance structures (rebuilt in the background whenever A
//! changes, and swapped in when ready), the collision queries of each frame, the physics mode,
//! and the colours and arrows they produce.

pub use super::built::Built;
use super::physics::{Push, RigidBody};
use geometry::collide::mesh::MeshContact;
use geometry::collide::pair::PairReport;
use geometry::collide::placement::SimilarityTransform;
use geometry::collide::sdf::SdfContact;
use geometry::smooth::taubin::{Mode, Smoother};
use geometry::{Adjacency, GridSpec, Mesh, Placement};
use glam::Vec3;
use std::sync::mpsc::{Receiver, channel};
use std::time::Instant;

/// Which collision method runs every frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// The meshes themselves (exact; no forces).
    Mesh,
    /// A's sampled SDF, with penalty forces.
    Sdf,
    /// Both, side by side.
    Both,
}

/// Smoothing settings the sliders edit; they take effect at the next step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Smoothing {
    /// Shrink, inflate or Taubin's λ|μ.
    pub mode: Mode,
    /// λ.
    pub lambda: f32,
    /// μ.
    pub mu: f32,
    /// Stepping every frame.
    pub playing: bool,
}

impl Default for Smoothing {
    fn default() -> Self {
        Smoothing { mode: Mode::Taubin, lambda: 0.6307, mu: 0.6732, playing: false }
    }
}

/// Per-stage times of the last frame, milliseconds.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Timings {
    /// The mesh method's query.
    pub mesh: f64,
    /// The SDF method's query.
    pub sdf: f64,
    /// The pair's distance, depth and contacts (the last query of the frame).
    pub distance: f64,
    /// One smoothing step.
    pub smooth: f64,
    /// The last background rebuild of A's structures.
    pub rebuild: f64,
    /// The last refit of the mesh method's and the pair's trees to A's moved vertices.
    pub refit: f64,
}

/// The state of the view.
pub struct Scene {
    /// A as loaded.
    pub a_original: Mesh,
    /// A now (smoothed).
    pub a: Mesh,
    /// B in its own frame.
    pub b: Mesh,
    /// B's placement: what the mouse, the keys, the script and the physics body set.
    pub placement: Placement,
    /// B's map to the world for `placement`, made once a frame by [`Scene::query`]: what the
    /// collision queries of the frame ran on and what the renderer draws B with.
    pose: SimilarityTransform,
    /// Which collision method runs.
    pub method: Method,
    /// The penalty's elasticity k.
    pub k: f32,
    /// Samples along x of A's grid.
    pub samples_x: u32,
    /// A sparse grid exact within this many samples of the surface, instead of a dense one.
    pub narrow_band: Option<f32>,
    /// Smoothing settings.
    pub smoothing: Smoothing,
    /// Smoothing steps taken since the last reset.
    pub iterations: usize,
    /// A's signed volume after each step (the first is the original's).
    pub volumes: Vec<f64>,
    /// Colour A by |δ| (white to blue), this quantile of |δ| at full blue.
    pub delta_quantile: Option<f32>,
    /// The physics mode's body, when on.
    pub physics: Option<RigidBody>,
    /// Gravity in the physics mode.
    pub gravity: bool,
    /// What pushes B in the physics mode.
    pub push: Push,
    /// Query the pair's distance, depth and contacts every frame (and show them).
    pub show_distance: bool,
    /// The last frame's pair report, when asked for.
    pub pair: Option<PairReport>,
    /// B's translation when the physics mode started (the body moves relative to it).
    pub(super) physics_start: Vec3,
    /// The last frame's contacts.
    pub mesh_contact: MeshContact,
    /// The last frame's SDF contact (forces).
    pub sdf_contact: SdfContact,
    /// Times of the last frame.
    pub timings: Timings,
    /// A's collision structures, when built.
    pub built: Option<Built>,
    /// The slice shown through A's grid, when on.
    pub slice: Option<crate::slice::SliceAt>,
    /// VFF arrows on the slice.
    pub show_vff: bool,
    /// Bake A's grid on this GPU (the window's device) instead of the CPU.
    pub gpu: Option<compute::GpuContext>,
    /// Smooth on this GPU pass (the window's device) instead of the CPU smoother.
    pub gpu_smoother: Option<compute::taubin::GpuSmoother>,
    gpu_smooth_ctx: Option<compute::GpuContext>,
    /// Rows of the running bake done so far, of `progress.1`.
    pub progress: (std::sync::Arc<std::sync::atomic::AtomicUsize>, usize),
    smoother: Smoother,
    pub(super) adjacency: Adjacency,
    version: u64,
    b_version: u64,
    pending: Option<(u64, Receiver<Built>)>,
}

impl Scene {
    /// A scene of `a` and `b`, B placed beside A, A's structures building in the background.
    pub fn new(a: Mesh, b: Mesh) -> Scene {
        let adjacency = Adjacency::from_mesh(&a);
        let smoother = Smoother::new(&a.positions, adjacency.clone());
        let ab = a.bounds();
        // B scaled to a fifth of A and placed off A's +x side.
        let scale = 0.2 * ab.diagonal() / b.bounds().diagonal().max(1e-12);
        let translation = ab.centre() + Vec3::X * (0.5 * ab.size().x + 0.3 * ab.diagonal()) - b.bounds().centre();
        let mut s = Scene {
            volumes: vec![a.signed_volume()],
            a_original: a.clone(),
            a,
            b,
            placement: Placement { scale, translation, ..Placement::default() },
            pose: Placement::default().transform(Vec3::ZERO),
            method: Method::Sdf,
            k: 1.0,
            samples_x: 64,
            narrow_band: None,
            smoothing: Smoothing::default(),
            iterations: 0,
            delta_quantile: None,
            physics: None,
            gravity: false,
            push: Push::Penalty,
            show_distance: false,
            pair: None,
            physics_start: Vec3::ZERO,
            mesh_contact: MeshContact::default(),
            sdf_contact: SdfContact::default(),
            timings: Timings::default(),
            built: None,
            slice: None,
            show_vff: false,
            gpu: None,
            gpu_smoother: None,
            gpu_smooth_ctx: None,
            progress: (Default::default(), 1),
            smoother,
            adjacency,
            version: 0,
            b_version: 0,
            pending: None,
        };
        s.pose = s.placement.transform(s.b.bounds().centre());
        s.rebuild();
        s
    }

    /// Starts building A's structures for the current A in a background thread (a build already
    /// running finishes first and is then superseded).
    pub fn rebuild(&mut self) {
        let (a, b, version, grid) = (self.a.clone(), self.b.clone(), self.version, (self.samples_x, self.narrow_band));
        let (tx, rx) = channel();
        let gpu = self.gpu.clone();
        let done = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
        let rows = match grid {
            // The sparse bake counts its bricks in thousandths.
            (_, Some(_)) => 1000,
            (n, None) => GridSpec::for_bounds(&a.bounds(), n, None).map_or(1, |g| (g.dims.x * g.dims.y) as usize),
        };
        self.progress = (done.clone(), rows);
        std::thread::spawn(move || {
            if let Some(built) = Built::build(&a, &b, version, grid, gpu.as_ref(), &done) {
                let _ = tx.send(built);
            }
        });
        self.pending = Some((version, rx));
    }

    /// The version of A now (bumped by every change).
    pub fn version(&self) -> u64 {
        self.version
    }

    /// The version of B now (bumped when B is replaced).
    pub fn b_version(&self) -> u64 {
        self.b_version
    }

    /// Whether the ray from `origin` along unit `dir` passes through B's bounding sphere (in
    /// the world, as placed): what a click on B picks.
    pub fn pick_b(&self, origin: Vec3, dir: Vec3) -> bool {
        let c = self.b.bounds().centre() + self.placement.translation;
        let r = 0.5 * self.placement.scale * self.b.bounds().diagonal();
        let t = (c - origin).dot(dir).max(0.0);
        (origin + dir * t - c).length() <= r
    }

    /// Whether a background build is running.
    pub fn rebuilding(&self) -> bool {
        self.pending.is_some()
    }

    /// Takes a finished build (swapping it in) and, if A has changed since it started, starts
    /// the next. Returns whether one was swapped in.
    pub fn poll_rebuild(&mut self) -> bool {
        let Some((v, rx)) = &self.pending else { return false };
        let Ok(built) = rx.try_recv() else { return false };
        let started = *v;
        self.timings.rebuild = built.ms;
        self.built = Some(built);
        self.pending = None;
        if started != self.version {
            // A moved while it built: its trees follow A now, its grid at the next build.
            self.refit_built();
            self.rebuild();
        }
        true
    }

    /// Waits for the running build (tests and scripted runs).
    pub fn wait_rebuild(&mut self) {
        while self.pending.is_some() {
            if !self.poll_rebuild() {
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
        }
    }

    /// One smoothing step with the current settings; A's structures are rebuilt in the
    /// background.
    pub fn step_smoothing(&mut self) {
        let t0 = Instant::now();
        let s = self.smoothing;
        let on_gpu = self.gpu_smoother.as_mut().map(|g| {
            g.step(s.mode, s.lambda, s.mu);
            g.read_positions()
        });
        match on_gpu {
            Some(Ok(p)) => {
                self.a.positions.copy_from_slice(&p);
                // The CPU smoother follows, so switching back continues from here.
                self.smoother.reset(&p);
            }
            _ => {
                self.gpu_smoother = None;
                self.smoother.step(s.mode, s.lambda, s.mu);
                self.a.positions.copy_from_slice(self.smoother.positions());
            }
        }
        self.iterations += 1;
        self.volumes.push(self.a.signed_volume());
        self.timings.smooth = t0.elapsed().as_secs_f64() * 1e3;
        self.a_changed();
        self.refit_built();
    }

    /// The mesh method's and the pair's trees refit to A as it is now (the grid re-bakes in the
    /// background), so the mesh method follows A while it smooths.
    fn refit_built(&mut self) {
        let version = self.version;
        if let Some(built) = self.built.as_mut().filter(|b| b.mesh_version != version)
            && let Some(ms) = built.refit(&self.a, version)
        {
            self.timings.refit = ms;
        }
    }

    /// A back as loaded.
    pub fn reset_smoothing(&mut self) {
        self.smoother.reset(&self.a_original.positions);
        self.a.positions.copy_from_slice(&self.a_original.positions);
        if let Some(ctx) = self.gpu_smooth_ctx.clone() {
            self.set_gpu_smoothing(Some(ctx));
        }
        self.iterations = 0;
        self.volumes = vec![self.a.signed_volume()];
        self.a_changed();
    }

    /// Smoothing on `ctx`'s GPU from A's current positions (`None`: on the CPU).
    pub fn set_gpu_smoothing(&mut self, ctx: Option<compute::GpuContext>) {
        self.gpu_smoother =
            ctx.as_ref().and_then(|c| compute::taubin::GpuSmoother::new(c, &self.a.positions, &self.adjacency).ok());
        self.gpu_smooth_ctx = ctx.filter(|_| self.gpu_smoother.is_some());
    }

    /// A's grid settings changed (samples along x, the backend): rebuild.
    pub fn grid_changed(&mut self) {
        self.a_changed();
    }

    fn a_changed(&mut self) {
        self.version += 1;
        if self.pending.is_none() {
            self.rebuild();
        }
    }

    /// Replaces B (a file loaded, a built-in shape), keeping its placement's centre where it was.
    pub fn set_b(&mut self, b: Mesh) {
        let old = self.b.bounds().centre() + self.placement.translation;
        self.placement.translation = old - b.bounds().centre();
        self.placement.scale *= self.b.bounds().diagonal() / b.bounds().diagonal().max(1e-12);
        self.b = b;
        self.b_version += 1;
        self.built = None;
        self.version += 1;
        self.pending = None;
        self.rebuild();
    }

    /// A frame: a smoothing step when playing, the physics steps over `dt` seconds when on
    /// (four substeps, each with a fresh query of what pushes B), the collision queries.
    pub fn update(&mut self, dt: f32) {
        self.poll_rebuild();
        if self.smoothing.playing {
            self.step_smoothing();
        }
        self.physics_steps(dt);
        self.query();
    }

    /// Makes B's pose for its placement now and runs the chosen collision methods there.
    pub fn query(&mut self) {
        self.pose = self.placement.transform(self.b.bounds().centre());
        let Some(b) = &mut self.built else { return };
        if self.method != Method::Sdf {
            let t = Instant::now();
            b.mesh.query(&self.placement, &mut self.mesh_contact);
            self.timings.mesh = t.elapsed().as_secs_f64() * 1e3;
        } else {
            self.mesh_contact = MeshContact::default();
        }
        if self.method != Method::Mesh {
            let t = Instant::now();
            b.sdf.query(&self.placement, self.k, &mut self.sdf_contact);
            self.timings.sdf = t.elapsed().as_secs_f64() * 1e3;
        } else {
            self.sdf_contact = SdfContact::default();
        }
        if self.show_distance {
            let t = Instant::now();
            // Into the last frame's report: its contacts' storage is reused.
            b.pair.query_into(&self.placement, self.pair.get_or_insert_with(PairReport::default));
            self.timings.distance = t.elapsed().as_secs_f64() * 1e3;
        } else if !(self.physics.is_some() && self.push == Push::Contacts) {
            self.pair = None;
        }
    }

    /// B's map to the world as the last [`Scene::query`] placed it.
    pub fn pose(&self) -> &SimilarityTransform {
        &self.pose
    }

    /// B's vertices in the world, as the last [`Scene::query`] placed it.
    pub fn b_world(&self) -> Vec<Vec3> {
        self.b.positions.iter().map(|p| self.pose.apply(*p)).collect()
    }

    /// Whether the last frame found contact (by the methods that ran).
    pub fn colliding(&self) -> bool {
        self.mesh_contact.colliding || self.sdf_contact.b_in_a.iter().len() > 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> Scene {
        let a = crate::view::builtin::builtin("cube").unwrap();
        let b = crate::view::builtin::builtin("sphere").unwrap();
        let mut s = Scene::new(a, b);
        s.samples_x = 24;
        s.rebuild();
        s.wait_rebuild();
        s
    }

    #[test]
    fn a_sparse_grid_finds_the_dense_grids_contacts_and_slices() {
        let a = crate::view::builtin::builtin("armadillo").unwrap();
        let b = crate::view::builtin::builtin("sphere").unwrap();
        let place = |s: &mut Scene| {
            s.method = Method::Sdf;
            s.placement.translation = s.a.bounds().centre() - s.b.bounds().centre();
            s.placement.scale = 0.3 * s.a.bounds().diagonal() / s.b.bounds().diagonal();
        };
        let mut dense = Scene::new(a.clone(), b.clone());
        dense.samples_x = 48;
        dense.rebuild();
        dense.wait_rebuild();
        place(&mut dense);
        dense.query();
        let mut sparse = Scene::new(a, b);
        sparse.samples_x = 48;
        sparse.narrow_band = Some(3.0);
        sparse.rebuild();
        sparse.wait_rebuild();
        place(&mut sparse);
        sparse.query();
        assert!(!dense.sdf_contact.b_in_a.is_empty());
        assert_eq!(sparse.sdf_contact.b_in_a, dense.sdf_contact.b_in_a);
        let built = sparse.built.as_ref().unwrap();
        assert!(built.sdf.describe().contains("bricks stored"));
        let at = crate::slice::SliceAt { axis: 2, t: 0.5 };
        let (dims, inside) = built.sdf.with_slice(at, |g| (g.spec.dims, g.values.iter().filter(|v| **v < 0.0).count()));
        assert_eq!(dims.z, 1);
        let want = dense.built.as_ref().unwrap().sdf.with_slice(at, |g| {
            let layer = ((g.spec.dims.z - 1) as f32 * 0.5).round() as u32;
            (0..g.spec.dims.x)
                .flat_map(|i| (0..g.spec.dims.y).map(move |j| (i, j)))
                .filter(|&(i, j)| g.values[g.spec.index(i, j, layer)] < 0.0)
                .count()
        });
        assert_eq!(inside, want, "the same inside samples in the slice");
    }

    #[test]
    fn contact_colours_and_forces_follow_the_placement() {
        let mut s = scene();
        s.method = Method::Both;
        s.query();
        assert!(!s.colliding(), "B starts beside A");
        let (a, b) = crate::view::draw::colours(&s);
        assert!(a.iter().chain(&b).all(|c| c[1] < 0.9 || c[0] > 0.6), "no green while apart");
        // B at A's centre, smaller than A: B's vertices inside A, forces pushing them out.
        s.placement.translation = s.a.bounds().centre() - s.b.bounds().centre();
        s.placement.scale = 0.3 * s.a.bounds().diagonal() / s.b.bounds().diagonal();
        s.query();
        assert!(s.colliding() && s.mesh_contact.b_in_a.len() == s.b.vertex_count());
        assert_eq!(s.sdf_contact.b_in_a.len(), s.b.vertex_count());
        let (_, b) = crate::view::draw::colours(&s);
        assert!(b.iter().all(|c| *c == [0.45, 0.95, 0.45, 1.0]), "B's inside vertices light green");
        // Each force points from the vertex toward A's surface (away from the centre).
        let world = s.b_world();
        for (&i, f) in s.sdf_contact.b_in_a.iter().zip(&s.sdf_contact.forces) {
            assert!(f.dot(world[i as usize] - s.a.bounds().centre()) >= 0.0);
        }
    }

    #[test]
    fn smoothing_uses_the_sliders_and_the_rebuild_swaps_in() {
        let mut s = scene();
        let v0 = s.a.signed_volume();
        s.smoothing = Smoothing { mode: Mode::Shrink, lambda: 0.5, mu: 0.5, playing: false };
        let before = s.built.as_ref().unwrap().version;
        s.step_smoothing();
        // The same step by hand: v − λδ.
        let mut by_hand = Smoother::new(&s.a_original.positions, Adjacency::from_mesh(&s.a_original));
        by_hand.step(Mode::Shrink, 0.5, 0.5);
        assert_eq!(s.a.positions, by_hand.positions());
        assert!(s.a.signed_volume() < v0, "shrinking shrinks");
        assert_eq!(s.volumes.len(), 2);
        assert!(s.rebuilding());
        s.wait_rebuild();
        let after = s.built.as_ref().unwrap();
        assert!(after.version > before, "the structures of the smoothed A are in");
        // A λ changed between steps takes effect at once.
        s.smoothing.lambda = 0.1;
        let p = s.a.positions.clone();
        s.step_smoothing();
        let mut again = Smoother::new(&p, Adjacency::from_mesh(&s.a_original));
        again.step(Mode::Shrink, 0.1, 0.5);
        assert_eq!(s.a.positions, again.positions());
        s.reset_smoothing();
        assert_eq!(s.a.positions, s.a_original.positions);
        s.wait_rebuild();
    }

    #[test]
    fn the_mesh_method_follows_a_while_it_smooths() {
        let mut s = scene();
        s.wait_rebuild();
        s.smoothing = Smoothing { mode: Mode::Shrink, lambda: 0.5, mu: 0.5, playing: false };
        for _ in 0..3 {
            s.step_smoothing();
        }
        let built = s.built.as_ref().unwrap();
        assert_eq!(built.mesh_version, s.version(), "the trees follow every step");
        // The refit trees answer as trees built from the smoothed A.
        let fresh = geometry::MeshDistance::new(&s.a, geometry::sign::SignMethod::Auto);
        let b = s.a.bounds();
        for k in 0..500 {
            let t = k as f32 / 500.0;
            let p = b.min + b.size() * glam::Vec3::new(t, (7.0 * t).fract(), (13.0 * t).fract());
            assert_eq!(built.mesh.a().signed(p).distance, fresh.signed(p).distance, "{p}");
            assert_eq!(built.pair.a().signed(p).distance, fresh.signed(p).distance, "{p}");
        }
        s.wait_rebuild();
        assert_eq!(s.built.as_ref().unwrap().mesh_version, s.version());
    }

    #[test]
    fn picking_b_through_the_camera() {
        let s = scene();
        let cam = crate::view::camera::Camera::fit(&s.a.bounds().grow(s.b_world()[0]), 0.4, 0.3, 1.5);
        let centre = s.b.bounds().centre() + s.placement.translation;
        let ndc = cam.view_proj(1.5).project_point3(centre).truncate();
        let (o, d) = cam.ray(ndc, 1.5);
        assert!(s.pick_b(o, d), "the ray through B's centre picks it");
        let (o, d) = cam.ray(ndc + glam::Vec2::new(0.5, 0.5), 1.5);
        assert!(!s.pick_b(o, d), "a ray well off B does not");
    }

    #[test]
    fn gpu_smoothing_matches_the_cpu() {
        let Ok(ctx) = compute::GpuContext::new() else {
            assert!(!std::env::var("LEVELSETS_REQUIRE_GPU").is_ok_and(|v| v == "1"), "no adapter");
            return;
        };
        let (mut cpu, mut gpu) = (scene(), scene());
        gpu.set_gpu_smoothing(Some(ctx));
        assert!(gpu.gpu_smoother.is_some());
        for _ in 0..5 {
            cpu.step_smoothing();
            gpu.step_smoothing();
        }
        let diag = cpu.a.bounds().diagonal();
        let worst = cpu.a.positions.iter().zip(&gpu.a.positions).map(|(p, q)| (*p - *q).length()).fold(0.0, f32::max);
        assert!(worst < 1e-5 * diag, "{worst}");
        gpu.reset_smoothing();
        assert_eq!(gpu.a.positions, gpu.a_original.positions);
        assert!(gpu.gpu_smoother.is_some(), "still on the GPU after a reset");
        cpu.wait_rebuild();
        gpu.wait_rebuild();
    }

    #[test]
    fn physics_pushes_b_out_of_a() {
        let mut s = scene();
        s.method = Method::Sdf;
        // B half in A's +x face: the penalty pushes it out along +x.
        let ab = s.a.bounds();
        s.placement.scale = 0.3 * ab.diagonal() / s.b.bounds().diagonal();
        s.placement.translation = Vec3::new(ab.max.x, ab.centre().y, ab.centre().z) - s.b.bounds().centre();
        s.set_physics(true);
        let x0 = s.placement.translation.x;
        for _ in 0..120 {
            s.update(1.0 / 60.0);
        }
        assert!(s.placement.translation.x > x0, "pushed out: {} -> {}", x0, s.placement.translation.x);
        let body = s.physics.unwrap();
        assert!(body.position.y.abs() < 0.05 * ab.diagonal() && body.position.z.abs() < 0.05 * ab.diagonal());
    }

    /// A slab a fiftieth as thick as it is wide and a ball thrown at it faster than the ball's
    /// diameter plus the slab's thickness per substep: the penalty sees no vertex inside and lets
    /// it through; the contacts stop it on the near side at both frame rates.
    #[test]
    fn contacts_with_the_time_of_impact_do_not_tunnel() {
        let mut slab = crate::view::builtin::builtin("cube").unwrap();
        for p in &mut slab.positions {
            p.z *= 0.02;
        }
        let through = |push: Push, dt: f32| {
            let mut s = Scene::new(slab.clone(), crate::view::builtin::builtin("sphere").unwrap());
            s.samples_x = 24;
            s.rebuild();
            s.wait_rebuild();
            let (ab, bb) = (s.a.bounds(), s.b.bounds());
            s.placement.scale = 0.1 * ab.diagonal() / bb.diagonal();
            s.placement.translation =
                Vec3::new(ab.centre().x, ab.centre().y, ab.max.z + 0.2 * ab.diagonal()) - bb.centre();
            s.push = push;
            s.set_physics(true);
            let speed = 200.0 * ab.diagonal();
            s.physics.as_mut().unwrap().velocity = Vec3::new(0.0, 0.0, -speed);
            s.physics.as_mut().unwrap().damping = 0.0;
            let z = |s: &Scene| s.placement.translation.z + bb.centre().z;
            let mut lowest = f32::INFINITY;
            for _ in 0..(0.5 / dt) as usize {
                s.update(dt);
                lowest = lowest.min(z(&s));
            }
            (lowest, ab.max.z + 0.5 * s.placement.scale * bb.size().z)
        };
        for dt in [1.0 / 20.0, 1.0 / 240.0] {
            let (lowest, _) = through(Push::Penalty, dt);
            assert!(lowest < slab.bounds().min.z, "the penalty lets the ball through at dt {dt}: {lowest}");
            let (lowest, resting) = through(Push::Contacts, dt);
            // The ball's centre never gets closer than its radius less a sliver.
            assert!(
                lowest > resting - 0.01 * slab.bounds().diagonal(),
                "dt {dt}: centre at {lowest}, surface touch at {resting}"
            );
        }
    }

    /// A rod above the thin slab spinning so fast that a substep's turn swings its ends through
    /// the slab: with contacts the turn is swept with the translation, and at no frame does the
    /// rod cross the slab, at either frame rate; it does come up against it.
    #[test]
    fn a_spinning_rod_stops_at_the_slab_with_contacts() {
        let mut slab = crate::view::builtin::builtin("cube").unwrap();
        for p in &mut slab.positions {
            p.z *= 0.02;
        }
        let mut rod = crate::view::builtin::builtin("cube").unwrap();
        for p in &mut rod.positions {
            (p.y, p.z) = (p.y * 0.05, p.z * 0.05);
        }
        for dt in [1.0 / 20.0, 1.0 / 240.0] {
            let mut s = Scene::new(slab.clone(), rod.clone());
            s.samples_x = 24;
            s.rebuild();
            s.wait_rebuild();
            let (ab, bb) = (s.a.bounds(), s.b.bounds());
            s.placement.scale = 0.5 * ab.size().x / bb.size().x;
            // The rod's centre a fifth of its length above the slab: half a turn's swing reaches far below.
            let length = s.placement.scale * bb.size().x;
            s.placement.translation = Vec3::new(ab.centre().x, ab.centre().y, ab.max.z + 0.2 * length) - bb.centre();
            s.push = Push::Contacts;
            s.show_distance = true;
            s.set_physics(true);
            let body = s.physics.as_mut().unwrap();
            body.angular = Vec3::new(0.0, 60.0, 0.0);
            body.damping = 0.0;
            let mut closest = f64::INFINITY;
            for frame in 0..(0.5 / dt) as usize {
                s.update(dt);
                let r = s.pair.clone().expect("a report every frame");
                assert!(!r.intersecting, "dt {dt}, frame {frame}: the rod crosses the slab");
                closest = closest.min(r.closest.distance);
            }
            assert!(closest < 0.01 * ab.diagonal() as f64, "dt {dt}: the rod never came near ({closest})");
        }
    }

    #[test]
    fn the_distance_option_reports_witnesses_apart_and_contacts_crossing() {
        let mut s = scene();
        s.show_distance = true;
        s.update(1.0 / 60.0);
        let r = s.pair.clone().expect("a report every frame");
        assert!(!r.intersecting && r.closest.distance > 0.0);
        assert!(((r.closest.b - r.closest.a).length() as f64 - r.closest.distance).abs() < 1e-4);
        // B's centre on the cube's +x face: crossing, with contacts.
        let ab = s.a.bounds();
        s.placement.translation = Vec3::new(ab.max.x, ab.centre().y, ab.centre().z) - s.b.bounds().centre();
        s.update(1.0 / 60.0);
        let r = s.pair.clone().unwrap();
        assert!(r.intersecting && r.depth > 0.0 && !r.contacts.is_empty());
        // B's points inside A leave it through the +x face; A's inside B (near B's centre) may
        // leave B in any direction.
        let on_b: Vec<_> = r.contacts.iter().filter(|c| c.on == geometry::collide::pair::Side::B).collect();
        assert!(!on_b.is_empty() && on_b.iter().all(|c| c.normal.x > 0.99), "{:?}", r.contacts);
        assert!(s.timings.distance > 0.0);
    }
}
