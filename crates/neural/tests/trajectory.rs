//! Trajectory modes against analytic answers: a sphere's exact contact steps, a thin plate that a
//! fast sphere jumps over between two centres (only `swept` sees it), and a thin horn inside a
//! big ball that samples on the ball's surface miss.

use glam::Vec3;
use neural::field::FnField;
use neural::trajectory::{Mode, Test, compare, run};

fn test(mode: Mode, samples: usize) -> Test {
    Test { mode, samples, seed: 3, lipschitz: 1.0 }
}

#[test]
fn exact_mode_finds_exactly_the_steps_within_reach_of_a_sphere() {
    let big = 1.0;
    let field = FnField(move |p: Vec3| p.length() - big, 1.0);
    let r = 0.25;
    let centres: Vec<Vec3> = (0..61).map(|i| Vec3::new(-3.0 + 0.1 * i as f32, 1.1, 0.0)).collect();
    let steps = run(&field, r, &centres, &test(Mode::Exact, 0));
    for (s, c) in steps.iter().zip(&centres) {
        let truth = c.length() - big <= r;
        assert_eq!(s.colliding, truth, "at {c}");
        assert!((s.min_sdf - (c.length() - big - r)).abs() < 1e-6);
    }
    assert!(steps.iter().any(|s| s.colliding) && steps.iter().any(|s| !s.colliding));
    // Sampling a big smooth sphere finds the same contacts, nearly: compare counts the differences.
    let sampled = run(&field, r, &centres, &test(Mode::Sampled, 256));
    let (missed, false_alarms) = compare(&sampled, &steps);
    assert_eq!(false_alarms, 0);
    assert!(missed <= 2, "{missed}");
}

#[test]
fn swept_mode_catches_a_sphere_jumping_over_a_thin_plate() {
    let field = FnField(|p: Vec3| p.x.abs() - 0.01, 1.0);
    let centres = [Vec3::new(-1.0, 0.0, 0.0), Vec3::new(1.0, 0.2, 0.0), Vec3::new(3.0, 0.0, 0.0)];
    let exact = run(&field, 0.1, &centres, &test(Mode::Exact, 0));
    assert!(exact.iter().all(|s| !s.colliding));
    let swept = run(&field, 0.1, &centres, &test(Mode::Swept, 0));
    assert_eq!(swept.iter().map(|s| s.colliding).collect::<Vec<_>>(), [false, true, false]);
    // Declared within the tracing tolerance, 1e-4 r.
    assert!(swept[1].min_sdf <= 1e-5);
}

#[test]
fn samples_on_the_sphere_miss_a_thin_horn_that_exact_mode_sees() {
    // A horn: a segment along z of radius 0.01; the ball (r = 0.5) holds part of it.
    let horn = |p: Vec3| Vec3::new(p.x, p.y, p.z.clamp(-1.0, 1.0) - p.z).length() - 0.01;
    let field = FnField(horn, 1.0);
    let centres: Vec<Vec3> = (0..20).map(|i| Vec3::new(0.3 + 0.001 * i as f32, 0.0, 0.0)).collect();
    let exact = run(&field, 0.5, &centres, &test(Mode::Exact, 0));
    assert!(exact.iter().all(|s| s.colliding));
    let sampled = run(&field, 0.5, &centres, &test(Mode::Sampled, 16));
    let (missed, _) = compare(&sampled, &exact);
    assert!(missed >= 18, "{missed} of 20 missed");
}
