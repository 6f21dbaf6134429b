//! The real window under Xvfb, on whatever adapter wgpu finds (lavapipe in CI): a script moves B
//! into A, takes a picture of the window and exits; then the same with B far away. The pictures
//! must show the meshes (a non-uniform view) and the force arrows' red exactly when B is in A.
//! Without `xvfb-run` the test skips with a message, unless LEVELSETS_REQUIRE_GPU=1 (CI).

use std::path::Path;
use std::process::Command;

fn xvfb() -> bool {
    Command::new("xvfb-run").arg("--help").output().is_ok()
}

/// Runs the window with `script` and returns the picture's pixels.
fn shot(script: &str, dir: &Path, name: &str) -> image::RgbaImage {
    let png = dir.join(format!("{name}.png"));
    let file = dir.join(format!("{name}.txt"));
    std::fs::write(&file, format!("{script}\nscreenshot {}\nexit\n", png.display())).unwrap();
    let runtime = tempfile::tempdir().unwrap();
    let out = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1400x900x24", env!("CARGO_BIN_EXE_levelsets"), "view", "--script"])
        .arg(&file)
        .env_remove("WAYLAND_DISPLAY")
        .env("XDG_RUNTIME_DIR", runtime.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "the window failed: {}", String::from_utf8_lossy(&out.stderr));
    image::open(&png).unwrap_or_else(|e| panic!("{}: {e}", png.display())).to_rgba8()
}

fn red_arrow_pixels(img: &image::RgbaImage) -> usize {
    img.pixels().filter(|p| p[0] > 150 && p[1] < 70 && p[2] < 70).count()
}

#[test]
fn the_window_shows_the_meshes_and_arrows_only_on_contact() {
    if !xvfb() {
        let required = std::env::var("LEVELSETS_REQUIRE_GPU").is_ok_and(|v| v == "1");
        assert!(!required, "LEVELSETS_REQUIRE_GPU=1 but xvfb-run is missing");
        eprintln!("SKIPPED: no xvfb-run");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    // The built-in armadillo and sphere; B moved onto A's leg, then far off to the side.
    let touching = shot("move 30,0,0\nwait 15", dir.path(), "touching");
    let apart = shot("move 400,0,0\nwait 15", dir.path(), "apart");
    for img in [&touching, &apart] {
        assert!(img.width() >= 800 && img.height() >= 600, "{}x{}", img.width(), img.height());
        let first = img.get_pixel(img.width() / 2, img.height() / 2);
        let distinct = img.pixels().filter(|p| *p != first).count();
        assert!(distinct > img.len() / 40, "the view is nearly uniform");
    }
    let (t, a) = (red_arrow_pixels(&touching), red_arrow_pixels(&apart));
    assert!(t > 200, "{t} arrow pixels while touching");
    assert!(a < 20, "{a} arrow pixels while apart");
}
