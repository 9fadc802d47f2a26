//! Removal of failed particles (damage ≥ 1) and of detached fragments (method.md §6.3).
//!
//! **What is eroded.** A removed particle takes its whole mass mᵢ with it: the eroded mass is
//! the sum of the removed particles' masses (the study's "removed from the system"), and
//! `remaining + eroded = initial` holds to round-off. Nothing is handed to the neighbours.
//!
//! **What the neighbours do.** Removing a support re-partitions the space it covered: the
//! surviving neighbours' geometric volumes Vⱼ grow into the hole. With `ρ = m/V` that would be
//! a sudden tension pulse (a 10 % volume jump is 10 GPa of tension). Instead each jump
//! `Vⱼ' − Vⱼ` is added to the neighbour's void volume V̂ⱼ ([`crate::particles::Particles::void_volume`]):
//! its material volume `Vⱼ − V̂ⱼ`, its density `ρⱼ = mⱼ/(Vⱼ − V̂ⱼ)`, pressure, mass and elastic
//! energy `(Vⱼ − V̂ⱼ)(s:s/4G + p²/2K)` are unchanged by the removal, so the removal creates no
//! energy (the removed particle's kinetic and elastic energy go to [`super::EnergyBook::removed`]).
//! The neighbour's faces βⱼₖ and its free-surface vector are those of the new geometry, so the
//! hole is a traction-free surface from the next step on. Only the geometry the removal
//! changed is evaluated again: the spheres of the removed particles' neighbours (whose
//! partition of unity changed) and, for their exact volumes, of those neighbours' neighbours;
//! the rest of the target keeps its amortised Γ and volumes. The same fold absorbs the drift
//! of the amortised volumes when the whole exact geometry is re-evaluated (impact boundaries,
//! [`fold_volume_jumps`]): geometry drift is neither erosion nor a pressure jump.
//!
//! **Diagnostic.** The earlier book, `ρ` times the domain volume the removal uncovered
//! (`Σ ρᵢVᵢ` of the removed particles minus `Σ ρⱼ(Vⱼ' − Vⱼ)` over their surviving neighbours),
//! is kept as [`super::World::lost_domain_mass`]; it is about 20 % of the removed mass for a
//! surface particle and near 0 for an interior one.
//!
//! **Fragments.** Particles no longer connected to the fixed base are removed and booked as
//! eroded too. Two particles are connected when their interface area |βᵢⱼ| is at least
//! [`super::SolverParams::connection_area_fraction`] times the face area min(Δxᵢ, Δxⱼ)² of
//! the finer of the two: a chip hanging by a sliver of support overlap is detached.

use super::{DamageRegularisation, FailureRecord, Solver, StepError, World};
use crate::geometry::Geometry;
use crate::material::damage::triaxiality;
use crate::neighbours::NeighbourCsr;
use crate::particles::Particles;
use std::collections::VecDeque;

/// Removes failed particles and detached fragments; returns how many were removed. It takes
/// the solver whole because a removal updates its state: neighbour lists, the geometry of the
/// spheres it touched, weights and the ALE reference of the surviving particles.
pub fn remove_failed(solver: &mut Solver, world: &mut World) -> Result<usize, StepError> {
    // Which particles stay: D < 1 (local), or D̄ < 1 where it was evaluated (nonlocal: NaN, not
    // evaluated, cannot fail).
    let mut keep: Vec<bool> = match solver.params.damage_regularisation {
        DamageRegularisation::Local => {
            if !world.particles.plastic.iter().any(|s| s.damage >= 1.0) {
                return Ok(0);
            }
            world.particles.plastic.iter().map(|s| s.damage < 1.0).collect()
        }
        DamageRegularisation::Nonlocal { length } => {
            if !solver.ws.nonlocal.evaluate(length, &world.particles, &world.failures) {
                return Ok(0);
            }
            solver.ws.nonlocal.nonlocal.iter().map(|d| d.is_nan() || *d < 1.0).collect()
        }
    };
    let mut total = 0;
    let mut fragment = false;
    loop {
        let removed_here = keep.iter().filter(|k| !**k).count();
        if removed_here == 0 {
            break;
        }
        total += removed_here;
        compact(solver, world, &keep, fragment);
        if world.particles.fixed.iter().all(|f| !f) {
            break; // no base to be connected to (free-body tests)
        }
        let frac = solver.params.connection_area_fraction;
        keep = connected_to_base(&solver.geometry, solver.neighbours.exact(), frac, &world.particles);
        fragment = true;
    }
    Ok(total)
}

/// Flood fill from the fixed base over the pairs whose interface area |βᵢⱼ| reaches
/// `frac · min(Δxᵢ, Δxⱼ)²` (`frac` = [`super::SolverParams::connection_area_fraction`]);
/// `true` for every particle reached.
pub fn connected_to_base(geometry: &Geometry, nb: &NeighbourCsr, frac: f64, p: &Particles) -> Vec<bool> {
    let mut reached = vec![false; p.len()];
    let mut queue: VecDeque<usize> = (0..p.len()).filter(|&i| p.fixed[i]).collect();
    for &i in &queue {
        reached[i] = true;
    }
    while let Some(i) = queue.pop_front() {
        for s in nb.range(i) {
            let j = nb.index[s] as usize;
            if reached[j] {
                continue;
            }
            let dx = p.spacing[i].min(p.spacing[j]);
            if geometry.beta(nb, s).norm() >= frac * dx * dx {
                reached[j] = true;
                queue.push_back(j);
            }
        }
    }
    reached
}

/// Adds the jump `Vᵢ − Vᵢ^old` of every volume to the void volume V̂ᵢ, so the material volume
/// `Vᵢ − V̂ᵢ` (hence ρᵢ and pᵢ) is what it was before the exact geometry was re-evaluated.
pub fn fold_volume_jumps(p: &mut Particles, old_volume: &[f64]) {
    for ((v_hat, v), v_old) in p.void_volume.iter_mut().zip(&p.volume).zip(old_volume) {
        *v_hat += v - v_old;
    }
}

/// Drops the particles with `!keep`, re-evaluates the geometry the removal changed (the
/// spheres of the removed particles' neighbours and of theirs, [`Solver::refresh_after_removal`];
/// everything exactly when the geometry is not amortised) and folds the volume jumps of the
/// survivors into their void volumes (module docs).
#[allow(clippy::needless_range_loop)] // several SoA arrays are indexed together
fn compact(solver: &mut Solver, world: &mut World, keep: &[bool], fragment: bool) {
    let g = solver.material.shear_modulus();
    let nonlocal = matches!(solver.params.damage_regularisation, DamageRegularisation::Nonlocal { .. })
        .then_some(&solver.ws.nonlocal.nonlocal[..]);
    let p = &world.particles;
    // Surviving neighbours of removed particles (for the lost-domain diagnostic).
    let mut beside = vec![false; p.len()];
    let mut removed_mass = 0.0;
    let mut removed_domain = 0.0;
    {
        let nb = solver.neighbours.exact();
        for i in 0..p.len() {
            if keep[i] {
                continue;
            }
            for s in nb.range(i) {
                let j = nb.index[s] as usize;
                beside[j] = keep[j];
            }
            let st = p.plastic[i];
            let eta = triaxiality(p.pressure[i], p.stress_dev[i].von_mises(), g);
            removed_mass += p.mass[i];
            removed_domain += p.density[i] * p.volume[i];
            world.energy.removed +=
                0.5 * p.mass[i] * p.velocity[i].norm_squared() + solver.particle_elastic_energy(p, i);
            world.failures.push(FailureRecord {
                id: p.id[i],
                eroded_mass: p.mass[i],
                plastic_work_density: st.plastic_work,
                ultimate_stress: st.peak_von_mises,
                stress_at_failure: p.stress_dev[i].von_mises(),
                failure_strain: st.eqps,
                triaxiality: Some(eta),
                at_strain_floor: !fragment && solver.material.damage.at_floor(eta, st.eqps_rate),
                fragment,
                position: Some([p.position[i].x, p.position[i].y, p.position[i].z]),
                spacing: Some(p.spacing[i]),
                stress: Some(p.stress_dev[i].with_pressure(p.pressure[i]).0),
                damage: Some(st.damage),
                nonlocal_damage: nonlocal
                    .filter(|_| !fragment)
                    .and_then(|d| d.get(i).copied())
                    .filter(|d| d.is_finite()),
                volume: Some(p.material_volume(i)),
            });
        }
    }
    let old_volume: Vec<f64> = (0..p.len()).filter(|&i| keep[i]).map(|i| p.volume[i]).collect();
    let old_density: Vec<f64> = (0..p.len()).filter(|&i| keep[i]).map(|i| p.density[i]).collect();
    let beside: Vec<bool> = (0..p.len()).filter(|&i| keep[i]).map(|i| beside[i]).collect();
    world.particles.retain(keep);
    crate::particles::retain_field(&mut world.acceleration, keep);
    for a in world.class_acceleration.iter_mut() {
        crate::particles::retain_field(a, keep);
    }
    solver.retain_held_rows(keep);
    solver.weights.truncate(world.particles.len());
    solver.retain_ale_reference(keep);
    if !solver.refresh_after_removal(world, keep) {
        solver.neighbours.invalidate();
        solver.refresh_geometry(world);
    }
    let p = &mut world.particles;
    let mut handed = 0.0;
    for i in 0..p.len() {
        if beside[i] {
            handed += old_density[i] * (p.volume[i] - old_volume[i]);
        }
    }
    fold_volume_jumps(p, &old_volume);
    world.eroded_mass += removed_mass;
    world.lost_domain_mass += removed_domain - handed;
}
