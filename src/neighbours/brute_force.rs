//! O(N²) reference neighbour search, always compiled, for tests and benchmarks.

use super::NeighbourCsr;
use crate::math::Vec3;

/// All pairs with `|x_i − x_j| < h_i + h_j + skin`, rows ascending, with mirrors.
#[doc(hidden)]
pub fn pairs_within(positions: &[Vec3], radii: &[f64], skin: f64) -> NeighbourCsr {
    let n = positions.len();
    let mut out = NeighbourCsr { ptr: vec![0], ..Default::default() };
    for i in 0..n {
        for j in 0..n {
            if i != j && (positions[i] - positions[j]).norm() < radii[i] + radii[j] + skin {
                out.index.push(j as u32);
            }
        }
        out.ptr.push(out.index.len() as u32);
    }
    out.compute_mirror();
    out
}
