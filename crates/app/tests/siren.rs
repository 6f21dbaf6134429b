//! `levelsets siren` end to end: train (log, plot, checkpoints, resume), query against the
//! library, mesh, and trajectory with `--mesh` on the shipped triceratops sweep.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn asset(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets").join(name).display().to_string()
}

fn levelsets(args: &[&str]) -> Output {
    let o = Command::new(env!("CARGO_BIN_EXE_levelsets")).args(args).output().unwrap();
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    o
}

fn json(o: &Output) -> serde_json::Value {
    serde_json::from_slice(&o.stdout).unwrap()
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

/// A cloud of the triceratops (20k points) and a small, fast fit of it: the paper's loss with the
/// settings that make it converge in a few hundred steps (the robust default is tested by `eval`).
fn small_fit(dir: &Path, steps: &str) -> (String, String) {
    let cloud = s(&dir.join("tri.xyz"));
    levelsets(&["sample-points", &asset("triceratops.off"), "-n", "20000", "-o", &cloud, "--seed", "1"]);
    let model = s(&dir.join(format!("tri_{steps}.siren")));
    levelsets(&[
        "siren", "train", &cloud, "-o", &model, "--width", "32", "--steps", steps, "--batch", "2000", "--omega0", "15",
        "--lr", "5e-4", "--loss", "paper", "-q",
    ]);
    (cloud, model)
}

#[test]
fn train_writes_model_log_plot_and_resume_continues_the_same_run() {
    let dir = tempfile::tempdir().unwrap();
    let cloud = s(&dir.path().join("tri.xyz"));
    levelsets(&["sample-points", &asset("triceratops.off"), "-n", "5000", "-o", &cloud]);
    let (m20, m10) = (s(&dir.path().join("a.siren")), s(&dir.path().join("b.siren")));
    let (log, plot) = (s(&dir.path().join("loss.csv")), s(&dir.path().join("loss.png")));
    let common = ["--width", "16", "--layers", "2", "--batch", "500", "--seed", "3"];
    let o = levelsets(
        &[
            &["siren", "train", &cloud, "-o", &m20, "--steps", "20", "--json", "--log", &log, "--plot", &plot][..],
            &common,
        ]
        .concat(),
    );
    let j = json(&o);
    assert_eq!(j["steps"], 20);
    assert!(j["final_loss"].as_f64().unwrap() > 0.0 && j["ms"]["total"].as_f64().is_some());
    let csv = std::fs::read_to_string(&log).unwrap();
    assert!(csv.starts_with("step,seconds,sdf,inter,normal,eikonal,sign,total\n"));
    assert_eq!(csv.lines().count(), 21);
    assert!(image::open(&plot).unwrap().width() > 100);
    // 10 steps, then 10 more from the file: the same parameters bit for bit as 20 at once.
    levelsets(&[&["siren", "train", &cloud, "-o", &m10, "--steps", "10", "-q"][..], &common].concat());
    let o = levelsets(&["siren", "train", &cloud, "-o", &m10, "--resume", &m10, "--steps", "10", "--json"]);
    assert_eq!(json(&o)["total_steps"], 20);
    let (a, b) = (std::fs::read(&m20).unwrap(), std::fs::read(&m10).unwrap());
    let (a, b) = (neural::model::Model::from_bytes(&a).unwrap(), neural::model::Model::from_bytes(&b).unwrap());
    assert_eq!(a.net, b.net);
    assert_eq!(a.adam, b.adam);
    // --checkpoint-every writes the model on the way.
    let ck = s(&dir.path().join("ck.siren"));
    levelsets(
        &[&["siren", "train", &cloud, "-o", &ck, "--steps", "4", "--checkpoint-every", "2", "-q"][..], &common]
            .concat(),
    );
    assert!(Path::new(&ck).exists());
}

#[test]
fn query_mesh_and_trajectory_agree_with_the_library_and_the_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let (cloud, model) = small_fit(dir.path(), "300");
    // Query: the CLI's values are the library's, in the cloud's units.
    let vals = s(&dir.path().join("v.npy"));
    let grads = s(&dir.path().join("g.npy"));
    let o = levelsets(&["siren", "query", &model, &cloud, "-o", &vals, "--gradient", &grads, "--json"]);
    assert_eq!(json(&o)["points"], 20000);
    let (shape, v) = geometry::io::parse_npy_f32(&std::fs::read(&vals).unwrap()).unwrap();
    assert_eq!(shape, [20000]);
    let (gshape, _) = geometry::io::parse_npy_f32(&std::fs::read(&grads).unwrap()).unwrap();
    assert_eq!(gshape, [20000, 3]);
    let m = neural::model::Model::from_bytes(&std::fs::read(&model).unwrap()).unwrap();
    let field = neural::field::NeuralField { net: m.net, normalization: m.header.normalization };
    let pts = geometry::io::read_points(Path::new(&cloud)).unwrap();
    let lib = neural::field::Field::values(&field, &pts[..100]);
    assert_eq!(&v[..100], &lib[..]);
    // The surface samples sit near the zero level set after even a short fit.
    let mean = v.iter().map(|x| x.abs()).sum::<f32>() / v.len() as f32;
    assert!(mean < 0.1, "mean |φ| on the surface {mean}");

    // Mesh: a welded, consistently oriented reconstruction in the cloud's coordinates.
    let obj = s(&dir.path().join("r.obj"));
    let j = json(&levelsets(&["siren", "mesh", &model, "--samples-x", "48", "-o", &obj, "--json"]));
    assert!(j["vertices"].as_u64().unwrap() > 500);
    let rec = geometry::io::read_mesh(Path::new(&obj)).unwrap();
    let topo = geometry::Topology::of(&rec);
    assert_eq!(topo.inconsistent_edges, 0);
    let tri = geometry::io::read_mesh(Path::new(&asset("triceratops.off"))).unwrap();
    let (b, rb) = (tri.bounds(), rec.bounds());
    assert!((b.centre() - rb.centre()).length() < 0.1 * b.diagonal(), "{b:?} vs {rb:?}");

    // Trajectory: SPEC's JSON, and with --mesh the comparison counts.
    for mode in ["sampled", "exact", "swept"] {
        let o = levelsets(&[
            "siren",
            "trajectory",
            &model,
            &asset("trajectories/triceratops_horn.txt"),
            "--mode",
            mode,
            "--mesh",
            &asset("triceratops.off"),
            "--json",
        ]);
        let j = json(&o);
        assert_eq!(j["radius"], 0.5);
        let steps = j["steps"].as_array().unwrap();
        assert_eq!(steps.len(), 81);
        let colliding = steps.iter().filter(|s| s["colliding"].as_bool().unwrap()).count();
        assert_eq!(j["colliding_steps"], colliding);
        let missed =
            steps.iter().filter(|s| s["truth"].as_bool().unwrap() && !s["colliding"].as_bool().unwrap()).count();
        let false_alarms =
            steps.iter().filter(|s| !s["truth"].as_bool().unwrap() && s["colliding"].as_bool().unwrap()).count();
        assert_eq!(
            (j["missed"].as_u64().unwrap() as usize, j["false_alarms"].as_u64().unwrap() as usize),
            (missed, false_alarms)
        );
        assert!(steps[0]["center"].as_array().unwrap().len() == 3 && steps[0]["min_sdf"].as_f64().is_some());
        // The mesh's own answer: the steps within 0.5 of the horns.
        assert!(steps.iter().filter(|s| s["truth"].as_bool().unwrap()).count() >= 20);
        if mode != "sampled" {
            assert!(j["lipschitz"].as_f64().unwrap() > 0.5);
        }
    }
}

#[test]
fn eval_measures_a_fit_against_its_mesh_and_against_its_own_cloud_alike() {
    let dir = tempfile::tempdir().unwrap();
    let cloud = s(&dir.path().join("spot.xyz"));
    levelsets(&["sample-points", &asset("spot.ply"), "-n", "20000", "-o", &cloud, "--seed", "1"]);
    let model = s(&dir.path().join("spot.siren"));
    // The defaults but a small network; --eval-mesh reports the figures, and the ghost check
    // runs on every fit.
    let t = json(&levelsets(&[
        "siren",
        "train",
        &cloud,
        "-o",
        &model,
        "--width",
        "64",
        "--steps",
        "300",
        "--eval-mesh",
        &asset("spot.ply"),
        "--json",
    ]));
    assert_eq!(t["loss"], "robust");
    assert!(t["terms"]["sign"].as_f64().is_some());
    assert!(t["ghosts"]["points"].as_u64().unwrap() > 10_000);
    let by_mesh = json(&levelsets(&["siren", "eval", &model, "--mesh", &asset("spot.ply"), "--json"]));
    let by_cloud = json(&levelsets(&["siren", "eval", &model, "--cloud", &cloud, "--json"]));
    // --eval-mesh is `eval --mesh`.
    assert_eq!(t["eval"]["inside_iou"], by_mesh["inside_iou"]);
    let f = |j: &serde_json::Value, k: &str| j[k].as_f64().unwrap_or_else(|| panic!("{k}: {j}"));
    for j in [&by_mesh, &by_cloud] {
        assert!((0.0..=1.0).contains(&f(j, "inside_iou")) && (0.0..=1.0).contains(&f(j, "ghost_fraction")));
        assert!(f(j, "chamfer_over_diagonal") < 0.05 && f(j, "mean_abs_phi_surface") < 0.05, "{j}");
    }
    // Two independent references (the mesh's exact signs; the cloud's own winding number) agree
    // on the fit.
    assert!(f(&by_mesh, "inside_iou") > 0.9, "{by_mesh}");
    assert!((f(&by_mesh, "inside_iou") - f(&by_cloud, "inside_iou")).abs() < 0.03, "{by_mesh} vs {by_cloud}");
    assert!((f(&by_mesh, "inside_fraction") - f(&by_cloud, "inside_fraction")).abs() < 0.01);
    // Without a reference, a clear error.
    let bad = Command::new(env!("CARGO_BIN_EXE_levelsets")).args(["siren", "eval", &model]).output().unwrap();
    assert!(!bad.status.success());
    let bad = Command::new(env!("CARGO_BIN_EXE_levelsets"))
        .args(["siren", "eval", &s(&dir.path().join("none.siren")), "--cloud", &cloud])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("none.siren"));
}

#[test]
fn sdf_mesh_out_writes_the_grids_closed_zero_level_set() {
    let dir = tempfile::tempdir().unwrap();
    let (g, obj) = (s(&dir.path().join("g.npy")), s(&dir.path().join("z.obj")));
    let o = levelsets(&[
        "sdf",
        &asset("bunny.off"),
        "-o",
        &g,
        "--samples-x",
        "40",
        "--mesh-out",
        &obj,
        "--backend",
        "cpu",
        "--json",
    ]);
    let j = json(&o);
    let z = &j["zero_level_set"];
    let m = geometry::io::read_mesh(Path::new(&obj)).unwrap();
    assert_eq!(z["vertices"].as_u64().unwrap() as usize, m.positions.len());
    let topo = geometry::Topology::of(&m);
    assert!(topo.closed && topo.inconsistent_edges == 0, "{topo:?}");
    let bunny = geometry::io::read_mesh(Path::new(&asset("bunny.off"))).unwrap();
    assert!((m.signed_volume() - bunny.signed_volume()).abs() < 0.05 * bunny.signed_volume());
    // Refused for --points, and an unknown extension is refused before any work.
    let bad = Command::new(env!("CARGO_BIN_EXE_levelsets"))
        .args(["sdf", &asset("bunny.off"), "-o", &g, "--mesh-out", &s(&dir.path().join("z.stl"))])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--mesh-out"));
}

#[test]
fn sample_sdf_writes_deepsdf_arrays_whose_distances_are_the_meshs() {
    let dir = tempfile::tempdir().unwrap();
    let out = s(&dir.path().join("bunny.npz"));
    let j = json(&levelsets(&[
        "sample-sdf",
        &asset("bunny.off"),
        "-o",
        &out,
        "-n",
        "3000",
        "--closest",
        "--seed",
        "2",
        "--json",
    ]));
    let arrays = geometry::io::parse_npz_f32(&std::fs::read(&out).unwrap()).unwrap();
    let get = |n: &str| arrays.iter().find(|a| a.0 == n).unwrap_or_else(|| panic!("no {n}")).clone();
    let (pos, neg) = (get("pos"), get("neg"));
    assert_eq!(pos.1[0] + neg.1[0], 3000);
    assert_eq!((pos.1[1], neg.1[1]), (4, 4));
    assert_eq!((j["pos"].as_u64().unwrap() as usize, j["neg"].as_u64().unwrap() as usize), (pos.1[0], neg.1[0]));
    assert!(pos.2.chunks(4).all(|r| r[3] >= 0.0) && neg.2.chunks(4).all(|r| r[3] < 0.0));
    assert_eq!(get("pos_closest").1, [pos.1[0], 3]);
    let (scale, o) = (get("scale").2[0], get("offset").2);
    let offset = [o[0], o[1], o[2]];
    // Mapped back to the mesh's frame, `sdf --points` gives the same distances (times the scale).
    let back: Vec<f32> = neg.2.chunks(4).flat_map(|r| (0..3).map(move |k| r[k] / scale - offset[k])).collect();
    let pts = s(&dir.path().join("p.npy"));
    std::fs::write(&pts, geometry::io::npy_f32_bytes(&back, &[back.len() / 3, 3])).unwrap();
    let vals = s(&dir.path().join("v.npy"));
    levelsets(&["sdf", &asset("bunny.off"), "--points", &pts, "-o", &vals, "-q"]);
    let (_, v) = geometry::io::parse_npy_f32(&std::fs::read(&vals).unwrap()).unwrap();
    for (r, d) in neg.2.chunks(4).zip(&v) {
        assert!((r[3] - d * scale).abs() < 1e-4, "{} vs {}", r[3], d * scale);
    }
}
