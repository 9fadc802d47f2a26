//! ALE particle shifting where the particle distribution distorts (method.md §3.1, ALE form).
//!
//! The particles move with `ẋᵢ = uᵢ + δuᵢ`. Distortion is measured against the configuration
//! the solver was built on (the start of the impact) through the centroid of the neighbours
//! weighted by the interface areas, `cᵢ = Σⱼ |βᵢⱼ| (xⱼ − xᵢ) / Σⱼ |βᵢⱼ|`:
//!
//! `eᵢ = P_b (cᵢ − cᵢ⁰)`,  `δxᵢ = Δt δuᵢ = r · ramp(|eᵢ|/(d₀ Δxᵢ)) · eᵢ`,
//!
//! a step of relative size `r` back towards the reference arrangement, with
//! `ramp(a) = clamp(a − 1, 0, 1)` above the threshold `d₀` and `P_b` removing the component
//! along the free-surface vector βᵇᵢ (the shift is tangential at free surfaces, so no flux
//! crosses them). Fixed particles and their neighbours do not shift. A reference is needed
//! because the absolute measures are not zero in an undistorted target: `Mᵢ = I` and
//! `cᵢ = 0` hold in the regular interior and under uniform deformation, but not at level
//! interfaces (one-sided spacing) or at free surfaces (the union-of-spheres boundary bulges),
//! where an absolute trigger would move particles that are not distorted.
//!
//! Moving the particles relative to the material exchanges volume between neighbours at the
//! rates `qᵢⱼ = Γᵢⱼ·δuⱼ − Γⱼᵢ·δuᵢ = −qⱼᵢ` (the δu part of the exact `dVᵢ/dt`). The material
//! swept across the interface carries the upwind state (donor cell):
//!
//! `Δmᵢ = Δt Σⱼ ρ_up qᵢⱼ`,  `Δ(m φ)ᵢ = Δt Σⱼ ρ_up φ_up qᵢⱼ`,  `up = j if qᵢⱼ > 0 else i`,
//!
//! for the momentum (φ = u) and every history variable (deviatoric stress, plastic strain and
//! its rate, damage, plastic work density, peak von Mises stress). The fluxes are antisymmetric
//! bitwise, so mass and momentum are conserved to round-off; the new values are convex
//! combinations of the old ones (no new extrema) while the outflow of a step stays below the
//! particle's mass. The cost is numerical diffusion; its kinetic and deviatoric-elastic energy
//! loss is booked in [`super::EnergyBook::ale_diffusion`].

use crate::geometry::Geometry;
use crate::math::{SymTensor3, Vec3};
use crate::neighbours::NeighbourCsr;
use crate::particles::{Particles, PlasticState};
use rayon::prelude::*;

/// Parameters of the shifting (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AleParams {
    /// Relative step `r` back towards the reference arrangement per time step (–);
    /// 0 = Lagrangian.
    pub shift: f64,
    /// Distortion threshold `d₀` on `|eᵢ|/Δxᵢ` (–).
    pub distortion: f64,
}

/// `ramp(a) = clamp(a − 1, 0, 1)` with `a = |e|/(d₀ Δx)`: no shift below the threshold, full
/// shift from twice it on.
#[inline]
pub fn ramp(a: f64) -> f64 {
    (a - 1.0).clamp(0.0, 1.0)
}

/// Neighbour centroids `cᵢ = Σⱼ |βᵢⱼ| (xⱼ − xᵢ) / Σⱼ |βᵢⱼ|` (m) into `out`.
pub fn centroid_offsets_into(geom: &Geometry, nb: &NeighbourCsr, x: &[Vec3], out: &mut Vec<Vec3>) {
    out.resize(x.len(), Vec3::zeros());
    out.par_iter_mut().enumerate().for_each(|(i, c)| *c = centroid_offset(geom, nb, x, i));
}

#[inline]
fn centroid_offset(geom: &Geometry, nb: &NeighbourCsr, x: &[Vec3], i: usize) -> Vec3 {
    let (mut sum_w, mut acc) = (0.0, Vec3::zeros());
    for s in nb.range(i) {
        let a = geom.beta(nb, s).norm();
        sum_w += a;
        acc += (x[nb.index[s] as usize] - x[i]) * a;
    }
    if sum_w > 0.0 {
        acc / sum_w
    } else {
        Vec3::zeros()
    }
}

/// Shift velocities `δuᵢ` (m/s) into `out` for the current positions and geometry against the
/// reference centroids `reference`; returns the number of shifted particles.
#[allow(clippy::too_many_arguments)]
pub fn shift_velocities_into(
    params: &AleParams,
    geom: &Geometry,
    nb: &NeighbourCsr,
    x: &[Vec3],
    spacing: &[f64],
    fixed: &[bool],
    reference: &[Vec3],
    dt: f64,
    out: &mut [Vec3],
) -> usize {
    out.par_iter_mut()
        .enumerate()
        .map(|(i, du)| {
            *du = Vec3::zeros();
            // Fixed particles and their neighbours keep still: no material crosses the support.
            let near_support = fixed[i] || nb.range(i).any(|s| fixed[nb.index[s] as usize]);
            if near_support || dt <= 0.0 || params.distortion <= 0.0 {
                return 0;
            }
            let mut e = centroid_offset(geom, nb, x, i) - reference[i];
            let bb = geom.boundary_vector[i];
            let bn = bb.norm_squared();
            if bn > 0.0 {
                e -= bb * (e.dot(&bb) / bn);
            }
            let w = ramp(e.norm() / (params.distortion * spacing[i]));
            if w == 0.0 {
                return 0;
            }
            *du = e * (params.shift * w / dt);
            1
        })
        .sum()
}

/// New state of the remap, one entry per particle (scratch kept across steps).
#[derive(Debug, Default)]
pub struct RemapScratch {
    mass: Vec<f64>,
    velocity: Vec<Vec3>,
    stress_dev: Vec<SymTensor3>,
    plastic: Vec<PlasticState>,
}

/// Mass-weighted state of a particle, `m φ` for every remapped field.
#[derive(Clone, Copy)]
struct Weighted {
    m: f64,
    mu: Vec3,
    ms: SymTensor3,
    pl: PlasticState,
}

impl Weighted {
    fn of(m: f64, u: Vec3, s: SymTensor3, pl: &PlasticState) -> Self {
        Weighted {
            m,
            mu: u * m,
            ms: s.scale(m),
            pl: PlasticState {
                eqps: m * pl.eqps,
                eqps_rate: m * pl.eqps_rate,
                damage: m * pl.damage,
                plastic_work: m * pl.plastic_work,
                peak_von_mises: m * pl.peak_von_mises,
            },
        }
    }

    fn add(&mut self, o: &Weighted) {
        self.m += o.m;
        self.mu += o.mu;
        self.ms = self.ms.add(&o.ms);
        self.pl.eqps += o.pl.eqps;
        self.pl.eqps_rate += o.pl.eqps_rate;
        self.pl.damage += o.pl.damage;
        self.pl.plastic_work += o.pl.plastic_work;
        self.pl.peak_von_mises += o.pl.peak_von_mises;
    }
}

/// Upwind remap of mass, momentum and history over a step of size `dt` with the shift
/// velocities `du` and the interaction vectors of the new positions. Returns the kinetic plus
/// deviatoric-elastic energy it removed (J), `shear_modulus` G giving `Vᵢ sᵢ:sᵢ/4G`.
pub fn remap_upwind(
    p: &mut Particles,
    geom: &Geometry,
    nb: &NeighbourCsr,
    du: &[Vec3],
    dt: f64,
    shear_modulus: f64,
    scratch: &mut RemapScratch,
) -> f64 {
    let n = p.len();
    let energy = |p: &Particles, i: usize| {
        0.5 * p.mass[i] * p.velocity[i].norm_squared()
            + p.material_volume(i) * p.stress_dev[i].double_dot(&p.stress_dev[i]) / (4.0 * shear_modulus)
    };
    let before = crate::par::chunked_sum(n, |i| energy(p, i));
    scratch.mass.resize(n, 0.0);
    scratch.velocity.resize(n, Vec3::zeros());
    scratch.stress_dev.resize(n, SymTensor3::ZERO);
    scratch.plastic.resize(n, PlasticState::default());
    {
        let pr = &*p;
        scratch
            .mass
            .par_iter_mut()
            .zip(scratch.velocity.par_iter_mut())
            .zip(scratch.stress_dev.par_iter_mut())
            .zip(scratch.plastic.par_iter_mut())
            .enumerate()
            .for_each(|(i, (((m, u), s), pl))| {
                let mut acc = Weighted::of(pr.mass[i], pr.velocity[i], pr.stress_dev[i], &pr.plastic[i]);
                for sl in nb.range(i) {
                    let j = nb.index[sl] as usize;
                    let g_ij = geom.gamma_on[nb.mirror[sl] as usize];
                    let g_ji = geom.gamma_on[sl];
                    let q = g_ij.dot(&du[j]) - g_ji.dot(&du[i]);
                    if q == 0.0 {
                        continue;
                    }
                    let up = if q > 0.0 { j } else { i };
                    let mdot = pr.density[up] * q * dt;
                    let flux = Weighted::of(mdot, pr.velocity[up], pr.stress_dev[up], &pr.plastic[up]);
                    acc.add(&flux);
                }
                let inv = 1.0 / acc.m;
                *m = acc.m;
                *u = acc.mu * inv;
                *s = acc.ms.scale(inv);
                *pl = PlasticState {
                    eqps: acc.pl.eqps * inv,
                    eqps_rate: acc.pl.eqps_rate * inv,
                    damage: acc.pl.damage * inv,
                    plastic_work: acc.pl.plastic_work * inv,
                    peak_von_mises: acc.pl.peak_von_mises * inv,
                };
            });
    }
    std::mem::swap(&mut p.mass, &mut scratch.mass);
    std::mem::swap(&mut p.velocity, &mut scratch.velocity);
    std::mem::swap(&mut p.stress_dev, &mut scratch.stress_dev);
    std::mem::swap(&mut p.plastic, &mut scratch.plastic);
    let after = crate::par::chunked_sum(n, |i| energy(p, i));
    before - after
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_is_zero_below_threshold_and_one_from_twice_it() {
        assert_eq!(ramp(0.5), 0.0);
        assert_eq!(ramp(1.0), 0.0);
        assert!((ramp(1.5) - 0.5).abs() < 1e-15);
        assert_eq!(ramp(3.0), 1.0);
    }
}
