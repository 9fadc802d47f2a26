//! Velocity gradient and moment matrix from the interaction vectors (method.md §4.1).
//!
//! `Lᵢ = (1/2Vᵢ) Σⱼ (uⱼ − uᵢ) ⊗ βᵢⱼ` (difference form: exact for constant fields by closure,
//! correct at free surfaces where `u_b = uᵢ`), `Mᵢ = (1/2Vᵢ) Σⱼ (xⱼ − xᵢ) ⊗ βᵢⱼ`, and the
//! first-order corrected gradient `L̃ᵢ = Lᵢ Mᵢ⁻¹`, exact for linear velocity fields. The
//! momentum flux uses the matching corrected pair vectors (see [`super::fluxes`]), which keeps
//! it antisymmetric (momentum) and paired with this gradient (energy).

use crate::geometry::Geometry;
use crate::math::{Mat3, Vec3};
use crate::neighbours::NeighbourCsr;
use rayon::prelude::*;

/// Corrected velocity gradients into `out` (1/s) and the correction `Mᵢ⁻¹` into `minv`.
/// `min_det` guards Mᵢ⁻¹: where `det Mᵢ < min_det` (sparse free-surface particles) the
/// uncorrected gradient is used (`Mᵢ⁻¹ = I`).
///
/// `volume_step`: `Some(Δt)` when the volumes of this step are still to be advanced by the
/// amortised geometry's exact rate `dVᵢ/dt = βᵇᵢ·uᵢ + Σⱼ(Γᵢⱼ·uⱼ − Γⱼᵢ·uᵢ)`
/// ([`Geometry::volume_rate_into`]): the same pass over a row's Γ then also gives
/// `Vᵢ ← Vᵢ + Δt dVᵢ/dt` before `Vᵢ` divides the sums, bitwise what the separate rate pass and
/// update give (one read of the slot arrays instead of two). `None`: the volumes are current.
#[allow(clippy::too_many_arguments)]
pub fn velocity_gradient_into(
    geom: &Geometry,
    nb: &NeighbourCsr,
    x: &[Vec3],
    u: &[Vec3],
    volume: &mut [f64],
    volume_step: Option<f64>,
    min_det: f64,
    out: &mut [Mat3],
    minv: &mut [Mat3],
) {
    match volume_step {
        Some(dt) => gradients::<true>(geom, nb, x, u, volume, dt, min_det, out, minv),
        None => gradients::<false>(geom, nb, x, u, volume, 0.0, min_det, out, minv),
    }
}

/// [`velocity_gradient_into`], with the volume update when `ADVANCE`.
#[allow(clippy::too_many_arguments)]
fn gradients<const ADVANCE: bool>(
    geom: &Geometry,
    nb: &NeighbourCsr,
    x: &[Vec3],
    u: &[Vec3],
    volume: &mut [f64],
    dt: f64,
    min_det: f64,
    out: &mut [Mat3],
    minv: &mut [Mat3],
) {
    out.par_iter_mut().zip(minv.par_iter_mut()).zip(volume.par_iter_mut()).enumerate().for_each(
        |(i, ((l, mi_out), vol))| {
            let mut lu = Mat3::zeros();
            let mut m = Mat3::zeros();
            // The terms of Geometry::volume_rate_into, in its order.
            let mut rate = if ADVANCE { geom.volume_rate_boundary(i, &u[i]) } else { 0.0 };
            for s in nb.range(i) {
                let j = nb.index[s] as usize;
                if ADVANCE {
                    rate += geom.volume_rate_slot(s, &u[j], &u[i]);
                }
                let b = geom.beta(nb, s);
                lu += (u[j] - u[i]) * b.transpose();
                m += (x[j] - x[i]) * b.transpose();
            }
            if ADVANCE {
                *vol += dt * rate;
            }
            let inv2v = 0.5 / *vol;
            lu *= inv2v;
            m *= inv2v;
            let mi = if m.determinant() >= min_det {
                m.try_inverse().unwrap_or_else(Mat3::identity)
            } else {
                Mat3::identity()
            };
            *l = lu * mi;
            *mi_out = mi;
        },
    );
}
