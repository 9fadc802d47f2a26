//! Internal forces: central traction plus an acoustic Riemann dissipation (method.md §3.2).
//!
//! For a pair (i, j) with `n = βᵢⱼ/|βᵢⱼ|` and the interface velocity jump `Δu`:
//!
//! `Fᵢⱼ = −(pᵢ Γᵢⱼ − pⱼ Γⱼᵢ) + ½(sᵢ Mᵢ⁻ᵀ + sⱼ Mⱼ⁻ᵀ) βᵢⱼ + ½|βᵢⱼ| [Z_p (Δu·n) n + Z_s (Δu − (Δu·n) n)]`,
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
//! traction `½(σᵢ + σⱼ)βᵢⱼ`.
//!
//! `Δu` is the jump of the linearly reconstructed velocities at the pair midpoint,
//! `Δu_rec = (uⱼ − uᵢ) − ½(L̃ᵢ + L̃ⱼ)(xⱼ − xᵢ)`, used per component where it is smaller in
//! magnitude than the raw jump; otherwise the raw jump is used. Linear fields are therefore not
//! dissipated, odd–even modes (whose discrete gradient vanishes) are.
//!
//! Pass A evaluates each unique pair once (in the slot of its lower index); pass B gathers
//! `+F` or `−F` per particle in CSR order. The same float is added and subtracted, so momentum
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

/// Pass A: pair force and dissipated power for every slot whose neighbour index is larger.
/// `s_corr` is scratch for the per-particle `sᵢ Mᵢ⁻ᵀ` (computed once, not once per pair).
pub fn pair_forces_into(
    inp: &FluxInput<'_>,
    geom: &Geometry,
    nb: &NeighbourCsr,
    s_corr: &mut Vec<Mat3>,
    pair_force: &mut Vec<Vec3>,
    pair_power: &mut Vec<f64>,
) {
    let n = inp.x.len();
    s_corr.resize(n, Mat3::zeros());
    s_corr.par_iter_mut().enumerate().with_min_len(256).for_each(|(i, m)| {
        *m = inp.s[i].to_matrix() * inp.minv[i].transpose();
    });
    let s_corr = &*s_corr;
    pair_force.resize(nb.index.len(), Vec3::zeros());
    pair_power.resize(nb.index.len(), 0.0);
    let pf = SyncSlice::new(pair_force);
    let pp = SyncSlice::new(pair_power);
    (0..n).into_par_iter().with_min_len(64).for_each(|i| {
        let si = s_corr[i];
        for s in nb.range(i) {
            let j = nb.index[s] as usize;
            if j < i {
                continue;
            }
            let g_ij = geom.gamma_on[nb.mirror[s] as usize];
            let g_ji = geom.gamma_on[s];
            let b = g_ij - g_ji;
            let bn = b.norm();
            let sj = s_corr[j];
            let mut f = (si + sj) * b * 0.5 - (g_ij * inp.p[i] - g_ji * inp.p[j]);
            let mut power = 0.0;
            if bn > 0.0 {
                let nrm = b / bn;
                let du_raw = inp.u[j] - inp.u[i];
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
                power = -fd.dot(&du_raw);
            }
            // SAFETY: slot s belongs to particle i's row only.
            unsafe {
                pf.write(s, f);
                pp.write(s, power);
            }
        }
    });
}

/// Pass B: internal force per particle, `fᵢ = Σ_{j>i} F[s] − Σ_{j<i} F[mirror s]` (N).
pub fn gather_forces_into(nb: &NeighbourCsr, pair_force: &[Vec3], out: &mut [Vec3]) {
    out.par_iter_mut().enumerate().with_min_len(64).for_each(|(i, f)| {
        let mut acc = Vec3::zeros();
        for s in nb.range(i) {
            let j = nb.index[s] as usize;
            if j > i {
                acc += pair_force[s];
            } else {
                acc -= pair_force[nb.mirror[s] as usize];
            }
        }
        *f = acc;
    });
}
