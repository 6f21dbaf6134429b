//! Making a mesh's orientation consistent: triangles turned to agree with their neighbours, and
//! closed parts turned to face outward.

use super::Mesh;

/// A copy of `mesh` whose triangles are turned (two corners swapped) so that every manifold edge
/// is traversed once each way, and whose closed parts then have a positive signed volume (face
/// outward); with the number of triangles turned. Vertices keep their order and positions.
///
/// Each part (triangles joined through manifold edges) is oriented from its first triangle by a
/// breadth-first walk; non-manifold edges (three or more triangles) join nothing. A part that
/// admits no consistent orientation (a Möbius strip) keeps the orientation the walk reached
/// first, and its conflicting edges stay inconsistent. O(F log F).
pub fn orient_consistently(mesh: &Mesh) -> (Mesh, usize) {
    let tris = &mesh.triangles;
    // Directed edges keyed by their undirected edge: (key, face, forward).
    let mut half: Vec<(u64, u32, bool)> = Vec::with_capacity(tris.len() * 3);
    for (f, t) in tris.iter().enumerate() {
        for (u, v) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            if u != v {
                half.push((((u.min(v) as u64) << 32) | u.max(v) as u64, f as u32, u < v));
            }
        }
    }
    half.sort_unstable();
    // Manifold neighbours: (other face, whether they traverse the edge the same way).
    let mut start = vec![0u32; tris.len() + 1];
    let mut pairs = Vec::new();
    let mut boundary = vec![false; tris.len()];
    let mut i = 0;
    while i < half.len() {
        let mut j = i;
        while j < half.len() && half[j].0 == half[i].0 {
            j += 1;
        }
        match j - i {
            1 => boundary[half[i].1 as usize] = true,
            2 => {
                let (a, b) = (half[i], half[i + 1]);
                let same = a.2 == b.2;
                pairs.push((a.1, b.1, same));
                pairs.push((b.1, a.1, same));
            }
            _ => {}
        }
        i = j;
    }
    pairs.sort_unstable();
    for &(f, _, _) in &pairs {
        start[f as usize + 1] += 1;
    }
    for f in 0..tris.len() {
        start[f + 1] += start[f];
    }
    // Breadth-first over each part: flip[g] = flip[f] XOR same-direction.
    let mut flip = vec![false; tris.len()];
    let mut seen = vec![false; tris.len()];
    let mut queue = std::collections::VecDeque::new();
    let mut parts: Vec<Vec<u32>> = Vec::new();
    for first in 0..tris.len() {
        if seen[first] {
            continue;
        }
        seen[first] = true;
        queue.push_back(first as u32);
        let mut part = Vec::new();
        while let Some(f) = queue.pop_front() {
            part.push(f);
            for &(_, g, same) in &pairs[start[f as usize] as usize..start[f as usize + 1] as usize] {
                if !seen[g as usize] {
                    seen[g as usize] = true;
                    flip[g as usize] = flip[f as usize] ^ same;
                    queue.push_back(g);
                }
            }
        }
        parts.push(part);
    }
    let turned = |t: [u32; 3], f: bool| if f { [t[0], t[2], t[1]] } else { t };
    // Closed parts face outward.
    for part in &parts {
        if part.iter().any(|&f| boundary[f as usize]) {
            continue;
        }
        let volume: f64 = part
            .iter()
            .map(|&f| {
                let [a, b, c] =
                    turned(tris[f as usize], flip[f as usize]).map(|v| mesh.positions[v as usize].as_dvec3());
                a.dot(b.cross(c))
            })
            .sum::<f64>();
        if volume < 0.0 {
            for &f in part {
                flip[f as usize] = !flip[f as usize];
            }
        }
    }
    let triangles: Vec<[u32; 3]> = tris.iter().zip(&flip).map(|(t, &f)| turned(*t, f)).collect();
    let count = flip.iter().filter(|&&f| f).count();
    (Mesh { positions: mesh.positions.clone(), triangles }, count)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::topology::Topology;

    #[test]
    fn flipped_faces_and_an_inside_out_cube_are_mended() {
        let good = crate::mesh::tests::unit_cube();
        let mut bad = good.clone();
        for f in [1, 4, 7] {
            bad.triangles[f].swap(1, 2);
        }
        assert!(Topology::of(&bad).inconsistent_edges > 0);
        let (fixed, n) = orient_consistently(&bad);
        assert_eq!(n, 3);
        assert_eq!(fixed, good);
        // All turned: consistent but inside out; the walk keeps it consistent, the volume turns it.
        let mut inside_out = good.clone();
        inside_out.triangles.iter_mut().for_each(|t| t.swap(1, 2));
        let (fixed, n) = orient_consistently(&inside_out);
        assert_eq!((fixed.clone(), n), (good.clone(), 12));
        assert!(fixed.signed_volume() > 0.0);
        assert_eq!(orient_consistently(&good), (good, 0));
    }
}
