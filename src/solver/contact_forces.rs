//! Contact stage of a step: Hertz-penalty normal forces and Coulomb friction between the rigid
//! sphere and the target particles (method.md §5), applied to both bodies.
//!
//! Each particle is a sphere of its support radius rᵢ against the erodent's radius R: overlap
//! `δᵢ = R + rᵢ − |xᵢ − x_s|`, `fₙ,ᵢ = k_p (4/3) E* √R*ᵢ δᵢ^{3/2}` ([`hertz::normal_force`]),
//! friction from the tangential spring of [`friction::friction_force`]. The forces are summed
//! onto the sphere in ascending particle index, so the result does not depend on threads; the
//! sphere receives exactly the negated sum of what the particles receive (momentum to round-off).

use super::state::{ContactSummary, Erodent};
use super::workspace::ContactScratch;
use super::{StepInfo, World};
use crate::contact::{friction, hertz, ContactParams};
use crate::math::Vec3;
use crate::neighbours::NeighbourSearch;
use crate::particles::Particles;

/// Contact forces of this step: adds those of every erodent in flight, in launch order, to
/// `force` (per particle); sets each erodent's `force`, `torque` and `contact` figures, replaces
/// its `friction_springs` with the springs of the particles now in contact with it (sorted by
/// id); books the work on the target in `world.energy.contact_work`, and fills the contact
/// fields of `info` with the sums over the erodents (erodent–erodent contact is neglected).
pub(super) fn apply_contact_forces(
    neighbours: &NeighbourSearch,
    cp: &ContactParams,
    world: &mut World,
    dt: f64,
    scratch: &mut ContactScratch,
    force: &mut [Vec3],
    info: &mut StepInfo,
) {
    if world.erodents.is_empty() {
        return;
    }
    let p = &world.particles;
    let h_max = p.support_radius.iter().cloned().fold(0.0, f64::max);
    for e in world.erodents.iter_mut() {
        erodent_contact(neighbours, cp, p, h_max, e, dt, scratch, force, &mut world.energy.contact_work);
        let c = &e.contact;
        info.contacts += c.contacts;
        info.max_overlap = info.max_overlap.max(c.max_overlap);
        info.contact_force += c.contact_force;
        info.friction_force += c.friction_force;
        info.normal_force_on_target += c.normal_force_on_target;
        info.contact_force_magnitudes[0] += c.force_magnitudes[0];
        info.contact_force_magnitudes[1] += c.force_magnitudes[1];
    }
}

/// The contact of one erodent (module docs).
#[allow(clippy::too_many_arguments)]
fn erodent_contact(
    neighbours: &NeighbourSearch,
    cp: &ContactParams,
    p: &Particles,
    h_max: f64,
    e: &mut Erodent,
    dt: f64,
    scratch: &mut ContactScratch,
    force: &mut [Vec3],
    contact_work: &mut f64,
) {
    let sp = &e.sphere;
    neighbours.query_ball_into(&p.position, &sp.position, sp.radius + h_max, &mut scratch.candidates);
    scratch.forces.clear();
    scratch.springs.clear();
    let old_springs = &e.friction_springs;
    let mut c = ContactSummary::default();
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
        c.max_overlap = c.max_overlap.max(delta);
    }
    // Fixed order: ascending particle index.
    let (mut f_sphere, mut torque) = (Vec3::zeros(), Vec3::zeros());
    for &(iu, fnv, ft) in &scratch.forces {
        let i = iu as usize;
        let f = fnv + ft;
        force[i] += f;
        let lever = (p.position[i] - sp.position).normalize() * sp.radius;
        f_sphere -= f;
        torque -= lever.cross(&f);
        c.friction_force -= ft;
        c.normal_force_on_target += fnv;
        c.force_magnitudes[0] += fnv.norm();
        c.force_magnitudes[1] += ft.norm();
        *contact_work += f.dot(&p.velocity[i]) * dt;
    }
    // Springs of the particles in contact now, sorted by id for the next step's lookup
    // (copied, not swapped: each buffer then only grows when the contact count does).
    scratch.springs.sort_unstable_by_key(|s| s.0);
    e.friction_springs.clear();
    e.friction_springs.extend_from_slice(&scratch.springs);
    c.contacts = scratch.forces.len() as u32;
    c.contact_force = f_sphere;
    (e.force, e.torque, e.contact) = (f_sphere, torque, c);
}
