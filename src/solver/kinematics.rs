//! Velocity gradient and moment matrix from the interaction vectors (method.md §4.1).
//!
//! `Lᵢ = (1/2Vᵢ) Σⱼ (uⱼ − uᵢ) ⊗ βᵢⱼ` (difference form: exact for constant fields by closure,
//! correct at free surfaces where `u_b = uᵢ`), `Mᵢ = (1/2Vᵢ) Σⱼ (xⱼ − xᵢ) ⊗ βᵢⱼ`, and the
//! first-order corrected gradient `L̃ᵢ = Lᵢ Mᵢ⁻¹`, exact for linear velocity fields. The
//! momentum flux uses the matching corrected pair vectors (see [`super::fluxes`]), which keeps
//! it antisymmetric (momentum) and paired with this gradient (energy).

use super::lanes_available;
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
    let rows = 0..out.len();
    match volume_step {
        Some(dt) => gradients::<true>(geom, nb, x, u, volume, rows, dt, min_det, out, minv),
        None => gradients::<false>(geom, nb, x, u, volume, rows, 0.0, min_det, out, minv),
    }
}

/// [`velocity_gradient_into`] for the rows `rows` only (one level's rows in a multi-rate
/// substep, [`super::multirate`]) with the velocity field `u` (that level's mean velocities
/// over its step), the volumes advanced by `dt` (the level's step) when `advance`; the other
/// rows keep their values.
#[allow(clippy::too_many_arguments)]
pub(super) fn velocity_gradient_rows_into(
    geom: &Geometry,
    nb: &NeighbourCsr,
    x: &[Vec3],
    u: &[Vec3],
    volume: &mut [f64],
    rows: std::ops::Range<usize>,
    advance: bool,
    dt: f64,
    min_det: f64,
    out: &mut [Mat3],
    minv: &mut [Mat3],
) {
    match advance {
        true => gradients::<true>(geom, nb, x, u, volume, rows, dt, min_det, out, minv),
        false => gradients::<false>(geom, nb, x, u, volume, rows, dt, min_det, out, minv),
    }
}

/// The gradients of the rows `rows`, with the volume update `Vᵢ ← Vᵢ + Δt dVᵢ/dt` when `ADVANCE`.
#[allow(clippy::too_many_arguments)]
fn gradients<const ADVANCE: bool>(
    geom: &Geometry,
    nb: &NeighbourCsr,
    x: &[Vec3],
    u: &[Vec3],
    volume: &mut [f64],
    rows: std::ops::Range<usize>,
    dt: f64,
    min_det: f64,
    out: &mut [Mat3],
    minv: &mut [Mat3],
) {
    let avx2 = lanes_available();
    let first = rows.start;
    let (out, minv, volume) = (&mut out[rows.clone()], &mut minv[rows.clone()], &mut volume[rows]);
    out.par_iter_mut()
        .zip(minv.par_iter_mut())
        .zip(volume.par_iter_mut())
        .enumerate()
        .with_max_len(crate::par::MAX_ROWS_PER_JOB)
        .for_each(|(k, ((l, mi_out), vol))| {
            let i = first + k;
            let (mut lu, mut m, rate) = match avx2 {
                // SAFETY: lanes_available() checked the CPU.
                #[cfg(target_arch = "x86_64")]
                true => unsafe { avx::row_sums::<ADVANCE>(geom, nb, x, u, i) },
                _ => row_sums::<ADVANCE>(geom, nb, x, u, i),
            };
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
        });
}

/// Row `i`'s sums `Σⱼ (uⱼ − uᵢ) ⊗ βᵢⱼ` and `Σⱼ (xⱼ − xᵢ) ⊗ βᵢⱼ` in slot order (from zero), and
/// with `ADVANCE` the volume rate `βᵇᵢ·uᵢ + Σⱼ(Γᵢⱼ·uⱼ − Γⱼᵢ·uᵢ)` in
/// [`Geometry::volume_rate_into`]'s order.
#[inline]
fn row_sums<const ADVANCE: bool>(
    geom: &Geometry,
    nb: &NeighbourCsr,
    x: &[Vec3],
    u: &[Vec3],
    i: usize,
) -> (Mat3, Mat3, f64) {
    let mut lu = Mat3::zeros();
    let mut m = Mat3::zeros();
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
    (lu, m, rate)
}

/// [`row_sums`] with the 18 products of a slot in five AVX2 vectors: each entry is the same
/// product added to the same running sum in slot order, so the bits are the scalar ones.
#[cfg(target_arch = "x86_64")]
mod avx {
    use super::super::load3;
    use super::{Geometry, Mat3, NeighbourCsr, Vec3};
    use std::arch::x86_64::*;

    /// `Γᵢⱼ·uⱼ − Γⱼᵢ·uᵢ` (`Geometry::volume_rate_slot`) from the three-lane vectors: each dot
    /// product `(a₀b₀ + a₁b₁) + a₂b₂` in the scalar order. Lane 3 of the products is set to −0,
    /// which leaves any sum unchanged (`x + (−0) = x`, signed zeros included), so the pairwise
    /// horizontal add gives `a₀b₀ + a₁b₁` and `a₂b₂` exactly.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn volume_rate_term(g_in: __m256d, uj: __m256d, g_on: __m256d, ui: __m256d) -> f64 {
        let minus_zero = _mm256_set1_pd(-0.0);
        let pj = _mm256_blend_pd::<0b1000>(_mm256_mul_pd(g_in, uj), minus_zero);
        let pi = _mm256_blend_pd::<0b1000>(_mm256_mul_pd(g_on, ui), minus_zero);
        // (a₀b₀ + a₁b₁, c₀d₀ + c₁d₁, a₂b₂, c₂d₂), then (Γᵢⱼ·uⱼ, Γⱼᵢ·uᵢ).
        let h = _mm256_hadd_pd(pj, pi);
        let dots = _mm_add_pd(_mm256_castpd256_pd128(h), _mm256_extractf128_pd::<1>(h));
        _mm_cvtsd_f64(_mm_sub_sd(dots, _mm_unpackhi_pd(dots, dots)))
    }

    /// See [`super::row_sums`]; the products in row-major order of `lu` then `m`:
    /// entry `3r + c` of `lu` is `Δu_r β_c`, entry `9 + 3r + c` is `Δx_r β_c`.
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn row_sums<const ADVANCE: bool>(
        geom: &Geometry,
        nb: &NeighbourCsr,
        x: &[Vec3],
        u: &[Vec3],
        i: usize,
    ) -> (Mat3, Mat3, f64) {
        let mut acc = [_mm256_setzero_pd(); 5];
        let mut rate = if ADVANCE { geom.volume_rate_boundary(i, &u[i]) } else { 0.0 };
        let (ui, xi) = (load3(&u[i]), load3(&x[i]));
        for s in nb.range(i) {
            let j = nb.index[s] as usize;
            debug_assert!(geom.gamma_in[s] == geom.gamma_on[nb.mirror[s] as usize], "gamma_in out of step at slot {s}");
            let (g_in, g_on, uj) = (load3(&geom.gamma_in[s]), load3(&geom.gamma_on[s]), load3(&u[j]));
            if ADVANCE {
                rate += volume_rate_term(g_in, uj, g_on, ui);
            }
            let b = _mm256_sub_pd(g_in, g_on);
            let du = _mm256_sub_pd(uj, ui);
            let dx = _mm256_sub_pd(load3(&x[j]), xi);
            // β in the column patterns (0 1 2 0), (1 2 0 1), (2 0 1 2) of the five vectors.
            let b0 = _mm256_permute4x64_pd::<0b00_10_01_00>(b);
            let b1 = _mm256_permute4x64_pd::<0b01_00_10_01>(b);
            let b2 = _mm256_permute4x64_pd::<0b10_01_00_10>(b);
            // Rows: (u0 u0 u0 u1), (u1 u1 u2 u2), (u2 x0 x0 x0), (x1 x1 x1 x2), (x2 x2 . .).
            let r0 = _mm256_permute4x64_pd::<0b01_00_00_00>(du);
            let r1 = _mm256_permute4x64_pd::<0b10_10_01_01>(du);
            let r2 = _mm256_blend_pd::<0b1110>(
                _mm256_permute4x64_pd::<0b10_10_10_10>(du),
                _mm256_permute4x64_pd::<0b00_00_00_00>(dx),
            );
            let r3 = _mm256_permute4x64_pd::<0b10_01_01_01>(dx);
            let r4 = _mm256_permute4x64_pd::<0b10_10_10_10>(dx);
            acc[0] = _mm256_add_pd(acc[0], _mm256_mul_pd(r0, b0));
            acc[1] = _mm256_add_pd(acc[1], _mm256_mul_pd(r1, b1));
            acc[2] = _mm256_add_pd(acc[2], _mm256_mul_pd(r2, b2));
            acc[3] = _mm256_add_pd(acc[3], _mm256_mul_pd(r3, b0));
            acc[4] = _mm256_add_pd(acc[4], _mm256_mul_pd(r4, b1));
        }
        let mut e = [0.0; 20];
        for (k, a) in acc.iter().enumerate() {
            // SAFETY: e holds 20 f64, 4k + 4 ≤ 20.
            unsafe { _mm256_storeu_pd(e.as_mut_ptr().add(4 * k), *a) };
        }
        let lu = Mat3::new(e[0], e[1], e[2], e[3], e[4], e[5], e[6], e[7], e[8]);
        let m = Mat3::new(e[9], e[10], e[11], e[12], e[13], e[14], e[15], e[16], e[17]);
        (lu, m, rate)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::super::test_graphs::{graph_with_gamma, signed_vec3};
    use super::*;
    use rand::SeedableRng;

    /// The AVX2 row sums equal the scalar ones bit for bit (every row of a 17-particle graph
    /// with random positions, velocities and Γ, zeros and signed zeros among them), with and
    /// without the volume rate.
    #[test]
    #[cfg(target_arch = "x86_64")]
    fn lane_row_sums_equal_the_scalar_sums_bitwise() {
        if !lanes_available() {
            return;
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let n: usize = 17;
        let x: Vec<Vec3> = (0..n).map(|_| signed_vec3(&mut rng, 1e-5)).collect();
        let u: Vec<Vec3> = (0..n).map(|_| signed_vec3(&mut rng, 30.0)).collect();
        let (nb, mut geom) = graph_with_gamma(&mut rng, n, |i, j| (i + j) % 3 != 0, 1e-10);
        geom.boundary_vector = (0..n).map(|_| signed_vec3(&mut rng, 1e-10)).collect();
        let bits = |(a, b, r): (Mat3, Mat3, f64)| {
            a.iter().chain(b.iter()).map(|v| v.to_bits()).chain([r.to_bits()]).collect::<Vec<u64>>()
        };
        for i in 0..n {
            // SAFETY: lanes_available() checked the CPU.
            let lanes = unsafe { avx::row_sums::<true>(&geom, &nb, &x, &u, i) };
            assert_eq!(bits(lanes), bits(row_sums::<true>(&geom, &nb, &x, &u, i)), "row {i}");
            let lanes = unsafe { avx::row_sums::<false>(&geom, &nb, &x, &u, i) };
            assert_eq!(bits(lanes), bits(row_sums::<false>(&geom, &nb, &x, &u, i)), "row {i}");
        }
    }
}
