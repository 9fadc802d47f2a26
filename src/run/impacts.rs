//! Impact sequence: seeded impact points, surface height, and the per-impact record.

use super::ImpactProgress;
use crate::case::ResolvedCase;
use crate::io::summary::ImpactRecord;
use crate::math::Vec3;
use crate::particles::Particles;
use crate::solver::World;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Consecutive contact-free steps after which a receding sphere counts as gone.
pub const FREE_STEPS_TO_LEAVE: u32 = 20;

/// Impact points uniform over the disc of diameter `spot` around the origin in the plane
/// `z = 0`, from ChaCha8 seeded with `seed` (stream stable across crate versions):
/// `r = (spot/2)√u₁`, `φ = 2π u₂`.
pub fn impact_points(seed: u64, n: usize, spot: f64) -> Vec<Vec3> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let u1: f64 = rng.random();
            let u2: f64 = rng.random();
            let r = 0.5 * spot * u1.sqrt();
            let phi = 2.0 * std::f64::consts::PI * u2;
            Vec3::new(r * phi.cos(), r * phi.sin(), 0.0)
        })
        .collect()
}

/// Height of the FVPM free surface (top of the union of supports) above `point`: the highest
/// `zᵢ + hᵢ` among particles within a lateral distance `0.3 R` (m).
pub fn surface_height(p: &Particles, point: &Vec3, r_sphere: f64) -> f64 {
    let reach = 0.3 * r_sphere;
    let mut z = f64::NEG_INFINITY;
    for i in 0..p.len() {
        let d = p.position[i] - point;
        if (d.x * d.x + d.y * d.y).sqrt() < reach.max(p.spacing[i]) {
            z = z.max(p.position[i].z + p.support_radius[i]);
        }
    }
    if z.is_finite() {
        z
    } else {
        0.0
    }
}

fn mean(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    (n > 0).then(|| s / n as f64)
}

/// The finished impact's record (contracts.md `impacts` entry plus extras).
pub fn impact_record(
    case: &ResolvedCase,
    cur: &ImpactProgress,
    point: &Vec3,
    w: &World,
    done: &[ImpactRecord],
) -> ImpactRecord {
    let rec = &cur.recorder;
    let mass = case.erodent_mass();
    let eroded = w.eroded_mass - cur.eroded_before;
    let fails = &w.failures[cur.failures_before..];
    let dmg = || fails.iter().filter(|f| !f.fragment);
    let vin = rec.v_in;
    let vout = cur.v_out;
    let restitution = if vin.z != 0.0 { -vout.z / vin.z } else { 0.0 };
    let cum_erodent = done.last().map(|r| r.cumulative_erodent_mass_kg).unwrap_or(0.0) + mass;
    ImpactRecord {
        index: cur.index,
        point_m: [point.x, point.y, rec.surface_z],
        v_in_m_per_s: [vin.x, vin.y, vin.z],
        v_out_m_per_s: [vout.x, vout.y, vout.z],
        contact_time_s: rec.contact_time(),
        max_normal_force_n: rec.max_normal_force,
        max_penetration_m: rec.max_penetration,
        eroded_mass_kg: eroded,
        spin_out_rad_per_s: [cur.spin_out.x, cur.spin_out.y, cur.spin_out.z],
        restitution,
        failed_particles: fails.len(),
        mean_plastic_work_density_at_failure_j_per_m3: mean(dmg().map(|f| f.plastic_work_density)),
        mean_ultimate_stress_pa: mean(dmg().map(|f| f.ultimate_stress)),
        mean_failure_plastic_strain: mean(dmg().map(|f| f.failure_strain)),
        cumulative_erodent_mass_kg: cum_erodent,
        cumulative_eroded_mass_kg: w.eroded_mass,
        max_penalty_overlap_m: rec.max_penalty_overlap,
    }
}
