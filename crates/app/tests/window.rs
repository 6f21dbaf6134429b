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

/// `render` draws what the window would: the arrows' red only when B touches A, the contact
/// green on B's vertices inside A, a slice plane in the study's colours.
#[test]
fn render_draws_contact_arrows_and_slices() {
    let have_gpu = compute::GpuContext::new().is_ok();
    if !have_gpu {
        let required = std::env::var("LEVELSETS_REQUIRE_GPU").is_ok_and(|v| v == "1");
        assert!(!required, "LEVELSETS_REQUIRE_GPU=1 but no adapter");
        eprintln!("SKIPPED: no GPU adapter");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let asset = |n: &str| {
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets").join(n).display().to_string()
    };
    let picture = |extra: &[&str], name: &str| {
        let png = dir.path().join(name);
        let mut args = vec![
            "render".to_string(),
            asset("armadillo.off"),
            asset("sphere_642.obj"),
            "-o".into(),
            png.display().to_string(),
        ];
        args.extend(["--scale", "12"].map(String::from));
        if !extra.contains(&"--size") {
            args.extend(["--size", "320x240"].map(String::from));
        }
        args.extend(extra.iter().map(|s| s.to_string()));
        let out = Command::new(env!("CARGO_BIN_EXE_levelsets")).args(&args).output().unwrap();
        assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
        image::open(&png).unwrap().to_rgba8()
    };
    let touching = picture(&["--translate", "30,0,0", "--arrows", "--color", "contact"], "t.png");
    let apart = picture(&["--translate", "300,0,0", "--arrows", "--color", "contact"], "a.png");
    assert!(red_arrow_pixels(&touching) > 50, "arrows while touching");
    assert!(red_arrow_pixels(&apart) < 20, "no arrows while apart (the x axis is red too)");
    // Contact colours alone (the arrows would cover them): the green seam where B enters A.
    let touching = picture(&["--translate", "30,0,0", "--color", "contact", "--size", "640x480"], "tc.png");
    let apart = picture(&["--translate", "300,0,0", "--color", "contact", "--size", "640x480"], "ac.png");
    let green = |img: &image::RgbaImage| {
        img.pixels().filter(|p| p[1] as i32 > p[0] as i32 + 40 && p[1] as i32 > p[2] as i32 + 40).count()
    };
    assert!(green(&touching) > green(&apart), "contact green while touching");
    let slice = picture(&["--translate", "300,0,0", "--slice", "z=0.5", "--yaw", "0", "--pitch", "0"], "s.png");
    let cyan = slice.pixels().filter(|p| p[0] < 60 && p[2] > 150).count();
    assert!(cyan > 2000, "{cyan} pixels of the slice's blue");
}
