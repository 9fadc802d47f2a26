//! Parallel-loop helpers shared by every layer.
//!
//! Loops are gathers: each task writes only the slots it owns. [`SyncSlice`] lets rayon tasks
//! write disjoint slots of one buffer without locks; [`chunked_sum`] is the fixed-order float
//! reduction that keeps results bitwise independent of the thread count.

use rayon::prelude::*;
use std::marker::PhantomData;

/// Most rows in one leaf job of a per-row pass (`with_max_len`). Rayon's adaptive splitting
/// stops at leaves of n/4 to n/16 rows unless they are stolen, and a leaf runs start to end on
/// one thread: on 2 threads the last leaf of pass A ran alone for ≈ 10 % of that pass's wall
/// time (the 108 000-particle plate). With leaves this short the tail is short; rows are
/// independent, so the split changes no result.
pub const MAX_ROWS_PER_JOB: usize = 512;

/// A slice that rayon tasks may write at disjoint indices.
pub struct SyncSlice<'a, T> {
    ptr: *mut T,
    len: usize,
    _m: PhantomData<&'a mut [T]>,
}

// SAFETY: access goes through `write`, whose contract requires disjoint indices per task.
unsafe impl<T: Send> Sync for SyncSlice<'_, T> {}
unsafe impl<T: Send> Send for SyncSlice<'_, T> {}

impl<'a, T> SyncSlice<'a, T> {
    /// Wraps a mutable slice.
    pub fn new(s: &'a mut [T]) -> Self {
        SyncSlice { ptr: s.as_mut_ptr(), len: s.len(), _m: PhantomData }
    }
    /// Writes `v` at `i`.
    ///
    /// # Safety
    /// No two tasks may write (or read through another path) the same index concurrently.
    #[inline]
    pub unsafe fn write(&self, i: usize, v: T) {
        assert!(i < self.len, "SyncSlice index {i} out of bounds {}", self.len);
        unsafe { *self.ptr.add(i) = v };
    }
    /// Mutable sub-slice `[start, end)`.
    ///
    /// # Safety
    /// Ranges handed to concurrent tasks must not overlap.
    #[inline]
    #[allow(clippy::mut_from_ref)]
    pub unsafe fn slice_mut(&self, start: usize, end: usize) -> &mut [T] {
        assert!(start <= end && end <= self.len);
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(start), end - start) }
    }
}

/// Number of fixed chunks of [`chunked_sum`]: the partial sums live in a stack array.
const CHUNKS: usize = 64;
/// Below this length the sum is one sequential loop (a parallel split would cost more).
const PARALLEL_FROM: usize = 8192;

/// Fold of `f(i)` for `i in 0..n` with `add`, starting from `zero`, bitwise independent of the
/// thread count: the range is cut into `CHUNKS` (64) chunks whose bounds depend on `n` alone,
/// each chunk is folded in index order (in parallel), and the partial results are added in
/// chunk order. No allocation. The sums below are this fold for their accumulator.
fn chunked_fold<T, A, F>(n: usize, zero: T, add: A, f: F) -> T
where
    T: Copy + Send + Sync,
    A: Fn(T, T) -> T + Sync,
    F: Fn(usize) -> T + Sync,
{
    chunked_fold_ranges(n, zero, &add, |r: std::ops::Range<usize>| r.fold(zero, |a, i| add(a, f(i))))
}

/// The fixed-chunk fold behind [`chunked_sum`], with each chunk's fold left to
/// `fold_chunk(range)`, which must fold the range in index order from `zero`: the same chunks,
/// the same order of the partial results.
/// A sum that knows some terms are `+0` may skip them and stays bitwise [`chunked_sum`]: a
/// sum from `+0` never reaches `−0` (an exact zero sum rounds to `+0`), and `a + (+0)` is `a`
/// for every other `a`.
pub fn chunked_fold_ranges<T, A, R>(n: usize, zero: T, add: A, fold_chunk: R) -> T
where
    T: Copy + Send + Sync,
    A: Fn(T, T) -> T + Sync,
    R: Fn(std::ops::Range<usize>) -> T + Sync,
{
    if n < PARALLEL_FROM {
        return fold_chunk(0..n);
    }
    let len = n.div_ceil(CHUNKS);
    let mut part = [zero; CHUNKS];
    part.par_iter_mut().enumerate().for_each(|(c, s)| {
        *s = fold_chunk(c * len..((c + 1) * len).min(n));
    });
    part.iter().fold(zero, |a, s| add(a, *s))
}

/// Sum of `f(i)` for `i in 0..n`, bitwise independent of the thread count (`chunked_fold`:
/// 64 fixed chunks, each summed in index order, the partial sums added in chunk order).
pub fn chunked_sum<F>(n: usize, f: F) -> f64
where
    F: Fn(usize) -> f64 + Sync,
{
    chunked_fold(n, 0.0, |a, b| a + b, f)
}

/// Two sums `[Σ f(i)[0], Σ f(i)[1]]` in one pass over `0..n`, each bitwise the [`chunked_sum`]
/// of its component (the same chunks, the same order): one read of data that holds both.
pub fn chunked_sum2<F>(n: usize, f: F) -> [f64; 2]
where
    F: Fn(usize) -> [f64; 2] + Sync,
{
    chunked_fold(n, [0.0; 2], |a, b| [a[0] + b[0], a[1] + b[1]], f)
}

/// Vector version of [`chunked_sum`].
pub fn chunked_sum_vec3<F>(n: usize, f: F) -> crate::math::Vec3
where
    F: Fn(usize) -> crate::math::Vec3 + Sync,
{
    chunked_fold(n, crate::math::Vec3::zeros(), |a, b| a + b, f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunked_sum_is_the_same_on_one_and_two_threads_and_close_to_the_exact_sum() {
        let n = 100_003;
        let f = |i: usize| 1.0 / (1.0 + i as f64);
        let run = |t: usize| {
            rayon::ThreadPoolBuilder::new().num_threads(t).build().map(|p| p.install(|| chunked_sum(n, f))).ok()
        };
        let (a, b) = (run(1), run(2));
        assert!(a.is_some());
        assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
        let seq = (0..n).fold(0.0, |a, i| a + f(i));
        assert!((a.unwrap_or(0.0) - seq).abs() < 1e-12 * seq);
    }

    #[test]
    fn the_paired_sum_equals_the_two_chunked_sums_bitwise() {
        for n in [10, 8191, 100_003] {
            let f0 = |i: usize| (i as f64 * 0.37).sin() * 1e3;
            let f1 = |i: usize| if i % 3 == 0 { -0.0 } else { 1.0 / (1.0 + i as f64) };
            let [a, b] = chunked_sum2(n, |i| [f0(i), f1(i)]);
            assert_eq!(a.to_bits(), chunked_sum(n, f0).to_bits(), "n = {n}");
            assert_eq!(b.to_bits(), chunked_sum(n, f1).to_bits(), "n = {n}");
        }
    }
}
