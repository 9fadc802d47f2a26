//! Internal forces: central traction plus an acoustic Riemann dissipation (method.md §3.2).
//!
//! For a pair (i, j) with `n = βᵢⱼ/|βᵢⱼ|` and the interface velocity jump `Δu`:
//!
//! `Fᵢⱼ = −(pᵢ Γᵢⱼ − pⱼ Γⱼᵢ) + ½(sᵢ Mᵢ⁻ᵀ + sⱼ Mⱼ⁻ᵀ) βᵢⱼ + Fᵢⱼᶜ + ½|βᵢⱼ| [Z_p (Δu·n) n + Z_s (Δu − (Δu·n) n)]`,
//! `Z_p = ρ̄ c_L`, `Z_s = ρ̄ c_S`.
//!
//! Both conservative parts are antisymmetric in (i, j) (momentum to round-off) and each is the
//! exact adjoint of the kinematics it is paired with, so stress power and kinetic energy
//! exchange exactly (semi-discretely):
//! * pressure: `Σᵢ uᵢ·fᵢᵖ = Σᵢ pᵢ dVᵢ/dt` with the exact `dVᵢ/dt = Σⱼ(Γᵢⱼ·uⱼ − Γⱼᵢ·uᵢ) + βᵇᵢ·uᵢ`
//!   of the geometric volumes that give `ρ = m/V` (method.md §1.4); for uniform p it is `p βᵇᵢ`;
//! * deviator: `Σᵢ uᵢ·fᵢˢ = −Σᵢ Vᵢ sᵢ : L̃ᵢ` with the corrected gradient `L̃ᵢ = Lᵢ Mᵢ⁻¹`.
//!
//! In the interior of a regular lattice `M = I`, and for smooth fields both reduce to the central
//! traction `½(σᵢ + σⱼ)βᵢⱼ`, whose phase error is second order: a plane wave lags by ≈ θ²/6
//! (θ = 2π Δx/λ; −1.8 % at 20 particles per wavelength).
//!
//! **Curvature correction** `Fᵢⱼᶜ` (MUSCL): each stress scalar q of (p, sᵢⱼ) is reconstructed
//! linearly from both sides to the pair midpoint with the corrected gradients `∇qᵢ`
//! ([`stress_gradients_into`]); the mean of the two reconstructions is `½(qᵢ + qⱼ) + cᵢⱼ` with
//! `cᵢⱼ = ¼(∇qᵢ − ∇qⱼ)·(xⱼ − xᵢ)`, clipped to `|cᵢⱼ| ≤ κ |qⱼ − qᵢ|` (κ =
//! [`super::SolverParams::curvature_clip`]), which switches it off on discontinuities and at
//! the extremum of a jump. It acts only between interior particles (both with zero free-surface
//! area Aᵇ): with the one-sided gradients of surface particles it fed energy into a free 6³
//! block's vibration (kinetic + elastic ×1.4 over 1000 steps against ×0.56 without), while
//! interior-only it changes that energy by 0.3 %. Added to both sides of the pair:
//! `Fᵢⱼᶜ = [½ cˢᵢⱼ (Mᵢ⁻ᵀ + Mⱼ⁻ᵀ) − cᵖᵢⱼ I] βᵢⱼ`, antisymmetric like the rest (momentum stays
//! exact), zero for linear fields. On a regular lattice it turns the central stress divergence
//! into `(6 sin θ − sin 2θ)/(4θ) ≈ 1 + θ²/12` times the exact one, so the wave lags only by
//! ≈ θ²/24 (measured −0.56 % at 20 ppw, tests/verification_waves.rs). It is not the adjoint of
//! the kinematics, so its power `−Fᵢⱼᶜ·(uⱼ − uᵢ)` is booked separately
//! ([`super::EnergyBook::flux_reconstruction`]); on the regular lattice it conserves the
//! modified energy `½uᵀS⁻¹u + elastic` (S symmetric positive), i.e. it oscillates, it does
//! not drift.
//!
//! `Δu` is the jump of the linearly reconstructed velocities at the pair midpoint,
//! `Δu_rec = (uⱼ − uᵢ) − ½(L̃ᵢ + L̃ⱼ)(xⱼ − xᵢ)`, used per component where it is smaller in
//! magnitude than the raw jump; otherwise the raw jump is used. Linear fields are therefore not
//! dissipated, odd–even modes (whose discrete gradient vanishes) are.
//!
//! Pass A evaluates each unique pair once (in the slot of its lower index, `−F` going to the
//! mirror slot); pass B sums each row's slots in CSR order. The same float is added and subtracted, so momentum
//! is conserved to round-off and results do not depend on the thread count.

use crate::geometry::Geometry;
use crate::math::{Mat3, SymTensor3, Vec3};
use crate::neighbours::NeighbourCsr;
use crate::par::SyncSlice;
use rayon::prelude::*;

/// Inputs of the flux evaluation (borrowed particle fields).
pub struct FluxInput<'a> {
    /// Positions (m).
    pub x: &'a [Vec3],
    /// Velocities (m/s).
    pub u: &'a [Vec3],
    /// Densities (kg/m³).
    pub rho: &'a [f64],
    /// Pressures (Pa).
    pub p: &'a [f64],
    /// Deviatoric stresses (Pa).
    pub s: &'a [SymTensor3],
    /// Corrected velocity gradients (1/s).
    pub l: &'a [Mat3],
    /// Gradient corrections Mᵢ⁻¹ (–).
    pub minv: &'a [Mat3],
    /// Longitudinal wave speed c_L (m/s).
    pub c_long: f64,
    /// Shear wave speed c_S (m/s).
    pub c_shear: f64,
    /// Use the limited linear reconstruction of the velocity jump.
    pub reconstruct: bool,
    /// Stress gradients `∇qᵢ` ([`stress_gradients_into`]) for the curvature correction of the
    /// central traction; `None` = central traction only.
    pub stress_grad: Option<&'a [StressGradient]>,
    /// Clip κ of the curvature correction: `|cᵢⱼ| ≤ κ |qⱼ − qᵢ|` (–).
    pub curvature_clip: f64,
}

/// Gradients (Pa/m) of the seven stress scalars (p, s_xx, s_yy, s_zz, s_xy, s_yz, s_xz).
pub type StressGradient = [Vec3; 7];

/// Corrected gradients of the seven stress scalars q = (p, s_xx, s_yy, s_zz, s_xy, s_yz, s_xz):
/// `∇qᵢ = Mᵢ⁻ᵀ (1/2Vᵢ) Σⱼ (qⱼ − qᵢ) βᵢⱼ`, exact for linear fields (as `L̃ᵢ` of the kinematics);
/// zero for free-surface particles (`Aᵇᵢ > 0`), which the correction leaves out.
pub fn stress_gradients_into(
    geom: &Geometry,
    nb: &NeighbourCsr,
    p: &[f64],
    s: &[SymTensor3],
    volume: &[f64],
    minv: &[Mat3],
    out: &mut Vec<StressGradient>,
) {
    out.resize(p.len(), [Vec3::zeros(); 7]);
    out.par_iter_mut().enumerate().with_min_len(64).for_each(|(i, g)| {
        if geom.boundary_area[i] > 0.0 {
            // Surface particles take no curvature correction (see the module docs).
            *g = [Vec3::zeros(); 7];
            return;
        }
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
        let t = minv[i].transpose() * (0.5 / volume[i]);
        for k in 0..7 {
            g[k] = t * acc[k];
        }
    });
}

/// Clipped curvature correction of one stress scalar at a pair midpoint:
/// `c = ¼(∇qᵢ − ∇qⱼ)·(xⱼ − xᵢ)`, limited to `|c| ≤ κ |qⱼ − qᵢ|`. `½(qᵢ + qⱼ) + c` is the mean
/// of the two linear reconstructions at the midpoint; the clip switches it off where the field
/// is not smooth on the pair's scale (extrema of the jump, discontinuities).
#[inline]
fn curvature(gi: &Vec3, gj: &Vec3, r: &Vec3, qi: f64, qj: f64, clip: f64) -> f64 {
    let c = 0.25 * (gi - gj).dot(r);
    let lim = clip * (qj - qi).abs();
    c.clamp(-lim, lim)
}

/// Curvature correction of the traction of pair (i, j) with `βᵢⱼ = b`:
/// `Fᵢⱼᶜ = [½ cˢᵢⱼ (Mᵢ⁻ᵀ + Mⱼ⁻ᵀ) − cᵖᵢⱼ I] βᵢⱼ`, each c from [`curvature`].
#[inline]
fn curvature_force(inp: &FluxInput<'_>, gs: &[StressGradient], i: usize, j: usize, b: &Vec3) -> Vec3 {
    let r = inp.x[j] - inp.x[i];
    let (gi, gj) = (&gs[i], &gs[j]);
    let kap = inp.curvature_clip;
    let cp = curvature(&gi[0], &gj[0], &r, inp.p[i], inp.p[j], kap);
    let (si, sj) = (&inp.s[i].0, &inp.s[j].0);
    let mut cs = [0.0; 6];
    for (k, c) in cs.iter_mut().enumerate() {
        *c = curvature(&gi[k + 1], &gj[k + 1], &r, si[k], sj[k], kap);
    }
    SymTensor3(cs).to_matrix() * ((inp.minv[i].transpose() + inp.minv[j].transpose()) * (b * 0.5)) - b * cp
}

/// Limited jump: the reconstructed jump where it is smaller than the raw one (smooth fields,
/// where it is O(Δx²) of either sign), the raw first-order jump where reconstruction would make
/// it larger (under-resolved or odd–even content).
#[inline]
fn limited(raw: f64, rec: f64) -> f64 {
    if rec.abs() <= raw.abs() {
        rec
    } else {
        raw
    }
}

/// Pass A: pair force and the power of its non-adjoint parts for every slot whose neighbour
/// index is larger: `pair_power[s] = [−F_Riemann·(uⱼ − uᵢ), −Fᶜ·(uⱼ − uᵢ)]` (W); the other
/// slots get zero power, so `Σ_s pair_power[s]` is the power of every pair once. `s_corr` is
/// scratch for the per-particle `sᵢ Mᵢ⁻ᵀ` (computed once, not once per pair).
pub fn pair_forces_into(
    inp: &FluxInput<'_>,
    geom: &Geometry,
    nb: &NeighbourCsr,
    s_corr: &mut Vec<Mat3>,
    pair_force: &mut Vec<Vec3>,
    pair_power: &mut Vec<[f64; 2]>,
) {
    let n = inp.x.len();
    s_corr.resize(n, Mat3::zeros());
    s_corr.par_iter_mut().enumerate().with_min_len(256).for_each(|(i, m)| {
        *m = inp.s[i].to_matrix() * inp.minv[i].transpose();
    });
    let s_corr = &*s_corr;
    pair_force.resize(nb.index.len(), Vec3::zeros());
    pair_power.resize(nb.index.len(), [0.0; 2]);
    let pf = SyncSlice::new(pair_force);
    let pp = SyncSlice::new(pair_power);
    (0..n).into_par_iter().with_min_len(64).for_each(|i| {
        let si = s_corr[i];
        for s in nb.range(i) {
            let j = nb.index[s] as usize;
            if j < i {
                // The pair is booked in j's row; a lower slot must not keep the power of
                // another pair from before the neighbour list was rewritten.
                // SAFETY: slot s belongs to particle i's row only.
                unsafe { pp.write(s, [0.0; 2]) };
                continue;
            }
            let g_ij = geom.gamma_in[s];
            let g_ji = geom.gamma_on[s];
            let b = g_ij - g_ji;
            let bn = b.norm();
            let sj = s_corr[j];
            let mut f = (si + sj) * b * 0.5 - (g_ij * inp.p[i] - g_ji * inp.p[j]);
            let du_raw = inp.u[j] - inp.u[i];
            let mut power = [0.0; 2];
            let interior = geom.boundary_area[i] == 0.0 && geom.boundary_area[j] == 0.0;
            if let Some(gs) = inp.stress_grad.filter(|_| interior) {
                let fr = curvature_force(inp, gs, i, j, &b);
                f += fr;
                power[1] = -fr.dot(&du_raw);
            }
            if bn > 0.0 {
                let nrm = b / bn;
                let du = if inp.reconstruct {
                    let rec = du_raw - (inp.l[i] + inp.l[j]) * (inp.x[j] - inp.x[i]) * 0.5;
                    Vec3::new(limited(du_raw.x, rec.x), limited(du_raw.y, rec.y), limited(du_raw.z, rec.z))
                } else {
                    du_raw
                };
                let rho = 0.5 * (inp.rho[i] + inp.rho[j]);
                let dun = du.dot(&nrm);
                let fd = (nrm * (dun * inp.c_long) + (du - nrm * dun) * inp.c_shear) * (0.5 * bn * rho);
                f += fd;
                // Work done by the dissipative force per unit time: Fd·uᵢ − Fd·uⱼ.
                power[0] = -fd.dot(&du_raw);
            }
            // SAFETY: slot s belongs to particle i's row only, and its mirror (j's lower slot)
            // is written by this pair alone (row j skips its lower slots).
            unsafe {
                pf.write(s, f);
                pf.write(nb.mirror[s] as usize, -f);
                pp.write(s, power);
            }
        }
    });
}

/// Pass B: internal force per particle, `fᵢ = Σ_{j>i} F[s] − Σ_{j<i} F[mirror s]` (N), summed
/// over the row in slot order; pass A stored `−F` in the lower slots, and `a + (−F)` is `a − F`
/// bitwise.
pub fn gather_forces_into(nb: &NeighbourCsr, pair_force: &[Vec3], out: &mut [Vec3]) {
    out.par_iter_mut().enumerate().with_min_len(64).for_each(|(i, f)| {
        let mut acc = Vec3::zeros();
        for s in nb.range(i) {
            acc += pair_force[s];
        }
        *f = acc;
    });
}

/// Scratch of the flux stage: stress gradients per particle, `sᵢ Mᵢ⁻ᵀ`, and the pair forces
/// and powers per neighbour slot.
#[derive(Debug, Default)]
pub struct FluxScratch {
    pub(super) stress_grad: Vec<StressGradient>,
    pub(super) s_corr: Vec<Mat3>,
    pub(super) pair_force: Vec<Vec3>,
    pub(super) pair_power: Vec<[f64; 2]>,
}

/// Options of the flux evaluation (from [`super::SolverParams`] and the material).
#[derive(Clone, Copy, Debug)]
pub struct FluxOptions {
    /// Longitudinal wave speed c_L (m/s).
    pub c_long: f64,
    /// Shear wave speed c_S (m/s).
    pub c_shear: f64,
    /// Use the limited linear reconstruction of the velocity jump.
    pub reconstruct: bool,
    /// Clip κ of the curvature correction (0 = central traction only).
    pub curvature_clip: f64,
}

/// Flux stage of a step: the internal force `fᵢ = Σⱼ Fᵢⱼ` of every particle into `force` (N),
/// from the stress gradients (when κ > 0), pass A and pass B. Returns the powers
/// `[Σ_s −F_Riemann·Δu, Σ_s −Fᶜ·Δu]` (W) of all pairs, summed in a fixed order.
#[allow(clippy::too_many_arguments)]
pub fn internal_forces_into(
    geom: &Geometry,
    nb: &NeighbourCsr,
    p: &crate::particles::Particles,
    l: &[Mat3],
    minv: &[Mat3],
    opts: FluxOptions,
    scratch: &mut FluxScratch,
    force: &mut Vec<Vec3>,
) -> [f64; 2] {
    let kap = opts.curvature_clip;
    if kap > 0.0 {
        stress_gradients_into(geom, nb, &p.pressure, &p.stress_dev, &p.volume, minv, &mut scratch.stress_grad);
    }
    let inp = FluxInput {
        x: &p.position,
        u: &p.velocity,
        rho: &p.density,
        p: &p.pressure,
        s: &p.stress_dev,
        l,
        minv,
        c_long: opts.c_long,
        c_shear: opts.c_shear,
        reconstruct: opts.reconstruct,
        stress_grad: if kap > 0.0 { Some(&scratch.stress_grad) } else { None },
        curvature_clip: kap,
    };
    pair_forces_into(&inp, geom, nb, &mut scratch.s_corr, &mut scratch.pair_force, &mut scratch.pair_power);
    force.resize(p.len(), Vec3::zeros());
    gather_forces_into(nb, &scratch.pair_force, force);
    let pw = &scratch.pair_power;
    [crate::par::chunked_sum(pw.len(), |s| pw[s][0]), crate::par::chunked_sum(pw.len(), |s| pw[s][1])]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curvature_correction_vanishes_for_linear_fields_and_is_quarter_curvature_for_quadratics() {
        let (xi, xj) = (Vec3::new(1.0, 2.0, 0.5), Vec3::new(1.5, 2.0, 0.5));
        let r = xj - xi;
        // q = 3 + 2x − y: equal gradients, no correction.
        let g = Vec3::new(2.0, -1.0, 0.0);
        assert_eq!(curvature(&g, &g, &r, 3.0 + 2.0 - 2.0, 3.0 + 3.0 - 2.0, 1.0), 0.0);
        // q = x²: ∇q = 2x, c = ¼(2xᵢ − 2xⱼ)Δx = −½Δx² = −¼ q'' Δx².
        let (gi, gj) = (Vec3::new(2.0 * xi.x, 0.0, 0.0), Vec3::new(2.0 * xj.x, 0.0, 0.0));
        let c = curvature(&gi, &gj, &r, xi.x * xi.x, xj.x * xj.x, 1.0);
        assert!((c + 0.5 * 0.25).abs() < 1e-15, "c = {c}");
    }

    #[test]
    fn curvature_correction_is_clipped_beside_a_jump() {
        // A step between i and j seen from the pair (i−1, i): equal values, gradient 0 at i−1
        // and ½/Δx at i (central difference across the step) — no correction may appear.
        let r = Vec3::new(1.0, 0.0, 0.0);
        let (g_left, g_i) = (Vec3::zeros(), Vec3::new(0.5, 0.0, 0.0));
        assert_eq!(curvature(&g_left, &g_i, &r, 0.0, 0.0, 1.0), 0.0);
        // Otherwise limited to κ|qⱼ − qᵢ|.
        let c = curvature(&Vec3::new(4.0, 0.0, 0.0), &Vec3::zeros(), &r, 0.0, 0.1, 1.0);
        assert_eq!(c, 0.1);
        assert_eq!(curvature(&Vec3::new(4.0, 0.0, 0.0), &Vec3::zeros(), &r, 0.0, 0.1, 0.5), 0.05);
    }
}
