//! Ctrl-C during long work: the process stops within a second, exits with 130 and leaves no
//! output and no temporary file behind.
#![cfg(unix)]

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn asset(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets").join(name).display().to_string()
}

#[test]
fn sigint_stops_a_long_bake_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let grid = dir.path().join("g.npy");
    let vff = dir.path().join("v.npy");
    // A bake of several seconds (about 30 million samples).
    let mut child = Command::new(env!("CARGO_BIN_EXE_levelsets"))
        .args(["sdf", &asset("armadillo.off"), "-o", grid.to_str().unwrap(), "--samples-x", "300", "--backend", "cpu"])
        .args(["--vff", vff.to_str().unwrap()])
        .env("LEVELSETS_CACHE", dir.path().join("cache"))
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    interrupt_after(&mut child, Duration::from_millis(800));
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().flatten().map(|e| e.file_name()).collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

/// Sends SIGINT to `child` after `wait` (it must still be running) and checks it exits with 130
/// within a second.
fn interrupt_after(child: &mut std::process::Child, wait: Duration) {
    std::thread::sleep(wait);
    assert!(child.try_wait().unwrap().is_none(), "the work ended before the signal: make it longer");
    // SAFETY: kill has no memory-safety preconditions; the pid is our live child's.
    assert_eq!(unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) }, 0);
    let sent = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(sent.elapsed() < Duration::from_secs(1), "still running a second after Ctrl-C");
        std::thread::sleep(Duration::from_millis(10));
    };
    assert_eq!(status.code(), Some(130));
}

#[test]
fn sigint_stops_a_sparse_bake_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.npz");
    // Armadillo at 1024 samples: several seconds of bricks.
    let mut child = Command::new(env!("CARGO_BIN_EXE_levelsets"))
        .args([
            "sdf",
            &asset("armadillo.off"),
            "--samples-x",
            "1024",
            "--narrow-band",
            "3",
            "-o",
            out.to_str().unwrap(),
        ])
        .args(["--backend", "cpu", "--quiet"])
        .spawn()
        .unwrap();
    interrupt_after(&mut child, Duration::from_millis(1500));
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().flatten().map(|e| e.file_name()).collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

#[test]
fn sigint_stops_a_streamed_query_cleanly() {
    use std::io::Write;
    let dir = tempfile::tempdir().unwrap();
    let pts = dir.path().join("p.npy");
    // Five million points against armadillo: several chunks, some seconds.
    let n = 5_000_000usize;
    {
        let mut f = std::io::BufWriter::new(std::fs::File::create(&pts).unwrap());
        f.write_all(&geometry::io::npy_header("<f4", &[n, 3])).unwrap();
        let mut x = 1u32;
        for _ in 0..3 * n {
            x = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            f.write_all(&((x >> 8) as f32 / (1 << 24) as f32 * 100.0 - 50.0).to_le_bytes()).unwrap();
        }
    }
    let out = dir.path().join("q.npz");
    let mut child = Command::new(env!("CARGO_BIN_EXE_levelsets"))
        .args(["query", &asset("armadillo.off"), "--points", pts.to_str().unwrap(), "-o", out.to_str().unwrap()])
        .args(["--backend", "cpu"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    interrupt_after(&mut child, Duration::from_millis(800));
    let left: Vec<_> =
        std::fs::read_dir(dir.path()).unwrap().flatten().map(|e| e.file_name()).filter(|n| n != "p.npy").collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}
