//! The view's orbit camera: it looks at a target from a distance, turned by yaw about the
//! vertical (+y) axis and tilted by pitch; mouse drags orbit, pan and zoom it.

use geometry::Bounds;
use glam::{Mat4, Vec2, Vec3, Vec4};

/// Vertical field of view, radians.
const FOV_Y: f32 = 0.75;
/// The pitch stays this far from straight up or down, where the view's "up" degenerates.
const PITCH_LIMIT: f32 = 1.55;

/// An orbit camera (right-handed, +y up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// The point looked at.
    pub target: Vec3,
    /// From the target to the eye.
    pub distance: f32,
    /// About +y, radians (0: the eye on +z).
    pub yaw: f32,
    /// Above the horizon, radians.
    pub pitch: f32,
}

impl Camera {
    /// Looking at `bounds`' centre from yaw and pitch, close enough that its bounding sphere fills
    /// the view's shorter side at `aspect` (width / height).
    pub fn fit(bounds: &Bounds, yaw: f32, pitch: f32, aspect: f32) -> Camera {
        let radius = (bounds.diagonal() * 0.5).max(1e-6);
        let half = (FOV_Y * 0.5).tan() * aspect.min(1.0);
        Camera {
            target: bounds.centre(),
            distance: radius / half.atan().sin(),
            yaw,
            pitch: pitch.clamp(-PITCH_LIMIT, PITCH_LIMIT),
        }
    }

    /// The eye's position.
    pub fn eye(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        self.target + self.distance * Vec3::new(sy * cp, sp, cy * cp)
    }

    /// World → view.
    pub fn view(&self) -> Mat4 {
        look_at_rh(self.eye(), self.target, Vec3::Y)
    }

    /// View → clip for a view of `aspect` (width / height), depth 0..1, near and far planes
    /// around the target.
    pub fn proj(&self, aspect: f32) -> Mat4 {
        let near = (self.distance * 1e-3).max(1e-6);
        perspective_rh(FOV_Y, aspect.max(1e-3), near, self.distance * 100.0 + 1.0)
    }

    /// World → clip.
    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        self.proj(aspect) * self.view()
    }

    /// The view plane's right and up directions in the world.
    pub fn right_up(&self) -> (Vec3, Vec3) {
        let v = self.view();
        (Vec3::new(v.x_axis.x, v.y_axis.x, v.z_axis.x), Vec3::new(v.x_axis.y, v.y_axis.y, v.z_axis.y))
    }

    /// Turns by `delta` pixels of drag (a full turn across 600 pixels).
    pub fn orbit(&mut self, delta: Vec2) {
        let per_pixel = std::f32::consts::TAU / 600.0;
        self.yaw -= delta.x * per_pixel;
        self.pitch = (self.pitch + delta.y * per_pixel).clamp(-PITCH_LIMIT, PITCH_LIMIT);
    }

    /// World units per pixel at the target's depth in a view `height` pixels tall.
    pub fn units_per_pixel(&self, height: f32) -> f32 {
        2.0 * self.distance * (FOV_Y * 0.5).tan() / height.max(1.0)
    }

    /// World units per pixel at `p`'s depth (along the view axis) in a view `height` pixels tall:
    /// what a drag moves a point there by to keep it under the cursor.
    pub fn units_per_pixel_at(&self, p: Vec3, height: f32) -> f32 {
        let forward = (self.target - self.eye()).normalize();
        let depth = (p - self.eye()).dot(forward).max(1e-6 * self.distance);
        2.0 * depth * (FOV_Y * 0.5).tan() / height.max(1.0)
    }

    /// `p` moved along the ray from the eye onto the plane through `through` facing the camera:
    /// it keeps its place on the screen and takes `through`'s depth (where a dragged mesh goes
    /// so that dragging it onto another on the screen brings it to that one).
    pub fn onto_depth_of(&self, p: Vec3, through: Vec3) -> Vec3 {
        let (eye, forward) = (self.eye(), (self.target - self.eye()).normalize());
        let (want, now) = ((through - eye).dot(forward), (p - eye).dot(forward));
        if want <= 0.0 || now <= 0.0 {
            return p;
        }
        eye + (p - eye) * (want / now)
    }

    /// Moves the target so that what is under the cursor at the target's depth follows a drag of
    /// `delta` pixels (x right, y down) in a view `height` pixels tall.
    pub fn pan(&mut self, delta: Vec2, height: f32) {
        let (right, up) = self.right_up();
        let s = self.units_per_pixel(height);
        self.target += (-delta.x * right + delta.y * up) * s;
    }

    /// Moves the eye toward the target by `factor` (< 1 closer, > 1 farther).
    pub fn zoom(&mut self, factor: f32) {
        if factor.is_finite() && factor > 0.0 {
            self.distance = (self.distance * factor).clamp(1e-5, 1e7);
        }
    }

    /// The ray through a point of the view at `ndc` (x right, y up, both −1..1): origin, unit
    /// direction.
    pub fn ray(&self, ndc: Vec2, aspect: f32) -> (Vec3, Vec3) {
        let inv = self.view_proj(aspect).inverse();
        let near = inv.project_point3(ndc.extend(0.0));
        let far = inv.project_point3(ndc.extend(1.0));
        (near, (far - near).normalize())
    }
}

/// World → view for an eye at `eye` looking at `target` (right-handed: the view looks down −z).
fn look_at_rh(eye: Vec3, target: Vec3, up: Vec3) -> Mat4 {
    let f = (target - eye).normalize();
    let s = f.cross(up).normalize();
    let u = s.cross(f);
    Mat4::from_cols(
        Vec4::new(s.x, u.x, -f.x, 0.0),
        Vec4::new(s.y, u.y, -f.y, 0.0),
        Vec4::new(s.z, u.z, -f.z, 0.0),
        Vec4::new(-s.dot(eye), -u.dot(eye), f.dot(eye), 1.0),
    )
}

/// View → clip, right-handed, depth 0 at `near` to 1 at `far` (wgpu's convention).
fn perspective_rh(fov_y: f32, aspect: f32, near: f32, far: f32) -> Mat4 {
    let h = 1.0 / (0.5 * fov_y).tan();
    let r = far / (near - far);
    Mat4::from_cols(
        Vec4::new(h / aspect, 0.0, 0.0, 0.0),
        Vec4::new(0.0, h, 0.0, 0.0),
        Vec4::new(0.0, 0.0, r, -1.0),
        Vec4::new(0.0, 0.0, r * near, 0.0),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bounds() -> Bounds {
        Bounds { min: Vec3::new(-1.0, 0.0, 2.0), max: Vec3::new(3.0, 1.0, 4.0) }
    }

    #[test]
    fn fit_puts_the_whole_box_in_view() {
        for aspect in [0.5, 1.0, 1.6, 3.0] {
            for (yaw, pitch) in [(0.0, 0.0), (0.7, 0.4), (-2.0, -1.2), (3.0, 1.5)] {
                let c = Camera::fit(&bounds(), yaw, pitch, aspect);
                let m = c.view_proj(aspect);
                let b = bounds();
                for i in 0..8 {
                    let p = Vec3::new(
                        if i & 1 == 0 { b.min.x } else { b.max.x },
                        if i & 2 == 0 { b.min.y } else { b.max.y },
                        if i & 4 == 0 { b.min.z } else { b.max.z },
                    );
                    let ndc = m.project_point3(p);
                    assert!(ndc.x.abs() <= 1.0 && ndc.y.abs() <= 1.0 && (0.0..=1.0).contains(&ndc.z), "{ndc}");
                }
                assert!(((c.eye() - c.target).length() - c.distance).abs() < 1e-4 * c.distance);
            }
        }
    }

    #[test]
    fn orbit_pan_zoom_and_the_centre_ray() {
        let mut c = Camera::fit(&bounds(), 0.3, 0.2, 1.5);
        let d = c.distance;
        c.orbit(Vec2::new(150.0, 40.0));
        assert!((c.distance - d).abs() < 1e-6, "orbiting keeps the distance");
        c.orbit(Vec2::new(0.0, 1e6));
        assert!(c.pitch <= PITCH_LIMIT, "the pitch is clamped");
        // The centre ray runs from the eye through the target.
        let (o, dir) = c.ray(Vec2::ZERO, 1.5);
        let to_target = (c.target - o).normalize();
        assert!(dir.dot(to_target) > 0.99999, "{dir} vs {to_target}");
        // A pan of 100 pixels moves the target's image by 100 pixels.
        let height = 500.0;
        let before = c.target;
        let probe = c.view_proj(1.5).project_point3(before);
        c.pan(Vec2::new(100.0, 0.0), height);
        let after = c.view_proj(1.5).project_point3(before);
        let moved_px = (after.x - probe.x) * 0.5 * height * 1.5;
        assert!((moved_px - 100.0).abs() < 0.5, "{moved_px}");
        c.zoom(0.5);
        assert!((c.distance - d * 0.5).abs() < 1e-4 * d);
        c.zoom(f32::NAN);
        assert!(c.distance.is_finite());
    }

    #[test]
    fn a_point_taken_to_another_depth_stays_under_the_cursor() {
        let c = Camera::fit(&bounds(), 0.6, 0.3, 1.0);
        let m = c.view_proj(1.0);
        let (p, through) = (c.target + Vec3::new(0.7, -0.2, 1.5), c.target + Vec3::new(-0.3, 0.1, -0.4));
        let q = c.onto_depth_of(p, through);
        let (sp, sq) = (m.project_point3(p), m.project_point3(q));
        assert!((sp.truncate() - sq.truncate()).length() < 1e-5, "{sp} vs {sq}");
        let forward = (c.target - c.eye()).normalize();
        assert!(((q - through).dot(forward)).abs() < 1e-5);
        // At the target's depth the scale is the camera's; twice as far, twice as large.
        assert!((c.units_per_pixel_at(c.target, 400.0) - c.units_per_pixel(400.0)).abs() < 1e-6);
        let far = c.eye() + (c.target - c.eye()) * 2.0;
        assert!((c.units_per_pixel_at(far, 400.0) - 2.0 * c.units_per_pixel(400.0)).abs() < 1e-5);
    }
}
