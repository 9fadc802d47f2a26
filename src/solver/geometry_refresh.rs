//! Geometry refresh of a step: neighbour lists, then the interaction vectors Γ and volumes of
//! the new positions — every sphere exactly, or amortised (a sphere is re-evaluated only where a
//! neighbour moved by more than `geometry_tolerance · Δxᵢ` relative to it since its last
//! evaluation, and volumes follow the exact rate `dVᵢ/dt = Σⱼ(Γᵢⱼ·uⱼ − Γⱼᵢ·uᵢ) + βᵇᵢ·uᵢ` of the
//! current Γ, a discrete geometric conservation law; BENCHMARKS.md "Geometry amortisation").

use crate::geometry::Geometry;
use crate::math::Vec3;
use crate::neighbours::NeighbourSearch;
use crate::par::SyncSlice;
use crate::particles::{retain_field, Particles};
use rayon::prelude::*;

/// State of the geometry amortisation (see [`super::SolverParams::geometry_tolerance`]).
#[derive(Debug, Default)]
pub(super) struct Amortisation {
    /// Relative position xₖ − xⱼ per slot at sphere j's last evaluation.
    pub(super) rel_ref: Vec<Vec3>,
    pub(super) prev: crate::neighbours::NeighbourCsr,
    /// [`crate::neighbours::NeighbourSearch::exact_generation`] of `prev`.
    pub(super) prev_generation: u64,
    pub(super) prev_gamma: Vec<Vec3>,
    pub(super) prev_rel: Vec<Vec3>,
    pub(super) mask: Vec<bool>,
    /// The spheres to re-evaluate this step (ascending), from `mask`.
    pub(super) list: Vec<u32>,
    pub(super) rate: Vec<f64>,
    pub(super) valid: bool,
    /// Index maps of a removal (old → new, `u32::MAX` removed; new → old), scratch.
    pub(super) old_to_new: Vec<u32>,
    pub(super) new_to_old: Vec<u32>,
    /// The spheres a removal re-evaluates (R2), scratch.
    pub(super) ring: Vec<u32>,
    /// Sphere evaluations so far and particle-steps so far (the amortisation ratio).
    pub(super) evaluated: u64,
    pub(super) offered: u64,
    /// Which spheres the dirty test visits ([`super::dirty_watch`]).
    pub(super) watch: super::dirty_watch::DirtyWatch,
}

/// What a refresh did.
#[must_use]
#[derive(Clone, Copy, Debug)]
pub(super) struct Refreshed {
    /// The neighbour candidates were rebuilt.
    pub(super) rebuilt: bool,
    /// The volumes still have to be advanced by `Δt dVᵢ/dt` of the current Γ (the amortised
    /// refresh left it to the kinematics pass, [`super::kinematics::velocity_gradient_into`]).
    pub(super) volumes_pending: bool,
}

/// Neighbours, Γ and volumes at the current positions. `step_dt`: the step that moved the
/// particles (`None`: evaluate everything exactly); `shift`: the ALE shift velocities the
/// particles also moved with (with a shift the amortised volumes are advanced here, for the
/// remap; without one the update is left to the kinematics pass, `volumes_pending`); `xdot`
/// scratch;
/// `neighbour_time` accumulates the neighbour search's wall time (s).
#[allow(clippy::too_many_arguments)]
pub(super) fn refresh(
    neighbours: &mut NeighbourSearch,
    geometry: &mut Geometry,
    am: &mut Amortisation,
    weights: &mut Vec<f64>,
    p: &mut Particles,
    tol: f64,
    step_dt: Option<f64>,
    shift: Option<&[Vec3]>,
    xdot: &mut Vec<Vec3>,
    neighbour_time: &mut f64,
) -> Refreshed {
    let n = p.len();
    if weights.len() != n {
        weights.resize(n, 1.0);
        neighbours.invalidate();
        am.valid = false;
    }
    let t_nb = std::time::Instant::now();
    let kind = neighbours.update(&p.position, &p.support_radius);
    *neighbour_time += t_nb.elapsed().as_secs_f64();
    let nb = neighbours.exact();
    am.offered += n as u64;
    let amortised = tol > 0.0 && am.valid && step_dt.is_some();
    if !amortised {
        am.watch.invalidate();
        geometry.compute(&p.position, &p.support_radius, weights, nb, None);
        geometry.volumes_into(&p.position, &p.support_radius, nb, &mut p.volume);
        am.evaluated += n as u64;
        if tol > 0.0 {
            am.rel_ref.resize(nb.index.len(), Vec3::zeros());
            for j in 0..n {
                for s in nb.range(j) {
                    am.rel_ref[s] = p.position[nb.index[s] as usize] - p.position[j];
                }
            }
            am.prev.clone_from(nb);
            am.prev_generation = neighbours.exact_generation();
            am.valid = true;
        }
        return Refreshed { rebuilt: kind == crate::neighbours::RebuildKind::Rebuilt, volumes_pending: false };
    }
    let x = &p.position;
    am.mask.resize(n, false);
    let generation = neighbours.exact_generation();
    let same = am.prev_generation == generation || (am.prev.ptr == nb.ptr && am.prev.index == nb.index);
    if !same {
        // Carry the values of rows whose neighbour set is unchanged into the new slots.
        std::mem::swap(&mut am.prev_gamma, &mut geometry.gamma_on);
        // The scalar twins are not carried: the amortised refresh does not maintain them
        // (`Geometry::compute_vectors`).
        std::mem::swap(&mut am.prev_rel, &mut am.rel_ref);
        geometry.gamma_on.resize(nb.index.len(), Vec3::zeros());
        am.rel_ref.resize(nb.index.len(), Vec3::zeros());
        {
            let g = SyncSlice::new(&mut geometry.gamma_on);
            let rr = SyncSlice::new(&mut am.rel_ref);
            let (prev, pg, pr) = (&am.prev, &am.prev_gamma, &am.prev_rel);
            am.mask.par_iter_mut().enumerate().with_min_len(64).for_each(|(j, m)| {
                let new = nb.range(j);
                let old = prev.range(j);
                *m = nb.index[new.clone()] != prev.index[old.clone()];
                if !*m {
                    // SAFETY: row j owns its slots `new` in both arrays.
                    let (gs, rs) = unsafe { (g.slice_mut(new.start, new.end), rr.slice_mut(new.start, new.end)) };
                    gs.copy_from_slice(&pg[old.clone()]);
                    rs.copy_from_slice(&pr[old]);
                }
            });
        }
        am.prev.clone_from(nb);
    } else {
        am.mask.iter_mut().for_each(|m| *m = false);
    }
    am.prev_generation = generation;
    am.watch.dirty_into(x, nb, &am.rel_ref, &p.spacing, tol, &mut am.mask);
    if am.list.capacity() < n {
        am.list.reserve(n - am.list.len());
    }
    am.list.clear();
    am.list.extend((0..n as u32).filter(|&j| am.mask[j as usize]));
    geometry.compute_vectors(x, &p.support_radius, weights, nb, &am.list);
    am.watch.evaluated(&am.list);
    if !same {
        // The carried rows moved to new slots: their mirror copies must follow.
        geometry.sync_gamma_in(nb, None);
    }
    am.evaluated += am.list.len() as u64;
    {
        let rr = SyncSlice::new(&mut am.rel_ref);
        am.list.par_iter().for_each(|&j| {
            let (j, r) = (j as usize, nb.range(j as usize));
            // SAFETY: row j owns its slots.
            let rs = unsafe { rr.slice_mut(r.start, r.end) };
            for (k, s) in r.enumerate() {
                rs[k] = x[nb.index[s] as usize] - x[j];
            }
        });
    }
    let rebuilt = kind == crate::neighbours::RebuildKind::Rebuilt;
    if shift.is_none() {
        return Refreshed { rebuilt, volumes_pending: true };
    }
    // Volumes follow the exact rate of the current interaction vectors.
    let dt = step_dt.unwrap_or(0.0);
    if let Some(du) = shift {
        xdot.resize(n, Vec3::zeros());
        let u = &p.velocity;
        xdot.par_iter_mut().enumerate().for_each(|(i, xd)| *xd = u[i] + du[i]);
        geometry.volume_rate_into(xdot, nb, &mut am.rate);
    } else {
        geometry.volume_rate_into(&p.velocity, nb, &mut am.rate);
    }
    p.volume.par_iter_mut().zip(am.rate.par_iter()).for_each(|(v, r)| *v += dt * r);
    Refreshed { rebuilt, volumes_pending: false }
}

/// Geometry after particles were dropped (`keep`, by old index; `p` already compacted), the
/// amortised way: only the spheres a removal touched are evaluated again. Removing particle k
/// changes the partition of unity only inside its support, so the integrals change only on the
/// spheres of its surviving neighbours, R1 (exactly the rows whose neighbour list lost an
/// entry). Their exact volumes need the scalar integrals of their own neighbours' spheres, so
/// R2 = R1 and its neighbours are evaluated with the scalars; every other row keeps its
/// amortised Γ (carried to its new slots) and its volume. The volumes of R1 are set exact; the
/// caller folds their jumps into the void volumes. Returns `false` (nothing done) when there
/// is no valid amortised state to carry: the caller then evaluates everything exactly.
#[allow(clippy::too_many_arguments)]
pub(super) fn refresh_after_removal(
    neighbours: &mut NeighbourSearch,
    geometry: &mut Geometry,
    am: &mut Amortisation,
    weights: &[f64],
    p: &mut Particles,
    keep: &[bool],
    tol: f64,
    neighbour_time: &mut f64,
) -> bool {
    let n = p.len();
    am.watch.invalidate();
    if !(tol > 0.0 && am.valid && am.prev.n() == keep.len() && weights.len() == n) {
        return false;
    }
    // Old index → new index (u32::MAX: removed), and back.
    am.old_to_new.clear();
    let mut next = 0u32;
    am.old_to_new.extend(keep.iter().map(|&k| {
        if k {
            next += 1;
            next - 1
        } else {
            u32::MAX
        }
    }));
    am.new_to_old.clear();
    am.new_to_old.extend((0..keep.len() as u32).filter(|&o| keep[o as usize]));
    retain_field(&mut geometry.boundary_vector, keep);
    retain_field(&mut geometry.boundary_area, keep);
    retain_field(&mut geometry.arcs, keep);
    retain_field(&mut geometry.self_scalar, keep);
    std::mem::swap(&mut am.prev_gamma, &mut geometry.gamma_on);
    std::mem::swap(&mut am.prev_rel, &mut am.rel_ref);
    let t_nb = std::time::Instant::now();
    neighbours.invalidate();
    let _ = neighbours.update(&p.position, &p.support_radius);
    *neighbour_time += t_nb.elapsed().as_secs_f64();
    let nb = neighbours.exact();
    let m = nb.index.len();
    geometry.gamma_on.resize(m, Vec3::zeros());
    geometry.scalar_on.resize(m, 0.0);
    am.rel_ref.resize(m, Vec3::zeros());
    am.mask.resize(n, false);
    {
        // R1: the rows that differ from their old row mapped to the new indices.
        let g = SyncSlice::new(&mut geometry.gamma_on);
        let rr = SyncSlice::new(&mut am.rel_ref);
        let (prev, pg, pr, o2n, n2o) = (&am.prev, &am.prev_gamma, &am.prev_rel, &am.old_to_new, &am.new_to_old);
        am.mask.par_iter_mut().enumerate().with_min_len(64).for_each(|(j, changed)| {
            let new = nb.range(j);
            let old = prev.range(n2o[j] as usize);
            *changed = new.len() != old.len()
                || nb.index[new.clone()].iter().zip(&prev.index[old.clone()]).any(|(a, b)| *a != o2n[*b as usize]);
            if !*changed {
                // SAFETY: row j owns its slots `new` in both arrays.
                let (gs, rs) = unsafe { (g.slice_mut(new.start, new.end), rr.slice_mut(new.start, new.end)) };
                gs.copy_from_slice(&pg[old.clone()]);
                rs.copy_from_slice(&pr[old]);
            }
        });
    }
    am.list.clear();
    am.list.extend((0..n as u32).filter(|&j| am.mask[j as usize]));
    // R2: R1 and its neighbours (the mask now marks R2; `list` keeps R1).
    for &j in &am.list {
        for s in nb.range(j as usize) {
            am.mask[nb.index[s] as usize] = true;
        }
    }
    am.ring.clear();
    am.ring.extend((0..n as u32).filter(|&j| am.mask[j as usize]));
    geometry.compute(&p.position, &p.support_radius, weights, nb, Some(&am.ring));
    // The carried rows moved to new slots: their mirror copies must follow.
    geometry.sync_gamma_in(nb, None);
    let x = &p.position;
    for &j in &am.ring {
        for s in nb.range(j as usize) {
            am.rel_ref[s] = x[nb.index[s] as usize] - x[j as usize];
        }
    }
    for &i in &am.list {
        p.volume[i as usize] = geometry.volume_of(x, &p.support_radius, nb, i as usize);
    }
    am.evaluated += am.ring.len() as u64;
    am.prev.clone_from(nb);
    am.prev_generation = neighbours.exact_generation();
    true
}
