//! Each surface-free cell's clearance: how many rings of surface-free cells surround it. A cell
//! with clearance m is the centre of a (2m + 1)³ block of cells none of which the surface passes
//! through; the block is connected and surface-free, so one answer holds all over it, and a
//! whole cluster of points whose box fits in it is answered by one load
//! ([`Occupancy::classify_box`](super::Occupancy::classify_box)).
//!
//! The clearance is the chessboard (L∞) distance in cells to the nearest surface cell, minus
//! one, from the two-pass chamfer transform over the 26 neighbours: exact for this metric, whose
//! shortest paths move each index monotonically (Borgefors 1984; a test holds it to brute force).

/// The largest clearance recorded (six bits beside the cell's two-bit state).
pub(super) const MAX_CLEARANCE: u8 = 63;

/// The clearance of every cell, indexed x fastest over `dims` ([`super::cell_index`]): `MAX_CLEARANCE` at most, 0 for cells
/// next to a surface cell and for surface cells themselves (`surface(i)`). Cells beyond the grid
/// count as surface-free.
pub(super) fn clearance(dims: [usize; 3], surface: impl Fn(usize) -> bool) -> Vec<u8> {
    let [nx, ny, nz] = dims;
    // The distances on a grid padded by one far cell each side, so no neighbour needs a check.
    let (px, py) = (nx + 2, ny + 2);
    let far = u8::MAX;
    let mut d = vec![far; px * py * (nz + 2)];
    let at = |i: usize, j: usize, k: usize| ((k + 1) * py + j + 1) * px + i + 1;
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                if surface(super::cells::cell_index(dims, i, j, k)) {
                    d[at(i, j, k)] = 0;
                }
            }
        }
    }
    // Forward pass over the 13 neighbours before a cell in raster order, backward over the
    // other 13, row by row: the 12 in neighbouring rows (row j ∓ 1 of this slice, rows j − 1 ..
    // j + 1 of slice k ∓ 1, three cells each) come from finished rows, in a loop the compiler
    // vectorises; then the one beside it in the row, in a scan.
    let row = |j: usize, k: usize| ((k + 1) * py + j + 1) * px;
    let mut near = vec![far; px];
    for backward in [false, true] {
        let (dj, dk): (isize, isize) = if backward { (1, 1) } else { (-1, -1) };
        for r in 0..ny * nz {
            let r = if backward { ny * nz - 1 - r } else { r };
            let (j, k) = (r % ny, r / ny);
            let me = row(j, k);
            let shift = |dj: isize, dk: isize| (me as isize + (dk * py as isize + dj) * px as isize) as usize;
            near.fill(far);
            for r in [shift(dj, 0), shift(-1, dk), shift(0, dk), shift(1, dk)] {
                let src = &d[r..r + px];
                for (n, w) in near[1..px - 1].iter_mut().zip(src.windows(3)) {
                    *n = (*n).min(w[0]).min(w[1]).min(w[2]);
                }
            }
            let cells = &mut d[me..me + px];
            let mut prev = far;
            let mut scan = |i: usize| {
                let v = cells[i].min(near[i].saturating_add(1)).min(prev.saturating_add(1));
                cells[i] = v;
                prev = v;
            };
            if backward {
                (1..=nx).rev().for_each(&mut scan);
            } else {
                (1..=nx).for_each(&mut scan);
            }
        }
    }
    let mut out = Vec::with_capacity(nx * ny * nz);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                out.push(d[at(i, j, k)].saturating_sub(1).min(MAX_CLEARANCE));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chamfer_equals_brute_force_chessboard_distance() {
        let dims = [13, 9, 11];
        let n = dims[0] * dims[1] * dims[2];
        let mut rng = crate::mesh::sample::SplitMix64(0x9E3779B97F4A7C15);
        // Sparse random surface cells, so distances reach several cells.
        let marks: Vec<bool> = (0..n).map(|_| rng.next_u64().is_multiple_of(97)).collect();
        let got = clearance(dims, |c| marks[c]);
        let ijk = |c: usize| [c % dims[0], (c / dims[0]) % dims[1], c / (dims[0] * dims[1])];
        for (c, &g) in got.iter().enumerate() {
            let p = ijk(c);
            let d = (0..n)
                .filter(|&q| marks[q])
                .map(|q| {
                    let q = ijk(q);
                    (0..3).map(|a| p[a].abs_diff(q[a])).max().unwrap()
                })
                .min()
                .unwrap_or(255);
            let want = (d.saturating_sub(1)).min(MAX_CLEARANCE as usize) as u8;
            assert_eq!(g, want, "cell {p:?}");
        }
        assert!(got.iter().any(|&g| g >= 3), "the test reaches distances of several cells");
    }
}
