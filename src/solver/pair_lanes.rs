//! Pass A of the fluxes on four pairs of a row at once (AVX2 lanes): the pair force `Fᵢⱼ` and
//! the power of its non-adjoint parts, exactly as [`super::fluxes::pair_scalar`] gives them.
//!
//! Each lane performs the same IEEE operations in the same order as the scalar kernel (nalgebra's
//! `M v` is `(M₀₀v₀ + M₀₁v₁) + M₀₂v₂` per row, a dot product `(a₀b₀ + a₁b₁) + a₂b₂`, `|v|` the
//! root of that), and the scalar kernel's branches become selections — never an added zero,
//! which would turn a −0 into +0 — so the results are bitwise those of the scalar kernel, for
//! any grouping of a row's pairs into lanes. [`Lanes::detect`] picks the lanes at run time
//! where the CPU has AVX2 and the scalar kernel elsewhere: the default build runs on any x86-64.
//!
//! The far particles' fields are packed once per step into aligned 64-f64 [`Record`]s, which load
//! as 4 × 4 transposed blocks; the upper slots of a row (its sorted tail) go in groups of four,
//! the last group padded with its last pair. Measured (BENCHMARKS.md): the flux stage of a
//! default-resolution impact 10.9–11.4 → 8.8 s on one thread; what remains is mostly the loads
//! of the records.

use super::fluxes::{pair_scalar, FluxInput};
use crate::geometry::Geometry;
use crate::math::{Mat3, Vec3};
use crate::neighbours::NeighbourCsr;
use crate::par::SyncSlice;

/// Pairs per lane group.
pub(super) const LANES: usize = 4;

/// Offsets in a [`Record`]: position, velocity, pressure, density, free-surface area,
/// deviator (xx, yy, zz, xy, yz, xz), `sᵢMᵢ⁻ᵀ`, `Mᵢ⁻ᵀ` and `L̃ᵢ` (rows), the seven stress
/// gradients.
const X: usize = 0;
const U: usize = 3;
const P: usize = 6;
const RHO: usize = 7;
const AREA: usize = 8;
const S: usize = 9;
const SC: usize = 16;
const MT: usize = 25;
const LG: usize = 34;
const SG: usize = 43;
/// f64 per record (63 used, one pad): 16 blocks of four.
const FIELDS: usize = 64;

/// A particle's fields as the far side `j` of a pair reads them, in one aligned block: four
/// records load as 16 `4 × 4` blocks that transpose into lanes (instead of 63 scattered loads
/// per pair). Built once per step ([`pack`]); the values are copies, so nothing changes.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub(super) struct Record([f64; FIELDS]);

impl Default for Record {
    fn default() -> Self {
        Record([0.0; FIELDS])
    }
}

/// The record of particle `i` (`s_corr[i] = sᵢMᵢ⁻ᵀ`); stress gradients zero without them.
pub(super) fn pack(inp: &FluxInput<'_>, s_corr: &[Mat3], area: &[f64], i: usize) -> Record {
    let mut r = [0.0; FIELDS];
    r[X..X + 3].copy_from_slice(inp.x[i].as_slice());
    r[U..U + 3].copy_from_slice(inp.u[i].as_slice());
    r[P] = inp.p[i];
    r[RHO] = inp.rho[i];
    r[AREA] = area[i];
    r[S..S + 6].copy_from_slice(&inp.s[i].0);
    let mt = inp.minv[i].transpose();
    for row in 0..3 {
        for c in 0..3 {
            r[SC + 3 * row + c] = s_corr[i][(row, c)];
            r[MT + 3 * row + c] = mt[(row, c)];
            r[LG + 3 * row + c] = inp.l[i][(row, c)];
        }
    }
    if let Some(gs) = inp.stress_grad {
        for (q, g) in gs[i].iter().enumerate() {
            r[SG + 3 * q..SG + 3 * q + 3].copy_from_slice(g.as_slice());
        }
    }
    Record(r)
}

/// The AVX2 lanes: one `__m256d` holds a field of the four pairs. Every function here is
/// compiled for AVX2 and inlined into [`row_avx2`], the only entry.
#[cfg(target_arch = "x86_64")]
mod avx {
    use super::{FluxInput, Record, SyncSlice, AREA, FIELDS, LANES, LG, MT, P, RHO, S, SC, SG, U, X};
    use crate::math::Vec3;
    use std::arch::x86_64::*;

    /// One f64 per pair of the group (a comparison's result is a lane mask of the same type).
    pub(super) type L = __m256d;
    type V = [L; 3];
    /// Rows of a 3×3 matrix, `m[r][c]`.
    type M = [[L; 3]; 3];

    #[inline]
    #[target_feature(enable = "avx2")]
    fn splat(v: f64) -> L {
        _mm256_set1_pd(v)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn add(a: L, b: L) -> L {
        _mm256_add_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn sub(a: L, b: L) -> L {
        _mm256_sub_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn mul(a: L, b: L) -> L {
        _mm256_mul_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn div(a: L, b: L) -> L {
        _mm256_div_pd(a, b)
    }
    /// `−a`: the sign bit flipped, as the scalar negation.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn neg(a: L) -> L {
        _mm256_xor_pd(a, _mm256_set1_pd(-0.0))
    }
    /// `|a|`: the sign bit cleared, as `f64::abs`.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn abs(a: L) -> L {
        _mm256_andnot_pd(_mm256_set1_pd(-0.0), a)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn sqrt(a: L) -> L {
        _mm256_sqrt_pd(a)
    }
    /// `a < b` (false with a NaN, as the scalar comparison).
    #[inline]
    #[target_feature(enable = "avx2")]
    fn lt(a: L, b: L) -> L {
        _mm256_cmp_pd::<_CMP_LT_OQ>(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn gt(a: L, b: L) -> L {
        _mm256_cmp_pd::<_CMP_GT_OQ>(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn le(a: L, b: L) -> L {
        _mm256_cmp_pd::<_CMP_LE_OQ>(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn eq(a: L, b: L) -> L {
        _mm256_cmp_pd::<_CMP_EQ_OQ>(a, b)
    }
    /// `m ? a : b` per lane.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn sel(m: L, a: L, b: L) -> L {
        _mm256_blendv_pd(b, a, m)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn gather_v(f: impl Fn(usize) -> Vec3) -> V {
        let v = [f(0), f(1), f(2), f(3)];
        [
            _mm256_setr_pd(v[0].x, v[1].x, v[2].x, v[3].x),
            _mm256_setr_pd(v[0].y, v[1].y, v[2].y, v[3].y),
            _mm256_setr_pd(v[0].z, v[1].z, v[2].z, v[3].z),
        ]
    }
    /// The four records' fields in lanes: `out[f]` holds field f of records 0–3, by 4 × 4
    /// transposes of aligned loads.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn transpose(recs: [&Record; LANES]) -> [L; FIELDS] {
        // Not zero-filled first: a 2 KiB memset per group of four pairs cost more than the
        // transposes (15 % of an impact).
        let mut out = std::mem::MaybeUninit::<[L; FIELDS]>::uninit();
        let o = out.as_mut_ptr() as *mut L;
        for b in (0..FIELDS).step_by(4) {
            // SAFETY: records are 32-byte aligned blocks of FIELDS f64, b + 4 ≤ FIELDS.
            let row = |k: usize| unsafe { _mm256_load_pd(recs[k].0.as_ptr().add(b)) };
            let (r0, r1, r2, r3) = (row(0), row(1), row(2), row(3));
            let t0 = _mm256_unpacklo_pd(r0, r1);
            let t1 = _mm256_unpackhi_pd(r0, r1);
            let t2 = _mm256_unpacklo_pd(r2, r3);
            let t3 = _mm256_unpackhi_pd(r2, r3);
            // SAFETY: b + 3 < FIELDS, inside `out`.
            unsafe {
                o.add(b).write(_mm256_permute2f128_pd::<0x20>(t0, t2));
                o.add(b + 1).write(_mm256_permute2f128_pd::<0x20>(t1, t3));
                o.add(b + 2).write(_mm256_permute2f128_pd::<0x31>(t0, t2));
                o.add(b + 3).write(_mm256_permute2f128_pd::<0x31>(t1, t3));
            }
        }
        // SAFETY: the loop wrote every one of the FIELDS entries.
        unsafe { out.assume_init() }
    }
    /// The vector at offset `o` of the transposed records.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn vec_at(t: &[L; FIELDS], o: usize) -> V {
        [t[o], t[o + 1], t[o + 2]]
    }
    /// The 3 × 3 matrix (rows) at offset `o`.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn mat_at(t: &[L; FIELDS], o: usize) -> M {
        [vec_at(t, o), vec_at(t, o + 3), vec_at(t, o + 6)]
    }
    /// The splatted vector at offset `o` of one record.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn splat_vec_at(r: &Record, o: usize) -> V {
        [splat(r.0[o]), splat(r.0[o + 1]), splat(r.0[o + 2])]
    }
    /// The splatted matrix (rows) at offset `o` of one record.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn splat_mat_at(r: &Record, o: usize) -> M {
        [splat_vec_at(r, o), splat_vec_at(r, o + 3), splat_vec_at(r, o + 6)]
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn add_v(a: V, b: V) -> V {
        [add(a[0], b[0]), add(a[1], b[1]), add(a[2], b[2])]
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn sub_v(a: V, b: V) -> V {
        [sub(a[0], b[0]), sub(a[1], b[1]), sub(a[2], b[2])]
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn scale(a: V, k: L) -> V {
        [mul(a[0], k), mul(a[1], k), mul(a[2], k)]
    }
    /// `(a₀b₀ + a₁b₁) + a₂b₂`, nalgebra's order for 3-vectors.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn dot(a: V, b: V) -> L {
        add(add(mul(a[0], b[0]), mul(a[1], b[1])), mul(a[2], b[2]))
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn add_m(a: M, b: M) -> M {
        [add_v(a[0], b[0]), add_v(a[1], b[1]), add_v(a[2], b[2])]
    }
    /// `M v` as nalgebra's gemv: `(M_r0 v₀ + M_r1 v₁) + M_r2 v₂` per row.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn mat_vec(m: M, v: V) -> V {
        [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    fn sel_v(m: L, a: V, b: V) -> V {
        [sel(m, a[0], b[0]), sel(m, a[1], b[1]), sel(m, a[2], b[2])]
    }

    /// The clipped curvature correction of one stress scalar (fluxes' `curvature`):
    /// `c = ¼(∇qᵢ − ∇qⱼ)·r` clamped to `[−κ|qⱼ − qᵢ|, κ|qⱼ − qᵢ|]` (as `f64::clamp`: the low
    /// bound first).
    #[inline]
    #[target_feature(enable = "avx2")]
    fn curvature(gi: V, gj: V, r: V, qi: L, qj: L, clip: L) -> L {
        let c = mul(splat(0.25), dot(sub_v(gi, gj), r));
        let lim = mul(clip, abs(sub(qj, qi)));
        let low = neg(lim);
        let c = sel(lt(c, low), low, c);
        sel(gt(c, lim), lim, c)
    }

    /// Forces and powers of the four pairs in `slots` (all of row `i`, neighbour index ≥ i):
    /// [`super::pair_scalar`]'s operations lane by lane, the particles' fields read from their
    /// records.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(super) fn four_pairs(
        inp: &FluxInput<'_>,
        geom: &crate::geometry::Geometry,
        nb: &crate::neighbours::NeighbourCsr,
        records: &[Record],
        i: usize,
        slots: &[usize; LANES],
    ) -> (V, [L; 2]) {
        let j = |k: usize| &records[nb.index[slots[k]] as usize];
        let t = transpose([j(0), j(1), j(2), j(3)]);
        let ri = &records[i];
        let g_ij = gather_v(|k| geom.gamma_in[slots[k]]);
        let g_ji = gather_v(|k| geom.gamma_on[slots[k]]);
        let b = sub_v(g_ij, g_ji);
        let bn = sqrt(dot(b, b));
        let half = splat(0.5);
        let zero = splat(0.0);
        // (sᵢMᵢ⁻ᵀ + sⱼMⱼ⁻ᵀ) β ½ − (Γᵢⱼ pᵢ − Γⱼᵢ pⱼ)
        let sc = add_m(splat_mat_at(ri, SC), mat_at(&t, SC));
        let (pi, pj) = (splat(ri.0[P]), t[P]);
        let central = scale(mat_vec(sc, b), half);
        let pressure = sub_v(scale(g_ij, pi), scale(g_ji, pj));
        let mut f = sub_v(central, pressure);
        let du_raw = sub_v(vec_at(&t, U), splat_vec_at(ri, U));
        let r = sub_v(vec_at(&t, X), splat_vec_at(ri, X));
        let mut power = [zero, zero];
        if inp.stress_grad.is_some() && ri.0[AREA] == 0.0 {
            let interior = eq(t[AREA], zero);
            let kap = splat(inp.curvature_clip);
            let c = |q: usize, qi: L, qj: L| {
                curvature(splat_vec_at(ri, SG + 3 * q), vec_at(&t, SG + 3 * q), r, qi, qj, kap)
            };
            let cp = c(0, pi, pj);
            let mut cs = [zero; 6];
            for (q, cq) in cs.iter_mut().enumerate() {
                *cq = c(q + 1, splat(ri.0[S + q]), t[S + q]);
            }
            // SymTensor3::to_matrix: (xx, yy, zz, xy, yz, xz).
            let sym = [[cs[0], cs[3], cs[5]], [cs[3], cs[1], cs[4]], [cs[5], cs[4], cs[2]]];
            let mt = add_m(splat_mat_at(ri, MT), mat_at(&t, MT));
            let fr = sub_v(mat_vec(sym, mat_vec(mt, scale(b, half))), scale(b, cp));
            f = sel_v(interior, add_v(f, fr), f);
            power[1] = sel(interior, neg(dot(fr, du_raw)), zero);
        }
        let has_area = gt(bn, zero);
        let nrm = [div(b[0], bn), div(b[1], bn), div(b[2], bn)];
        let du = if inp.reconstruct {
            let ls = add_m(splat_mat_at(ri, LG), mat_at(&t, LG));
            let rec = sub_v(du_raw, scale(mat_vec(ls, r), half));
            let limited = |c: usize| sel(le(abs(rec[c]), abs(du_raw[c])), rec[c], du_raw[c]);
            [limited(0), limited(1), limited(2)]
        } else {
            du_raw
        };
        let rho = mul(half, add(splat(ri.0[RHO]), t[RHO]));
        let dun = dot(du, nrm);
        let normal = scale(nrm, mul(dun, splat(inp.c_long)));
        let shear = scale(sub_v(du, scale(nrm, dun)), splat(inp.c_shear));
        let fd = scale(add_v(normal, shear), mul(mul(half, bn), rho));
        f = sel_v(has_area, add_v(f, fd), f);
        power[0] = sel(has_area, neg(dot(fd, du_raw)), zero);
        (f, power)
    }

    /// Writes the first `count` pairs of the group: force `f` into slot `slots[k]` (pass B
    /// reads the mirror slot's `−f` from there), the powers into `pp`, straight from the vectors
    /// (each lane's force transposed into `(x, y, z, 0)` and stored as 16 + 8 bytes; the pair of
    /// powers as 16).
    ///
    /// # Safety
    /// The slots belong to the calling row (pass A's rule).
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn store_group(
        pf: &SyncSlice<'_, Vec3>,
        pp: &SyncSlice<'_, [f64; 2]>,
        slots: &[usize; LANES],
        count: usize,
        f: V,
        power: [L; 2],
    ) {
        // 4 × 4 transpose of the rows (fx, fy, fz, 0): lane k's force in fk[k].
        let zero = _mm256_setzero_pd();
        let t0 = _mm256_unpacklo_pd(f[0], f[1]);
        let t1 = _mm256_unpackhi_pd(f[0], f[1]);
        let t2 = _mm256_unpacklo_pd(f[2], zero);
        let t3 = _mm256_unpackhi_pd(f[2], zero);
        let fk = [
            _mm256_permute2f128_pd::<0x20>(t0, t2),
            _mm256_permute2f128_pd::<0x20>(t1, t3),
            _mm256_permute2f128_pd::<0x31>(t0, t2),
            _mm256_permute2f128_pd::<0x31>(t1, t3),
        ];
        let lo = _mm256_unpacklo_pd(power[0], power[1]);
        let hi = _mm256_unpackhi_pd(power[0], power[1]);
        let pk = [
            _mm256_castpd256_pd128(lo),
            _mm256_castpd256_pd128(hi),
            _mm256_extractf128_pd::<1>(lo),
            _mm256_extractf128_pd::<1>(hi),
        ];
        for k in 0..count {
            let s = slots[k];
            // SAFETY: the caller owns slot `s` (see above); a Vec3 is three contiguous f64.
            unsafe {
                let dst = pf.slice_mut(s, s + 1).as_mut_ptr() as *mut f64;
                _mm_storeu_pd(dst, _mm256_castpd256_pd128(fk[k]));
                _mm_store_sd(dst.add(2), _mm256_extractf128_pd::<1>(fk[k]));
            }
            // SAFETY: as above; [f64; 2] is two contiguous f64.
            unsafe { _mm_storeu_pd(pp.slice_mut(s, s + 1).as_mut_ptr() as *mut f64, pk[k]) };
        }
    }
}

/// Writes pair `s`'s force and power (pass B reads the mirror slot's `−F` from slot `s`).
///
/// # Safety
/// Slot `s` belongs to the calling row (pass A's rule).
#[inline(always)]
unsafe fn store(pf: &SyncSlice<'_, Vec3>, pp: &SyncSlice<'_, [f64; 2]>, s: usize, f: Vec3, p: [f64; 2]) {
    unsafe {
        pf.write(s, f);
        pp.write(s, p);
    }
}

/// Pass A over row `i` one pair at a time: the upper slots get their [`pair_scalar`] force and
/// power; the lower ones are left alone (their pair is written, and booked, by the other row).
///
/// # Safety
/// Concurrent calls are for different rows (each writes its own slots only).
unsafe fn row_scalar(
    inp: &FluxInput<'_>,
    geom: &Geometry,
    nb: &NeighbourCsr,
    s_corr: &[Mat3],
    i: usize,
    pf: &SyncSlice<'_, Vec3>,
    pp: &SyncSlice<'_, [f64; 2]>,
) {
    for s in nb.range(i) {
        let j = nb.index[s] as usize;
        if j > i {
            let (f, p) = pair_scalar(inp, geom, s_corr, i, j, s);
            unsafe { store(pf, pp, s, f, p) };
        }
    }
}

/// Pass A over row `i` in AVX2 lanes: as [`row_scalar`], the upper slots (the tail of the
/// sorted row) four at a time through [`avx::four_pairs`], the last group padded with its last
/// pair (whose repeated results are dropped).
///
/// # Safety
/// As [`row_scalar`], and the CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn row_avx2(
    inp: &FluxInput<'_>,
    geom: &Geometry,
    nb: &NeighbourCsr,
    i: usize,
    pf: &SyncSlice<'_, Vec3>,
    pp: &SyncSlice<'_, [f64; 2]>,
    records: &[Record],
) {
    let row = nb.range(i);
    // The lower slots are left alone: pass B and the power sum read their pair's upper slot.
    let upper = nb.upper_start(i);
    debug_assert!(nb.index[upper..row.end].iter().all(|&j| j as usize >= i), "row {i} is not sorted");
    let mut s0 = upper;
    while s0 < row.end {
        let last = row.end - 1;
        let group = [s0, (s0 + 1).min(last), (s0 + 2).min(last), (s0 + 3).min(last)];
        let (f, p) = avx::four_pairs(inp, geom, nb, records, i, &group);
        unsafe { avx::store_group(pf, pp, &group, LANES.min(row.end - s0), f, p) };
        s0 += LANES;
    }
}

/// How pass A evaluates its pairs (the same bits either way).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Lanes {
    /// One pair at a time ([`pair_scalar`]), on any CPU.
    Scalar,
    /// Four pairs at a time in AVX2 lanes, where the CPU has AVX2.
    #[cfg(target_arch = "x86_64")]
    Avx2,
}

impl Lanes {
    /// Whether pass A reads the particles' [`Record`]s.
    pub(super) fn uses_records(self) -> bool {
        self != Lanes::Scalar
    }

    /// The widest kind this CPU runs.
    pub(super) fn detect() -> Lanes {
        #[cfg(target_arch = "x86_64")]
        if super::lanes_available() {
            return Lanes::Avx2;
        }
        Lanes::Scalar
    }

    /// Pass A over row `i` ([`row_scalar`], or its lanes twin).
    ///
    /// # Safety
    /// Concurrent calls are for different rows.
    #[allow(clippy::too_many_arguments)]
    pub(super) unsafe fn row(
        self,
        inp: &FluxInput<'_>,
        geom: &Geometry,
        nb: &NeighbourCsr,
        s_corr: &[Mat3],
        i: usize,
        pf: &SyncSlice<'_, Vec3>,
        pp: &SyncSlice<'_, [f64; 2]>,
        records: &[Record],
    ) {
        match self {
            // SAFETY: detect() chose it only on a CPU with AVX2.
            #[cfg(target_arch = "x86_64")]
            Lanes::Avx2 => unsafe { row_avx2(inp, geom, nb, i, pf, pp, records) },
            Lanes::Scalar => unsafe { row_scalar(inp, geom, nb, s_corr, i, pf, pp) },
        }
    }
}
