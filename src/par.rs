//! Parallel-loop helpers shared by every layer.
//!
//! Loops are gathers: each task writes only the slots it owns. [`SyncSlice`] lets rayon tasks
//! write disjoint slots of one buffer without locks; [`chunked_sum`] is the fixed-order float
//! reduction that keeps results bitwise independent of the thread count.

use std::marker::PhantomData;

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

/// Sum of `f(i)` for `i in 0..n` in index order (sequential: deterministic and allocation-free;
/// the per-step reductions are a few flops per particle, far below the geometry's cost).
pub fn chunked_sum<F>(n: usize, f: F) -> f64
where
    F: Fn(usize) -> f64,
{
    (0..n).fold(0.0, |a, i| a + f(i))
}

/// Vector version of [`chunked_sum`].
pub fn chunked_sum_vec3<F>(n: usize, f: F) -> crate::math::Vec3
where
    F: Fn(usize) -> crate::math::Vec3,
{
    (0..n).fold(crate::math::Vec3::zeros(), |a, i| a + f(i))
}
