//! Time-step selection (method.md §4.4): `Δt = min(C min Δxᵢ/(c_L + |uᵢ|), C_c min 2√(mᵢ/kᵢ))`.
//!
//! The contact stiffness `kᵢ = dfₙ/dδ` is evaluated at the overlap the particle would reach
//! after one more acoustic step at the current closing speed, so the limit tightens before the
//! overlap grows. Minima are order-independent, so the result does not depend on threads.

use super::{SolverParams, World};
use crate::contact::hertz;
use crate::contact::ContactParams;
use rayon::prelude::*;

/// Stable step for the current state (s), `c_long` the target's longitudinal wave speed.
pub fn stable_dt(params: &SolverParams, contact: &ContactParams, c_long: f64, world: &World) -> f64 {
    let p = &world.particles;
    let c = c_long;
    let cfl = params.cfl;
    let acoustic = (0..p.len())
        .into_par_iter()
        .map(|i| cfl * p.spacing[i] / (c + p.velocity[i].norm()))
        .reduce(|| f64::INFINITY, f64::min);
    with_contact_limit(params, contact, world, acoustic, acoustic)
}

/// The fine substep of a multi-rate cycle ([`super::multirate`]), held for the cycle: level l
/// steps at `2ˡ Δt`, so the acoustic limit is `Δt = C minᵢ (Δxᵢ/2^{lᵢ})/(c_L + |uᵢ|)`; the
/// contact limit is the single-rate one at the cycle's start (one acoustic step of look-ahead).
/// Held over a cycle of 4 while the overlap grows, that step can exceed the single-rate choice
/// of the last substeps by up to `((δ + 4s)/(δ + s))^{1/4} ≤ 4^{1/4}` (s the look-ahead
/// overlap; k ∝ √δ), i.e. `contact_cfl` 0.6 acts as ≤ 0.85 at a first touch: stable. Looking
/// ahead over the whole cycle instead took 21 % more contact substeps on the standard impact
/// and moved its peak force by 0.17 % and its restitution by 0.06 % (BENCHMARKS.md).
pub fn stable_dt_multirate(params: &SolverParams, contact: &ContactParams, c_long: f64, world: &World) -> f64 {
    let p = &world.particles;
    let (c, cfl) = (c_long, params.cfl);
    let acoustic = (0..p.len())
        .into_par_iter()
        .map(|i| cfl * (p.spacing[i] / (1u64 << p.level[i]) as f64) / (c + p.velocity[i].norm()))
        .reduce(|| f64::INFINITY, f64::min);
    with_contact_limit(params, contact, world, acoustic, acoustic)
}

/// `min(acoustic, C_c min 2√(mᵢ/kᵢ))` over the particles near a sphere, `kᵢ` at the overlap
/// reached after a further time `ahead` at the current closing speed.
fn with_contact_limit(params: &SolverParams, contact: &ContactParams, world: &World, acoustic: f64, ahead: f64) -> f64 {
    let p = &world.particles;
    let mut dt = acoustic;
    if world.erodents.is_empty() {
        return dt;
    }
    let h_max = p.support_radius.iter().cloned().fold(0.0, f64::max);
    for sp in world.erodents.iter().map(|e| &e.sphere) {
        let cp = contact;
        for i in 0..p.len() {
            let d = (p.position[i] - sp.position).norm();
            let rc = p.support_radius[i];
            if d > sp.radius + h_max + 2.0 * rc {
                continue;
            }
            let closing = (sp.velocity - p.velocity[i]).norm();
            let delta = (sp.radius + rc - d + closing * ahead).max(0.0);
            if delta <= 0.0 {
                continue;
            }
            let k = hertz::stiffness(
                cp.penalty_factor,
                cp.effective_modulus,
                hertz::effective_radius(sp.radius, rc),
                delta,
            );
            dt = dt.min(params.contact_cfl * hertz::stable_dt(p.mass[i], k));
        }
    }
    dt
}
