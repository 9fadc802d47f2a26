//! Contact stage of a step: Hertz-penalty normal forces and Coulomb friction between the rigid
//! sphere and the target particles (method.md §5), applied to both bodies.
//!
//! Each particle is a sphere of its support radius rᵢ against the erodent's radius R: overlap
//! `δᵢ = R + rᵢ − |xᵢ − x_s|`, `fₙ,ᵢ = k_p (4/3) E* √R*ᵢ δᵢ^{3/2}` ([`hertz::normal_force`]),
//! friction from the tangential spring of [`friction::friction_force`]. The forces are summed
//! onto the sphere in ascending particle index, so the result does not depend on threads; the
//! sphere receives exactly the negated sum of what the particles receive (momentum to round-off).

use super::workspace::ContactScratch;
use super::{StepInfo, World};
use crate::contact::{friction, hertz, ContactParams};
use crate::math::Vec3;
use crate::neighbours::NeighbourSearch;

/// Contact forces of this step: adds them to `force` (per particle), sets `world.sphere_force`
/// and `world.sphere_torque` (zero without a sphere), books their work on the target in
/// `world.energy.contact_work`, replaces `world.friction_springs` with the springs of the
/// particles now in contact (sorted by id), and fills the contact fields of `info`.
pub(super) fn apply_contact_forces(
    neighbours: &NeighbourSearch,
    cp: &ContactParams,
    world: &mut World,
    dt: f64,
    scratch: &mut ContactScratch,
    force: &mut [Vec3],
    info: &mut StepInfo,
) {
    world.sphere_force = Vec3::zeros();
    world.sphere_torque = Vec3::zeros();
    let Some(sp) = world.sphere.as_ref() else { return };
    let p = &world.particles;
    let h_max = p.support_radius.iter().cloned().fold(0.0, f64::max);
    neighbours.query_ball_into(&p.position, &sp.position, sp.radius + h_max, &mut scratch.candidates);
    scratch.forces.clear();
    scratch.springs.clear();
    let old_springs = &world.friction_springs;
    for &iu in &scratch.candidates {
        let i = iu as usize;
        let rc = p.support_radius[i];
        let d = p.position[i] - sp.position;
        let dist = d.norm();
        let delta = sp.radius + rc - dist;
        if delta <= 0.0 || dist == 0.0 {
            continue;
        }
        let nrm = d / dist;
        let rstar = hertz::effective_radius(sp.radius, rc);
        let fnm = hertz::normal_force(cp.penalty_factor, cp.effective_modulus, rstar, delta);
        let vc = sp.velocity + sp.angular_velocity.cross(&(nrm * sp.radius));
        let slip = p.velocity[i] - vc;
        let id = p.id[i];
        let mut spring = match old_springs.binary_search_by_key(&id, |s| s.0) {
            Ok(k) => old_springs[k].1,
            Err(_) => Vec3::zeros(),
        };
        let ft = friction::friction_force(
            cp.friction,
            cp.tangential_stiffness_ratio,
            fnm,
            delta,
            &nrm,
            &slip,
            dt,
            &mut spring,
        );
        if cp.friction > 0.0 {
            scratch.springs.push((id, spring));
        }
        scratch.forces.push((iu, nrm * fnm, ft));
        info.max_overlap = info.max_overlap.max(delta);
    }
    // Fixed order: ascending particle index.
    for &(iu, fnv, ft) in &scratch.forces {
        let i = iu as usize;
        let f = fnv + ft;
        force[i] += f;
        let lever = (p.position[i] - sp.position).normalize() * sp.radius;
        world.sphere_force -= f;
        world.sphere_torque -= lever.cross(&f);
        info.friction_force -= ft;
        info.normal_force_on_target += fnv;
        info.contact_force_magnitudes[0] += fnv.norm();
        info.contact_force_magnitudes[1] += ft.norm();
        world.energy.contact_work += f.dot(&p.velocity[i]) * dt;
    }
    // Springs of the particles in contact now, sorted by id for the next step's lookup
    // (copied, not swapped: each buffer then only grows when the contact count does).
    scratch.springs.sort_unstable_by_key(|s| s.0);
    world.friction_springs.clear();
    world.friction_springs.extend_from_slice(&scratch.springs);
    info.contacts = scratch.forces.len() as u32;
    info.contact_force = world.sphere_force;
}
