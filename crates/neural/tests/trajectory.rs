//! Trajectory modes against analytic answers: a sphere's exact contact steps (by the distance
//! formula, and by the certified Lipschitz test on a field not known to be a distance), a thin
//! plate that a fast sphere jumps over between two centres (only `swept` sees it), and a thin
//! horn inside a big ball that samples on the ball's surface miss.

use glam::Vec3;
use neural::field::FnField;
use neural::trajectory::{MAX_DEPTH, Mode, Test, compare, run};

fn test(mode: Mode, samples: usize, lipschitz: f32) -> Test {
    Test { mode, samples, seed: 3, lipschitz }
}

#[test]
fn exact_mode_finds_exactly_the_steps_within_reach_of_a_sphere() {
    let big = 1.0;
    let sphere = |p: Vec3| p.length() - big;
    let r = 0.25;
    let centres: Vec<Vec3> = (0..61).map(|i| Vec3::new(-3.0 + 0.1 * i as f32, 1.1, 0.0)).collect();
    let truth = run(&FnField(sphere, 1.0, true), r, &centres, &test(Mode::Exact, 0, 1.0));
    for (s, c) in truth.iter().zip(&centres) {
        assert_eq!(s.colliding, c.length() - big <= r, "at {c}");
        assert!((s.min_sdf - (c.length() - big - r)).abs() < 1e-6);
    }
    assert!(truth.iter().any(|s| s.colliding) && truth.iter().any(|s| !s.colliding));
    // The certified test, with the bound 1 and with a loose bound 3: never a miss; a false alarm
    // only where the ball comes within L·r·√3/3^MAX_DEPTH of the sphere.
    for l in [1.0, 3.0] {
        let certified = run(&FnField(sphere, l, false), r, &centres, &test(Mode::Exact, 0, l));
        let (missed, _) = compare(&certified, &truth);
        assert_eq!(missed, 0);
        let margin = l * r * 3f32.sqrt() / 3f32.powi(MAX_DEPTH as i32);
        for (s, c) in certified.iter().zip(&centres) {
            if s.colliding {
                assert!(c.length() - big - r <= margin, "false alarm at {c}");
            } else {
                assert!(s.min_sdf > 0.0 && s.min_sdf <= c.length() - big - r + 1e-6);
            }
        }
    }
    // Sampling a big smooth sphere finds nearly the same contacts, and none that are not there.
    let sampled = run(&FnField(sphere, 1.0, true), r, &centres, &test(Mode::Sampled, 256, 1.0));
    let (missed, false_alarms) = compare(&sampled, &truth);
    assert_eq!(false_alarms, 0);
    assert!(missed <= 2, "{missed}");
}

#[test]
fn swept_mode_catches_a_sphere_jumping_over_a_thin_plate() {
    let plate = |p: Vec3| p.x.abs() - 0.01;
    let centres = [Vec3::new(-1.0, 0.0, 0.0), Vec3::new(1.0, 0.2, 0.0), Vec3::new(3.0, 0.0, 0.0)];
    for exact in [true, false] {
        let field = FnField(plate, 1.0, exact);
        let at_centres = run(&field, 0.1, &centres, &test(Mode::Exact, 0, 1.0));
        assert!(at_centres.iter().all(|s| !s.colliding));
        let swept = run(&field, 0.1, &centres, &test(Mode::Swept, 0, 1.0));
        assert_eq!(swept.iter().map(|s| s.colliding).collect::<Vec<_>>(), [false, true, false], "exact {exact}");
        // Declared within the tracing tolerance (1e-4 r), or proved by a point inside.
        assert!(swept[1].min_sdf <= 1e-5);
    }
}

#[test]
fn samples_on_the_sphere_miss_a_thin_horn_that_exact_mode_sees() {
    // A horn: a segment along z of radius 0.01; the ball (r = 0.5) holds part of it.
    let horn = |p: Vec3| Vec3::new(p.x, p.y, p.z.clamp(-1.0, 1.0) - p.z).length() - 0.01;
    let centres: Vec<Vec3> = (0..20).map(|i| Vec3::new(0.3 + 0.001 * i as f32, 0.0, 0.0)).collect();
    let field = FnField(horn, 1.0, false);
    let exact = run(&field, 0.5, &centres, &test(Mode::Exact, 0, 1.0));
    assert!(exact.iter().all(|s| s.colliding && s.min_sdf <= 0.0));
    let sampled = run(&field, 0.5, &centres, &test(Mode::Sampled, 16, 1.0));
    let (missed, _) = compare(&sampled, &exact);
    assert!(missed >= 18, "{missed} of 20 missed");
}
