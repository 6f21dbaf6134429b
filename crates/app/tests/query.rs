//! `levelsets query`: per-point records against meshes and scenes (SPEC, Queries), streamed in
//! chunks: the arrays against the library's one-shot answers bit for bit, against `sdf
//! --points`, against each instance queried alone, in bounded memory; bad scene files.

use geometry::distance::record::PointRecord;
use geometry::io::{npy_f32_bytes, parse_npz_f32};
use geometry::scene::Scene;
use geometry::sign::SignMethod;
use geometry::{Mesh, MeshDistance, Placement};
use glam::Vec3;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn asset(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets").join(name)
}

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_levelsets")).args(args).output().unwrap()
}

fn ok_json(args: &[&str]) -> Value {
    let out = run(args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn fails(args: &[&str], needles: &[&str]) {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: stderr lacks '{n}': {err}");
    }
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Points spread through `m`'s box grown by a fifth of its diagonal (a fixed sequence).
fn points(m: &Mesh, n: usize) -> Vec<Vec3> {
    let b = m.bounds().padded(0.2 * m.bounds().diagonal());
    let mut x = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 40) as f32 / (1u64 << 24) as f32
    };
    (0..n).map(|_| b.min + b.size() * Vec3::new(next(), next(), next())).collect()
}

fn write_points(path: &Path, p: &[Vec3]) {
    let flat: Vec<f32> = p.iter().flat_map(|v| v.to_array()).collect();
    std::fs::write(path, npy_f32_bytes(&flat, &[p.len(), 3])).unwrap();
}

/// The same points as a float64 array (each value exact).
fn write_points_f64(path: &Path, p: &[Vec3]) {
    let mut b = geometry::io::npy_header("<f8", &[p.len(), 3]);
    for v in p.iter().flat_map(|v| v.to_array()) {
        b.extend_from_slice(&f64::from(v).to_le_bytes());
    }
    std::fs::write(path, b).unwrap();
}

/// A .npy's header length and shape.
fn npy_header_of(bytes: &[u8]) -> (usize, Vec<usize>) {
    let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = String::from_utf8_lossy(&bytes[10..10 + hlen]).into_owned();
    let dims = header.split("'shape': (").nth(1).unwrap().split(')').next().unwrap();
    (hlen, dims.split(',').map(str::trim).filter(|s| !s.is_empty()).map(|s| s.parse().unwrap()).collect())
}

type Arrays = std::collections::HashMap<String, (Vec<usize>, Vec<u8>)>;

/// Every array of an .npz or a folder of .npy files, as shape and raw data bytes.
fn read_arrays(path: &Path) -> Arrays {
    let raw = |bytes: &[u8]| {
        let (hlen, shape) = npy_header_of(bytes);
        (shape, bytes[10 + hlen..].to_vec())
    };
    let mut out = Arrays::new();
    if path.is_dir() {
        for e in std::fs::read_dir(path).unwrap().flatten() {
            let name = e.file_name().to_string_lossy().trim_end_matches(".npy").to_string();
            out.insert(name, raw(&std::fs::read(e.path()).unwrap()));
        }
    } else {
        let mut zip = zip_entries(path);
        for (name, bytes) in zip.drain(..) {
            out.insert(name, raw(&bytes));
        }
    }
    out
}

/// The .npz's entries (name without .npy, bytes), through the library's reader for the names
/// and a plain read of the stored data.
fn zip_entries(path: &Path) -> Vec<(String, Vec<u8>)> {
    // The archive is stored (no compression): each entry's .npy bytes follow its local header.
    let bytes = std::fs::read(path).unwrap();
    let names: Vec<String> = parse_npz_names(&bytes);
    let mut out = Vec::new();
    let mut at = 0;
    for name in names {
        let sig = at + bytes[at..].windows(4).position(|w| w == b"PK\x03\x04").unwrap();
        let nlen = u16::from_le_bytes([bytes[sig + 26], bytes[sig + 27]]) as usize;
        let xlen = u16::from_le_bytes([bytes[sig + 28], bytes[sig + 29]]) as usize;
        let start = sig + 30 + nlen + xlen;
        let (hlen, shape) = npy_header_of(&bytes[start..]);
        let len = 10 + hlen + 4 * shape.iter().product::<usize>();
        out.push((name, bytes[start..start + len].to_vec()));
        at = start + len;
    }
    out
}

fn parse_npz_names(bytes: &[u8]) -> Vec<String> {
    // float32 arrays parse whole through the library; int32 ones are named by the central
    // directory's order, which is the local order.
    let mut names = Vec::new();
    let mut at = 0;
    while let Some(k) = bytes[at..].windows(4).position(|w| w == b"PK\x01\x02") {
        let c = at + k;
        let nlen = u16::from_le_bytes([bytes[c + 28], bytes[c + 29]]) as usize;
        names.push(String::from_utf8_lossy(&bytes[c + 46..c + 46 + nlen]).trim_end_matches(".npy").to_string());
        at = c + 46 + nlen;
    }
    names
}

fn f32s(b: &[u8]) -> Vec<f32> {
    b.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
}

fn i32s(b: &[u8]) -> Vec<i32> {
    b.chunks_exact(4).map(|c| i32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
}

/// The records' fields as the command writes them.
fn expect(arrays: &Arrays, recs: &[PointRecord]) {
    let n = recs.len();
    let v3 = |get: fn(&PointRecord) -> Vec3| recs.iter().flat_map(|r| get(r).to_array()).collect::<Vec<f32>>();
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<u32>>();
    let d: Vec<f32> = recs.iter().map(|r| r.distance).collect();
    assert_eq!(arrays["distance"].0, vec![n]);
    assert!(bits(&f32s(&arrays["distance"].1)) == bits(&d), "distance");
    for (name, want) in
        [("closest", v3(|r| r.point)), ("barycentric", v3(|r| r.barycentric)), ("normal", v3(|r| r.normal))]
    {
        assert_eq!(arrays[name].0, vec![n, 3], "{name}");
        assert!(bits(&f32s(&arrays[name].1)) == bits(&want), "{name}");
    }
    let tri: Vec<i32> = recs.iter().map(|r| r.triangle as i32).collect();
    let mesh: Vec<i32> = recs.iter().map(|r| r.mesh as i32).collect();
    assert!(i32s(&arrays["triangle"].1) == tri, "triangle");
    assert!(i32s(&arrays["mesh"].1) == mesh, "mesh");
}

#[test]
fn records_stream_in_chunks_to_the_one_shot_bits() {
    let dir = tempfile::tempdir().unwrap();
    let spot = asset("spot.ply");
    let m = geometry::io::read_mesh(&spot).unwrap();
    // More than one chunk of points.
    let p = points(&m, geometry::distance::record::BLOCK + 50_000);
    let (p32, p64) = (dir.path().join("p.npy"), dir.path().join("p64.npy"));
    write_points(&p32, &p);
    write_points_f64(&p64, &p);
    let out = dir.path().join("out.npz");
    let v = ok_json(&["query", s(&spot), "--points", s(&p32), "-o", s(&out), "--json"]);
    assert_eq!(v["points"], p.len());
    assert_eq!(v["instances"], 1);
    assert_eq!(v["sign"][0], "parity");
    for k in ["build", "query", "total"] {
        assert!(v["ms"][k].is_number(), "ms.{k}");
    }
    let md = MeshDistance::new(&m, SignMethod::Auto);
    let mut recs = vec![PointRecord::NONE; p.len()];
    md.records(&p, &mut recs);
    let arrays = read_arrays(&out);
    expect(&arrays, &recs);
    // The float64 file and a folder of .npy files: the same arrays.
    let folder = dir.path().join("arrays");
    std::fs::create_dir(&folder).unwrap();
    ok_json(&["query", s(&spot), "--points", s(&p64), "-o", &format!("{}/", s(&folder)), "--json"]);
    let again = read_arrays(&folder);
    for k in ["distance", "closest", "triangle", "barycentric", "normal", "mesh"] {
        assert!(again[k] == arrays[k], "{k} from the float64 file");
    }
    // The distances are `sdf --points`' (parsed whole by the library's reader).
    let few = dir.path().join("few.npy");
    write_points(&few, &p[..5000]);
    let (vals, q) = (dir.path().join("v.npy"), dir.path().join("q.npz"));
    ok_json(&["sdf", s(&spot), "--points", s(&few), "-o", s(&vals), "--json"]);
    ok_json(&["query", s(&spot), "--points", s(&few), "-o", s(&q), "--fields", "distance,distance", "--json"]);
    let (_, sdf) = geometry::io::parse_npy_f32(&std::fs::read(&vals).unwrap()).unwrap();
    let z = parse_npz_f32(&std::fs::read(&q).unwrap()).unwrap();
    assert_eq!(z.len(), 1, "only the field asked for");
    assert_eq!(z[0].0, "distance");
    assert!(z[0].2.iter().zip(&sdf).all(|(a, b)| a.to_bits() == b.to_bits()));
}

#[test]
fn meshes_and_scene_instances_answer_the_nearest() {
    let dir = tempfile::tempdir().unwrap();
    let (spot, ball) = (asset("spot.ply"), asset("sphere_642.obj"));
    let scene_path = dir.path().join("scene.json");
    let placements = [
        Placement::from_degrees(0.3, Vec3::new(0.0, 0.0, 30.0), Vec3::new(0.9, 0.2, 0.0)),
        Placement::from_degrees(0.2, Vec3::ZERO, Vec3::new(-0.8, -0.3, 0.1)),
    ];
    let text = format!(
        r#"{{"instances": [{{"mesh": "{b}", "scale": 0.3, "rotate": [0, 0, 30], "translate": [0.9, 0.2, 0]}},
                          {{"mesh": "{b}", "scale": 0.2, "translate": [-0.8, -0.3, 0.1]}}]}}"#,
        b = s(&ball)
    );
    std::fs::write(&scene_path, text).unwrap();
    let spot_mesh = geometry::io::read_mesh(&spot).unwrap();
    let ball_mesh = geometry::io::read_mesh(&ball).unwrap();
    let p = points(&spot_mesh, 20_000);
    let pts = dir.path().join("p.npy");
    write_points(&pts, &p);
    let out = dir.path().join("out.npz");
    let v = ok_json(&["query", s(&spot), s(&scene_path), "--points", s(&pts), "-o", s(&out), "--json"]);
    assert_eq!((v["meshes"].as_u64(), v["instances"].as_u64()), (Some(2), Some(3)));
    // The library's scene built alike: the same bits.
    let mut scene = Scene::new();
    let a = scene.add_mesh(MeshDistance::new(&spot_mesh, SignMethod::Auto));
    let b = scene.add_mesh(MeshDistance::new(&ball_mesh, SignMethod::Auto));
    scene.add_instance(a, Placement::default());
    for pl in placements {
        scene.add_instance(b, pl);
    }
    let mut recs = vec![PointRecord::NONE; p.len()];
    scene.records(&p, &mut recs);
    let arrays = read_arrays(&out);
    expect(&arrays, &recs);
    // Independently: each instance's placed triangles queried alone.
    let alone: Vec<MeshDistance> = std::iter::once(spot_mesh.clone())
        .chain(placements.iter().map(|&pl| Scene::flatten(std::slice::from_ref(&ball_mesh), &[(0, pl)])))
        .map(|m| MeshDistance::new(&m, SignMethod::Auto))
        .collect();
    let mesh_ids = i32s(&arrays["mesh"].1);
    let dist = f32s(&arrays["distance"].1);
    let mut seen = [0usize; 3];
    for (k, q) in p.iter().enumerate() {
        let each: Vec<f32> = alone.iter().map(|m| m.signed(*q).distance).collect();
        let nearest = each.iter().map(|d| d.abs()).fold(f32::INFINITY, f32::min);
        let i = mesh_ids[k] as usize;
        seen[i] += 1;
        assert!((each[i].abs() - nearest).abs() <= 1e-5 * (1.0 + nearest), "{q}: instance {i}");
        assert!((dist[k].abs() - nearest).abs() <= 1e-5 * (1.0 + nearest), "{q}: {} vs {nearest}", dist[k]);
        assert_eq!(dist[k] < 0.0, each.iter().any(|d| *d < 0.0), "{q}: inside any");
    }
    assert!(seen.iter().all(|&c| c > 0), "every instance is nearest somewhere: {seen:?}");
    // The same scene as A for the grid and the mesh summary: its placed triangles.
    let info = ok_json(&["info", s(&scene_path), "--json"]);
    assert_eq!(info["faces"].as_u64(), Some(2 * ball_mesh.triangle_count() as u64));
    let grid = dir.path().join("g.npy");
    ok_json(&["sdf", s(&scene_path), "-o", s(&grid), "--samples-x", "16", "--backend", "cpu", "--json"]);
    assert!(grid.exists());
}

#[test]
fn bad_scene_files_and_outputs_name_the_file_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let pts = dir.path().join("p.npy");
    write_points(&pts, &[Vec3::ZERO, Vec3::ONE]);
    let out = dir.path().join("out.npz");
    let ball = asset("sphere_642.obj");
    let cases = [
        ("{\"instances\": [{\"mesh\": \"B\", \"scale\": 0}]}", vec!["bad.json", "instances[0].scale", "positive"]),
        (
            "{\"instances\": [{\"mesh\": \"B\", \"turn\": [0, 0, 1]}]}",
            vec!["bad.json", "instances[0].turn", "unknown key"],
        ),
        ("{\"instances\": [{\"scale\": 1}]}", vec!["bad.json", "instances[0].mesh", "missing"]),
        ("{\"instances\": [{\"mesh\": \"no_such.obj\"}]}", vec!["bad.json", "no_such.obj"]),
        ("{\"instances\": [", vec!["bad.json", "not valid JSON"]),
        ("{}", vec!["bad.json", "instances: missing"]),
    ];
    let bad = dir.path().join("bad.json");
    for (text, needles) in cases {
        std::fs::write(&bad, text.replace('B', s(&ball))).unwrap();
        fails(&["query", s(&bad), "--points", s(&pts), "-o", s(&out)], &needles);
        fails(&["sdf", s(&bad), "-o", s(&dir.path().join("g.npy")), "--samples-x", "8"], &needles);
    }
    fails(&["query", s(&ball), "--points", s(&pts), "-o", s(&dir.path().join("out.npy"))], &["out.npy", ".npz"]);
    fails(
        &["query", s(&ball), "--points", s(&pts), "-o", &format!("{}/none/out.npz", s(dir.path()))],
        &["out.npz", "no such folder"],
    );
    let taken = dir.path().join("taken.npz");
    std::fs::create_dir(&taken).unwrap();
    fails(&["query", s(&ball), "--points", s(&pts), "-o", s(&taken)], &["taken.npz", "is a folder"]);
    assert_eq!(std::fs::read_dir(&taken).unwrap().count(), 0, "nothing written into the folder");
    std::fs::remove_dir(&taken).unwrap();
    fails(&["query", s(&ball), "--points", s(&pts), "-o", &format!("{}/none/", s(dir.path()))], &["no such folder"]);
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n != "p.npy" && n != "bad.json")
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

#[test]
fn the_gpu_answers_as_the_cpu() {
    let dir = tempfile::tempdir().unwrap();
    let (spot, ball) = (asset("spot.ply"), asset("sphere_642.obj"));
    let scene_path = dir.path().join("scene.json");
    let text = format!(
        r#"{{"instances": [{{"mesh": "{}"}}, {{"mesh": "{}", "scale": 0.3, "translate": [0.9, 0.2, 0]}}]}}"#,
        s(&spot),
        s(&ball)
    );
    std::fs::write(&scene_path, text).unwrap();
    let m = geometry::io::read_mesh(&spot).unwrap();
    let p = points(&m, 50_000);
    let pts = dir.path().join("p.npy");
    write_points(&pts, &p);
    let tol = 1e-5 * m.bounds().diagonal();
    for a in [s(&spot), s(&scene_path)] {
        let (g, c) = (dir.path().join("g.npz"), dir.path().join("c.npz"));
        let out = run(&["query", a, "--points", s(&pts), "-o", s(&g), "--backend", "gpu", "--json"]);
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
        ok_json(&["query", a, "--points", s(&pts), "-o", s(&c), "--backend", "cpu", "--json"]);
        let (g, c) = (read_arrays(&g), read_arrays(&c));
        let (gd, cd) = (f32s(&g["distance"].1), f32s(&c["distance"].1));
        let (gp, cp) = (f32s(&g["closest"].1), f32s(&c["closest"].1));
        let (gt, ct) = (i32s(&g["triangle"].1), i32s(&c["triangle"].1));
        let (gm, cm) = (i32s(&g["mesh"].1), i32s(&c["mesh"].1));
        let mut same = 0;
        for k in 0..p.len() {
            assert!((gd[k] - cd[k]).abs() <= tol, "{a} point {k}: gpu {} cpu {}", gd[k], cd[k]);
            if cd[k].abs() > tol {
                assert_eq!(gd[k] < 0.0, cd[k] < 0.0, "{a} point {k}: sign");
            }
            let (q, r) = (Vec3::from_slice(&gp[3 * k..]), Vec3::from_slice(&cp[3 * k..]));
            // The same triangle, or one meeting it at the closest point (a tie).
            same += usize::from((gt[k], gm[k]) == (ct[k], cm[k]) || q.distance(r) <= tol);
        }
        assert!(same * 1000 >= p.len() * 999, "{a}: {same} of {}", p.len());
    }
}

/// Ten million points in a process limited to far less memory than the points and their
/// records would take whole: the chunks keep it bounded.
#[test]
#[cfg(target_os = "linux")]
fn ten_million_points_in_bounded_memory() {
    let dir = tempfile::tempdir().unwrap();
    let ball = asset("sphere_162.off");
    let m = geometry::io::read_mesh(&ball).unwrap();
    let n = 10_000_000;
    let pts = dir.path().join("p.npy");
    {
        use std::io::Write;
        let mut f = std::io::BufWriter::new(std::fs::File::create(&pts).unwrap());
        f.write_all(&geometry::io::npy_header("<f4", &[n, 3])).unwrap();
        for q in points(&m, n) {
            for c in q.to_array() {
                f.write_all(&c.to_le_bytes()).unwrap();
            }
        }
    }
    // Whole, the points (120 MB) and their six fields (440 MB) exceed the 350 MB limit on the
    // address space's data (RLIMIT_DATA: heap and anonymous maps, not the binary's own pages).
    let out = dir.path().join("out.npz");
    let cmd = format!(
        "ulimit -d 350000 && exec {} query {} --points {} -o {} --json",
        env!("CARGO_BIN_EXE_levelsets"),
        s(&ball),
        s(&pts),
        s(&out)
    );
    // Two threads, so that thread stacks and per-thread buffers do not grow the data with the
    // machine's core count.
    let o = Command::new("sh").args(["-c", &cmd]).env("RAYON_NUM_THREADS", "2").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["points"], n);
    let len = std::fs::metadata(&out).unwrap().len();
    assert!(len > 44 * n as u64, "{len} bytes");
}
