//! Impact sequence: seeded impact points, surface height, and the per-impact record.

use super::{mean, ImpactProgress};
use crate::case::ResolvedCase;
use crate::contact::impact::ImpactRecorder;
use crate::contact::RigidSphere;
use crate::io::summary::ImpactRecord;
use crate::math::Vec3;
use crate::particles::Particles;
use crate::solver::World;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Consecutive contact-free steps after which a receding sphere whose path is clear
/// ([`path_is_clear`]) counts as gone.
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

/// Distance back along the flight path at which the sphere first clears every particle.
///
/// The sphere flies along the unit direction `dir` and is aimed so that at `touch` it rests on
/// the local surface. Material raised by earlier impacts (crater lips, flaps) can stand higher
/// than that surface anywhere under the sphere's cap; placing the sphere at `touch` minus a gap
/// would then start it inside those contact spheres, and the penalty law would fire with a
/// huge overlap in the first step. The sphere at `touch − s·dir` touches the contact sphere of
/// particle i (radius `R + hᵢ`) where `|touch − s·dir − xᵢ| = R + hᵢ`; the largest root
/// `s = d·dir + √((d·dir)² − |d|² + (R + hᵢ)²)`, `d = touch − xᵢ`, over all particles (and 0)
/// is the last contact-free point on the way in (m).
pub fn clear_distance(p: &Particles, touch: &Vec3, dir: &Vec3, r_sphere: f64) -> f64 {
    let back = -dir;
    (0..p.len()).filter_map(|i| overlap_interval(p, i, touch, &back, r_sphere)).fold(0.0, |m, (_, hi)| m.max(hi))
}

/// Whether a contact-free sphere at `centre` moving with `velocity` will meet no particle on
/// its straight path: no contact sphere (radius `R + hᵢ`) is entered at a distance
/// `s = −d·v̂ − √((d·v̂)² − |d|² + (R + hᵢ)²) ≥ 0` ahead, `d = centre − xᵢ`. A sphere that
/// leaves the crater almost sideways (a grazing rebound off a lip) would otherwise be taken
/// away before it strikes the crater's far wall.
pub fn path_is_clear(p: &Particles, centre: &Vec3, velocity: &Vec3, r_sphere: f64) -> bool {
    let speed = velocity.norm();
    if speed == 0.0 {
        return false;
    }
    let dir = velocity / speed;
    (0..p.len()).all(|i| overlap_interval(p, i, centre, &dir, r_sphere).is_none_or(|(lo, _)| lo < 0.0))
}

/// The open interval `(s₋, s₊)` of `s` in which a sphere of radius `R` centred at `c + s·u`
/// (`u` a unit vector) overlaps the contact sphere of particle `i`, radius `R + hᵢ`:
/// `s± = −d·u ± √((d·u)² − |d|² + (R + hᵢ)²)`, `d = c − xᵢ`; `None` if the line misses it.
fn overlap_interval(p: &Particles, i: usize, c: &Vec3, u: &Vec3, r_sphere: f64) -> Option<(f64, f64)> {
    let d = c - p.position[i];
    let b = d.dot(u);
    let reach = r_sphere + p.support_radius[i];
    let disc = b * b - d.norm_squared() + reach * reach;
    (disc > 0.0).then(|| {
        let q = disc.sqrt();
        (-b - q, -b + q)
    })
}

/// Relative kinetic-energy gain of the erodent above which a run stops as unstable (–).
/// Physical gains are impossible for a rigid sphere on a target at rest; 5 % leaves room for the
/// residual vibration a relaxation phase may leave.
pub const ENERGY_GAIN_TOLERANCE: f64 = 0.05;

/// A rigid erodent hitting a target at rest can only lose energy: the sphere's kinetic energy
/// `½ m v² + ½ I ω²` may not exceed `(½ m v_in² + m g h)(1 + tol)`, with `h` its fall below the
/// local surface plus one radius (an upper bound on the work gravity did), `tol` =
/// [`ENERGY_GAIN_TOLERANCE`]. A larger energy shows a numerical instability (an explicit step
/// too long for some particle); the reason is returned so that the run stops with it instead of
/// going on with a sphere thrown back at many times its speed. `impact` is 0-based.
pub fn energy_gain(sp: &RigidSphere, rec: &ImpactRecorder, gravity: f64, impact: usize, time: f64) -> Option<String> {
    let e_in = 0.5 * sp.mass * rec.v_in.norm_squared();
    let fall = (rec.surface_z - (sp.position.z - sp.radius)).abs() + sp.radius;
    let e = 0.5 * sp.mass * sp.velocity.norm_squared() + 0.5 * sp.inertia() * sp.angular_velocity.norm_squared();
    let allowed = (e_in + sp.mass * gravity * fall) * (1.0 + ENERGY_GAIN_TOLERANCE);
    (e > allowed).then(|| {
        format!(
            "numerical instability: the erodent's kinetic energy rose to {:.3}× its incoming value in impact {} \
             (t = {time:e} s); reduce numerics.cfl",
            e / e_in,
            impact + 1,
        )
    })
}

/// How long the target's kinetic energy must stay below the relaxation threshold before the
/// relaxation ends (s): `π/c`, with `c = 2ω₁` the relaxation damping of
/// [`super::setup::relaxation_damping`] (ω₁ the block's lowest thickness mode). Mass-proportional
/// damping leaves modes below c/2 overdamped (no zero of their kinetic energy), so only modes
/// above ω₁ can pass a node of zero kinetic energy, twice per period; `π/c` is half the period
/// of the mode at 2ω₁, and a quiet spell that long is no node of the modes that carry the
/// residual energy (measured: the kinetic energy falls monotonically below 10⁻³ of the incoming
/// energy, BENCHMARKS.md).
pub fn quiet_window(relaxation_damping: f64) -> f64 {
    if relaxation_damping > 0.0 {
        std::f64::consts::PI / relaxation_damping
    } else {
        0.0
    }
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
    // What happened since the previous impact ended (with sequential impacts: since this one
    // began, nothing happening in between).
    let (eroded_before, lost_before) =
        done.last().map_or((0.0, 0.0), |r| (r.cumulative_eroded_mass_kg, r.cumulative_lost_domain_mass_kg));
    let failures_before: usize = done.iter().map(|r| r.failed_particles).sum();
    let eroded = w.eroded_mass - eroded_before;
    let fails = &w.failures[failures_before.min(w.failures.len())..];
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
        lost_domain_mass_kg: w.lost_domain_mass - lost_before,
        cumulative_lost_domain_mass_kg: w.lost_domain_mass,
        contact_point_m: [rec.first_contact_point.x, rec.first_contact_point.y, rec.first_contact_point.z],
        local_angle_deg: rec.local_angle_deg,
        mean_stress_at_failure_pa: mean(dmg().map(|f| f.stress_at_failure)),
        friction_impulse_n_s: rec.tangential_impulse_vec.norm(),
        timed_out: cur.timed_out,
        steps_approach: cur.steps[0],
        steps_contact: cur.steps[1],
        steps_relaxation: cur.steps[2],
        // Set by the loop, which holds the initial surface (`run::crater`).
        crater_depth_m: 0.0,
        lip_height_m: 0.0,
        crater_volume_m3: 0.0,
        // The maximum is order-independent, so the record does not depend on threads.
        max_damage: Some(w.particles.plastic.iter().map(|p| p.damage).fold(0.0, f64::max)),
        mean_triaxiality_at_failure: mean(dmg().filter_map(|f| f.triaxiality)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat_surface_with_a_lip() -> Particles {
        // A 9×9 layer of particles (Δx = 1 µm, h = 1.5 µm) at z = −h, so the support tops are at
        // z = 0, plus one raised particle (a crater lip) 20 µm off the aim point, 6 µm higher.
        let (dx, h) = (1e-6, 1.5e-6);
        let mut p = Particles::default();
        let mut id = 0;
        for i in -4..=4 {
            for j in -4..=4 {
                p.push(id, 0, Vec3::new(i as f64 * dx, j as f64 * dx, -h), dx, h);
                id += 1;
            }
        }
        p.push(id, 0, Vec3::new(20e-6, 0.0, 6e-6 - h), dx, h);
        p
    }

    fn min_gap(p: &Particles, centre: &Vec3, r: f64) -> f64 {
        (0..p.len()).map(|i| (p.position[i] - centre).norm() - r - p.support_radius[i]).fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn a_sphere_aimed_at_the_surface_starts_clear_of_a_raised_lip() {
        let p = flat_surface_with_a_lip();
        let r = 50e-6;
        let point = Vec3::zeros();
        let surface = surface_height(&p, &point, r);
        assert!(surface.abs() < 1e-18, "the lip lies outside the surface search, surface = {surface:e}");
        let touch = Vec3::new(0.0, 0.0, surface + r);
        // Resting on the flat part, the sphere's cap is 50 − √(50² − 20²) = 4.17 µm high at the
        // lip, whose support top is at 6 µm: placed there, the sphere would overlap it by ≈ 1.7 µm.
        let overlap_at_touch = -min_gap(&p, &touch, r);
        assert!(overlap_at_touch > 1.5e-6, "overlap at the touch point {overlap_at_touch:e}");
        for angle in [90.0f64, 45.0, 30.0] {
            let a = angle.to_radians();
            let dir = Vec3::new(a.cos(), 0.0, -a.sin());
            let s = clear_distance(&p, &touch, &dir, r);
            let gap = min_gap(&p, &(touch - dir * s), r);
            assert!(s > 0.0 && gap.abs() < 1e-15, "{angle}°: s = {s:e}, gap there {gap:e} (must touch the lip)");
            for k in 1..=10 {
                let before = touch - dir * (s * (1.0 + 0.1 * k as f64));
                assert!(min_gap(&p, &before, r) > 0.0, "{angle}°: overlap before the first contact");
            }
        }
    }

    #[test]
    fn a_grazing_sphere_still_has_the_lip_ahead_and_a_rebounding_one_does_not() {
        let p = flat_surface_with_a_lip();
        let r = 50e-6;
        // Just above the flat part (gap 0.1 µm), 25 µm before the lip.
        let centre = Vec3::new(-5e-6, 0.0, r + 0.1e-6);
        let grazing = Vec3::new(21.0, 0.0, 0.14);
        assert!(!path_is_clear(&p, &centre, &grazing, r), "the lip is on the grazing path");
        let rebound = Vec3::new(21.0, 0.0, 25.0);
        assert!(path_is_clear(&p, &centre, &rebound, r), "a 50° rebound clears the lip");
        let backwards = Vec3::new(-21.0, 0.0, 0.14);
        assert!(path_is_clear(&p, &centre, &backwards, r), "nothing lies behind");
    }

    #[test]
    fn an_erodent_leaving_faster_than_it_came_is_reported_as_an_instability() {
        let mut sp = RigidSphere::new(Vec3::new(0.0, 0.0, 60e-6), 1e-4, 3100.0);
        let v_in = Vec3::new(38.89, 0.0, -38.89);
        let rec = ImpactRecorder::new(v_in, 10e-6);
        let g = 9.81;
        // A rebound with e = 0.6 and some spin: fine.
        sp.velocity = Vec3::new(25.0, 0.0, 23.0);
        sp.angular_velocity = Vec3::new(0.0, 5e5, 0.0);
        assert_eq!(energy_gain(&sp, &rec, g, 4, 1e-7), None);
        // Exactly the incoming energy, and 4 % more: within the tolerance.
        sp.angular_velocity = Vec3::zeros();
        sp.velocity = v_in * 1.04f64.sqrt();
        assert_eq!(energy_gain(&sp, &rec, g, 4, 1e-7), None);
        // Spin alone carrying 10 % more than the incoming energy: an instability.
        sp.velocity = Vec3::zeros();
        let e_in = 0.5 * sp.mass * v_in.norm_squared();
        sp.angular_velocity = Vec3::new(0.0, (2.0 * 1.1 * e_in / sp.inertia()).sqrt(), 0.0);
        let reason = energy_gain(&sp, &rec, g, 4, 7.5e-7).expect("10 % gain must be flagged");
        assert!(
            reason.contains("1.100×") && reason.contains("impact 5") && reason.contains("numerics.cfl"),
            "{reason}"
        );
        // The work gravity can do is allowed for: a slow sphere falling 1 m may gain m g h.
        sp.angular_velocity = Vec3::zeros();
        let slow = ImpactRecorder::new(Vec3::new(0.0, 0.0, -0.1), 1.0);
        sp.velocity = Vec3::new(0.0, 0.0, -(0.01 + 2.0 * g * 1.0f64).sqrt());
        sp.position.z = sp.radius;
        assert_eq!(energy_gain(&sp, &slow, g, 0, 0.45), None);
        assert!(energy_gain(&sp, &slow, 0.0, 0, 0.45).is_some(), "without gravity the same speed is a gain");
    }

    #[test]
    fn clear_distance_is_zero_on_a_flat_surface() {
        let mut p = flat_surface_with_a_lip();
        p.retain(&(0..p.len()).map(|i| i + 1 < p.len()).collect::<Vec<_>>());
        let r = 50e-6;
        let touch = Vec3::new(0.0, 0.0, r);
        for angle in [90.0f64, 60.0, 15.0] {
            let a = angle.to_radians();
            let dir = Vec3::new(a.cos(), 0.0, -a.sin());
            let s = clear_distance(&p, &touch, &dir, r);
            assert!(s < 1e-12, "{angle}°: a sphere resting on a flat surface is already clear, s = {s:e}");
        }
    }
}
