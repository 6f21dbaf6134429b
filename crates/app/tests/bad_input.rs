//! Every command on every file of the bad-input corpus (`tests/data/bad/`, one defect a file,
//! `EXPECT.tsv` saying what the message must mention): exit code 1, a message naming the file
//! and the problem (its line or byte where it has one), no panic, and nothing written. Besides:
//! a directory or a missing path given as the input, outputs that cannot be written, and the
//! files that are odd but valid (a byte order mark, mixed or old-Mac line endings, PLY elements
//! without properties), which load as the plain file does.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn data(dir: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(dir)
}

fn asset(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets").join(name).display().to_string()
}

fn run(args: &[String], cache: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_levelsets")).args(args).env("LEVELSETS_CACHE", cache).output().unwrap()
}

/// The commands that read a mesh, with `{in}` for the mesh and `{out}` for the output folder.
const MESH_COMMANDS: &[&str] = &[
    "info {in} --json",
    "diffcoords {in} -o {out}/d.ply --values {out}/d.npy",
    "smooth {in} -o {out}/s.obj --mode taubin --lambda 0.5 --mu 0.53 --iterations 2 --backend cpu",
    "sdf {in} -o {out}/g.npy --samples-x 8 --backend cpu",
    "sdf {in} -o {out}/g.npy --samples-x 8 --method nearest-vertex",
    "sdf {in} -o {out}/g.npz --samples-x 16 --narrow-band 2 --backend cpu",
    "collide {in} {cube} --samples-x 8 --backend cpu --json",
    "collide {cube} {in} --samples-x 8 --backend cpu --json",
    "distance {in} {cube} --json",
    "distance {cube} {in} --json",
    "sample-points {in} -n 10 -o {out}/c.xyz",
    "sample-sdf {in} -n 50 -o {out}/s.npz",
    "render {in} -o {out}/r.png --size 32x32",
    "query {in} --points {kitten} -o {out}/q.npz",
    "query {cube} {in} --points {kitten} -o {out}/",
];

/// The commands that read `.npy` points.
const POINTS_COMMANDS: &[&str] = &[
    "sdf {cube} --points {in} -o {out}/v.npy --backend cpu",
    "siren query {model} {in} -o {out}/v.npy",
    "query {cube} --points {in} -o {out}/q.npz",
];

/// The commands that read an oriented cloud or query points as text.
const CLOUD_COMMANDS: &[&str] = &[
    "siren train {in} -o {out}/m.siren --width 4 --layers 1 --steps 1 --batch 8",
    "siren query {model} {in} -o {out}/v.npy",
];

/// The commands that read a model.
const MODEL_COMMANDS: &[&str] = &[
    "siren query {in} {traj} -o {out}/v.npy",
    "siren mesh {in} --samples-x 8 -o {out}/m.obj",
    "siren trajectory {in} {traj} --json",
    "siren train {kitten} -o {out}/m.siren --resume {in} --steps 1",
];

/// The commands that read a trajectory.
const TRAJECTORY_COMMANDS: &[&str] =
    &["siren trajectory {model} {in} --json", "siren trajectory {model} {in} --mode swept"];

/// A small valid model, trained once for the whole run.
fn model() -> &'static str {
    static MODEL: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    MODEL.get_or_init(|| {
        let dir = Box::leak(Box::new(tempfile::tempdir().unwrap()));
        let path = dir.path().join("tiny.siren").display().to_string();
        let cache = tempfile::tempdir().unwrap();
        let a: Vec<String> = [
            "siren",
            "train",
            &asset("pointclouds/kitten.xyz"),
            "-o",
            &path,
            "--width",
            "8",
            "--layers",
            "1",
            "--steps",
            "2",
            "--batch",
            "16",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let o = run(&a, cache.path());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        path
    })
}

fn args(template: &str, input: &str, out: &Path) -> Vec<String> {
    template
        .split_whitespace()
        .map(|w| {
            let w =
                w.replace("{in}", input).replace("{out}", out.to_str().unwrap()).replace("{cube}", &asset("cube.off"));
            let w = w.replace("{traj}", &asset("trajectories/triceratops_horn_fast.txt"));
            let w = w.replace("{kitten}", &asset("pointclouds/kitten.xyz"));
            if w.contains("{model}") { w.replace("{model}", model()) } else { w }
        })
        .collect()
}

/// Runs `template` on `input` and checks the failure; `needle` must be in the message.
fn check_fails(template: &str, input: &str, needle: &str, name: &str) {
    let out = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let a = args(template, input, out.path());
    let o = run(&a, cache.path());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{a:?}: {err}");
    assert!(!err.contains("panicked"), "{a:?} panicked: {err}");
    assert!(err.contains(name), "{a:?}: the message does not name the file: {err}");
    assert!(err.to_lowercase().contains(&needle.to_lowercase()), "{a:?}: the message lacks '{needle}': {err}");
    let left: Vec<_> = std::fs::read_dir(out.path()).unwrap().flatten().map(|e| e.file_name()).collect();
    assert!(left.is_empty(), "{a:?} left {left:?} behind");
    let cached: Vec<_> = std::fs::read_dir(cache.path()).unwrap().flatten().map(|e| e.file_name()).collect();
    assert!(cached.is_empty(), "{a:?} cached {cached:?}");
}

fn expectations() -> BTreeMap<String, String> {
    let text = std::fs::read_to_string(data("bad").join("EXPECT.tsv")).unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let (f, e) = l.split_once('\t').expect("file<TAB>expectation");
            (f.to_string(), e.to_string())
        })
        .collect()
}

#[test]
fn every_command_fails_cleanly_on_every_bad_file() {
    let expect = expectations();
    let listed: Vec<String> = std::fs::read_dir(data("bad"))
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n != "EXPECT.tsv")
        .collect();
    assert!(listed.len() >= 40, "the corpus has {} files", listed.len());
    for name in &listed {
        assert!(expect.contains_key(name), "{name} has no line in EXPECT.tsv");
    }
    let mut runs = 0;
    for (name, needle) in &expect {
        let path = data("bad").join(name);
        assert!(path.exists(), "EXPECT.tsv names {name}, which is missing");
        let input = path.to_str().unwrap();
        let commands = match name.rsplit('.').next() {
            Some("obj" | "off" | "ply" | "stl") => MESH_COMMANDS,
            Some("npy") => POINTS_COMMANDS,
            Some("xyz") => CLOUD_COMMANDS,
            Some("siren") => MODEL_COMMANDS,
            Some("txt") => TRAJECTORY_COMMANDS,
            other => panic!("{name}: no commands for {other:?}"),
        };
        for c in commands {
            // `query` streams float64 points as well (the others read float32 only).
            if name == "points_float64.npy" && c.starts_with("query") {
                continue;
            }
            check_fails(c, input, needle, name);
            runs += 1;
        }
    }
    assert!(runs > 300, "{runs} runs");
}

#[test]
fn directories_missing_paths_and_unwritable_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let as_mesh = dir.path().join("folder.obj");
    std::fs::create_dir(&as_mesh).unwrap();
    for c in MESH_COMMANDS {
        check_fails(c, as_mesh.to_str().unwrap(), "folder.obj", "folder.obj");
        check_fails(c, dir.path().join("missing.off").to_str().unwrap(), "missing.off", "missing.off");
    }
    let as_points = dir.path().join("folder.npy");
    std::fs::create_dir(&as_points).unwrap();
    check_fails(POINTS_COMMANDS[0], as_points.to_str().unwrap(), "folder.npy", "folder.npy");
    // Outputs in a folder that does not exist, and outputs that are folders.
    let cube = asset("cube.off");
    let nowhere = dir.path().join("no/such/dir");
    let outputs = [
        ("diffcoords {cube} -o {o}/d.ply", "d.ply"),
        ("smooth {cube} -o {o}/s.obj --mode shrink --lambda 0.5 --iterations 1 --backend cpu", "s.obj"),
        ("sdf {cube} -o {o}/g.npy --samples-x 8 --backend cpu", "g.npy"),
        ("sample-points {cube} -n 10 -o {o}/c.xyz", "c.xyz"),
        ("render {cube} -o {o}/r.png --size 32x32", "r.png"),
    ];
    let cache = tempfile::tempdir().unwrap();
    for (template, file) in outputs {
        for o in [nowhere.clone(), dir.path().join("taken")] {
            if o.ends_with("taken") {
                std::fs::create_dir_all(o.join(file)).unwrap();
            }
            let a: Vec<String> = template
                .split_whitespace()
                .map(|w| w.replace("{cube}", &cube).replace("{o}", o.to_str().unwrap()))
                .collect();
            let out = run(&a, cache.path());
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(1), "{a:?}: {err}");
            assert!(err.contains(file) && !err.contains("panicked"), "{a:?}: {err}");
        }
    }
    assert!(!nowhere.exists());
}

#[test]
fn odd_but_valid_files_load_as_the_plain_one() {
    let cache = tempfile::tempdir().unwrap();
    let info = |p: &Path| {
        let o = run(&["info".into(), p.display().to_string(), "--json".into()], cache.path());
        assert!(o.status.success(), "{}: {}", p.display(), String::from_utf8_lossy(&o.stderr));
        let mut v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v.as_object_mut().unwrap().retain(|k, _| k != "ms" && k != "mesh");
        v
    };
    let plain = info(&data("odd").join("tetra.obj"));
    assert_eq!(plain["faces"], 4);
    for odd in ["tetra_bom.obj", "tetra_crlf_mixed.obj", "tetra_cr_only.obj"] {
        assert_eq!(info(&data("odd").join(odd)), plain, "{odd}");
    }
    // Elements without properties, claimed 2^64 − 1 times (found by fuzzing: the reader looped
    // over them): skipped, the triangle read.
    for ply in ["tri_empty_elements.ply", "tri_empty_elements_ascii.ply"] {
        let v = info(&data("odd").join(ply));
        assert_eq!((v["vertices"].as_u64(), v["faces"].as_u64()), (Some(3), Some(1)), "{ply}");
    }
}

#[test]
fn limits_say_the_limit_and_the_flag_that_raises_it() {
    let dir = tempfile::tempdir().unwrap();
    let cube = asset("cube.off");
    let (c, s, g) = ["c.xyz", "s.obj", "g.npy"].map(|f| dir.path().join(f).display().to_string()).into();
    let o = |f: &str| match f {
        "c.xyz" => c.as_str(),
        "s.obj" => s.as_str(),
        _ => g.as_str(),
    };
    let cases = [
        (vec!["sample-points", &cube, "-n", "100000000000", "-o", o("c.xyz")], "--max-memory"),
        (vec!["sample-points", &cube, "-n", "1000", "-o", o("c.xyz"), "--max-memory", "10K"], "limit is"),
        (vec!["smooth", &cube, "-o", o("s.obj"), "--iterations", "99999999999"], "--max-iterations"),
        (vec!["sdf", &cube, "-o", o("g.npy"), "--samples-x", "1"], "--samples-x"),
        (vec!["sdf", &cube, "-o", o("g.npy"), "--samples-x", "100000"], "--max-memory"),
        (vec!["collide", &cube, &cube, "--samples-x", "1"], "--samples-x"),
        (vec!["distance", &cube, &cube, "--scale", "0"], "--scale"),
        (vec!["sdf", &cube, "-o", o("g.npy"), "--padding=-1"], "--padding"),
    ];
    let cache = tempfile::tempdir().unwrap();
    for (a, needle) in cases {
        let args: Vec<String> = a.iter().map(|s| s.to_string()).collect();
        let out = run(&args, cache.path());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: no '{needle}' in {err}");
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}
