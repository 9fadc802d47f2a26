//! Kick–drift–kick (velocity Verlet) integration of the target particles and the sphere
//! (method.md §4.4), and the per-particle body forces of the step.
//!
//! `u ← u + ½Δt a`, `x ← x + Δt (u + δu)` (δu the ALE shift velocity, zero without shifting),
//! forces at the new positions, `a = f/m`, `u ← u + ½Δt a`. Fixed particles keep `u = 0`; the
//! force they would have received goes to the support (`support_force`, `support_impulse`),
//! accumulated with the same half kicks as the particles so the momentum balance closes to
//! round-off.

use super::{EnergyBook, World};
use crate::math::Vec3;
use crate::particles::Particles;
use rayon::prelude::*;

/// First half kick and drift of the particles and of the sphere (with the forces of the last
/// evaluation in `world.acceleration` and each erodent's `force` and `torque`).
pub(super) fn kick_and_drift(world: &mut World, shift: Option<&[Vec3]>, gravity: Vec3, rotation: bool, dt: f64) {
    let p = &mut world.particles;
    let acc = &world.acceleration;
    p.velocity
        .par_iter_mut()
        .zip(p.position.par_iter_mut())
        .zip(acc.par_iter())
        .zip(p.fixed.par_iter())
        .enumerate()
        .for_each(|(i, (((v, x), a), &fixed))| {
            if fixed {
                *v = Vec3::zeros();
            } else {
                *v += a * (0.5 * dt);
                *x += *v * dt;
                if let Some(du) = shift {
                    *x += du[i] * dt;
                }
            }
        });
    world.support_impulse += world.support_force * (0.5 * dt);
    for e in world.erodents.iter_mut() {
        e.kick(gravity, rotation, dt);
        e.sphere.position += e.sphere.velocity * dt;
    }
}

/// Second half kick with the new forces: `aᵢ = (fᵢ/mᵢ) ∘ mask` (the velocity constraint of
/// verification runs), the support's reaction from the fixed particles (summed in a fixed
/// order), each erodent's kick from its `force` and `torque`.
pub(super) fn closing_kick(world: &mut World, force: &[Vec3], mask: Vec3, gravity: Vec3, rotation: bool, dt: f64) {
    let p = &mut world.particles;
    let n = p.len();
    let acc = &mut world.acceleration;
    acc.resize(n, Vec3::zeros());
    let fixed = &p.fixed;
    let mass = &p.mass;
    acc.par_iter_mut().zip(p.velocity.par_iter_mut()).enumerate().for_each(|(i, (a, v))| {
        if fixed[i] {
            *a = Vec3::zeros();
            *v = Vec3::zeros();
        } else {
            *a = (force[i] / mass[i]).component_mul(&mask);
            *v += *a * (0.5 * dt);
        }
    });
    let reaction = crate::par::chunked_sum_vec3(n, |i| if fixed[i] { force[i] } else { Vec3::zeros() });
    world.support_force = reaction;
    world.support_impulse += reaction * (0.5 * dt);
    for e in world.erodents.iter_mut() {
        e.kick(gravity, rotation, dt);
    }
}

/// Body forces added to `force`: gravity `mᵢ g` and mass-proportional damping
/// `−cᵢ mᵢ uᵢ` with `cᵢ = c_b wᵢ + c_g` (`wᵢ` the absorbing-layer profile `Particles::damping`,
/// `c_g` the relaxation's global rate). Books their work over the step (fixed-order sums):
/// damping `Δt Σ cᵢ mᵢ |uᵢ|²` (removed), gravity `Δt Σ mᵢ g·uᵢ`.
pub(super) fn body_forces(
    p: &Particles,
    gravity: Vec3,
    boundary_damping: f64,
    global_damping: f64,
    dt: f64,
    force: &mut [Vec3],
    energy: &mut EnergyBook,
) {
    let n = p.len();
    let (g, cb, cg) = (gravity, boundary_damping, global_damping);
    force.par_iter_mut().enumerate().for_each(|(i, f)| {
        let c = cb * p.damping[i] + cg;
        *f += g * p.mass[i] - p.velocity[i] * (c * p.mass[i]);
    });
    energy.damping +=
        dt * crate::par::chunked_sum(n, |i| (cb * p.damping[i] + cg) * p.mass[i] * p.velocity[i].norm_squared());
    energy.gravity_work += dt * crate::par::chunked_sum(n, |i| p.mass[i] * g.dot(&p.velocity[i]));
}
