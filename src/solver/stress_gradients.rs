//! Corrected gradients of the seven stress scalars, the input of the fluxes' curvature
//! correction ([`super::fluxes`]):
//!
//! `∇qᵢ = Mᵢ⁻ᵀ (1/2Vᵢ) Σⱼ (qⱼ − qᵢ) βᵢⱼ`, q = (p, s_xx, s_yy, s_zz, s_xy, s_yz, s_xz),
//!
//! exact for linear fields (as `L̃ᵢ` of the kinematics), zero for free-surface particles
//! (`Aᵇᵢ > 0`), which the correction leaves out. Where the CPU has AVX2 a row's 21 products per
//! slot go through [`avx::row_sums`] in seven vector operations: each entry is the same product
//! added to the same running sum in slot order, so the bits are those of [`row_sums`].

use super::lanes_available;
use crate::geometry::Geometry;
use crate::math::{Mat3, SymTensor3, Vec3};
use crate::neighbours::NeighbourCsr;
use rayon::prelude::*;

/// Gradients (Pa/m) of the seven stress scalars (p, s_xx, s_yy, s_zz, s_xy, s_yz, s_xz).
pub type StressGradient = [Vec3; 7];

/// The stress gradients `∇qᵢ` (module docs) of every particle into `out`.
pub fn stress_gradients_into(
    geom: &Geometry,
    nb: &NeighbourCsr,
    p: &[f64],
    s: &[SymTensor3],
    volume: &[f64],
    minv: &[Mat3],
    out: &mut Vec<StressGradient>,
) {
    stress_gradient_rows_into(geom, nb, p, s, volume, minv, p.len(), out);
}

/// [`stress_gradients_into`] for rows `0..rows` only (the others keep their values).
#[allow(clippy::too_many_arguments)]
pub(super) fn stress_gradient_rows_into(
    geom: &Geometry,
    nb: &NeighbourCsr,
    p: &[f64],
    s: &[SymTensor3],
    volume: &[f64],
    minv: &[Mat3],
    rows: usize,
    out: &mut Vec<StressGradient>,
) {
    let avx2 = lanes_available();
    out.resize(p.len(), [Vec3::zeros(); 7]);
    out[..rows].par_iter_mut().enumerate().with_min_len(64).with_max_len(crate::par::MAX_ROWS_PER_JOB).for_each(
        |(i, g)| {
            if geom.boundary_area[i] > 0.0 {
                // Surface particles take no curvature correction (see the fluxes' module docs).
                *g = [Vec3::zeros(); 7];
                return;
            }
            let acc = match avx2 {
                // SAFETY: lanes_available() checked the CPU.
                #[cfg(target_arch = "x86_64")]
                true => unsafe { avx::row_sums(geom, nb, p, s, i) },
                _ => row_sums(geom, nb, p, s, i),
            };
            let t = minv[i].transpose() * (0.5 / volume[i]);
            for k in 0..7 {
                g[k] = t * acc[k];
            }
        },
    );
}

/// Row `i`'s sums `Σⱼ (qⱼ − qᵢ) βᵢⱼ` of the seven scalars, in slot order from zero.
#[inline]
fn row_sums(geom: &Geometry, nb: &NeighbourCsr, p: &[f64], s: &[SymTensor3], i: usize) -> [Vec3; 7] {
    let mut acc = [Vec3::zeros(); 7];
    let (pi, si) = (p[i], &s[i].0);
    for sl in nb.range(i) {
        let j = nb.index[sl] as usize;
        let b = geom.beta(nb, sl);
        acc[0] += b * (p[j] - pi);
        let sj = &s[j].0;
        for k in 0..6 {
            acc[k + 1] += b * (sj[k] - si[k]);
        }
    }
    acc
}

/// [`row_sums`] in AVX2 vectors: `Σ β (pⱼ − pᵢ)` as one vector of the three components, and
/// for each component c of β the six deviator sums `Σ β_c (sⱼ − sᵢ)` in a four- and a
/// two-lane vector. `b * d` of the scalar loop is `b_c · d` per component, the same product.
#[cfg(target_arch = "x86_64")]
mod avx {
    use super::super::load3;
    use super::{Geometry, NeighbourCsr, SymTensor3, Vec3};
    use std::arch::x86_64::*;

    /// See [`super::row_sums`].
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn row_sums(
        geom: &Geometry,
        nb: &NeighbourCsr,
        p: &[f64],
        s: &[SymTensor3],
        i: usize,
    ) -> [Vec3; 7] {
        let (si_lo, si_hi) = lo_hi(&s[i]);
        let pi = _mm256_set1_pd(p[i]);
        let mut acc_p = _mm256_setzero_pd();
        let mut acc_lo = [_mm256_setzero_pd(); 3];
        let mut acc_hi = [_mm_setzero_pd(); 3];
        for sl in nb.range(i) {
            let j = nb.index[sl] as usize;
            debug_assert!(
                geom.gamma_in[sl] == geom.gamma_on[nb.mirror[sl] as usize],
                "gamma_in out of step at slot {sl}"
            );
            let (gin, gon) = (&geom.gamma_in[sl], &geom.gamma_on[sl]);
            let b = _mm256_sub_pd(load3(gin), load3(gon));
            acc_p = _mm256_add_pd(acc_p, _mm256_mul_pd(b, _mm256_sub_pd(_mm256_set1_pd(p[j]), pi)));
            let (sj_lo, sj_hi) = lo_hi(&s[j]);
            let (d_lo, d_hi) = (_mm256_sub_pd(sj_lo, si_lo), _mm_sub_pd(sj_hi, si_hi));
            for c in 0..3 {
                // β_c in every lane: the same difference Γᵢⱼ,c − Γⱼᵢ,c as lane c of `b`.
                let bc = _mm256_sub_pd(_mm256_set1_pd(gin[c]), _mm256_set1_pd(gon[c]));
                acc_lo[c] = _mm256_add_pd(acc_lo[c], _mm256_mul_pd(bc, d_lo));
                acc_hi[c] = _mm_add_pd(acc_hi[c], _mm_mul_pd(_mm256_castpd256_pd128(bc), d_hi));
            }
        }
        let mut e_p = [0.0; 4];
        let mut e = [[0.0; 6]; 3];
        // SAFETY: e_p holds four f64, each e[c] six (lanes 0–3 and 4–5).
        unsafe {
            _mm256_storeu_pd(e_p.as_mut_ptr(), acc_p);
            for c in 0..3 {
                _mm256_storeu_pd(e[c].as_mut_ptr(), acc_lo[c]);
                _mm_storeu_pd(e[c].as_mut_ptr().add(4), acc_hi[c]);
            }
        }
        let mut out = [Vec3::new(e_p[0], e_p[1], e_p[2]); 7];
        for (k, g) in out.iter_mut().enumerate().skip(1) {
            *g = Vec3::new(e[0][k - 1], e[1][k - 1], e[2][k - 1]);
        }
        out
    }

    #[inline]
    #[target_feature(enable = "avx2")]
    fn lo_hi(t: &SymTensor3) -> (__m256d, __m128d) {
        // SAFETY: `t.0` holds six f64, read as lanes 0–3 and 4–5.
        unsafe { (_mm256_loadu_pd(t.0.as_ptr()), _mm_loadu_pd(t.0.as_ptr().add(4))) }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::super::test_graphs::{graph_with_gamma, signed_value};
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The AVX2 row sums equal the scalar ones bit for bit: every row of a 19-particle graph
    /// with random pressures, deviators and Γ, exact and signed zeros among them.
    #[test]
    #[cfg(target_arch = "x86_64")]
    fn lane_stress_gradient_sums_equal_the_scalar_sums_bitwise() {
        if !lanes_available() {
            return;
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let n: usize = 19;
        let p: Vec<f64> = (0..n).map(|_| signed_value(&mut rng, 1e9)).collect();
        let s: Vec<SymTensor3> =
            (0..n).map(|_| SymTensor3(std::array::from_fn(|_| signed_value(&mut rng, 1e8)))).collect();
        let (nb, geom) = graph_with_gamma(&mut rng, n, |i, j| (i + j) % 5 != 0 && (i * j) % 7 != 3, 1e-10);
        let bits = |g: [Vec3; 7]| g.iter().flat_map(|v| [v.x, v.y, v.z]).map(f64::to_bits).collect::<Vec<u64>>();
        let mut nonzero = false;
        for i in 0..n {
            let scalar = row_sums(&geom, &nb, &p, &s, i);
            nonzero |= scalar.iter().any(|g| g.norm() > 0.0);
            // SAFETY: lanes_available() checked the CPU.
            let lanes = unsafe { avx::row_sums(&geom, &nb, &p, &s, i) };
            assert_eq!(bits(lanes), bits(scalar), "row {i}");
        }
        assert!(nonzero, "nothing summed");
    }

    /// The gradients are exact for linear fields whatever the β (random here, on random
    /// positions), with `Mᵢ⁻¹` built from the same β: q = q₀ + g·x gives ∇q = g for each scalar.
    #[test]
    fn stress_gradients_are_exact_for_linear_fields() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let n: usize = 12;
        let x: Vec<Vec3> = (0..n).map(|_| Vec3::new(rng.random(), rng.random(), rng.random())).collect();
        let mut nb = NeighbourCsr { ptr: vec![0], ..Default::default() };
        for i in 0..n {
            nb.index.extend((0..n).filter(|&j| j != i).map(|j| j as u32));
            nb.ptr.push(nb.index.len() as u32);
        }
        nb.compute_mirror();
        let mut geom = Geometry::default();
        geom.gamma_on = (0..nb.index.len()).map(|_| Vec3::new(rng.random(), rng.random(), rng.random())).collect();
        geom.gamma_in = (0..nb.index.len()).map(|k| geom.gamma_on[nb.mirror[k] as usize]).collect();
        geom.boundary_area = vec![0.0; n];
        let volume = vec![0.7; n];
        // Mᵢ = (1/2Vᵢ) Σⱼ (xⱼ − xᵢ) ⊗ βᵢⱼ; ∇q = Mᵢ⁻ᵀ (1/2Vᵢ) Σ (qⱼ − qᵢ) β is exact for linear q.
        let minv: Vec<Mat3> = (0..n)
            .map(|i| {
                let m: Mat3 =
                    nb.range(i).map(|sl| (x[nb.index[sl] as usize] - x[i]) * geom.beta(&nb, sl).transpose()).sum();
                (m * (0.5 / volume[i])).try_inverse().unwrap()
            })
            .collect();
        let grads: [Vec3; 7] = std::array::from_fn(|k| Vec3::new(1.0 + k as f64, -2.0 * k as f64, 0.5));
        let q = |k: usize, xi: &Vec3| 3.0 + grads[k].dot(xi);
        let p: Vec<f64> = x.iter().map(|xi| q(0, xi)).collect();
        let s: Vec<SymTensor3> = x.iter().map(|xi| SymTensor3(std::array::from_fn(|k| q(k + 1, xi)))).collect();
        let mut out = Vec::new();
        stress_gradients_into(&geom, &nb, &p, &s, &volume, &minv, &mut out);
        for (i, g) in out.iter().enumerate() {
            for k in 0..7 {
                assert!(
                    (g[k] - grads[k]).norm() < 1e-9 * grads[k].norm(),
                    "particle {i}, scalar {k}: {} vs {}",
                    g[k],
                    grads[k]
                );
            }
        }
    }
}
