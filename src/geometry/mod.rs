//! FVPM geometry of one configuration: volumes Vᵢ, interaction vectors Γᵢⱼ, βᵢⱼ and boundary
//! vectors βᵇᵢ of spherical top-hat kernels (method.md §1–2).
//!
//! Storage follows the neighbour CSR ([`NeighbourCsr`]): for slot `s` of particle `o` whose
//! neighbour is `n`, `gamma_on[s] = Γ_{n o}` — the integral on the surface of sphere `o`. Hence
//! for particle `i` and its neighbour `j` at slot `s`:
//!
//! `βᵢⱼ = Γᵢⱼ − Γⱼᵢ = gamma_on[mirror[s]] − gamma_on[s]`,
//!
//! and the same expression evaluated at `mirror[s]` is bitwise `−βᵢⱼ`. The hot loops read
//! `Γᵢⱼ` from `gamma_in[s]`, a copy of `gamma_on[mirror[s]]` aligned with slot `s` (kept in step
//! by [`Geometry::compute`] and [`Geometry::sync_gamma_in`]), so a row's pass streams its own
//! slots instead of gathering every neighbour's mirror slot; the values are the same floats.
//!
//! Each sphere is processed independently ([`interaction::process_sphere`]), in parallel. A
//! sphere only needs re-evaluation when its neighbourhood has changed shape: [`Geometry::compute`]
//! takes an optional list of spheres so the solver can refresh only deformed neighbourhoods
//! (the amortisation strategy documented in BENCHMARKS.md).

pub mod interaction;

use crate::math::{Mat3, Vec3};
use crate::neighbours::NeighbourCsr;
use crate::par::SyncSlice;
use interaction::{process_sphere, ArcScratch, ArcTolerances, SphereOutput};
use rayon::prelude::*;
use std::cell::RefCell;

thread_local! {
    static SCRATCH: RefCell<ArcScratch> = RefCell::new(ArcScratch::default());
}

/// Interaction vectors and surface sums of one configuration.
#[derive(Clone, Debug, Default)]
pub struct Geometry {
    /// `Γ_{n o}` per CSR slot (m²), see the module docs.
    pub gamma_on: Vec<Vec3>,
    /// `gamma_in[s] = gamma_on[mirror[s]] = Γᵢⱼ` for slot `s = (i, j)` (m²): the same values as
    /// the mirror slots, stored in row order for the passes over a row.
    pub gamma_in: Vec<Vec3>,
    /// `S_{n o}` per CSR slot (m²): scalar twin of `gamma_on`, used for exact volumes; current
    /// after [`Geometry::compute`], not maintained by [`Geometry::compute_vectors`].
    pub scalar_on: Vec<f64>,
    /// `S_oo = ∫_{∂B_o} w_o/σ⁻ dS` per particle (m²); maintained as `scalar_on`.
    pub self_scalar: Vec<f64>,
    /// Free-surface vector βᵇᵢ per particle (m²).
    pub boundary_vector: Vec<Vec3>,
    /// Free-surface area Aᵇᵢ per particle (m²).
    pub boundary_area: Vec<f64>,
    /// Arcs processed per particle at its last evaluation.
    pub arcs: Vec<u32>,
    /// Tolerances of the arc algorithm.
    pub tolerances: ArcTolerances,
}

impl Geometry {
    /// Evaluates the spheres listed in `subset` (all when `None`). `weights` are the kernel
    /// weights wᵢ (1 for every live particle; a fading particle has 0 < w < 1). When the
    /// neighbour lists changed since the last call, every sphere must be evaluated.
    ///
    /// A subset is given as a list, not a mask, so that the parallel loop splits the work by
    /// sphere count: the deformed spheres of an impact sit in one block of indices, which a
    /// split of the index range would hand to a single thread.
    pub fn compute(&mut self, x: &[Vec3], h: &[f64], w: &[f64], nb: &NeighbourCsr, subset: Option<&[u32]>) {
        self.evaluate(x, h, w, nb, subset, true);
    }

    /// Re-evaluates Γ, βᵇ and Aᵇ of the spheres in `subset` (as [`Geometry::compute`], bitwise
    /// the same values) but not the scalar twins `S` and `S_jj`, which only the exact volumes of
    /// [`Geometry::volumes_into`] read: between full evaluations the solver's volumes follow
    /// `dVᵢ/dt` instead, so the amortised refresh skips three of the four transcendental calls
    /// of every interior arc. `scalar_on` and `self_scalar` of these spheres are left stale:
    /// call [`Geometry::compute`] on all spheres before [`Geometry::volumes_into`].
    pub fn compute_vectors(&mut self, x: &[Vec3], h: &[f64], w: &[f64], nb: &NeighbourCsr, subset: &[u32]) {
        self.evaluate(x, h, w, nb, Some(subset), false);
    }

    fn evaluate(&mut self, x: &[Vec3], h: &[f64], w: &[f64], nb: &NeighbourCsr, subset: Option<&[u32]>, scalars: bool) {
        let n = x.len();
        let m = nb.index.len();
        self.gamma_on.resize(m, Vec3::zeros());
        self.gamma_in.resize(m, Vec3::zeros());
        self.scalar_on.resize(m, 0.0);
        self.self_scalar.resize(n, 0.0);
        self.boundary_vector.resize(n, Vec3::zeros());
        self.boundary_area.resize(n, 0.0);
        self.arcs.resize(n, 0);
        let tol = self.tolerances;
        let g = SyncSlice::new(&mut self.gamma_on);
        let s = SyncSlice::new(&mut self.scalar_on);
        let ss = SyncSlice::new(&mut self.self_scalar);
        let bv = SyncSlice::new(&mut self.boundary_vector);
        let ba = SyncSlice::new(&mut self.boundary_area);
        let ar = SyncSlice::new(&mut self.arcs);
        let count = subset.map_or(n, <[u32]>::len);
        let min_len = if subset.is_some() { 1 } else { 16 };
        // Each thread's scratch is sized for the largest sphere of the lists at once: otherwise
        // it grows whenever a thread first meets a larger sphere (the interface spheres of a
        // refined target, which the amortised geometry re-evaluates rarely), i.e. allocates
        // inside the time-step loop at moments that depend on the thread schedule.
        let largest = (0..n).map(|j| nb.range(j).len()).max().unwrap_or(0);
        (0..count).into_par_iter().with_min_len(min_len).for_each(|k| {
            let j = subset.map_or(k, |l| l[k] as usize);
            let r = nb.range(j);
            let idx = &nb.index[r.clone()];
            // SAFETY: sphere j owns its CSR slots and its per-particle entries.
            let (gs, sc) = unsafe { (g.slice_mut(r.start, r.end), s.slice_mut(r.start, r.end)) };
            let res = SCRATCH.with(|cell| {
                let mut scratch = cell.borrow_mut();
                scratch.reserve_for(largest);
                process_sphere(
                    &x[j],
                    h[j],
                    w[j],
                    idx.iter().map(|&k| x[k as usize]),
                    idx.iter().map(|&k| h[k as usize]),
                    idx.iter().map(|&k| w[k as usize]),
                    &tol,
                    &mut scratch,
                    SphereOutput { gamma: gs, scalar: scalars.then_some(sc) },
                )
            });
            unsafe {
                if scalars {
                    ss.write(j, res.self_scalar);
                }
                bv.write(j, res.boundary_vector);
                ba.write(j, res.boundary_area);
                ar.write(j, res.arcs);
            }
        });
        self.sync_gamma_in(nb, subset);
    }

    /// Copies `gamma_on[s]` of the rows in `rows` (all rows when `None`) to their mirror slots
    /// in [`Geometry::gamma_in`]. [`Geometry::compute`] does it for the rows it evaluates; a
    /// caller that moves `gamma_on` values between slots itself (the solver carrying rows
    /// across a neighbour-list rebuild) calls it with `None` afterwards.
    pub fn sync_gamma_in(&mut self, nb: &NeighbourCsr, rows: Option<&[u32]>) {
        self.gamma_in.resize(nb.index.len(), Vec3::zeros());
        let gi = SyncSlice::new(&mut self.gamma_in);
        let g = &self.gamma_on;
        let count = rows.map_or(nb.n(), <[u32]>::len);
        (0..count).into_par_iter().with_min_len(64).for_each(|k| {
            let j = rows.map_or(k, |l| l[k] as usize);
            for s in nb.range(j) {
                // SAFETY: `mirror` is a permutation of the slots, so each target slot is
                // written by exactly one source slot.
                unsafe { gi.write(nb.mirror[s] as usize, g[s]) };
            }
        });
    }

    /// `βᵢⱼ` at slot `s` (particle `i`, neighbour `nb.index[s]`), m².
    #[inline]
    pub fn beta(&self, nb: &NeighbourCsr, s: usize) -> Vec3 {
        debug_assert!(self.gamma_in[s] == self.gamma_on[nb.mirror[s] as usize], "gamma_in out of step at slot {s}");
        self.gamma_in[s] - self.gamma_on[s]
    }

    /// Exact volumes `V_i = ⅓[h_i S_ii + Σ_j (h_j S_ij + (x_j − x_i)·Γ_ij)]` (m³).
    pub fn volumes_into(&self, x: &[Vec3], h: &[f64], nb: &NeighbourCsr, out: &mut Vec<f64>) {
        out.resize(x.len(), 0.0);
        out.par_iter_mut().enumerate().for_each(|(i, v)| *v = self.volume_of(x, h, nb, i));
    }

    /// The exact volume of particle `i` ([`Geometry::volumes_into`]); needs the scalars of
    /// sphere `i` and of its neighbours' spheres to be current.
    #[inline]
    pub fn volume_of(&self, x: &[Vec3], h: &[f64], nb: &NeighbourCsr, i: usize) -> f64 {
        let mut acc = h[i] * self.self_scalar[i];
        for s in nb.range(i) {
            let j = nb.index[s] as usize;
            let mi = nb.mirror[s] as usize; // slot (j, i): Γ_ij, S_ij on sphere j
            acc += h[j] * self.scalar_on[mi] + (x[j] - x[i]).dot(&self.gamma_on[mi]);
        }
        acc / 3.0
    }

    /// Volume of the union of supports from the free surface alone,
    /// `|Ω| = ⅓ Σ_j [h_j Aᵇ_j + (x_j − c)·βᵇ_j]` with `c` the first particle (m³). An
    /// independent check of `Σ V_i = |Ω|`.
    pub fn union_volume(&self, x: &[Vec3], h: &[f64]) -> f64 {
        let c = x.first().copied().unwrap_or_else(Vec3::zeros);
        crate::par::chunked_sum(x.len(), |j| {
            (h[j] * self.boundary_area[j] + (x[j] - c).dot(&self.boundary_vector[j])) / 3.0
        })
    }

    /// Closure residual of particle `i`, `‖Σⱼ βᵢⱼ + βᵇᵢ‖ / Σⱼ ‖βᵢⱼ‖` (dimensionless).
    pub fn closure_residual(&self, nb: &NeighbourCsr, i: usize) -> f64 {
        let mut sum = self.boundary_vector[i];
        let mut mag = 0.0;
        for s in nb.range(i) {
            let b = self.beta(nb, s);
            sum += b;
            mag += b.norm();
        }
        if mag > 0.0 {
            sum.norm() / mag
        } else {
            sum.norm()
        }
    }

    /// Moment matrix `Mᵢ = (1/2Vᵢ) Σⱼ (xⱼ − xᵢ) ⊗ βᵢⱼ` (equals I on regular lattices).
    pub fn moment_matrix(&self, x: &[Vec3], v: &[f64], nb: &NeighbourCsr, i: usize) -> Mat3 {
        let mut m = Mat3::zeros();
        for s in nb.range(i) {
            let j = nb.index[s] as usize;
            m += (x[j] - x[i]) * self.beta(nb, s).transpose();
        }
        m / (2.0 * v[i])
    }

    /// Exact `dVᵢ/dt = Σⱼ (Γᵢⱼ·ẋⱼ − Γⱼᵢ·ẋᵢ) + βᵇᵢ·ẋᵢ` for fixed supports (method.md §1.4), m³/s.
    pub fn volume_rate_into(&self, xdot: &[Vec3], nb: &NeighbourCsr, out: &mut Vec<f64>) {
        out.resize(xdot.len(), 0.0);
        out.par_iter_mut().enumerate().for_each(|(i, r)| {
            let mut acc = self.volume_rate_boundary(i, &xdot[i]);
            for s in nb.range(i) {
                acc += self.volume_rate_slot(s, &xdot[nb.index[s] as usize], &xdot[i]);
            }
            *r = acc;
        });
    }

    /// The free-surface term `βᵇᵢ·ẋᵢ` that starts the sum of [`Geometry::volume_rate_into`].
    #[inline(always)]
    pub fn volume_rate_boundary(&self, i: usize, xdot_i: &Vec3) -> f64 {
        self.boundary_vector[i].dot(xdot_i)
    }

    /// The term `Γᵢⱼ·ẋⱼ − Γⱼᵢ·ẋᵢ` of slot `s` (row i, neighbour j) in [`Geometry::volume_rate_into`].
    #[inline(always)]
    pub fn volume_rate_slot(&self, s: usize, xdot_j: &Vec3, xdot_i: &Vec3) -> f64 {
        self.gamma_in[s].dot(xdot_j) - self.gamma_on[s].dot(xdot_i)
    }
}
