//! The command line as SPEC.md fixes it: JSON keys, file formats, exit codes, bad input.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn asset(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets").join(name).display().to_string()
}

/// The words of `template`, each `{}` replaced by the next of `vars` (which may hold spaces).
fn argv(template: &str, vars: &[&str]) -> Vec<String> {
    let mut vars = vars.iter();
    template
        .split_whitespace()
        .map(|w| if w == "{}" { vars.next().expect("a value per {}").to_string() } else { w.to_string() })
        .collect()
}

fn run(args: &[String]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_levelsets"))
        .args(args)
        .env("LEVELSETS_CACHE", std::env::temp_dir().join("levelsets-test-cache"))
        .output()
        .unwrap()
}

/// Runs `template` and parses stdout as one JSON object.
fn json(template: &str, vars: &[&str]) -> Value {
    let args = argv(template, vars);
    let out = run(&args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{args:?}: stdout is not one JSON object: {e}"))
}

/// Runs `template`, expecting exit `code` and `needle` on stderr, and no panic.
fn fails(template: &str, vars: &[&str], code: i32, needle: &str) {
    let args = argv(template, vars);
    let out = run(&args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: stderr lacks '{needle}': {err}");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
}

fn npy_shape(path: &Path) -> Vec<usize> {
    geometry::io::parse_npy_f32(&std::fs::read(path).unwrap()).unwrap().0
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn info_keys() {
    let v = json("info {} --json", &[&asset("knot.off")]);
    for k in [
        "vertices",
        "faces",
        "closed",
        "boundary_edges",
        "nonmanifold_edges",
        "nonmanifold_vertices",
        "components",
        "degenerate_faces",
        "volume",
        "euler",
        "genus",
        "bbox",
        "ms",
    ] {
        assert!(v.get(k).is_some(), "info lacks {k}");
    }
    assert_eq!(v["genus"], 1);
    assert_eq!(v["closed"], true);
    assert_eq!(json("info {} --json", &[&asset("teapot_open.obj")])["genus"], Value::Null);
}

#[test]
fn diffcoords_and_smooth_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let (ply, npy, obj) = (dir.path().join("d.ply"), dir.path().join("d.npy"), dir.path().join("s.obj"));
    let spot = asset("spot.ply");
    let v = json("diffcoords {} -o {} --values {} --json", &[&spot, s(&ply), s(&npy)]);
    assert!(
        v["mean_norm"].as_f64().unwrap() > 0.0 && v["max_norm"].as_f64().unwrap() >= v["mean_norm"].as_f64().unwrap()
    );
    assert_eq!(npy_shape(&npy), vec![2930, 3]);
    assert_eq!(geometry::io::read_mesh(&ply).unwrap().vertex_count(), 2930);
    let v = json("smooth {} -o {} --mode shrink --lambda 0.5 --iterations 5 --backend cpu --json", &[&spot, s(&obj)]);
    assert_eq!(v["iterations"], 5);
    assert!(v["volume_after"].as_f64().unwrap() < v["volume_before"].as_f64().unwrap());
    assert!(v["ms"]["per_iteration"].as_f64().is_some());
    let v = json(
        "smooth {} -o {} --mode taubin --schedule 3x0.5,0.6 --mu 0.7 --iterations 5 --backend cpu --json",
        &[&spot, s(&obj)],
    );
    assert_eq!(v["schedule"], "3x0.5,0.6");
}

#[test]
fn sdf_writes_grid_json_vff_and_slice() {
    let dir = tempfile::tempdir().unwrap();
    let (grid, vff, png) = (dir.path().join("g.npy"), dir.path().join("v.npy"), dir.path().join("s.png"));
    let spot = asset("spot.ply");
    let v = json(
        "sdf {} -o {} --samples-x 16 --vff {} --slice z=0.5 --png {} --backend cpu --json",
        &[&spot, s(&grid), s(&vff), s(&png)],
    );
    for k in ["dims", "origin", "spacing", "sign", "method", "min", "max", "ms"] {
        assert!(v.get(k).is_some(), "sdf lacks {k}");
    }
    let dims: Vec<usize> = v["dims"].as_array().unwrap().iter().map(|d| d.as_u64().unwrap() as usize).collect();
    assert_eq!(dims[0], 16);
    assert_eq!(npy_shape(&grid), dims);
    assert_eq!(npy_shape(&vff), vec![dims[0], dims[1], dims[2], 3]);
    let side: Value = serde_json::from_slice(&std::fs::read(dir.path().join("g.json")).unwrap()).unwrap();
    assert_eq!(side["sign"], "parity");
    assert_eq!(side["method"], "exact");
    assert_eq!(side["dims"], v["dims"]);
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    let v = json("sdf {} -o {} --samples-x 12 --backend cpu --json", &[&asset("teapot_open.obj"), s(&grid)]);
    assert_eq!(v["sign"], "winding", "auto picks winding for an open mesh");
    let v = json("sdf {} -o {} --samples-x 12 --method nearest-vertex --json", &[&spot, s(&grid)]);
    assert_eq!(v["method"], "nearest-vertex");
}

#[test]
fn sdf_at_points_equals_the_library_query() {
    let dir = tempfile::tempdir().unwrap();
    let (pts, vals) = (dir.path().join("p.npy"), dir.path().join("v.npy"));
    let m = geometry::io::read_mesh(asset("spot.ply").as_ref()).unwrap();
    let b = m.bounds().padded(0.2 * m.bounds().diagonal());
    // A lattice through the box and the mesh's own first vertices (distance 0).
    let mut p: Vec<glam::Vec3> = (0..1000)
        .map(|i| b.min + b.size() * glam::Vec3::new((i % 10) as f32, ((i / 10) % 10) as f32, (i / 100) as f32) / 9.0)
        .collect();
    p.extend(&m.positions[..20]);
    let flat: Vec<f32> = p.iter().flat_map(|v| v.to_array()).collect();
    std::fs::write(&pts, geometry::io::npy_f32_bytes(&flat, &[p.len(), 3])).unwrap();
    let v = json("sdf {} --points {} -o {} --json", &[&asset("spot.ply"), s(&pts), s(&vals)]);
    assert_eq!(v["points"], p.len());
    assert_eq!(v["sign"], "parity");
    for k in ["min", "max", "inside_points", "ms"] {
        assert!(v.get(k).is_some(), "sdf --points lacks {k}");
    }
    let (shape, got) = geometry::io::parse_npy_f32(&std::fs::read(&vals).unwrap()).unwrap();
    assert_eq!(shape, vec![p.len()]);
    let md = geometry::MeshDistance::new(&m, geometry::sign::SignMethod::Auto);
    for (q, g) in p.iter().zip(&got) {
        assert_eq!(g.to_bits(), md.signed(*q).distance.to_bits(), "at {q}");
    }
    assert!(got.iter().any(|d| *d < 0.0), "some points inside");
    let side: Value = serde_json::from_slice(&std::fs::read(dir.path().join("v.json")).unwrap()).unwrap();
    assert_eq!(side["points"], p.len());
    // Bad point files name the file and write nothing.
    let two = dir.path().join("two.npy");
    std::fs::write(&two, geometry::io::npy_f32_bytes(&flat[..20], &[10, 2])).unwrap();
    let out = dir.path().join("none.npy");
    fails(
        "sdf {} --points {} -o {}",
        &[&asset("spot.ply"), s(&two), s(&out)],
        1,
        "two.npy: expected an array of shape (n, 3)",
    );
    let mut nan = flat.clone();
    nan[4] = f32::NAN;
    std::fs::write(&two, geometry::io::npy_f32_bytes(&nan, &[p.len(), 3])).unwrap();
    fails("sdf {} --points {} -o {}", &[&asset("spot.ply"), s(&two), s(&out)], 1, "point 1 is not finite");
    fails("sdf {} --points {} -o {} --vff {}", &[&asset("spot.ply"), s(&pts), s(&out), s(&two)], 1, "for grids");
    assert!(!out.exists());
}

#[test]
fn sdf_refuses_grids_over_the_memory_limit_before_allocating() {
    let dir = tempfile::tempdir().unwrap();
    let grid = dir.path().join("g.npy");
    let spot = asset("spot.ply");
    fails("sdf {} -o {} --samples-x 100000", &[&spot, s(&grid)], 1, "needs about");
    fails("sdf {} -o {} --samples-x 64 --max-memory 1K", &[&spot, s(&grid)], 1, "limit");
    assert!(!grid.exists(), "no partial output");
    // collide checks A's grid before the mesh method's work too, and --max-memory is parsed.
    let b = asset("sphere_162.off");
    fails("collide {} {} --samples-x 100000 --json", &[&spot, &b], 1, "needs about");
    fails("collide {} {} --method sdf --samples-x 64 --max-memory 1K", &[&spot, &b], 1, "limit");
    fails("collide {} {} --method sdf --max-memory lots", &[&spot, &b], 1, "--max-memory");
}

#[test]
fn collide_json_and_negative_vectors() {
    let (a, b) = (asset("armadillo.off"), asset("sphere_162.off"));
    let v =
        json("collide {} {} --translate -2,30,0 --scale 20 --samples-x 32 --indices --backend cpu --json", &[&a, &b]);
    assert_eq!(v["aabb_overlap"], true);
    for (obj, k) in [
        ("mesh", "colliding"),
        ("mesh", "b_in_a"),
        ("mesh", "a_in_b"),
        ("mesh", "ms"),
        ("sdf", "colliding"),
        ("sdf", "b_in_a"),
        ("sdf", "ms"),
        ("sdf", "bake_ms"),
        ("force", "total"),
        ("force", "point"),
        ("force", "torque"),
        ("force", "k"),
    ] {
        assert!(v[obj].get(k).is_some(), "collide lacks {obj}.{k}");
    }
    assert_eq!(v["mesh"]["b_in_a_indices"].as_array().unwrap().len() as u64, v["mesh"]["b_in_a"].as_u64().unwrap());
    // Colliding: the surfaces cross, so their distance is 0, as `distance` says.
    assert_eq!(v["distance"]["distance"], 0.0);
    let d = json("distance {} {} --translate -2,30,0 --scale 20 --json", &[&a, &b]);
    assert_eq!(d["distance"], v["distance"]["distance"]);
    assert!(v["sdf"]["b_in_a_indices"].is_array() && v["mesh"]["a_in_b_indices"].is_array());
    let w = json("collide {} {} --translate=-2,30,0 --scale 20 --samples-x 32 --backend cpu --json", &[&a, &b]);
    assert_eq!(v["mesh"]["b_in_a"], w["mesh"]["b_in_a"]);
    let far = json("collide {} {} --translate 1000,0,0 --method mesh --json", &[&a, &b]);
    assert_eq!(far["aabb_overlap"], false);
    assert_eq!(far["mesh"]["colliding"], false);
    let apart = json("distance {} {} --translate 1000,0,0 --json", &[&a, &b]);
    assert_eq!(far["distance"]["distance"], apart["distance"]);
    assert_eq!(far["distance"]["closest"], apart["closest"]);
}

#[test]
fn distance_json_apart_crossing_and_swept() {
    let s162 = asset("sphere_162.off");
    // Unit-diameter spheres: apart by 1 along x, then overlapping by 0.25.
    let apart = json("distance {} {} --translate 2,0,0 --json", &[&s162, &s162]);
    let d = apart["distance"].as_f64().unwrap();
    assert!((0.99..1.06).contains(&d), "{d}");
    assert_eq!(apart["intersecting"], false);
    assert_eq!(apart["depth"], 0.0);
    assert!(apart["deepest"].is_null() && apart["contacts"].as_array().unwrap().is_empty());
    let (a, b) = (&apart["closest"]["a"], &apart["closest"]["b"]);
    let gap: f64 = (0..3).map(|k| (a[k].as_f64().unwrap() - b[k].as_f64().unwrap()).powi(2)).sum::<f64>().sqrt();
    assert!((gap - d).abs() < 1e-5);
    for k in ["triangle_a", "triangle_b"] {
        assert!(apart["closest"][k].is_u64());
    }
    for k in ["build", "query", "total"] {
        assert!(apart["ms"][k].is_f64(), "ms.{k}");
    }
    let crossing = json("distance {} {} --translate=0.75,0,0 --json", &[&s162, &s162]);
    assert_eq!(crossing["distance"], 0.0);
    assert_eq!(crossing["intersecting"], true);
    let depth = crossing["depth"].as_f64().unwrap();
    assert!((0.2..0.3).contains(&depth), "{depth}");
    let deepest = &crossing["deepest"];
    assert!(deepest["on"] == "a" || deepest["on"] == "b");
    assert!(deepest["normal"][0].as_f64().unwrap().abs() > 0.95);
    let contacts = crossing["contacts"].as_array().unwrap();
    assert!(!contacts.is_empty() && contacts.iter().all(|c| c["depth"].as_f64().unwrap() > 0.0));
    // From a gap of 2, swept towards A by 4: touches at about t = 0.5.
    let swept = json("distance {} {} --translate 3,0,0 --sweep=-4,0,0 --json", &[&s162, &s162]);
    let toi = swept["toi"].as_f64().unwrap();
    assert!((0.49..0.52).contains(&toi), "{toi}");
    let miss = json("distance {} {} --translate 3,0,0 --sweep 0,4,0 --json", &[&s162, &s162]);
    assert!(miss["toi"].is_null());
    // A rod beside a block it reaches only by turning (a quarter turn about z brings its tips up
    // through the block's corner at about 0.9 of the turn): --sweep-turn alone, and with a
    // sweep away from the block that outruns the turn.
    let dir = tempfile::tempdir().unwrap();
    let cuboid = |name: &str, lo: [f32; 3], hi: [f32; 3]| {
        let path = dir.path().join(name);
        let mut text = String::new();
        for k in 0..8 {
            let c = |a: usize| if k >> a & 1 == 1 { hi[a] } else { lo[a] };
            text += &format!("v {} {} {}\n", c(0), c(1), c(2));
        }
        for f in [[1, 3, 4, 2], [5, 6, 8, 7], [1, 2, 6, 5], [3, 7, 8, 4], [1, 5, 7, 3], [2, 4, 8, 6]] {
            text += &format!("f {} {} {} {}\n", f[0], f[1], f[2], f[3]);
        }
        std::fs::write(&path, text).unwrap();
        path
    };
    let block = cuboid("block.obj", [-0.1, 0.8, -0.1], [0.1, 1.2, 0.1]);
    let rod = cuboid("rod.obj", [-1.0, -0.02, -0.02], [1.0, 0.02, 0.02]);
    let (block, rod) = (s(&block), s(&rod));
    let turned = json("distance {} {} --sweep-turn 0,0,90 --json", &[block, rod]);
    let toi = turned["toi"].as_f64().expect("the turn reaches the block");
    assert!((0.85..0.95).contains(&toi), "{toi}");
    let fled = json("distance {} {} --sweep 0,-3,0 --sweep-turn 0,0,90 --json", &[block, rod]);
    assert!(fled["toi"].is_null(), "{}", fled["toi"]);
}

#[test]
fn bad_input_is_exit_1_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.off");
    std::fs::write(&bad, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n").unwrap();
    fails("info {}", &[s(&bad)], 1, "bad.off: line 6");
    let out = dir.path().join("o.ply");
    fails("diffcoords {} -o {}", &[s(&bad), s(&out)], 1, "bad.off");
    assert!(!out.exists());
    fails("info {}", &[s(&dir.path().join("missing.obj"))], 1, "missing.obj");
    let garbage = dir.path().join("g.ply");
    std::fs::write(&garbage, [0u8, 159, 146, 150, 1, 2, 3]).unwrap();
    fails("info {}", &[s(&garbage)], 1, "g.ply");
    fails("info {}", &[&asset("SOURCES.md")], 1, "unknown mesh extension");
    let spot = asset("spot.ply");
    fails("smooth {} -o {} --mode taubin --lambda 0.7 --mu 0.6", &[&spot, s(&out)], 1, "mu > lambda");
    fails("sdf {} -o {}", &[&spot, s(&dir.path().join("x.txt"))], 1, ".npy");
    fails("collide {} {} --scale -1", &[&spot, &asset("cube.off")], 1, "--scale must be a positive number");
    // Usage errors are clap's: exit 2.
    fails("smooth {}", &[&spot], 2, "--output");
    fails("collide {} {} --translate 1,2", &[&spot, &asset("cube.off")], 2, "three");
    fails("distance {} {} --rotate 0,nan,0", &[&spot, &asset("cube.off")], 2, "not a finite number");
}

#[test]
fn sample_points_and_render() {
    let dir = tempfile::tempdir().unwrap();
    let (xyz, png) = (dir.path().join("c.xyz"), dir.path().join("r.png"));
    let spot = asset("spot.ply");
    let v = json("sample-points {} -n 500 -o {} --seed 3 --json", &[&spot, s(&xyz)]);
    assert_eq!(v["points"], 500);
    let cloud = geometry::io::read_cloud(&xyz).unwrap();
    assert_eq!(cloud.len(), 500);
    assert!(cloud.iter().all(|(_, n)| (n.length() - 1.0).abs() < 1e-4), "unit normals");
    assert!(run(&argv("render {} -o {} --color delta --size 64x48", &[&spot, s(&png)])).status.success());
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    fails("render {} -o {} --size big", &[&spot, s(&png)], 1, "--size");
}

#[test]
fn gpu_backend_matches_cpu_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let (g, c, m) = (dir.path().join("g.npy"), dir.path().join("c.npy"), dir.path().join("m.obj"));
    let spot = asset("spot.ply");
    let out = run(&argv("sdf {} -o {} --samples-x 20 --backend gpu --json", &[&spot, s(&g)]));
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            std::env::var("LEVELSETS_REQUIRE_GPU").ok().as_deref() != Some("1"),
            "LEVELSETS_REQUIRE_GPU=1 but: {err}"
        );
        eprintln!("SKIPPED: {err}");
        return;
    }
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_ne!(v["backend"], "cpu");
    json("sdf {} -o {} --samples-x 20 --backend cpu --json", &[&spot, s(&c)]);
    let (_, gv) = geometry::io::parse_npy_f32(&std::fs::read(&g).unwrap()).unwrap();
    let (_, cv) = geometry::io::parse_npy_f32(&std::fs::read(&c).unwrap()).unwrap();
    let diag = geometry::io::read_mesh(Path::new(&spot)).unwrap().bounds().diagonal();
    for (a, b) in gv.iter().zip(&cv) {
        assert!((a - b).abs() <= 1e-5 * diag && (*a < 0.0) == (*b < 0.0), "gpu {a} cpu {b}");
    }
    let v = json("smooth {} -o {} --iterations 20 --backend gpu --json", &[&spot, s(&m)]);
    assert_ne!(v["backend"], "cpu");
    let (a, b) = (asset("armadillo.off"), asset("sphere_162.off"));
    let collide = |backend: &str| {
        json(
            "collide {} {} --translate -2,30,0 --scale 20 --samples-x 24 --method sdf --backend {} --no-cache --json",
            &[&a, &b, backend],
        )
    };
    assert_eq!(collide("gpu")["sdf"]["b_in_a"], collide("cpu")["sdf"]["b_in_a"]);
}

/// A reader that stops early (`| head`) ends the process without a panic message.
#[test]
fn a_closed_stdout_is_not_a_panic() {
    use std::io::Read;
    let mut child = Command::new(env!("CARGO_BIN_EXE_levelsets"))
        // A inside a large B: every vertex of A listed, far more than a pipe holds.
        .args(["collide", &asset("armadillo.off"), &asset("cube.off"), "--method", "mesh", "--indices", "--json", "-q"])
        .args(["--scale", "1000"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 1];
    child.stdout.take().unwrap().read_exact(&mut first).unwrap();
    let out = child.wait_with_output().unwrap();
    assert_eq!(first[0], b'{');
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
}
