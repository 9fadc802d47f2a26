//! Velocity gradient and moment matrix from the interaction vectors (method.md §4.1).
//!
//! `Lᵢ = (1/2Vᵢ) Σⱼ (uⱼ − uᵢ) ⊗ βᵢⱼ` (difference form: exact for constant fields by closure,
//! correct at free surfaces where `u_b = uᵢ`), `Mᵢ = (1/2Vᵢ) Σⱼ (xⱼ − xᵢ) ⊗ βᵢⱼ`, and the
//! first-order corrected gradient `L̃ᵢ = Lᵢ Mᵢ⁻¹`, exact for linear velocity fields. The
//! corrected gradient enters only the constitutive update and the flux reconstruction; the
//! momentum flux itself stays uncorrected so it is conservative.

use crate::geometry::Geometry;
use crate::math::{Mat3, Vec3};
use crate::neighbours::NeighbourCsr;
use rayon::prelude::*;

/// Corrected velocity gradients into `out` (1/s). `min_det` guards Mᵢ⁻¹: where
/// `det Mᵢ < min_det` (sparse free-surface particles) the uncorrected gradient is used.
pub fn velocity_gradient_into(
    geom: &Geometry,
    nb: &NeighbourCsr,
    x: &[Vec3],
    u: &[Vec3],
    volume: &[f64],
    min_det: f64,
    out: &mut [Mat3],
) {
    out.par_iter_mut().enumerate().for_each(|(i, l)| {
        let mut lu = Mat3::zeros();
        let mut m = Mat3::zeros();
        for s in nb.range(i) {
            let j = nb.index[s] as usize;
            let b = geom.beta(nb, s);
            lu += (u[j] - u[i]) * b.transpose();
            m += (x[j] - x[i]) * b.transpose();
        }
        let inv2v = 0.5 / volume[i];
        lu *= inv2v;
        m *= inv2v;
        *l = if m.determinant() >= min_det {
            match m.try_inverse() {
                Some(mi) => lu * mi,
                None => lu,
            }
        } else {
            lu
        };
    });
}
