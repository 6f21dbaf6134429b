//! Readers: round trips, malformed inputs with located errors, random bytes never panic.

mod common;
use geometry::Mesh;
use geometry::io::{Format, Location, obj_string, parse_mesh, ply_bytes, stl_bytes};
use glam::Vec3;
use proptest::prelude::*;

fn err(bytes: &[u8], f: Format) -> geometry::io::MeshIoError {
    parse_mesh(bytes, f).expect_err("should fail")
}

#[test]
fn malformed_inputs_name_the_line_or_byte() {
    let e = err(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", Format::Off);
    assert_eq!(e.at, Some(Location::Line(6)));
    assert!(e.msg.contains("out of range"), "{e}");
    let e = err(b"OFF\n3 1 0\n0 0 0\n1 abc 0\n0 1 0\n3 0 1 2\n", Format::Off);
    assert_eq!(e.at, Some(Location::Line(4)));
    let e = err(b"OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n", Format::Off);
    assert!(e.msg.contains("not finite"), "{e}");
    let e = err(b"OFF\n3 1 0\n0 0 0\n1 0 0\n", Format::Off);
    assert!(e.msg.contains("file ends"), "{e}");
    let e = err(b"OFF\n0 0 0\n", Format::Off);
    assert!(e.msg.contains("empty"), "{e}");
    let e = err(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", Format::Obj);
    assert_eq!(e.at, Some(Location::Line(4)));
    let e = err(b"v 0 0 0\nv 1 0 inf\n", Format::Obj);
    assert_eq!(e.at, Some(Location::Line(2)));
    let e = err(b"v 0 0\n", Format::Obj);
    assert_eq!(e.at, Some(Location::Line(1)));
    // A PLY header that claims two billion vertices in a tiny file allocates nothing and says so.
    let e = err(b"ply\nformat binary_little_endian 1.0\nelement vertex 2000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n\0\0\0\0", Format::Ply);
    assert!(matches!(e.at, Some(Location::Byte(_))) && e.msg.contains("claims"), "{e}");
    let e = err(b"ply\nformat ascii 1.0\nelement vertex 2000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n", Format::Ply);
    assert!(e.msg.contains("file ends"), "{e}");
    let e = err(
        b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\nendsolid\n",
        Format::Stl,
    );
    assert!(e.msg.contains("2 vertices"), "{e}");
    let mut stl = vec![0u8; 84];
    stl[80] = 5;
    let e = err(&stl, Format::Stl);
    assert!(e.msg.contains("claims 5 triangles"), "{e}");
    let e = err(b"\x7fELF\x02\x01\x01garbage", Format::Ply);
    assert_eq!(e.at, Some(Location::Line(1)));
}

#[test]
fn polygons_are_triangulated() {
    let m = parse_mesh(b"OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n", Format::Off).unwrap();
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    let m = parse_mesh(b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1/1/1 2/2/2 3/3/3 -1\n", Format::Obj).unwrap();
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
}

#[test]
fn big_endian_binary_ply() {
    let mut b = b"ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\nelement face 1\nproperty list uchar uint vertex_indices\nend_header\n".to_vec();
    for v in [[0.0f64, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.5]] {
        for c in v {
            b.extend_from_slice(&c.to_be_bytes());
        }
    }
    b.push(3);
    for i in [0u32, 1, 2] {
        b.extend_from_slice(&i.to_be_bytes());
    }
    let m = parse_mesh(&b, Format::Ply).unwrap();
    assert_eq!(m.positions[2], Vec3::new(0.0, 1.0, 0.5));
    assert_eq!(m.triangles, vec![[0, 1, 2]]);
}

fn arb_mesh() -> impl Strategy<Value = Mesh> {
    (3usize..40).prop_flat_map(|n| {
        let pts = prop::collection::vec(prop::array::uniform3(-1e6f32..1e6f32), n);
        let tris = prop::collection::vec(prop::array::uniform3(0u32..n as u32), 1..60);
        // Meshes need a triangle of positive area; random ones almost always have one.
        (pts, tris).prop_filter_map("a triangle of positive area", |(p, t)| {
            Mesh::new(p.into_iter().map(Vec3::from_array).collect(), t).ok()
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn write_then_read_gives_the_same_mesh(m in arb_mesh()) {
        prop_assert_eq!(&parse_mesh(obj_string(&m).as_bytes(), Format::Obj).unwrap(), &m);
        prop_assert_eq!(&parse_mesh(&ply_bytes(&m, None), Format::Ply).unwrap(), &m);
        let colors = vec![[1u8, 2, 3]; m.vertex_count()];
        prop_assert_eq!(&parse_mesh(&ply_bytes(&m, Some(&colors)), Format::Ply).unwrap(), &m);
        // STL has no shared vertices: after merging, the positions of every corner survive.
        let s = parse_mesh(&stl_bytes(&m), Format::Stl).unwrap();
        prop_assert_eq!(s.triangle_count(), m.triangle_count());
        for t in 0..m.triangle_count() {
            prop_assert_eq!(s.corners(t), m.corners(t));
        }
    }

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        for f in [Format::Obj, Format::Off, Format::Ply, Format::Stl] {
            let _ = parse_mesh(&bytes, f);
        }
    }

    #[test]
    fn truncated_files_fail_cleanly(m in arb_mesh(), cut in 0.0f64..1.0) {
        for (f, bytes) in [(Format::Ply, ply_bytes(&m, None)), (Format::Obj, obj_string(&m).into_bytes()), (Format::Stl, stl_bytes(&m))] {
            let n = (bytes.len() as f64 * cut) as usize;
            let _ = parse_mesh(&bytes[..n], f);
        }
    }

    #[test]
    fn random_headers_with_huge_counts(nv in 0u64..4_000_000_000, nf in 0u64..4_000_000_000, tail in prop::collection::vec(any::<u8>(), 0..200)) {
        let mut b = format!("ply\nformat binary_little_endian 1.0\nelement vertex {nv}\nproperty float x\nproperty float y\nproperty float z\nelement face {nf}\nproperty list uchar int vertex_indices\nend_header\n").into_bytes();
        b.extend(tail.iter());
        let _ = parse_mesh(&b, Format::Ply);
        let mut o = format!("OFF\n{nv} {nf} 0\n").into_bytes();
        o.extend(tail);
        let _ = parse_mesh(&o, Format::Off);
    }
}

/// Elements without properties take no line: a body whose only element has none is read as
/// no records (an error for want of faces, not a panic), however the body is cut.
#[test]
fn ascii_ply_whose_elements_have_no_properties() {
    for body in ["0 0\n", "", "1 2 3\n4 5 6\n"] {
        let bytes = format!("ply\nformat ascii 1.0\nelement vertex 3\nend_header\n{body}");
        let e = err(bytes.as_bytes(), Format::Ply);
        assert!(!e.to_string().is_empty());
    }
}

/// A large ASCII PLY (parsed in pieces on all threads) gives the mesh it was written from,
/// with `\r\n` endings, blank lines, an extra per-vertex property and quads; a comment in the
/// body (which the sequential reader parses) gives the same mesh; a bad index deep in the file
/// still names its line.
#[test]
fn large_ascii_ply_in_pieces_equals_its_mesh() {
    let (nx, ny) = (400usize, 300usize);
    let mut positions = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            positions.push(Vec3::new(i as f32 * 0.37, j as f32 * 1.3e-3, ((i * 7 + j * 13) % 17) as f32 / 3.0));
        }
    }
    let mut quads = Vec::new();
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let v = (j * nx + i) as u32;
            quads.push([v, v + 1, v + 1 + nx as u32, v + nx as u32]);
        }
    }
    let body = |comment_at: Option<usize>, bad_at: Option<usize>| {
        let mut s = format!(
            "ply\r\nformat ascii 1.0\r\nelement vertex {}\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\nproperty uchar red\r\nelement face {}\r\nproperty list uchar int vertex_indices\r\nend_header\r\n",
            positions.len(),
            quads.len()
        );
        for (k, p) in positions.iter().enumerate() {
            s += &format!("{} {} {} {}\r\n", p.x, p.y, p.z, k % 256);
            if k % 1000 == 0 {
                s += "  \r\n";
            }
        }
        for (k, q) in quads.iter().enumerate() {
            if Some(k) == comment_at {
                s += "# a comment\r\n";
            }
            let first = if Some(k) == bad_at { positions.len() as u32 } else { q[0] };
            s += &format!("4 {} {} {} {}\r\n", first, q[1], q[2], q[3]);
        }
        s.into_bytes()
    };
    let mut triangles = Vec::new();
    for q in &quads {
        triangles.push([q[0], q[1], q[2]]);
        triangles.push([q[0], q[2], q[3]]);
    }
    let want = Mesh::new(positions.clone(), triangles).unwrap();
    let plain = body(None, None);
    assert!(plain.len() > 4 << 20, "large enough to be cut into pieces");
    assert_eq!(parse_mesh(&plain, Format::Ply).unwrap(), want);
    assert_eq!(parse_mesh(&body(Some(50_000), None), Format::Ply).unwrap(), want);
    let e = err(&body(None, Some(90_000)), Format::Ply);
    // Header (10 lines), the vertices and their blank lines, then the faces.
    let line = 10 + positions.len() + positions.len().div_ceil(1000) + 90_000 + 1;
    assert_eq!(e.at, Some(Location::Line(line)), "{e}");
    assert!(e.to_string().contains("out of range"), "{e}");
}
