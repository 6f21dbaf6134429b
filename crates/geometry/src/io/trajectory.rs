//! TRAJ text (SPEC): the first non-comment line holds the sphere's radius, then one centre
//! `x y z` a line, in order; `#` starts a comment.

use super::error::{IoResult, MeshIoError};
use super::text::{lines, parse_f32, tokens};
use glam::Vec3;
use std::fmt::Write as _;

/// Parses a trajectory: (radius, centres). The radius must be positive, every number finite,
/// and at least one centre given.
pub fn parse_trajectory(bytes: &[u8]) -> IoResult<(f32, Vec<Vec3>)> {
    let mut radius = None;
    let mut centres = Vec::new();
    for (ln, line) in lines(bytes) {
        let toks: Vec<&[u8]> = tokens(line).collect();
        if toks.is_empty() {
            continue;
        }
        if radius.is_none() {
            if toks.len() != 1 {
                return Err(MeshIoError::line(
                    ln,
                    format!("expected the sphere's radius alone, found {} numbers", toks.len()),
                ));
            }
            let r = parse_f32(toks[0], ln, "radius")?;
            if r <= 0.0 {
                return Err(MeshIoError::line(ln, format!("the radius must be positive, got {r}")));
            }
            radius = Some(r);
            continue;
        }
        if toks.len() != 3 {
            return Err(MeshIoError::line(ln, format!("expected a centre 'x y z', found {} numbers", toks.len())));
        }
        let mut v = [0.0f32; 3];
        for (k, t) in toks.iter().enumerate() {
            v[k] = parse_f32(t, ln, "centre")?;
        }
        centres.push(Vec3::from(v));
    }
    let Some(r) = radius else {
        return Err(MeshIoError::whole("the trajectory is empty: no radius line"));
    };
    if centres.is_empty() {
        return Err(MeshIoError::whole("the trajectory has a radius but no centres"));
    }
    Ok((r, centres))
}

/// TRAJ text for a radius and centres.
pub fn trajectory_string(radius: f32, centres: &[Vec3]) -> String {
    let mut s = format!("# sphere radius, then one centre per line\n{radius}\n");
    for c in centres {
        let _ = writeln!(s, "{} {} {}", c.x, c.y, c.z);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_what_it_writes_and_names_bad_lines() {
        let c = [Vec3::new(0.5, -1.0, 2.25), Vec3::ZERO];
        assert_eq!(parse_trajectory(trajectory_string(0.1, &c).as_bytes()).unwrap(), (0.1, c.to_vec()));
        let e = parse_trajectory(b"0.1\n1 2\n").unwrap_err();
        assert!(e.to_string().contains("line 2"), "{e}");
        assert!(parse_trajectory(b"-1\n0 0 0\n").unwrap_err().to_string().contains("positive"));
        assert!(parse_trajectory(b"# nothing\n").is_err());
        assert!(parse_trajectory(b"0.5\n").is_err());
        assert!(parse_trajectory(b"0.5\n0 nan 0\n").is_err());
    }
}
