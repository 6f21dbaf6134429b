//! Scripts for the window (`view --script FILE`), one command a line, `#` comments, run one
//! command a frame (a `wait` holds for its frames):
//!
//! ```text
//! move X,Y,Z        B's translation (as collide's --translate)
//! rotate X,Y,Z      B's rotation, degrees
//! scale S           B's scale
//! method mesh|sdf|both
//! smooth N          N smoothing steps now (and A's structures rebuilt for them)
//! physics on|off    the physics mode
//! push penalty|contacts   what pushes B in it: the SDF penalty or the meshes' contacts
//! distance on|off   the pair's distance, depth and contacts every frame, drawn
//! gravity on|off
//! throw             send B at A (physics mode)
//! slice z=0.5|off   the slice through A's grid, with VFF arrows
//! delta Q|off       colour A by |δ|, quantile Q at full blue
//! wait N            let N frames pass
//! screenshot OUT.png
//! record N OUT.gif  an animated GIF of the 3D view over the next N frames
//! model PATH        load a SIREN model (its reconstruction is drawn beside A)
//! train SECONDS     fit a SIREN to A's surface in the background
//! trajectory PATH|sweep   a sphere trajectory from a file, or one sweeping across A
//! mode sampled|exact|swept   the trajectory's contact test
//! samples K         K for sampled
//! show I            show the trajectory's step I
//! play on|off       animate the trajectory
//! exit
//! ```

use super::panels::neural::Neural;
use crate::view::physics::Push;
use crate::view::scene::{Method, Scene};
use geometry::Placement;
use geometry::collide::placement::rotation_from_degrees;
use glam::Vec3;
use std::collections::VecDeque;
use std::path::PathBuf;

/// One command.
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    /// B's translation.
    Move(glam::Vec3),
    /// B's rotation in degrees.
    Rotate(glam::Vec3),
    /// B's scale.
    Scale(f32),
    /// The collision method.
    Method(Method),
    /// Smoothing steps.
    Smooth(usize),
    /// The physics mode on or off.
    Physics(bool),
    /// What pushes B in the physics mode.
    Push(Push),
    /// The pair's distance, depth and contacts on or off.
    Distance(bool),
    /// Gravity on or off.
    Gravity(bool),
    /// Send B at A.
    Throw,
    /// The slice through A's grid (`None`: off), with VFF arrows.
    Slice(Option<crate::slice::SliceAt>),
    /// Colour A by |δ| at this quantile (`None`: off).
    Delta(Option<f32>),
    /// Let frames pass.
    Wait(u32),
    /// A picture of the window.
    Screenshot(PathBuf),
    /// An animated GIF of the 3D view over the next frames.
    Record(u32, PathBuf),
    /// Load a SIREN model.
    Model(PathBuf),
    /// Fit a SIREN to A for this many seconds.
    Train(f32),
    /// A trajectory file (`None`: a sweep across A).
    Trajectory(Option<PathBuf>),
    /// The trajectory's contact test.
    Mode(neural::trajectory::Mode),
    /// K for sampled.
    Samples(usize),
    /// Show this step.
    Show(usize),
    /// Animate the trajectory.
    Play(bool),
    /// Close the window.
    Exit,
}

/// The commands still to run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Script {
    steps: VecDeque<Step>,
}

impl Script {
    /// Parses a script; the error names the line and what is wrong.
    pub fn parse(text: &str) -> Result<Script, String> {
        let mut steps = VecDeque::new();
        for (n, line) in text.lines().enumerate() {
            let line = line.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let (cmd, arg) = line.split_once(char::is_whitespace).map_or((line, ""), |(c, a)| (c, a.trim()));
            let bad = |what: &str| format!("line {}: {what}", n + 1);
            // B's placement is checked as the command line's (finite, a positive scale).
            let placed = |scale: f32, rotate: Vec3, translate: Vec3| {
                Placement::checked(scale, rotate, translate).map_err(|e| bad(&e.to_string()))
            };
            let vec = || crate::output::parse_vec3(arg).map_err(|e| bad(&e));
            let onoff = || match arg {
                "on" => Ok(true),
                "off" => Ok(false),
                _ => Err(bad(&format!("'{cmd}' takes on or off, not '{arg}'"))),
            };
            steps.push_back(match cmd {
                "move" => Step::Move(placed(1.0, Vec3::ZERO, vec()?)?.translation),
                "rotate" => {
                    let r = vec()?;
                    placed(1.0, r, Vec3::ZERO)?;
                    Step::Rotate(r)
                }
                "scale" => Step::Scale(
                    placed(arg.parse().map_err(|_| bad("scale takes a number"))?, Vec3::ZERO, Vec3::ZERO)?.scale,
                ),
                "method" => Step::Method(match arg {
                    "mesh" => Method::Mesh,
                    "sdf" => Method::Sdf,
                    "both" => Method::Both,
                    _ => return Err(bad("method is mesh, sdf or both")),
                }),
                "smooth" => Step::Smooth(arg.parse().map_err(|_| bad("smooth takes a count"))?),
                "physics" => Step::Physics(onoff()?),
                "gravity" => Step::Gravity(onoff()?),
                "push" => Step::Push(match arg {
                    "penalty" => Push::Penalty,
                    "contacts" => Push::Contacts,
                    _ => return Err(bad("push is penalty or contacts")),
                }),
                "distance" => Step::Distance(onoff()?),
                "throw" => Step::Throw,
                "slice" if arg == "off" => Step::Slice(None),
                "slice" => Step::Slice(Some(arg.parse().map_err(|e: String| bad(&e))?)),
                "delta" if arg == "off" => Step::Delta(None),
                "delta" => Step::Delta(Some(
                    arg.parse()
                        .ok()
                        .filter(|q: &f32| (0.0..=1.0).contains(q))
                        .ok_or_else(|| bad("delta takes a quantile in [0, 1] or off"))?,
                )),
                "wait" => Step::Wait(arg.parse().map_err(|_| bad("wait takes a number of frames"))?),
                "screenshot" if !arg.is_empty() => Step::Screenshot(PathBuf::from(arg)),
                "record" => {
                    let (n, path) =
                        arg.split_once(char::is_whitespace).ok_or_else(|| bad("record takes FRAMES OUT.gif"))?;
                    let n = n
                        .parse()
                        .ok()
                        .filter(|n| (1..=1000).contains(n))
                        .ok_or_else(|| bad("record takes 1 to 1000 frames"))?;
                    Step::Record(n, PathBuf::from(path.trim()))
                }
                "model" if !arg.is_empty() => Step::Model(PathBuf::from(arg)),
                "train" => Step::Train(
                    arg.parse()
                        .ok()
                        .filter(|s: &f32| *s > 0.0 && s.is_finite())
                        .ok_or_else(|| bad("train takes seconds"))?,
                ),
                "trajectory" if arg == "sweep" => Step::Trajectory(None),
                "trajectory" if !arg.is_empty() => Step::Trajectory(Some(PathBuf::from(arg))),
                "mode" => Step::Mode(arg.parse().map_err(|e: String| bad(&e))?),
                "samples" => Step::Samples(
                    arg.parse().ok().filter(|k| *k > 0).ok_or_else(|| bad("samples takes a positive count"))?,
                ),
                "show" => Step::Show(arg.parse().map_err(|_| bad("show takes a step number"))?),
                "play" => Step::Play(onoff()?),
                "exit" => Step::Exit,
                other => return Err(bad(&format!("unknown command '{other}'"))),
            });
        }
        Ok(Script { steps })
    }

    /// Appends a command.
    pub fn push(&mut self, s: Step) {
        self.steps.push_back(s);
    }

    /// Puts a command back in front.
    pub fn push_front(&mut self, s: Step) {
        self.steps.push_front(s);
    }

    /// The next command.
    pub fn next_step(&mut self) -> Option<Step> {
        self.steps.pop_front()
    }

    /// A frame's commands: carries them out on the scene and the neural panel until one that
    /// the window must finish across frames (a wait, a picture, exit), and returns that one.
    pub fn run(&mut self, scene: &mut Scene, neural: &mut Neural) -> Flow {
        while let Some(step) = self.next_step() {
            match step {
                Step::Wait(n) => {
                    if n > 1 {
                        self.push_front(Step::Wait(n - 1));
                    }
                    return Flow::Wait;
                }
                Step::Screenshot(p) => return Flow::Screenshot(p),
                Step::Record(n, p) => return Flow::Record(n, p),
                Step::Exit => return Flow::Exit,
                other => apply(&other, scene, neural),
            }
        }
        Flow::Done
    }
}

/// What a frame's commands leave to the window.
#[derive(Debug, Clone, PartialEq)]
pub enum Flow {
    /// Nothing left.
    Done,
    /// Let this frame pass (more commands follow).
    Wait,
    /// Take a picture of the window into this file.
    Screenshot(PathBuf),
    /// Record this many frames of the 3D view into this GIF.
    Record(u32, PathBuf),
    /// Close the window.
    Exit,
}

/// Carries out a command on the scene or the neural panel (`wait`, `screenshot`, `record` and
/// `exit` are the window's: see [`Script::run`]).
pub fn apply(step: &Step, scene: &mut Scene, neural: &mut Neural) {
    match step {
        Step::Move(t) => scene.placement.translation = *t,
        Step::Rotate(r) => scene.placement.rotation = rotation_from_degrees(*r),
        Step::Scale(s) => scene.placement.scale = *s,
        Step::Method(m) => scene.method = *m,
        Step::Smooth(n) => {
            (0..*n).for_each(|_| scene.step_smoothing());
            // The scripted frames that follow see A's structures for the smoothed A.
            scene.wait_rebuild();
        }
        Step::Physics(on) => scene.set_physics(*on),
        Step::Gravity(on) => scene.gravity = *on,
        Step::Push(p) => scene.push = *p,
        Step::Distance(on) => scene.show_distance = *on,
        Step::Throw => scene.throw_at_a(),
        Step::Slice(at) => {
            scene.slice = *at;
            scene.show_vff = at.is_some();
        }
        Step::Delta(q) => scene.delta_quantile = *q,
        Step::Model(p) => neural.load(p),
        Step::Train(secs) => {
            neural.seconds = *secs;
            neural.train(&scene.a);
        }
        Step::Trajectory(Some(p)) => neural.load_trajectory(p),
        Step::Trajectory(None) => neural.default_trajectory(&scene.a),
        Step::Mode(m) => neural.mode = *m,
        Step::Samples(k) => neural.samples = *k,
        Step::Show(i) => neural.at = *i as f32,
        Step::Play(on) => neural.playing = *on,
        Step::Wait(_) | Step::Screenshot(_) | Step::Record(..) | Step::Exit => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_every_command_and_names_the_bad_line() {
        let s = Script::parse("# demo\nmove 1,-2,3\nrotate 0,90,0\nscale 0.5\nmethod both\nsmooth 3\nphysics on\ngravity off\nthrow\nwait 10\nscreenshot a.png\nexit\npush contacts\ndistance on\n").unwrap();
        assert_eq!(s.steps.len(), 13);
        assert_eq!(s.steps[11], Step::Push(Push::Contacts));
        assert_eq!(s.steps[12], Step::Distance(true));
        assert!(Script::parse("push hard\n").unwrap_err().starts_with("line 1"));
        assert_eq!(s.steps[0], Step::Move(glam::Vec3::new(1.0, -2.0, 3.0)));
        assert_eq!(s.steps[8], Step::Wait(10));
        let n = Script::parse(
            "model m.siren\ntrain 5\ntrajectory sweep\ntrajectory t.txt\nmode swept\nsamples 8\nshow 3\nplay on\n",
        )
        .unwrap();
        assert_eq!(n.steps.len(), 8);
        assert_eq!(n.steps[2], Step::Trajectory(None));
        assert_eq!(n.steps[4], Step::Mode(neural::trajectory::Mode::Swept));
        assert!(Script::parse("mode fast\n").unwrap_err().starts_with("line 1"));
        assert!(Script::parse("train -1\n").unwrap_err().starts_with("line 1"));
        assert!(Script::parse("move 1,2\n").unwrap_err().starts_with("line 1"));
        // The placement's checks are the command line's, with its words.
        assert_eq!(Script::parse("scale -1\n").unwrap_err(), "line 1: scale must be a positive number, got -1");
        assert!(Script::parse("\nrotate 1,inf,0\n").unwrap_err().starts_with("line 2: '1,inf,0'"));
        assert!(Script::parse("wait\n\nfly\n").unwrap_err().starts_with("line 1"));
        assert!(Script::parse("wait 1\n\nfly\n").unwrap_err().contains("line 3: unknown command 'fly'"));
    }
}
