//! Matrix products on row-major f32 slices, through the `gemm` crate (its AVX-512 and AVX2 kernels
//! are picked at run time). Each call is single-threaded: the training pass splits the batch
//! across threads itself, so a product never waits on another core.

/// A row-major matrix operand, used as stored or transposed.
#[derive(Clone, Copy)]
pub struct Mat<'a> {
    /// The elements, row-major.
    pub data: &'a [f32],
    /// Rows as stored.
    pub rows: usize,
    /// Columns as stored.
    pub cols: usize,
    /// Whether the product uses the transpose.
    pub t: bool,
}

impl<'a> Mat<'a> {
    /// `data` as a `rows × cols` matrix.
    pub fn new(data: &'a [f32], rows: usize, cols: usize) -> Mat<'a> {
        debug_assert!(data.len() >= rows * cols);
        Mat { data, rows, cols, t: false }
    }

    /// The transpose (no copy).
    pub fn t(self) -> Mat<'a> {
        Mat { t: !self.t, ..self }
    }

    fn shape(&self) -> (usize, usize) {
        if self.t { (self.cols, self.rows) } else { (self.rows, self.cols) }
    }

    /// (column stride, row stride) of the operand as used.
    fn strides(&self) -> (isize, isize) {
        if self.t { (self.cols as isize, 1) } else { (1, self.cols as isize) }
    }
}

/// `c = a·b` (or `c += a·b` with `accumulate`), `c` row-major with as many rows as `a` and columns
/// as `b`.
///
/// # Panics
/// When the shapes do not agree or `c` is too short.
pub fn matmul(c: &mut [f32], a: Mat, b: Mat, accumulate: bool) {
    let (m, k) = a.shape();
    let (k2, n) = b.shape();
    assert_eq!(k, k2, "inner dimensions");
    assert!(c.len() >= m * n && a.data.len() >= a.rows * a.cols && b.data.len() >= b.rows * b.cols);
    if m == 0 || n == 0 {
        return;
    }
    if k == 0 {
        if !accumulate {
            c[..m * n].fill(0.0);
        }
        return;
    }
    let (a_cs, a_rs) = a.strides();
    let (b_cs, b_rs) = b.strides();
    // SAFETY: the asserts above bound every index gemm forms from (m, n, k) and the strides:
    // a spans rows·cols elements either way round, b likewise, c holds m·n; c is borrowed
    // mutably, so it aliases neither input.
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            c.as_mut_ptr(),
            1,
            n as isize,
            accumulate,
            a.data.as_ptr(),
            a_cs,
            a_rs,
            b.data.as_ptr(),
            b_cs,
            b_rs,
            1.0,
            1.0,
            false,
            false,
            false,
            gemm::Parallelism::None,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(a: &[f32], (m, k): (usize, usize), ta: bool, b: &[f32], (k2, n): (usize, usize), tb: bool) -> Vec<f32> {
        let at = |i: usize, j: usize| if ta { a[j * m + i] } else { a[i * k + j] };
        let bt = |i: usize, j: usize| if tb { b[j * k2 + i] } else { b[i * n + j] };
        let mut c = vec![0.0; m * n];
        for i in 0..m {
            for j in 0..n {
                c[i * n + j] = (0..k).map(|l| at(i, l) * bt(l, j)).sum();
            }
        }
        c
    }

    #[test]
    fn all_four_transposes_match_the_naive_product() {
        let (m, k, n) = (7, 5, 9);
        let a: Vec<f32> = (0..m * k).map(|i| (i as f32 * 0.37).sin()).collect();
        let b: Vec<f32> = (0..k * n).map(|i| (i as f32 * 0.71).cos()).collect();
        for (ta, tb) in [(false, false), (true, false), (false, true), (true, true)] {
            let am = if ta { Mat::new(&a, k, m).t() } else { Mat::new(&a, m, k) };
            let bm = if tb { Mat::new(&b, n, k).t() } else { Mat::new(&b, k, n) };
            let mut c = vec![1.0; m * n];
            matmul(&mut c, am, bm, true);
            let r = naive(&a, (m, k), ta, &b, (k, n), tb);
            for (x, y) in c.iter().zip(&r) {
                assert!((x - 1.0 - y).abs() < 1e-5);
            }
            matmul(&mut c, am, bm, false);
            for (x, y) in c.iter().zip(&r) {
                assert!((x - y).abs() < 1e-5);
            }
        }
    }
}
