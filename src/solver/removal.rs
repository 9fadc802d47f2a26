//! Removal of failed particles (damage ≥ 1) and of detached fragments (method.md §6.3).
//!
//! Removing a support hands part of its volume to its neighbours (the partition of unity is
//! recomputed), which with `ρ = m/V` would be a sudden tension pulse. Option (b) of §6.3 is
//! used: after the exact geometry of the new configuration is computed, every surviving
//! particle whose volume changed keeps its density, `mⱼ ← mⱼ Vⱼ'/Vⱼ`, and that mass is taken
//! from the removed particle. The eroded mass is `mᵢ − Σⱼ Δmⱼ`, so
//! `remaining + eroded = initial` holds to round-off. Fragments no longer connected to the
//! fixed base through the neighbour graph are removed and booked as eroded too.

use super::{FailureRecord, Solver, StepError, World};
use crate::math::Vec3;
use std::collections::VecDeque;

/// Removes failed particles and detached fragments; returns how many were removed.
pub fn remove_failed(solver: &mut Solver, world: &mut World) -> Result<usize, StepError> {
    let failed = world.particles.plastic.iter().any(|s| s.damage >= 1.0);
    if !failed {
        return Ok(0);
    }
    let mut total = 0;
    let mut keep: Vec<bool> = world.particles.plastic.iter().map(|s| s.damage < 1.0).collect();
    let mut fragment = false;
    loop {
        let removed_here = keep.iter().filter(|k| !**k).count();
        if removed_here == 0 {
            break;
        }
        total += removed_here;
        compact(solver, world, &keep, fragment);
        // Detached fragments: flood fill from the fixed base over the exact neighbour graph.
        let p = &world.particles;
        let nb = solver.neighbours.exact();
        let mut reached = vec![false; p.len()];
        let mut queue: VecDeque<usize> = (0..p.len()).filter(|&i| p.fixed[i]).collect();
        for &i in &queue {
            reached[i] = true;
        }
        while let Some(i) = queue.pop_front() {
            for s in nb.range(i) {
                let j = nb.index[s] as usize;
                if !reached[j] {
                    reached[j] = true;
                    queue.push_back(j);
                }
            }
        }
        keep = reached;
        fragment = true;
        if p.fixed.iter().all(|f| !f) {
            break; // no base to be connected to (free-body tests)
        }
    }
    Ok(total)
}

/// Drops the particles with `!keep`, recomputes the geometry and moves mass as documented.
#[allow(clippy::needless_range_loop)] // several SoA arrays are indexed together
fn compact(solver: &mut Solver, world: &mut World, keep: &[bool], fragment: bool) {
    let old_volume: Vec<f64> = world.particles.volume.clone();
    let p = &world.particles;
    let mut removed_mass = 0.0;
    let mut first_record = world.failures.len();
    for i in 0..p.len() {
        if !keep[i] {
            let st = p.plastic[i];
            removed_mass += p.mass[i];
            world.energy.removed += 0.5 * p.mass[i] * p.velocity[i].norm_squared();
            world.failures.push(FailureRecord {
                id: p.id[i],
                eroded_mass: p.mass[i],
                plastic_work_density: st.plastic_work,
                ultimate_stress: st.peak_von_mises,
                failure_strain: st.eqps,
                fragment,
            });
        }
    }
    let mut kept_old_volume: Vec<f64> = Vec::with_capacity(p.len());
    for i in 0..p.len() {
        if keep[i] {
            kept_old_volume.push(old_volume[i]);
        }
    }
    world.particles.retain(keep);
    let mut acc_keep: Vec<Vec3> = Vec::with_capacity(world.particles.len());
    for (i, a) in world.acceleration.iter().enumerate() {
        if keep[i] {
            acc_keep.push(*a);
        }
    }
    world.acceleration = acc_keep;
    solver.weights.truncate(world.particles.len());
    solver.neighbours.invalidate();
    if solver.ale_ref.len() == keep.len() {
        let mut k = 0;
        for (i, &kp) in keep.iter().enumerate() {
            if kp {
                solver.ale_ref[k] = solver.ale_ref[i];
                k += 1;
            }
        }
        solver.ale_ref.truncate(k);
    }
    solver.refresh_geometry(world);
    let p = &mut world.particles;
    let mut gained = 0.0;
    for i in 0..p.len() {
        if p.volume[i] != kept_old_volume[i] {
            let m_new = p.mass[i] * p.volume[i] / kept_old_volume[i];
            gained += m_new - p.mass[i];
            p.mass[i] = m_new;
        }
    }
    let eroded = removed_mass - gained;
    world.eroded_mass += eroded;
    // Spread the volume hand-over over the records of this compaction, by mass share.
    let n_rec = world.failures.len() - first_record;
    if n_rec > 0 && removed_mass > 0.0 {
        let scale = eroded / removed_mass;
        while first_record < world.failures.len() {
            world.failures[first_record].eroded_mass *= scale;
            first_record += 1;
        }
    }
}
