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
            let delta = (sp.radius + rc - d + closing * acoustic).max(0.0);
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
