//! Oriented point clouds: `.xyz` text (`x y z nx ny nz` a line, `#` comments), `.pwn` (a count
//! line first), or PLY with normals.

use super::error::{IoResult, MeshIoError};
use super::text::{lines, parse_f32, parse_usize, tokens};
use glam::Vec3;
use std::fmt::Write as _;

/// Parses `.xyz` (or `.pwn` when `counted`) text into points and unit normals.
pub fn parse_xyz(bytes: &[u8], counted: bool) -> IoResult<Vec<(Vec3, Vec3)>> {
    let mut out = Vec::new();
    let mut expect = None;
    for (ln, line) in lines(bytes) {
        let toks: Vec<&[u8]> = tokens(line).collect();
        if toks.is_empty() {
            continue;
        }
        if counted && expect.is_none() {
            expect = Some(parse_usize(toks[0], ln, "point count")?);
            continue;
        }
        if toks.len() != 6 {
            return Err(MeshIoError::line(ln, format!("expected 6 numbers 'x y z nx ny nz', found {}", toks.len())));
        }
        let mut v = [0.0f32; 6];
        for (k, t) in toks.iter().enumerate() {
            v[k] = parse_f32(t, ln, "point")?;
        }
        out.push((Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5])));
    }
    if let Some(n) = expect
        && n != out.len()
    {
        return Err(MeshIoError::whole(format!("the count line says {n} points but {} follow", out.len())));
    }
    if out.is_empty() {
        return Err(MeshIoError::whole("the point cloud is empty"));
    }
    Ok(out)
}

/// Parses points as text, `x y z` a line (normals after them, `x y z nx ny nz`, are read and
/// dropped), so that a cloud file serves as query points too.
pub fn parse_points(bytes: &[u8]) -> IoResult<Vec<Vec3>> {
    let mut out = Vec::new();
    for (ln, line) in lines(bytes) {
        let toks: Vec<&[u8]> = tokens(line).collect();
        if toks.is_empty() {
            continue;
        }
        if toks.len() != 3 && toks.len() != 6 {
            return Err(MeshIoError::line(
                ln,
                format!("expected 'x y z' (or 'x y z nx ny nz'), found {} numbers", toks.len()),
            ));
        }
        let mut v = [0.0f32; 3];
        for (k, t) in toks.iter().take(3).enumerate() {
            v[k] = parse_f32(t, ln, "point")?;
        }
        for t in &toks[3..] {
            parse_f32(t, ln, "normal")?;
        }
        out.push(Vec3::from(v));
    }
    if out.is_empty() {
        return Err(MeshIoError::whole("the points file is empty"));
    }
    Ok(out)
}

/// `.xyz` text of an oriented cloud.
pub fn xyz_string(points: &[(Vec3, Vec3)]) -> String {
    let mut s = String::with_capacity(points.len() * 64);
    for (p, n) in points {
        let _ = writeln!(s, "{} {} {} {} {} {}", p.x, p.y, p.z, n.x, n.y, n.z);
    }
    s
}
