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
//! Pass A evaluates each unique pair once, into the slot of its lower index only; pass B sums
//! each row's slots in CSR order, reading a lower slot's force from its mirror and subtracting
//! it. The same float is added and subtracted, so momentum is conserved to round-off and results
//! do not depend on the thread count.

use super::multirate::MAX_CLASSES;
use super::pair_lanes::{pack, Lanes, Record};
use super::stress_gradients::stress_gradient_rows_into;
pub use super::stress_gradients::{stress_gradients_into, StressGradient};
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

/// Force `Fᵢⱼ` (N) of the pair in slot `s = (i, j)` with `j > i`, and the power of its
/// non-adjoint parts `[−F_Riemann·(uⱼ − uᵢ), −Fᶜ·(uⱼ − uᵢ)]` (W) (the module docs' formula);
/// `s_corr[i] = sᵢ Mᵢ⁻ᵀ`. [`super::pair_lanes`] evaluates four pairs at once with the same
/// operations in the same order, bitwise equal to this.
#[inline]
pub(super) fn pair_scalar(
    inp: &FluxInput<'_>,
    geom: &Geometry,
    s_corr: &[Mat3],
    i: usize,
    j: usize,
    s: usize,
) -> (Vec3, [f64; 2]) {
    let g_ij = geom.gamma_in[s];
    let g_ji = geom.gamma_on[s];
    let b = g_ij - g_ji;
    let bn = b.norm();
    let mut f = (s_corr[i] + s_corr[j]) * b * 0.5 - (g_ij * inp.p[i] - g_ji * inp.p[j]);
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
    (f, power)
}

/// Pass A: pair force and the power of its non-adjoint parts for every slot whose neighbour
/// index is larger: `pair_power[s] = [−F_Riemann·(uⱼ − uᵢ), −Fᶜ·(uⱼ − uᵢ)]` (W); the other
/// slots are not written (`upper_power_sum` sums the upper slots: the power of every pair once). `s_corr` is
/// scratch for the per-particle `sᵢ Mᵢ⁻ᵀ` (computed once, not once per pair). Where the CPU
/// has AVX2 the pairs of a row go four at a time through [`super::pair_lanes`] (bitwise
/// [`pair_scalar`]; `records` is its scratch), elsewhere one by one through [`pair_scalar`].
#[allow(clippy::too_many_arguments)]
pub(super) fn pair_forces_into(
    inp: &FluxInput<'_>,
    geom: &Geometry,
    nb: &NeighbourCsr,
    rows: usize,
    s_corr: &mut Vec<Mat3>,
    records: &mut Vec<Record>,
    pair_force: &mut Vec<Vec3>,
    pair_power: &mut Vec<[f64; 2]>,
) {
    let n = inp.x.len();
    let far = far_end(nb, rows);
    s_corr.resize(n, Mat3::zeros());
    s_corr[..far].par_iter_mut().enumerate().with_min_len(256).for_each(|(i, m)| {
        *m = inp.s[i].to_matrix() * inp.minv[i].transpose();
    });
    pair_forces_with(Lanes::detect(), inp, geom, nb, rows, far, s_corr, records, pair_force, pair_power);
}

/// One past the largest particle index that rows `0..rows` reach (their sorted rows' last
/// slots): the particles whose `sᵢMᵢ⁻ᵀ` and records pass A reads; `n` for every row.
fn far_end(nb: &NeighbourCsr, rows: usize) -> usize {
    let n = nb.n();
    if rows >= n {
        return n;
    }
    (0..rows).filter_map(|i| nb.range(i).last().map(|s| nb.index[s] as usize + 1)).max().unwrap_or(0).max(rows)
}

/// [`pair_forces_into`] with the given kind of lanes (every kind gives the same bits).
#[allow(clippy::too_many_arguments)]
fn pair_forces_with(
    lanes: Lanes,
    inp: &FluxInput<'_>,
    geom: &Geometry,
    nb: &NeighbourCsr,
    rows: usize,
    far: usize,
    s_corr: &[Mat3],
    records: &mut Vec<Record>,
    pair_force: &mut Vec<Vec3>,
    pair_power: &mut Vec<[f64; 2]>,
) {
    let n = inp.x.len();
    if lanes.uses_records() {
        records.resize(n, Record::default());
        let area = &geom.boundary_area;
        records[..far].par_iter_mut().enumerate().with_min_len(256).for_each(|(i, r)| *r = pack(inp, s_corr, area, i));
    }
    let records = &*records;
    pair_force.resize(nb.index.len(), Vec3::zeros());
    pair_power.resize(nb.index.len(), [0.0; 2]);
    let pf = SyncSlice::new(pair_force);
    let pp = SyncSlice::new(pair_power);
    (0..rows).into_par_iter().with_min_len(64).with_max_len(crate::par::MAX_ROWS_PER_JOB).for_each(|i| {
        // SAFETY: row i writes only its own slots.
        unsafe { lanes.row(inp, geom, nb, s_corr, i, &pf, &pp, records) };
    });
}

/// Pass B: internal force per particle, `fᵢ = Σ_{j>i} F[s] − Σ_{j<i} F[mirror s]` (N), summed
/// over the row in slot order. Pass A wrote only the upper slots (a store into the partner's row
/// per pair cost more than this read): a lower slot's force is read from its mirror, the upper
/// slot of the same pair in row j, and subtracted (`a − F` is `a + (−F)` bitwise).
/// The sorted row's lower slots come first, so the row is two runs in slot order: the mirrors'
/// forces subtracted, then the row's own upper slots added as they lie.
pub fn gather_forces_into(nb: &NeighbourCsr, pair_force: &[Vec3], out: &mut [Vec3]) {
    out.par_iter_mut().enumerate().with_min_len(64).with_max_len(crate::par::MAX_ROWS_PER_JOB).for_each(|(i, f)| {
        let (row, upper) = (nb.range(i), nb.upper_start(i));
        let mut acc = Vec3::zeros();
        for &m in &nb.mirror[row.start..upper] {
            acc -= pair_force[m as usize];
        }
        for pf in &pair_force[upper..row.end] {
            acc += pf;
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
    pub(super) records: Vec<Record>,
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
    pair_forces_of_rows(geom, nb, p, l, minv, opts, p.len(), scratch);
    force.resize(p.len(), Vec3::zeros());
    gather_forces_into(nb, &scratch.pair_force, force);
    upper_power_sum(nb, &scratch.pair_power, 0..nb.index.len())
}

/// `[Σ_s pw[s][0], Σ_s pw[s][1]]` over the slots `slots`, bitwise `chunked_sum2` of the slots
/// with zero in every lower slot (j < i), which it skips: pass A writes the powers of the
/// upper slots only, and a sum of `+0` terms adds nothing ([`crate::par::chunked_fold_ranges`]).
fn upper_power_sum(nb: &NeighbourCsr, pw: &[[f64; 2]], slots: std::ops::Range<usize>) -> [f64; 2] {
    let add = |a: [f64; 2], b: [f64; 2]| [a[0] + b[0], a[1] + b[1]];
    crate::par::chunked_fold_ranges(slots.len(), [0.0; 2], add, |r| {
        let (lo, hi) = (slots.start + r.start, slots.start + r.end);
        let mut acc = [0.0; 2];
        if lo == hi {
            return acc;
        }
        // The row holding slot `lo`: ptr[i] ≤ lo < ptr[i + 1] (empty rows skipped).
        let mut i = nb.ptr.partition_point(|&p| p as usize <= lo) - 1;
        let mut s = lo;
        while s < hi {
            let (upper, end) = (nb.upper_start(i), nb.range(i).end.min(hi));
            // A chunk may end inside the row's lower slots (end < upper): nothing to add.
            for v in &pw[s.max(upper).min(end)..end] {
                acc = add(acc, *v);
            }
            s = end;
            i += 1;
        }
        acc
    })
}

/// Stress gradients (when κ > 0) and pass A of rows `0..rows`: the pair forces and powers of
/// their upper slots; the other rows' slots keep their values.
#[allow(clippy::too_many_arguments)]
fn pair_forces_of_rows(
    geom: &Geometry,
    nb: &NeighbourCsr,
    p: &crate::particles::Particles,
    l: &[Mat3],
    minv: &[Mat3],
    opts: FluxOptions,
    rows: usize,
    scratch: &mut FluxScratch,
) {
    let kap = opts.curvature_clip;
    if kap > 0.0 {
        let sg = &mut scratch.stress_grad;
        stress_gradient_rows_into(geom, nb, &p.pressure, &p.stress_dev, &p.volume, minv, rows, sg);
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
    pair_forces_into(
        &inp,
        geom,
        nb,
        rows,
        &mut scratch.s_corr,
        &mut scratch.records,
        &mut scratch.pair_force,
        &mut scratch.pair_power,
    );
}

/// Pass B of row `i` (level `lᵢ`) by pair class `c = min(lᵢ, lⱼ)`: `out[c] = Σ_{slots of
/// class c} F` in slot order for the classes `c ≤ top`, zero above (each term as in [`gather_forces_into`]).
/// Levels are stored in order, so a lower slot (j < i) is of class lⱼ, which never decreases
/// along the sorted row, and only its prefix with lⱼ ≤ top (j < `row_start[top + 1]`) counts;
/// the upper slots are all of class lᵢ. Each class's slots are therefore one run, summed in a
/// register from zero, in the order and with the operations of a per-slot `out[c] += …`.
#[inline]
fn class_sums(
    nb: &NeighbourCsr,
    pf: &[Vec3],
    row_start: &[usize],
    top: usize,
    li: usize,
    i: usize,
) -> [Vec3; MAX_CLASSES] {
    let mut out = [Vec3::zeros(); MAX_CLASSES];
    let row = nb.range(i);
    let (mut c, mut run) = (0, Vec3::zeros());
    // The lower slots (j < i) that count: their pairs' forces, subtracted as in `gather_forces_into`.
    for s in row.start..nb.lower_end(i, i.min(row_start[top + 1])) {
        let j = nb.index[s] as usize;
        while j >= row_start[c + 1] {
            out[c] = run;
            run = Vec3::zeros();
            c += 1;
        }
        run -= pf[nb.mirror[s] as usize];
    }
    if li <= top {
        while c < li {
            out[c] = run;
            run = Vec3::zeros();
            c += 1;
        }
        for f in &pf[nb.upper_start(i)..row.end] {
            run += f;
        }
    }
    out[c] = run;
    out
}

/// The flux stage of a multi-rate substep ([`super::multirate`]): pass A over the rows of the
/// levels `≤ top` whose steps end now (`rows` of them, stored first), then pass B per pair class
/// `c = min(lᵢ, lⱼ)`: `class_force[i][c] = Σ_{slots of class c} F[s]` for every class `c ≤ top`
/// (zero above), each in slot order; class 0 also into `force`. Returns the powers of each class's pairs
/// (`[Σ −F_Riemann·Δu, Σ −Fᶜ·Δu]` over the upper slots of the rows of level c, W), fixed order.
#[allow(clippy::too_many_arguments)]
pub(super) fn class_forces_into(
    geom: &Geometry,
    nb: &NeighbourCsr,
    p: &crate::particles::Particles,
    l: &[Mat3],
    minv: &[Mat3],
    opts: FluxOptions,
    row_start: &[usize],
    top: usize,
    scratch: &mut FluxScratch,
    force: &mut Vec<Vec3>,
    class_force: &mut Vec<[Vec3; MAX_CLASSES]>,
) -> [[f64; 2]; MAX_CLASSES] {
    let n = p.len();
    let rows = row_start[top + 1];
    pair_forces_of_rows(geom, nb, p, l, minv, opts, rows, scratch);
    force.resize(n, Vec3::zeros());
    class_force.resize(n, [Vec3::zeros(); MAX_CLASSES]);
    let pf = &scratch.pair_force;
    let level = &p.level;
    force
        .par_iter_mut()
        .zip(class_force.par_iter_mut())
        .enumerate()
        .with_min_len(64)
        .with_max_len(crate::par::MAX_ROWS_PER_JOB)
        .for_each(|(i, (f, cf))| {
            *cf = class_sums(nb, pf, row_start, top, level[i] as usize, i);
            *f = cf[0];
        });
    let mut power = [[0.0; 2]; MAX_CLASSES];
    for (c, pc) in power.iter_mut().enumerate().take(top + 1) {
        let (a, b) = (nb.ptr[row_start[c]] as usize, nb.ptr[row_start[c + 1]] as usize);
        *pc = upper_power_sum(nb, &scratch.pair_power, a..b);
    }
    power
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Pass A's pair forces and powers with every kind of lanes this CPU runs equal the
    /// one-pair-at-a-time kernel's bit for bit: random fields on a 23-particle graph with rows
    /// of every length mod 4, zero β (coincident Γ) in some slots, free-surface particles,
    /// signed zeros and exact zeros in the fields, with and without the reconstruction and
    /// the curvature correction.
    #[test]
    fn pair_forces_in_lanes_equal_the_scalar_kernel_bitwise() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let n: usize = 23;
        let mut v = |scale: f64| {
            let r: f64 = rng.random_range(-1.0..1.0);
            match rng.random_range(0..10) {
                0 => 0.0,
                1 => -0.0,
                _ => r * scale,
            }
        };
        let mut vec3 = |scale: f64| Vec3::new(v(scale), v(scale), v(scale));
        let x: Vec<Vec3> = (0..n).map(|_| vec3(1e-5)).collect();
        let u: Vec<Vec3> = (0..n).map(|_| vec3(50.0)).collect();
        let mut rng2 = rand_chacha::ChaCha8Rng::seed_from_u64(8);
        let mut w = |scale: f64| rng2.random_range(-1.0..1.0) * scale;
        let rho: Vec<f64> = (0..n).map(|_| 4400.0 + w(100.0)).collect();
        let p: Vec<f64> = (0..n).map(|k| if k % 5 == 0 { 0.0 } else { w(1e9) }).collect();
        let s: Vec<SymTensor3> = (0..n).map(|_| SymTensor3([w(1e8), w(1e8), w(1e8), w(1e8), -0.0, w(1e8)])).collect();
        let mat =
            |w: &mut dyn FnMut(f64) -> f64, d: f64, o: f64| Mat3::from_fn(|r, c| if r == c { d + w(o) } else { w(o) });
        let l: Vec<Mat3> = (0..n).map(|_| mat(&mut w, 0.0, 1e5)).collect();
        let minv: Vec<Mat3> = (0..n).map(|_| mat(&mut w, 1.0, 0.1)).collect();
        let grads: Vec<StressGradient> =
            (0..n).map(|_| std::array::from_fn(|_| Vec3::new(w(1e13), w(1e13), w(1e13)))).collect();
        // Row i holds the particles whose index differs by a number not divisible by 3 or 7, so
        // the rows' upper parts have every length mod 4.
        let mut nb = NeighbourCsr { ptr: vec![0], ..Default::default() };
        for i in 0..n {
            for j in 0..n {
                let d = i.abs_diff(j);
                if d != 0 && d % 3 != 0 && d % 7 != 0 {
                    nb.index.push(j as u32);
                }
            }
            nb.ptr.push(nb.index.len() as u32);
        }
        nb.compute_mirror();
        let mut geom = Geometry::default();
        geom.gamma_on = (0..nb.index.len()).map(|k| if k % 11 == 0 { Vec3::zeros() } else { vec3(1e-10) }).collect();
        geom.gamma_in = (0..nb.index.len()).map(|k| geom.gamma_on[nb.mirror[k] as usize]).collect();
        // β = 0 where Γᵢⱼ = Γⱼᵢ: copy a slot's value onto its mirror.
        for k in (0..nb.index.len()).step_by(13) {
            let m = nb.mirror[k] as usize;
            geom.gamma_on[m] = geom.gamma_on[k];
            geom.gamma_in[k] = geom.gamma_on[m];
            geom.gamma_in[m] = geom.gamma_on[k];
        }
        geom.boundary_area = (0..n).map(|k| if k % 4 == 1 { 1e-11 } else { 0.0 }).collect();
        let s_corr: Vec<Mat3> = (0..n).map(|i| s[i].to_matrix() * minv[i].transpose()).collect();
        let kinds: Vec<Lanes> = [Lanes::Scalar, Lanes::detect()].into_iter().collect();
        for (reconstruct, with_grad) in [(true, true), (false, true), (true, false)] {
            let inp = FluxInput {
                x: &x,
                u: &u,
                rho: &rho,
                p: &p,
                s: &s,
                l: &l,
                minv: &minv,
                c_long: 6100.0,
                c_shear: 3100.0,
                reconstruct,
                stress_grad: with_grad.then_some(&grads[..]),
                curvature_clip: 1.0,
            };
            let run = |lanes: Lanes| {
                let (mut rec, mut f, mut pw) = (Vec::new(), Vec::new(), Vec::new());
                pair_forces_with(lanes, &inp, &geom, &nb, n, n, &s_corr, &mut rec, &mut f, &mut pw);
                let bits: Vec<u64> = f
                    .iter()
                    .flat_map(|v| [v.x, v.y, v.z])
                    .chain(pw.iter().flatten().copied())
                    .map(f64::to_bits)
                    .collect();
                bits
            };
            let reference = run(Lanes::Scalar);
            assert!(reference.iter().any(|&b| b != 0), "nothing computed");
            for &kind in &kinds {
                assert_eq!(run(kind), reference, "{kind:?}, reconstruct {reconstruct}, gradients {with_grad}");
            }
        }
    }

    /// The power sum that skips the lower slots equals the fixed-chunk sum over every slot with
    /// zero in the lower ones, bit for bit: rows of random length (empty ones among them), more
    /// slots than one chunk's worth, slot ranges that start and end inside rows, signed zeros
    /// and mixed signs in the powers.
    #[test]
    fn power_sum_over_upper_slots_equals_the_chunked_sum_with_zero_lower_slots_bitwise() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let n = 2000;
        let mut nb = NeighbourCsr { ptr: vec![0], ..Default::default() };
        for i in 0..n {
            let len = if rng.random_range(0..7) == 0 { 0 } else { rng.random_range(1..30) };
            let mut row: Vec<u32> =
                (0..len).map(|_| rng.random_range(0..n as u32)).filter(|&j| j as usize != i).collect();
            row.sort_unstable();
            row.dedup();
            nb.index.extend(row);
            nb.ptr.push(nb.index.len() as u32);
        }
        let total = nb.index.len();
        assert!(total > 8192 * 2, "{total} slots: too few for the chunked path");
        let mut pw: Vec<[f64; 2]> = (0..total)
            .map(|_| {
                let mut v = || match rng.random_range(0..8) {
                    0 => -0.0,
                    1 => 0.0,
                    _ => rng.random_range(-1.0..1.0) * 10f64.powi(rng.random_range(-3..4)),
                };
                [v(), v()]
            })
            .collect();
        let mut zeroed = pw.clone();
        for i in 0..n {
            for s in nb.range(i) {
                if (nb.index[s] as usize) < i {
                    zeroed[s] = [0.0; 2];
                    pw[s] = [f64::NAN; 2]; // never read
                }
            }
        }
        for (a, b) in [(0, total), (17, total - 5), (nb.ptr[300] as usize + 3, nb.ptr[1700] as usize), (40, 5000)] {
            let expect = crate::par::chunked_sum2(b - a, |s| zeroed[a + s]);
            let got = upper_power_sum(&nb, &pw, a..b);
            assert_eq!(got.map(f64::to_bits), expect.map(f64::to_bits), "slots {a}..{b}");
        }
    }

    /// Pass B's two runs per row (mirrors subtracted, then the upper slots added) equal the
    /// per-slot sum in slot order bit for bit, and the forces sum to zero over the particles
    /// (each pair's force enters once with each sign): random forces with signed zeros on
    /// rows of random length, empty ones among them.
    #[test]
    fn pass_b_sums_each_row_in_slot_order_bitwise_and_conserves_momentum() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        let n = 300;
        let mut adj = vec![Vec::new(); n];
        for i in 0..n {
            for _ in 0..rng.random_range(0..12) {
                let j = rng.random_range(0..n);
                if j != i {
                    adj[i].push(j as u32);
                    adj[j].push(i as u32);
                }
            }
        }
        let mut nb = NeighbourCsr { ptr: vec![0], ..Default::default() };
        for row in &mut adj {
            row.sort_unstable();
            row.dedup();
            nb.index.extend(row.iter());
            nb.ptr.push(nb.index.len() as u32);
        }
        nb.compute_mirror();
        let mut v = || match rng.random_range(0..8) {
            0 => -0.0,
            _ => rng.random_range(-1.0..1.0) * 10f64.powi(rng.random_range(-3..4)),
        };
        // Lower slots hold garbage: pass A writes the upper slots only.
        let pf: Vec<Vec3> = (0..nb.index.len()).map(|_| Vec3::new(v(), v(), v())).collect();
        let mut force = vec![Vec3::zeros(); n];
        gather_forces_into(&nb, &pf, &mut force);
        for (i, f) in force.iter().enumerate() {
            let mut acc = Vec3::zeros();
            for s in nb.range(i) {
                if (nb.index[s] as usize) < i {
                    acc -= pf[nb.mirror[s] as usize];
                } else {
                    acc += pf[s];
                }
            }
            assert_eq!(f.map(f64::to_bits), acc.map(f64::to_bits), "row {i}");
        }
        let total: Vec3 = force.iter().sum();
        let scale: f64 = force.iter().map(|f| f.norm()).sum();
        assert!(total.norm() <= 1e-13 * scale, "Σf = {total} of {scale}");
    }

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
