//! The training search of a GWR network: the best and second-best matching neurons of an input,
//! over weights transposed into blocks of [`LANES`] neurons so that one pass computes the
//! squared distances of a whole block at once, one neuron per SIMD lane.
//!
//! Every lane performs exactly the operations of [`dist2_below`], in the same order (the same
//! four partial sums, the same tail, the same early exit), so the search returns the same
//! neurons and distances, bit for bit, as the row-by-row search it replaces: the trained
//! networks do not change, only the time it takes (docs/gesture.md, "Speed"). No operation is
//! reassociated and none is fused (Rust never contracts `a * b + c`), so the results are the
//! same on every machine, with or without the wider vector units found at run time.

/// Neurons per block: each block computes this many squared distances at once.
pub const LANES: usize = 8;

/// The squared distance ‖a − b‖², summed in four lanes (so the compiler can vectorise it); stops
/// early, returning +∞, once the partial sum reaches `bound` (the neuron cannot be among the
/// best matches then). The partial sum is checked after every second chunk of four.
pub fn dist2_below(a: &[f64], b: &[f64], bound: f64) -> f64 {
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    let mut tail: f64 = ra.iter().zip(rb).map(|(x, y)| (x - y) * (x - y)).sum();
    for (i, (x, y)) in ca.zip(cb).enumerate() {
        for k in 0..4 {
            let d = x[k] - y[k];
            acc[k] += d * d;
        }
        if i % 2 == 1 && tail + acc[0] + acc[1] + acc[2] + acc[3] >= bound {
            return f64::INFINITY;
        }
    }
    tail += (acc[0] + acc[1]) + (acc[2] + acc[3]);
    tail
}

/// A network's weight vectors transposed into blocks of [`LANES`] neurons: element `e` of
/// neuron `j` sits at `((j / LANES) * dim + e) * LANES + j % LANES`. The lanes past the last
/// neuron hold zeros and are never read as results.
#[derive(Clone, Debug, PartialEq)]
pub struct Blocks {
    dim: usize,
    len: usize,
    data: Vec<f64>,
}

impl Blocks {
    /// The blocks of `len` weight vectors of `dim` elements, stored row by row in `rows`.
    pub fn new(dim: usize, rows: &[f64]) -> Blocks {
        let mut blocks = Blocks {
            dim,
            len: 0,
            data: Vec::new(),
        };
        for w in rows.chunks_exact(dim) {
            blocks.push(w);
        }
        blocks
    }

    /// Appends a neuron with weights `w`.
    pub fn push(&mut self, w: &[f64]) {
        if self.len % LANES == 0 {
            self.data.resize(self.data.len() + self.dim * LANES, 0.0);
        }
        self.len += 1;
        self.set(self.len - 1, w);
    }

    /// Where neuron `j`'s first element sits; its element `e` is `e * LANES` further.
    fn slot(&self, j: usize) -> usize {
        (j / LANES) * self.dim * LANES + j % LANES
    }

    /// Sets neuron `j`'s weights.
    pub fn set(&mut self, j: usize, w: &[f64]) {
        debug_assert_eq!(w.len(), self.dim);
        let base = self.slot(j);
        for (e, &v) in w.iter().enumerate() {
            self.data[base + e * LANES] = v;
        }
    }

    /// Removes neuron `i` as `Vec::swap_remove` does: the last neuron, whose weights are
    /// `last`, takes its index (`last` is ignored when `i` is the last).
    pub fn swap_remove(&mut self, i: usize, last: &[f64]) {
        let end = self.len - 1;
        if i != end {
            self.set(i, last);
        }
        let base = self.slot(end);
        for e in 0..self.dim {
            self.data[base + e * LANES] = 0.0;
        }
        self.len = end;
        if self.len % LANES == 0 {
            self.data.truncate(self.len / LANES * self.dim * LANES);
        }
    }

    /// The best and second-best matching neurons of `x` and the best one's squared distance,
    /// exactly as a search with [`dist2_below`] bounded by the second-best distance so far.
    pub fn two_best(&self, x: &[f64]) -> (usize, f64, usize) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has just been found to support AVX2.
            return unsafe { self.two_best_avx2(x) };
        }
        self.two_best_lanes(x)
    }

    /// [`Blocks::two_best`] compiled for AVX2's 256-bit lanes: the same operations.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn two_best_avx2(&self, x: &[f64]) -> (usize, f64, usize) {
        self.two_best_lanes(x)
    }

    #[inline(always)]
    fn two_best_lanes(&self, x: &[f64]) -> (usize, f64, usize) {
        let (mut s, mut ds, mut t, mut dt) = (0, f64::INFINITY, 0, f64::INFINITY);
        for (b, block) in self.data.chunks_exact(self.dim * LANES).enumerate() {
            // dt only falls within a block, so a block whose every lane reaches it now is
            // +∞ for every lane of the row search too.
            let Some((full, partial)) = block_dist2(x, block, dt) else {
                continue;
            };
            let first = b * LANES;
            for l in 0..LANES.min(self.len - first) {
                // dist2_below returns +∞ when a checked partial sum reaches the bound; the
                // partial sums only grow, so the last checked one decides.
                let d = if partial[l] >= dt {
                    f64::INFINITY
                } else {
                    full[l]
                };
                if d < ds {
                    (t, dt) = (s, ds);
                    (s, ds) = (first + l, d);
                } else if d < dt {
                    (t, dt) = (first + l, d);
                }
            }
        }
        (s, ds, t)
    }
}

/// The squared distances of `x` to the block's [`LANES`] neurons, lane by lane as
/// [`dist2_below`] sums them, and each lane's last partial sum that `dist2_below` checks
/// against its bound (−∞ when it checks none); `None` when after some chunk every lane's
/// partial sum has reached `bound` (every lane's `dist2_below` is +∞ then, for `bound` or any
/// smaller).
#[inline(always)]
fn block_dist2(x: &[f64], block: &[f64], bound: f64) -> Option<([f64; LANES], [f64; LANES])> {
    let dim = x.len();
    let column = |e: usize| -> &[f64] { &block[e * LANES..(e + 1) * LANES] };
    let chunks = dim / 4;
    let mut tail = [0.0; LANES];
    for (e, &xe) in x.iter().enumerate().skip(chunks * 4) {
        let w = column(e);
        for l in 0..LANES {
            let d = xe - w[l];
            tail[l] += d * d;
        }
    }
    let mut acc = [[0.0; LANES]; 4];
    let mut partial = [f64::NEG_INFINITY; LANES];
    for i in 0..chunks {
        for (k, acc) in acc.iter_mut().enumerate() {
            let e = i * 4 + k;
            let (xe, w) = (x[e], column(e));
            for l in 0..LANES {
                let d = xe - w[l];
                acc[l] += d * d;
            }
        }
        // The partial sums only grow: one that reaches the bound after any chunk reaches it at
        // every later check, so the block can stop there; each lane's decision is still the
        // row search's, at its checks (after every second chunk).
        let mut sum = [0.0; LANES];
        for l in 0..LANES {
            sum[l] = tail[l] + acc[0][l] + acc[1][l] + acc[2][l] + acc[3][l];
        }
        if i % 2 == 1 {
            partial = sum;
        }
        if sum.iter().all(|&p| p >= bound) {
            return None;
        }
    }
    let mut full = [0.0; LANES];
    for l in 0..LANES {
        full[l] = tail[l] + ((acc[0][l] + acc[1][l]) + (acc[2][l] + acc[3][l]));
    }
    Some((full, partial))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The row-by-row search the blocks replace.
    fn two_best_rows(dim: usize, rows: &[f64], x: &[f64]) -> (usize, f64, usize) {
        let (mut s, mut ds, mut t, mut dt) = (0, f64::INFINITY, 0, f64::INFINITY);
        for (j, w) in rows.chunks_exact(dim).enumerate() {
            let d = dist2_below(x, w, dt);
            if d < ds {
                (t, dt) = (s, ds);
                (s, ds) = (j, d);
            } else if d < dt {
                (t, dt) = (j, d);
            }
        }
        (s, ds, t)
    }

    proptest! {
        /// Any dimension (with and without a tail, with and without early exits), any number
        /// of neurons (full and partial blocks), with repeated rows for ties.
        #[test]
        fn the_block_search_is_the_row_search_bit_for_bit(
            dim in 1usize..40,
            n in 2usize..40,
            seed in any::<u64>(),
            repeat in any::<bool>(),
        ) {
            use rand::{Rng, SeedableRng};
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let mut rows: Vec<f64> = (0..n * dim).map(|_| rng.random_range(-1.0..1.0)).collect();
            if repeat {
                let copy = rows[..dim].to_vec();
                rows[(n - 1) * dim..].copy_from_slice(&copy);
            }
            let blocks = Blocks::new(dim, &rows);
            for _ in 0..8 {
                let x: Vec<f64> = (0..dim).map(|_| rng.random_range(-1.0..1.0)).collect();
                let (s, ds, t) = blocks.two_best(&x);
                let (rs, rds, rt) = two_best_rows(dim, &rows, &x);
                prop_assert_eq!((s, t), (rs, rt));
                prop_assert_eq!(ds.to_bits(), rds.to_bits());
                prop_assert_eq!(blocks.two_best_lanes(&x), (rs, rds, rt));
            }
        }

        /// Setting, appending and swap-removing neurons keeps the blocks equal to the rows.
        #[test]
        fn edits_keep_the_blocks_equal_to_the_rows(
            dim in 1usize..20,
            seed in any::<u64>(),
        ) {
            use rand::{Rng, SeedableRng};
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let mut rows: Vec<f64> = (0..3 * dim).map(|_| rng.random_range(-1.0..1.0)).collect();
            let mut blocks = Blocks::new(dim, &rows);
            for _ in 0..60 {
                let n = rows.len() / dim;
                let w: Vec<f64> = (0..dim).map(|_| rng.random_range(-1.0..1.0)).collect();
                match rng.random_range(0..3) {
                    0 => {
                        rows.extend_from_slice(&w);
                        blocks.push(&w);
                    }
                    1 => {
                        let j = rng.random_range(0..n);
                        rows[j * dim..(j + 1) * dim].copy_from_slice(&w);
                        blocks.set(j, &w);
                    }
                    _ if n > 2 => {
                        let i = rng.random_range(0..n);
                        let last = rows[(n - 1) * dim..].to_vec();
                        rows[i * dim..(i + 1) * dim].copy_from_slice(&last);
                        rows.truncate((n - 1) * dim);
                        blocks.swap_remove(i, &last);
                    }
                    _ => {}
                }
                prop_assert_eq!(&blocks.data, &Blocks::new(dim, &rows).data);
                let x: Vec<f64> = (0..dim).map(|_| rng.random_range(-1.0..1.0)).collect();
                prop_assert_eq!(blocks.two_best(&x), two_best_rows(dim, &rows, &x));
            }
        }
    }
}
