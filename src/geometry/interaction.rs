//! Exact interaction vectors of spherical top-hat kernels by the arc method (method.md §2.2).
//!
//! For every sphere `j` (centre `x_j`, radius `h_j`) the neighbours `k` that cut its surface
//! make circles; crossings of circles split them into arcs; every arc separates two faces of
//! constant coverage σ. Integrals of piecewise-constant functions over the faces are sums over
//! arcs of (value on the cap side − value on the far side) × (an arc integral), so faces are
//! never built:
//!
//! * vector area of an arc, `a_arc = ½∫ r × dr` (Stokes),
//!   `½[ρ²Δθ a − tρ((sin θ₂ − sin θ₁) e₁ − (cos θ₂ − cos θ₁) e₂)]`;
//! * scalar area of an arc through the 1-form `α = z·(p × dp)/(1 + p·z/h)` (dα = dS, singular
//!   only at the "south pole" `−h z`, chosen far from every circle), integrated in closed form;
//!   the face containing the south pole gets `4πh²` on top.
//!
//! With the jump rule `w_i w_j /(σ⁻σ⁺)` (method.md §1.3) this gives, per sphere `j`:
//!
//! * `Γ_ij = −∫_{∂B_j ∩ B_i} w_i w_j/(σ⁻σ⁺) n_j dS` for every neighbour `i`;
//! * `S_ij = −∫_{∂B_j ∩ B_i} w_i w_j/(σ⁻σ⁺) dS` (scalar twin of Γ, for volumes);
//! * `S_jj = ∫_{∂B_j} w_j/σ⁻ dS` (self term of the volume);
//! * the free-surface vector `βᵇ_j = ∫_{∂B_j \ ∪B_k} n dS` and the free area `Aᵇ_j`.
//!
//! Volumes follow from the divergence theorem applied face by face (origin `x_i`):
//! `V_i = ⅓[h_i S_ii + Σ_j (h_j S_ij + (x_j − x_i)·Γ_ij)]`, exact to round-off.

use crate::math::Vec3;
use std::f64::consts::PI;

/// Numerical thresholds of the arc algorithm (dimensionless, relative to the sphere radius).
#[derive(Clone, Copy, Debug)]
pub struct ArcTolerances {
    /// Circles whose crossing half-chord satisfies `γ² ≤ tangency · h²` are tangent: no crossing.
    /// Default 1e-24 (γ ≈ 1e-12 h).
    pub tangency: f64,
    /// Arcs shorter than this angle (rad) are skipped: their area is below round-off and their
    /// midpoint coverage is ambiguous at coincident crossings. Default 1e-12.
    pub min_arc_angle: f64,
}

impl Default for ArcTolerances {
    fn default() -> Self {
        ArcTolerances { tangency: 1e-24, min_arc_angle: 1e-12 }
    }
}

/// One circle cut on the surface of the sphere being processed.
#[derive(Clone, Copy, Debug)]
struct Circle {
    /// Slot of the neighbour in the sphere's neighbour list.
    slot: u32,
    /// Unit axis a (from the sphere centre towards the neighbour).
    axis: Vec3,
    /// Plane offset t: the cap inside the neighbour is p·a > t.
    t: f64,
    /// Circle radius ρ = √(h² − t²).
    rho: f64,
    /// In-plane basis with e₁ × e₂ = a.
    e1: Vec3,
    e2: Vec3,
    /// Weight w of the neighbour.
    w: f64,
}

/// Per-circle constants of the scalar-area antiderivative (see [`arc_scalar_area`]).
#[derive(Clone, Copy, Debug, Default)]
struct AreaConsts {
    cos_phi0: f64,
    sin_phi0: f64,
    /// m = √((D − N)/(D + N)).
    m: f64,
    /// −t h (coefficient of Δθ).
    lin: f64,
    /// h (h z·a + t) · 2/√(D² − N²) (coefficient of ΔG).
    coef: f64,
}

/// Per-thread scratch of the arc algorithm; capacity is kept between calls.
#[derive(Default, Debug)]
pub struct ArcScratch {
    circles: Vec<Circle>,
    full: Vec<(u32, f64)>,
    /// Crossing points per circle, flattened: (circle index, θ, cos θ, sin θ).
    crossings: Vec<(u32, f64, f64, f64)>,
    consts: Vec<AreaConsts>,
    /// How each circle relates to each other circle, `nc × nc` row-major ([`Relation`]).
    relation: Vec<Relation>,
    /// The circles that may cover points of the circle being walked (ascending index).
    candidates: Vec<Candidate>,
    covered: Vec<u32>,
    /// Tests only: classify no pair, test every arc midpoint against every circle.
    #[cfg(test)]
    test_every_circle: bool,
}

impl ArcScratch {
    /// Capacity for a sphere with `nc` neighbours (a no-op once there is enough): the
    /// per-circle buffers `nc`, the relations `nc²`, the crossings `2nc²` (two per circle and other circle at most).
    pub(crate) fn reserve_for(&mut self, nc: usize) {
        fn at_least<T>(v: &mut Vec<T>, cap: usize) {
            if v.capacity() < cap {
                v.reserve(cap - v.len());
            }
        }
        at_least(&mut self.circles, nc);
        at_least(&mut self.full, nc);
        at_least(&mut self.crossings, 2 * nc * nc);
        at_least(&mut self.consts, nc);
        at_least(&mut self.relation, nc * nc);
        at_least(&mut self.candidates, nc);
        at_least(&mut self.covered, nc);
    }
}

/// How circle `l` relates to the points of circle `k` (row `k` of [`ArcScratch::relation`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Relation {
    /// Cap `l` misses circle `k` by more than the round-off margin: it covers none of its points.
    Apart,
    /// Cap `l` holds circle `k` by more than the margin: it covers every point of it.
    Holds,
    /// The circles cross, or are within the margin of touching: test every arc midpoint.
    Test,
}

/// A circle that may cover points of the circle being walked, with what its test reads.
#[derive(Clone, Copy, Debug)]
struct Candidate {
    axis: Vec3,
    t: f64,
    w: f64,
    index: u32,
    /// [`Relation::Holds`]: covered without the test.
    holds: bool,
}

/// Margin of the coverage classification, relative to `h`. An arc midpoint is on its circle to
/// a few ulps of `h`, so a cap that misses (holds) the whole circle by more than this misses
/// (holds) every midpoint: the test of such a pair is skipped without changing a result.
const RELATION_MARGIN: f64 = 1e-9;

/// Extremes of `p·a_l` over the points `p` of circle `k`: `t_k c ∓ ρ_k √(1 − c²)` with
/// `c = a_k·a_l` and `√(1 − c²) = |a_k × a_l|`; classified against `t_l` with the margin.
#[inline]
fn relation(tk: f64, rhok: f64, cosang: f64, sinang: f64, tl: f64, margin: f64) -> Relation {
    if tk * cosang + rhok * sinang < tl - margin {
        Relation::Apart
    } else if tk * cosang - rhok * sinang > tl + margin {
        Relation::Holds
    } else {
        Relation::Test
    }
}

/// Result of one sphere, written into caller-provided slices aligned with its neighbour list.
pub struct SphereOutput<'a> {
    /// Γ_ij for each neighbour slot (i = neighbour), m².
    pub gamma: &'a mut [Vec3],
    /// S_ij for each neighbour slot, m²; `None` skips the scalar twins (and `S_jj`), which only
    /// exact volumes need: the scalar area of an arc is then integrated only where the arc
    /// bounds the free surface, for `Aᵇ_j`. Γ, βᵇ and `Aᵇ` are bitwise the same either way.
    pub scalar: Option<&'a mut [f64]>,
}

/// Sums for the sphere itself.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SphereSelf {
    /// `S_jj = ∫ w_j/σ⁻ dS` over the whole sphere, m².
    pub self_scalar: f64,
    /// Free-surface vector βᵇ_j, m².
    pub boundary_vector: Vec3,
    /// Free-surface area Aᵇ_j, m².
    pub boundary_area: f64,
    /// Number of arcs processed (cost diagnostic).
    pub arcs: u32,
}

/// Fixed set of well-spread candidate pole directions (a Fibonacci sphere of 24 points).
fn pole_candidates() -> [Vec3; 24] {
    let mut out = [Vec3::zeros(); 24];
    let golden = PI * (3.0 - 5f64.sqrt());
    for (k, o) in out.iter_mut().enumerate() {
        let z = 1.0 - (2.0 * k as f64 + 1.0) / 24.0;
        let r = (1.0 - z * z).sqrt();
        let phi = golden * k as f64 + 0.123;
        *o = Vec3::new(r * phi.cos(), r * phi.sin(), z);
    }
    out
}

/// Orthonormal e₁, e₂ with e₁ × e₂ = a.
#[inline]
fn basis(a: &Vec3) -> (Vec3, Vec3) {
    let helper = if a.x.abs() < 0.6 {
        Vec3::x()
    } else if a.y.abs() < 0.6 {
        Vec3::y()
    } else {
        Vec3::z()
    };
    let e1 = (helper - a * a.dot(&helper)).normalize();
    let e2 = a.cross(&e1);
    (e1, e2)
}

/// Constants of the scalar-area integral of circle `c` on a sphere of radius `h` with pole `z`.
///
/// `∫α = ∫ (ρ²(z·a) − tρ z·r̂)/(1 + (t z·a + ρ z·r̂)/h) dθ`, which reduces to
/// `−t h Δθ + h(h z·a + t) ∫ dψ/(D + N cos ψ)` with `D = 1 + t z·a/h`, `N = ρ|z_⊥|/h`,
/// `ψ = θ − φ₀`, and `∫ dψ/(D + N cos ψ) = (2/√(D² − N²)) G(ψ)`,
/// `G(ψ) = atan(m tan(ψ/2))` continued continuously, `m = √((D − N)/(D + N))`.
fn area_consts(c: &Circle, h: f64, z: &Vec3) -> AreaConsts {
    let za = z.dot(&c.axis);
    let ca = z.dot(&c.e1);
    let cb = z.dot(&c.e2);
    let wn = (ca * ca + cb * cb).sqrt();
    let (cos_phi0, sin_phi0) = if wn > 0.0 { (ca / wn, cb / wn) } else { (1.0, 0.0) };
    let d = 1.0 + c.t * za / h;
    let n = c.rho * wn / h;
    let k = ((d - n) * (d + n)).sqrt();
    AreaConsts { cos_phi0, sin_phi0, m: ((d - n) / (d + n)).sqrt(), lin: -c.t * h, coef: h * (h * za + c.t) * 2.0 / k }
}

/// `G(ψ) = atan2(m sin(ψ/2), cos(ψ/2))`, continuous for `ψ ∈ [−π, 3π)`. Evaluated from ψ itself:
/// G is well conditioned in ψ (dG/dψ ≤ 1/(2m)), whereas the (cos ψ, sin ψ) form loses
/// digits near ψ = ±π.
#[inline]
fn g_of(psi: f64, m: f64) -> f64 {
    let (sx, cx) = (0.5 * psi).sin_cos();
    let v = (m * sx).atan2(cx);
    if psi > PI && v < 0.0 {
        v + 2.0 * PI
    } else {
        v
    }
}

/// Scalar-area integral ∫α of the arc from (θ₁, cos θ₁, sin θ₁) to (θ₂, …) of a circle.
#[inline]
fn arc_scalar_area(k: &AreaConsts, th1: (f64, f64, f64), th2: (f64, f64, f64)) -> f64 {
    let dth = th2.0 - th1.0;
    // ψ₁ = θ₁ − φ₀ reduced to [−π, π]; ψ₂ = ψ₁ + Δθ ≤ 3π.
    let c1 = th1.1 * k.cos_phi0 + th1.2 * k.sin_phi0;
    let s1 = th1.2 * k.cos_phi0 - th1.1 * k.sin_phi0;
    let psi1 = s1.atan2(c1);
    let psi2 = psi1 + dth;
    k.lin * dth + k.coef * (g_of(psi2, k.m) - g_of(psi1, k.m))
}

/// Vector area ½∫ r × dr of an arc θ ∈ [θ₁, θ₂] (origin at the sphere centre).
#[inline]
fn arc_vector_area(c: &Circle, th1: (f64, f64, f64), th2: (f64, f64, f64)) -> Vec3 {
    let (c1, s1) = (th1.1, th1.2);
    let (c2, s2) = (th2.1, th2.2);
    (c.axis * (c.rho * c.rho * (th2.0 - th1.0)) - (c.e1 * (s2 - s1) - c.e2 * (c2 - c1)) * (c.t * c.rho)) * 0.5
}

/// Processes sphere `j`: `centre`, `radius`, weight `wj`; its neighbours are given by
/// `nbr_pos`, `nbr_radius`, `nbr_weight` (all with `|x_k − x_j| < h_j + h_k`, `k ≠ j`).
/// Writes Γ_kj and S_kj for each neighbour slot into `out` (overwritten) and returns the self sums.
#[allow(clippy::too_many_arguments)]
pub fn process_sphere(
    centre: &Vec3,
    radius: f64,
    wj: f64,
    nbr_pos: impl Iterator<Item = Vec3>,
    nbr_radius: impl Iterator<Item = f64>,
    nbr_weight: impl Iterator<Item = f64>,
    tol: &ArcTolerances,
    scratch: &mut ArcScratch,
    out: SphereOutput<'_>,
) -> SphereSelf {
    let SphereOutput { gamma: out_gamma, scalar: mut out_scalar } = out;
    let h = radius;
    let h2 = h * h;
    scratch.circles.clear();
    scratch.full.clear();
    scratch.crossings.clear();
    for g in out_gamma.iter_mut() {
        *g = Vec3::zeros();
    }
    if let Some(sc) = out_scalar.as_deref_mut() {
        sc.fill(0.0);
    }
    let mut s_full = 0.0;
    for (slot, ((xk, hk), wk)) in nbr_pos.zip(nbr_radius).zip(nbr_weight).enumerate() {
        if wk == 0.0 {
            continue;
        }
        let dvec = xk - centre;
        let d = dvec.norm();
        if d + h <= hk {
            scratch.full.push((slot as u32, wk));
            s_full += wk;
            continue;
        }
        if d + hk <= h || d == 0.0 {
            continue;
        }
        let axis = dvec / d;
        let t = (d * d + h2 - hk * hk) / (2.0 * d);
        let rho = (h2 - t * t).max(0.0).sqrt();
        let (e1, e2) = basis(&axis);
        scratch.circles.push(Circle { slot: slot as u32, axis, t, rho, e1, e2, w: wk });
    }
    let nc = scratch.circles.len();
    scratch.relation.clear();
    scratch.relation.resize(nc * nc, Relation::Test);
    let margin = RELATION_MARGIN * h;
    // Crossings of every pair of circles, and how each pair relates for the coverage test.
    for ka in 0..nc {
        for la in (ka + 1)..nc {
            let ck = &scratch.circles[ka];
            let cl = &scratch.circles[la];
            let cosang = ck.axis.dot(&cl.axis);
            let cross = ck.axis.cross(&cl.axis);
            let s2 = cross.norm_squared();
            let sinang = s2.sqrt();
            scratch.relation[ka * nc + la] = relation(ck.t, ck.rho, cosang, sinang, cl.t, margin);
            scratch.relation[la * nc + ka] = relation(cl.t, cl.rho, cosang, sinang, ck.t, margin);
            if s2 <= 1e-28 {
                continue; // parallel planes: nested or disjoint circles, no crossing
            }
            // 1 − c² computed as |a_k × a_l|²: for nearly collinear neighbours (lattice rows)
            // the difference form rounds to 0 while the cross product does not.
            let inv = 1.0 / s2;
            let alpha = (ck.t - cosang * cl.t) * inv;
            let beta = (cl.t - cosang * ck.t) * inv;
            let q = ck.axis * alpha + cl.axis * beta;
            let gamma2 = (h2 - q.norm_squared()) / s2;
            // Disjoint or tangent circles (also catches a NaN from degenerate input).
            if gamma2.is_nan() || gamma2 * s2 <= tol.tangency * h2 {
                continue;
            }
            let g = gamma2.sqrt();
            for sign in [1.0, -1.0] {
                let p = q + cross * (sign * g);
                for (ci, c) in [(ka, ck), (la, cl)] {
                    let r = p - c.axis * c.t;
                    let (cs, sn) = (r.dot(&c.e1) / c.rho, r.dot(&c.e2) / c.rho);
                    scratch.crossings.push((ci as u32, sn.atan2(cs), cs, sn));
                }
            }
        }
    }
    scratch.crossings.sort_unstable_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));

    // Pole: the candidate direction whose south pole −h z is farthest (in angle) from every circle.
    let mut z = Vec3::z();
    {
        let mut best = -1.0;
        for cand in pole_candidates() {
            let q = -cand;
            let mut worst = f64::INFINITY;
            // Distance of q from each circle's plane (a monotone proxy of the angular distance).
            for c in &scratch.circles {
                worst = worst.min((q.dot(&c.axis) * h - c.t).abs());
            }
            if worst > best {
                best = worst;
                z = cand;
            }
        }
    }

    let mut res = SphereSelf::default();
    // Γ and S of full covers differ only by their weight w_i: accumulate per unit weight.
    let mut full_gamma_unit = Vec3::zeros();
    let mut full_scalar_unit = 0.0;
    #[cfg(test)]
    if scratch.test_every_circle {
        scratch.relation.fill(Relation::Test);
    }
    // Per-circle constants of the scalar area.
    scratch.consts.clear();
    for c in &scratch.circles {
        scratch.consts.push(area_consts(c, h, &z));
    }
    let mut cursor = 0usize;
    for ka in 0..nc {
        let first = cursor;
        while cursor < scratch.crossings.len() && scratch.crossings[cursor].0 as usize == ka {
            cursor += 1;
        }
        let nang = cursor - first;
        let narcs = nang.max(1);
        let ck = scratch.circles[ka];
        let kc = scratch.consts[ka];
        // The circles that may cover points of circle k, ascending, so that the covered list
        // and the coverage sum below are those of a test against every circle.
        scratch.candidates.clear();
        for (la, (rel, cl)) in scratch.relation[ka * nc..(ka + 1) * nc].iter().zip(&scratch.circles).enumerate() {
            if la != ka && *rel != Relation::Apart {
                scratch.candidates.push(Candidate {
                    axis: cl.axis,
                    t: cl.t,
                    w: cl.w,
                    index: la as u32,
                    holds: *rel == Relation::Holds,
                });
            }
        }
        for ai in 0..narcs {
            let (e1, e2) = if nang == 0 {
                ((0.0, 1.0, 0.0), (2.0 * PI, 1.0, 0.0))
            } else {
                let a = scratch.crossings[first + ai];
                let b = scratch.crossings[first + (ai + 1) % nang];
                let th2 = if ai + 1 < nang { b.1 } else { b.1 + 2.0 * PI };
                ((a.1, a.2, a.3), (th2, b.2, b.3))
            };
            let dth = e2.0 - e1.0;
            if dth < tol.min_arc_angle {
                continue;
            }
            res.arcs += 1;
            // Arc midpoint direction: bisector of the end directions (sign flipped past π).
            let (mut mc, mut ms) = (e1.1 + e2.1, e1.2 + e2.2);
            let norm = (mc * mc + ms * ms).sqrt();
            if norm > 1e-6 {
                let sg = if dth > PI { -1.0 } else { 1.0 };
                mc *= sg / norm;
                ms *= sg / norm;
            } else {
                let (sn, cs) = (0.5 * (e1.0 + e2.0)).sin_cos();
                mc = cs;
                ms = sn;
            }
            let p = ck.axis * ck.t + (ck.e1 * mc + ck.e2 * ms) * ck.rho;
            // Coverage of the arc midpoint by the other circles (full covers are in s_full).
            scratch.covered.clear();
            let mut s0 = s_full;
            for c in &scratch.candidates {
                let dotp = p.x * c.axis.x + p.y * c.axis.y + p.z * c.axis.z;
                if c.holds || dotp > c.t {
                    scratch.covered.push(c.index);
                    s0 += c.w;
                }
            }
            let va = arc_vector_area(&ck, e1, e2);
            // The scalar area (three of the arc's four transcendental calls) is needed for the
            // scalar twins, or for the free area where the arc bounds the free surface.
            let sa = if out_scalar.is_some() || s0 == 0.0 { arc_scalar_area(&kc, e1, e2) } else { 0.0 };
            // σ⁻σ⁺ on the cap side (inside B_k) and on the far side.
            let f_in = 1.0 / ((s0 + ck.w + wj) * (s0 + ck.w));
            let f_out = if s0 > 0.0 { 1.0 / ((s0 + wj) * s0) } else { 0.0 };
            let diff = wj * (f_in - f_out);
            for &la in scratch.covered.iter() {
                let cl = &scratch.circles[la as usize];
                out_gamma[cl.slot as usize] -= va * (cl.w * diff);
            }
            full_gamma_unit -= va * diff;
            let fk = ck.w * wj * f_in;
            out_gamma[ck.slot as usize] -= va * fk;
            if let Some(sc) = out_scalar.as_deref_mut() {
                for &la in scratch.covered.iter() {
                    let cl = &scratch.circles[la as usize];
                    sc[cl.slot as usize] -= sa * (cl.w * diff);
                }
                full_scalar_unit -= sa * diff;
                sc[ck.slot as usize] -= sa * fk;
                res.self_scalar += wj * (1.0 / (s0 + ck.w + wj) - 1.0 / (s0 + wj)) * sa;
            }
            if s0 == 0.0 {
                res.boundary_vector -= va;
                res.boundary_area -= sa;
            }
        }
    }
    // The face that contains the south pole −h z gets the 4πh² of the 1-form's singularity.
    let q = -z * h;
    let mut s_pole = s_full;
    scratch.covered.clear();
    for (la, cl) in scratch.circles.iter().enumerate() {
        if q.dot(&cl.axis) > cl.t {
            scratch.covered.push(la as u32);
            s_pole += cl.w;
        }
    }
    let area = 4.0 * PI * h2;
    if s_pole == 0.0 {
        res.boundary_area += area;
    }
    for &(slot, wi) in scratch.full.iter() {
        out_gamma[slot as usize] += full_gamma_unit * wi;
    }
    if let Some(sc) = out_scalar {
        res.self_scalar += wj / (s_pole + wj) * area;
        if s_pole != 0.0 {
            let g_unit = -wj / ((s_pole + wj) * s_pole) * area;
            for &la in scratch.covered.iter() {
                let cl = &scratch.circles[la as usize];
                sc[cl.slot as usize] += cl.w * g_unit;
            }
            full_scalar_unit += g_unit;
        }
        for &(slot, wi) in scratch.full.iter() {
            sc[slot as usize] += full_scalar_unit * wi;
        }
    }
    res
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// One sphere with every output, classified or testing every circle.
    fn evaluate(nbrs: &[(Vec3, f64, f64)], every: bool, scratch: &mut ArcScratch) -> (Vec<Vec3>, Vec<f64>, SphereSelf) {
        let mut gamma = vec![Vec3::zeros(); nbrs.len()];
        let mut scalar = vec![0.0; nbrs.len()];
        scratch.test_every_circle = every;
        let res = process_sphere(
            &Vec3::new(0.1, -0.2, 0.3),
            1.05,
            1.0,
            nbrs.iter().map(|n| n.0 + Vec3::new(0.1, -0.2, 0.3)),
            nbrs.iter().map(|n| n.1),
            nbrs.iter().map(|n| n.2),
            &ArcTolerances::default(),
            scratch,
            SphereOutput { gamma: &mut gamma, scalar: Some(&mut scalar) },
        );
        (gamma, scalar, res)
    }

    /// The classification of circle pairs only skips coverage tests whose answer is known, so
    /// every output is bitwise that of testing each arc midpoint against every circle: on
    /// jittered lattices, mixed radii and weights, and neighbours placed so that circles nearly
    /// touch or nearly nest (within 1e-15–1e-6 of h), where a wrong skip would show.
    #[test]
    fn classified_coverage_is_bitwise_the_test_against_every_circle() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut scratch = ArcScratch::default();
        let mut skipped = 0usize;
        for case in 0..300 {
            let mut nbrs = Vec::new();
            for i in -2i32..=2 {
                for j in -2i32..=2 {
                    for k in -2i32..=2 {
                        let jit = if case % 3 == 0 { 0.0 } else { 0.05 };
                        let x = Vec3::new(i as f64, j as f64, k as f64)
                            + Vec3::new(
                                rng.random_range(-jit..=jit),
                                rng.random_range(-jit..=jit),
                                rng.random_range(-jit..=jit),
                            );
                        let hk = match case % 4 {
                            0 | 1 => 1.05,
                            2 => [0.525, 1.05, 2.1][rng.random_range(0..3)],
                            _ => rng.random_range(0.4..2.2),
                        };
                        let wk = if case % 5 == 4 { rng.random_range(0.1..=1.0) } else { 1.0 };
                        if x.norm() > 0.0 && x.norm() < 1.05 + hk {
                            nbrs.push((x, hk, wk));
                        }
                    }
                }
            }
            // Two neighbours whose circles nearly touch, or nearly nest.
            let a = Vec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0))
                .normalize();
            let t1: f64 = rng.random_range(0.1..0.9);
            let theta1 = (t1 / 1.05).acos();
            let theta2: f64 = rng.random_range(0.2..1.0);
            let eps = 10f64.powi(-rng.random_range(6..16)) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let sep = if case % 2 == 0 { theta1 + theta2 + eps } else { (theta1 - theta2).abs() + eps };
            let perp = a.cross(&Vec3::new(0.3, 0.5, 0.8)).normalize();
            let b = (a * sep.cos() + perp * sep.sin()).normalize();
            // Equal radii: the circle of a neighbour at distance d sits at t = d/2.
            for (dir, th) in [(a, theta1), (b, theta2)] {
                let d = 2.0 * 1.05 * th.cos();
                nbrs.push((dir * d, 1.05, 1.0));
            }
            let classified = evaluate(&nbrs, false, &mut scratch);
            skipped += scratch.relation.iter().filter(|r| **r != Relation::Test).count();
            let every = evaluate(&nbrs, true, &mut scratch);
            for (s, (g1, g2)) in classified.0.iter().zip(&every.0).enumerate() {
                for c in 0..3 {
                    assert_eq!(g1[c].to_bits(), g2[c].to_bits(), "case {case}, Γ at slot {s}");
                }
            }
            for (s1, s2) in classified.1.iter().zip(&every.1) {
                assert_eq!(s1.to_bits(), s2.to_bits(), "case {case}, S");
            }
            assert_eq!(classified.2, every.2, "case {case}, self sums");
        }
        assert!(skipped > 10_000, "the classification skipped only {skipped} pair tests");
    }
}
