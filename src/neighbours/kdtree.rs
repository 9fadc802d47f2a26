//! kiddo k-d tree wrapper: an independent oracle for the cell list (the only file that
//! imports kiddo). Uses `ImmutableKdTree`, which accepts the many equal coordinates of a
//! regular lattice (the mutable tree panics on them, kiddo issues #158/#475).

use super::NeighbourCsr;
use crate::math::Vec3;
use kiddo::immutable::float::kdtree::ImmutableKdTree;
use kiddo::SquaredEuclidean;

/// All pairs with `|x_i − x_j| < h_i + h_j + skin` found by kd-tree ball queries of radius
/// `h_i + h_max + skin` and filtered exactly; rows ascending, with mirrors.
pub fn pairs_within(positions: &[Vec3], radii: &[f64], skin: f64) -> NeighbourCsr {
    let pts: Vec<[f64; 3]> = positions.iter().map(|p| [p.x, p.y, p.z]).collect();
    let tree: ImmutableKdTree<f64, u64, 3, 32> = ImmutableKdTree::new_from_slice(&pts);
    let h_max = radii.iter().cloned().fold(0.0, f64::max);
    let mut out = NeighbourCsr { ptr: vec![0], ..Default::default() };
    let mut row = Vec::new();
    for (i, p) in pts.iter().enumerate() {
        let r = radii[i] + h_max + skin;
        row.clear();
        for nb in tree.within_unsorted::<SquaredEuclidean>(p, r * r) {
            let j = nb.item as usize;
            if j != i && (positions[i] - positions[j]).norm() < radii[i] + radii[j] + skin {
                row.push(j as u32);
            }
        }
        row.sort_unstable();
        out.index.extend_from_slice(&row);
        out.ptr.push(out.index.len() as u32);
    }
    out.compute_mirror();
    out
}
