//! Degenerate but loadable meshes (`tests/data/degenerate/`): `info` reports what is wrong; SDF,
//! collision and smoothing still answer, with at most one warning line, and write no NaN or
//! infinity; self-intersecting and inconsistently oriented meshes take winding-number signs
//! unless `--orient` mends the orientation.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn mesh(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/degenerate").join(name).display().to_string()
}

fn run(args: &[&str], cache: &Path) -> Output {
    let o = Command::new(env!("CARGO_BIN_EXE_levelsets")).args(args).env("LEVELSETS_CACHE", cache).output().unwrap();
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    o
}

fn json(o: &Output) -> Value {
    serde_json::from_slice(&o.stdout).unwrap()
}

fn npy(path: &Path) -> Vec<f32> {
    geometry::io::parse_npy_f32(&std::fs::read(path).unwrap()).unwrap().1
}

/// Every number in a JSON value is finite (serde_json writes NaN and infinity as null).
fn all_finite(v: &Value) -> bool {
    match v {
        Value::Null => false,
        Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
        Value::Array(a) => a.iter().all(all_finite),
        Value::Object(o) => o.iter().all(|(k, v)| k == "genus" || all_finite(v)),
        _ => true,
    }
}

#[test]
fn degenerate_meshes_are_reported_and_still_answered() {
    // (file, what info must count, the sign auto must choose)
    let cases = [
        ("zero_area_and_duplicates.obj", [("degenerate_faces", 1), ("duplicate_faces", 1)], "winding"),
        ("unreferenced_vertices.obj", [("isolated_vertices", 3), ("self_intersections", 0)], "parity"),
        ("inconsistent_orientation.obj", [("inconsistent_edges", 6), ("self_intersections", 0)], "winding"),
        ("overlapping_boxes.obj", [("self_intersections", 18), ("inconsistent_edges", 0)], "winding"),
        ("figure_eight_tube.obj", [("self_intersections", 196), ("degenerate_faces", 0)], "winding"),
        ("nonmanifold_fin.obj", [("nonmanifold_edges", 1), ("self_intersections", 0)], "winding"),
    ];
    let cache = tempfile::tempdir().unwrap();
    let cube = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/cube.off").display().to_string();
    for (name, counts, sign) in cases {
        // A small cube in the middle of the shape: of the unit cube, of the boxes' overlap, at the
        // figure eight's crossing.
        let (at, scale) = match name {
            "figure_eight_tube.obj" => ("0,0,0", "0.05"),
            "overlapping_boxes.obj" => ("1.5,1.5,1.5", "0.2"),
            _ => ("0.5,0.5,0.5", "0.2"),
        };
        let m = mesh(name);
        let info = json(&run(&["info", &m, "--json"], cache.path()));
        for (key, n) in counts {
            assert_eq!(info[key], n, "{name}: {key}");
        }
        let dir = tempfile::tempdir().unwrap();
        let p = |f: &str| dir.path().join(f).display().to_string();
        let sdf = run(
            &["sdf", &m, "-o", &p("g.npy"), "--vff", &p("v.npy"), "--samples-x", "24", "--backend", "cpu", "--json"],
            cache.path(),
        );
        let v = json(&sdf);
        assert_eq!(v["sign"], sign, "{name}");
        assert!(all_finite(&v), "{name}: {v}");
        assert!(npy(&dir.path().join("g.npy")).iter().all(|x| x.is_finite()), "{name}: φ");
        assert!(npy(&dir.path().join("v.npy")).iter().all(|x| x.is_finite()), "{name}: VFF");
        let err = String::from_utf8_lossy(&sdf.stderr);
        assert!(err.lines().filter(|l| l.starts_with("warning:")).count() <= 1, "{name}: {err}");
        for method in ["mesh", "sdf"] {
            let c = run(
                &[
                    "collide",
                    &m,
                    &cube,
                    "--scale",
                    scale,
                    "--translate",
                    at,
                    "--method",
                    method,
                    "--samples-x",
                    "24",
                    "--backend",
                    "cpu",
                    "--json",
                ],
                cache.path(),
            );
            let v = json(&c);
            assert!(all_finite(&v), "{name} {method}: {v}");
            assert_eq!(v[method]["colliding"], true, "{name} {method}: a small cube inside");
        }
        let s = run(
            &[
                "smooth",
                &m,
                "-o",
                &p("s.obj"),
                "--mode",
                "taubin",
                "--lambda",
                "0.5",
                "--mu",
                "0.53",
                "--iterations",
                "10",
                "--backend",
                "cpu",
                "--json",
            ],
            cache.path(),
        );
        assert!(all_finite(&json(&s)), "{name}: smooth");
        let smoothed = geometry::io::read_mesh(&dir.path().join("s.obj")).unwrap();
        assert!(smoothed.positions.iter().all(|q| q.is_finite()));
        run(&["diffcoords", &m, "-o", &p("d.ply"), "--values", &p("d.npy")], cache.path());
        assert!(npy(&dir.path().join("d.npy")).iter().all(|x| x.is_finite()), "{name}: δ");
    }
    // --orient mends the orientation, and parity is valid again.
    let m = mesh("inconsistent_orientation.obj");
    let out = tempfile::tempdir().unwrap();
    let g = out.path().join("g.npy").display().to_string();
    let o = run(&["sdf", &m, "-o", &g, "--samples-x", "16", "--backend", "cpu", "--orient", "--json"], cache.path());
    assert_eq!(json(&o)["sign"], "parity");
    assert!(String::from_utf8_lossy(&o.stderr).contains("turned 2 triangles"));
    let info = json(&run(&["info", &m, "--orient", "--json"], cache.path()));
    assert_eq!(info["inconsistent_edges"], 0);
}
