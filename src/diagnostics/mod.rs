//! Diagnostics of a configuration: the geometry-quality report of `fvpm check --geometry`.

use crate::geometry::Geometry;
use crate::neighbours::NeighbourSearch;
use crate::particles::lattice::TargetSpec;
use serde::Serialize;
use std::time::Instant;

/// Quality of the initial target's exact geometry (contracts.md, `fvpm check --geometry`).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct GeometryReport {
    /// Particles.
    pub particles: usize,
    /// Unique interacting pairs, |xᵢ − xⱼ| < hᵢ + hⱼ.
    pub pairs: usize,
    /// max over particles of ‖Σⱼβᵢⱼ + βᵇᵢ‖ / Σⱼ‖βᵢⱼ‖.
    pub max_closure_residual: f64,
    /// Interior particles (support clear of the block faces) with a non-zero boundary vector.
    pub interior_holes: usize,
    /// Σ Vᵢ (m³).
    pub volume_sum_m3: f64,
    /// Volume of the FVPM body Ω (the union of supports) from its free surface alone (m³).
    pub target_volume_m3: f64,
    /// Volume of the nominal block of cells (m³).
    pub block_volume_m3: f64,
    /// Wall time of the interaction vectors per particle on the current thread pool (µs).
    pub geometry_us_per_particle: f64,
    /// Mean arcs per sphere.
    pub mean_arcs: f64,
}

/// Builds the target of `spec`, its neighbour lists and exact geometry, and reports.
pub fn geometry_report(spec: &TargetSpec) -> GeometryReport {
    let p = spec.build();
    let mut ns = NeighbourSearch::new(0.0);
    ns.update(&p.position, &p.support_radius);
    let nb = ns.exact();
    let mut g = Geometry::default();
    let w = vec![1.0; p.len()];
    let t0 = Instant::now();
    g.compute(&p.position, &p.support_radius, &w, nb, None);
    let us = t0.elapsed().as_secs_f64() * 1e6 / p.len().max(1) as f64;
    let mut v = Vec::new();
    g.volumes_into(&p.position, &p.support_radius, nb, &mut v);
    let b = spec.boxes();
    let (hw, d) = (b.half_width.last().copied().unwrap_or(0.0), b.depth.last().copied().unwrap_or(0.0));
    let mut worst = 0.0f64;
    let mut holes = 0;
    for i in 0..p.len() {
        worst = worst.max(g.closure_residual(nb, i));
        let (x, h) = (p.position[i], p.support_radius[i]);
        let interior = x.x.abs() + h < hw && x.y.abs() + h < hw && x.z + h < 0.0 && -x.z + h < d;
        let mag: f64 = nb.range(i).map(|s| g.beta(nb, s).norm()).sum();
        if interior && g.boundary_vector[i].norm() > 1e-12 * mag {
            holes += 1;
        }
    }
    GeometryReport {
        particles: p.len(),
        pairs: nb.pairs(),
        max_closure_residual: worst,
        interior_holes: holes,
        volume_sum_m3: crate::par::chunked_sum(v.len(), |i| v[i]),
        target_volume_m3: g.union_volume(&p.position, &p.support_radius),
        block_volume_m3: spec.block_volume(),
        geometry_us_per_particle: us,
        mean_arcs: g.arcs.iter().map(|&a| a as f64).sum::<f64>() / p.len().max(1) as f64,
    }
}
