//! The study's erosion book (issue "The study's conventions", items 1–3): eroded mass is the
//! mass of the removed particles, the neighbours keep mass, density and pressure, geometry
//! drift is folded into void volumes at exact re-evaluations, and fragments are found by the
//! interface areas |βᵢⱼ|.
mod common;
use common::*;
use fvpm::material::ModelName;
use fvpm::math::{SymTensor3, Vec3};
use fvpm::solver::{removal, Solver, SolverParams};

fn fixed_bottom(p: &mut fvpm::particles::Particles, dx: f64) {
    for i in 0..p.len() {
        p.fixed[i] = p.position[i].z < 0.5 * dx;
    }
}

fn nearest(p: &fvpm::particles::Particles, x: Vec3) -> usize {
    (0..p.len()).min_by(|&a, &b| (p.position[a] - x).norm().total_cmp(&(p.position[b] - x).norm())).unwrap()
}

#[test]
fn removed_particles_take_their_whole_mass_and_the_neighbours_keep_mass_density_and_energy() {
    let mat = ti64(ModelName::JohnsonCook, "");
    let (g, k) = (mat.shear_modulus(), mat.bulk_modulus());
    let dx = 5.0e-6;
    let mut p = block(8, 8, 6, dx);
    fixed_bottom(&mut p, dx);
    let params = SolverParams { gravity: Vec3::zeros(), ..SolverParams::exact_geometry() };
    let (mut w, mut s) = setup(p, mat, params, contact_for(&ti64(ModelName::JohnsonCook, ""), 1.0, 0.0));
    let m0 = w.initial_mass;
    // A pre-stressed state with some motion, so density, pressure and energy are not trivial.
    for i in 0..w.particles.len() {
        let x = w.particles.position[i];
        w.particles.stress_dev[i] = SymTensor3([1e8, -5e7, -5e7, 2e7 * (x.x / dx).sin(), 0.0, 1e7]);
        w.particles.pressure[i] = 3e7;
        w.particles.velocity[i] = Vec3::new(0.1, -0.2, 0.05 * (x.y / dx).cos());
    }
    // One interior and one top-surface particle fail.
    let interior = nearest(&w.particles, Vec3::new(3.0 * dx, 4.0 * dx, 2.0 * dx));
    let surface = nearest(&w.particles, Vec3::new(4.0 * dx, 3.0 * dx, 5.0 * dx));
    let removed_mass = w.particles.mass[interior] + w.particles.mass[surface];
    let energy = |w: &fvpm::solver::World, i: usize| {
        let p = &w.particles;
        0.5 * p.mass[i] * p.velocity[i].norm_squared()
            + p.material_volume(i)
                * (p.stress_dev[i].double_dot(&p.stress_dev[i]) / (4.0 * g) + p.pressure[i].powi(2) / (2.0 * k))
    };
    let removed_energy = energy(&w, interior) + energy(&w, surface);
    let ids: Vec<u64> = w.particles.id.clone();
    let before: Vec<(f64, f64, f64)> = (0..w.particles.len())
        .map(|i| (w.particles.mass[i], w.particles.mass[i] / w.particles.material_volume(i), energy(&w, i)))
        .collect();
    w.particles.plastic[interior].damage = 1.0;
    w.particles.plastic[surface].damage = 1.0;
    let n = removal::remove_failed(&mut s, &mut w).expect("removal");
    assert_eq!(n, 2);
    eprintln!("VERIFY name=conventions.eroded_is_removed_mass measured={:e} expected={removed_mass:e} tolerance=0 unit=kg cmp=abs_le test=removed_particles_take_their_whole_mass_and_the_neighbours_keep_mass_density_and_energy", w.eroded_mass);
    // The eroded mass is exactly the two particles' masses.
    assert_eq!(
        w.eroded_mass, removed_mass,
        "eroded {:e} kg, removed particles' mass {removed_mass:e} kg",
        w.eroded_mass
    );
    let book = w.particles.total_mass() + w.eroded_mass;
    assert!((book - m0).abs() <= 1e-12 * m0, "remaining + eroded = {book:e} vs initial {m0:e}");
    // Survivors: same mass (bitwise), density m/(V − V̂) to round-off, although their geometric
    // volumes grew into the holes.
    let mut grown = 0usize;
    let mut e_after = 0.0;
    let mut e_before = 0.0;
    for i in 0..w.particles.len() {
        let k0 = ids.iter().position(|&id| id == w.particles.id[i]).unwrap();
        let (m, rho, e) = before[k0];
        assert_eq!(w.particles.mass[i], m, "particle {} mass changed", w.particles.id[i]);
        let rho_now = w.particles.mass[i] / w.particles.material_volume(i);
        assert!((rho_now - rho).abs() <= 1e-12 * rho, "density {rho_now} vs {rho}");
        if w.particles.void_volume[i] > 1e-6 * w.particles.volume[i] {
            grown += 1;
        }
        e_after += energy(&w, i);
        e_before += e;
    }
    assert!(grown >= 10, "neighbours whose support grew into a hole: {grown}");
    // No energy created: the survivors' kinetic + elastic energy is unchanged, the removed
    // particles' energy is booked.
    eprintln!("VERIFY name=conventions.removal_creates_no_energy measured={e_after:e} expected={e_before:e} tolerance=1e-12 unit=J cmp=rel_le test=removed_particles_take_their_whole_mass_and_the_neighbours_keep_mass_density_and_energy");
    assert!((e_after - e_before).abs() <= 1e-12 * e_before, "survivors' energy {e_after:e} J vs {e_before:e} J");
    assert!((w.energy.removed - removed_energy).abs() <= 1e-12 * removed_energy);
    // The earlier book (ρ × uncovered volume) is kept as a diagnostic: for the interior particle
    // almost nothing is uncovered, for the surface one a fraction.
    assert!(
        w.lost_domain_mass > 0.0 && w.lost_domain_mass < 0.6 * removed_mass,
        "lost-domain diagnostic {:e} kg vs removed {removed_mass:e} kg",
        w.lost_domain_mass
    );
    assert!(w.failures.iter().all(|f| !f.fragment));
    let booked: f64 = w.failures.iter().map(|f| f.eroded_mass).sum();
    assert_eq!(booked, removed_mass);
}

/// Smallest and largest |βᵢⱼ|/Δx² of the pairs of `p` at distance² `d2` (in Δx², rounded).
fn beta_range(s: &Solver, w: &fvpm::solver::World, dx: f64, d2: std::ops::RangeInclusive<i64>) -> (f64, f64) {
    let nb = s.neighbours.exact();
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for i in 0..w.particles.len() {
        for sl in nb.range(i) {
            let j = nb.index[sl] as usize;
            let d = ((w.particles.position[j] - w.particles.position[i]).norm_squared() / (dx * dx)).round() as i64;
            if d2.contains(&d) {
                let b = s.geometry.beta(nb, sl).norm() / (dx * dx);
                lo = lo.min(b);
                hi = hi.max(b);
            }
        }
    }
    (lo, hi)
}

#[test]
fn a_chip_hanging_by_a_sliver_of_support_overlap_is_detached_and_booked_as_eroded() {
    let mat = ti64(ModelName::JohnsonCook, "");
    let dx = 5.0e-6;
    let mut p = block(6, 6, 4, dx);
    fixed_bottom(&mut p, dx);
    // A two-particle chip above the top layer (z = 3Δx): its lower particle sits 2.09Δx above a
    // top particle, so their supports (h = 1.05Δx) overlap by a 0.01Δx sliver.
    let (cx, cy) = (2.0 * dx, 2.0 * dx);
    let base = p.len() as u64;
    p.push(base, 0, Vec3::new(cx, cy, 3.0 * dx + 2.09 * dx), dx, 1.05 * dx);
    p.push(base + 1, 0, Vec3::new(cx + dx, cy, 3.0 * dx + 2.09 * dx), dx, 1.05 * dx);
    let params = SolverParams { gravity: Vec3::zeros(), ..SolverParams::exact_geometry() };
    let (mut w, mut s) = setup(p, mat, params, contact_for(&ti64(ModelName::JohnsonCook, ""), 1.0, 0.0));
    let n = w.particles.len();
    let chip = [n - 2, n - 1];
    // The support-overlap graph connects the chip to the block (what the old flood fill used) ...
    let nb = s.neighbours.exact();
    let touching: Vec<usize> = nb.range(chip[0]).map(|sl| nb.index[sl] as usize).filter(|&j| j < n - 2).collect();
    assert!(!touching.is_empty(), "the chip's supports overlap the block");
    // ... by interface areas far below those of an intact lattice.
    let sliver = nb
        .range(chip[0])
        .filter(|&sl| (nb.index[sl] as usize) < n - 2)
        .map(|sl| s.geometry.beta(nb, sl).norm() / (dx * dx))
        .fold(0.0, f64::max);
    eprintln!("largest chip–block |β|/Δx² = {sliver:.4e}");
    assert!(sliver < s.params.connection_area_fraction, "sliver |β|/Δx² = {sliver:.3e}");
    let connected =
        removal::connected_to_base(&s.geometry, s.neighbours.exact(), s.params.connection_area_fraction, &w.particles);
    assert!(!connected[chip[0]] && !connected[chip[1]], "the chip is detached");
    assert!(connected[..n - 2].iter().all(|&c| c), "the block itself is connected");
    // A failure elsewhere triggers the removal pass, which takes the chip as a fragment.
    let chip_mass = w.particles.mass[chip[0]] + w.particles.mass[chip[1]];
    let failed = nearest(&w.particles, Vec3::new(4.0 * dx, 4.0 * dx, 3.0 * dx));
    let failed_mass = w.particles.mass[failed];
    w.particles.plastic[failed].damage = 1.0;
    let removed = removal::remove_failed(&mut s, &mut w).expect("removal");
    assert_eq!(removed, 3, "the failed particle and the two chip particles");
    assert_eq!(w.failures.iter().filter(|f| f.fragment).count(), 2);
    let expected = failed_mass + chip_mass;
    eprintln!("VERIFY name=conventions.sliver_chip_detached measured={:e} expected={expected:e} tolerance=1e-15 unit=kg cmp=rel_le test=a_chip_hanging_by_a_sliver_of_support_overlap_is_detached_and_booked_as_eroded", w.eroded_mass);
    assert!((w.eroded_mass - expected).abs() <= 1e-15 * expected, "eroded {:e} vs {expected:e}", w.eroded_mass);
}

#[test]
fn an_intact_lattice_is_connected_through_its_face_edge_and_corner_pairs_but_not_its_slivers() {
    // The threshold lies between the (2,0,0) pairs of a cubic lattice at κ = 1.05 (supports
    // overlapping by 0.1Δx: slivers) and its corner pairs, free surfaces and corners of the block
    // included, so no intact particle is taken for a fragment while a particle held only by
    // slivers is.
    let mat = ti64(ModelName::JohnsonCook, "");
    let dx = 5.0e-6;
    let mut p = block(6, 6, 5, dx);
    fixed_bottom(&mut p, dx);
    let (w, s) =
        setup(p, mat, SolverParams::exact_geometry(), contact_for(&ti64(ModelName::JohnsonCook, ""), 1.0, 0.0));
    let (near_lo, _) = beta_range(&s, &w, dx, 1..=3);
    let (_, far_hi) = beta_range(&s, &w, dx, 4..=4);
    let f = s.params.connection_area_fraction;
    eprintln!("|β|/Δx²: nearest pairs ≥ {near_lo:.4}, (2,0,0) pairs ≤ {far_hi:.4}, threshold {f}");
    assert!(far_hi < f && f < near_lo, "threshold {f} must lie in ({far_hi:.4}, {near_lo:.4})");
    assert!(removal::connected_to_base(
        &s.geometry,
        s.neighbours.exact(),
        s.params.connection_area_fraction,
        &w.particles
    )
    .iter()
    .all(|&c| c));
}

#[test]
fn an_exact_geometry_re_evaluation_keeps_the_pressures_of_a_prestressed_target_at_rest() {
    // Amortised geometry drifts from the exact one; a run resumed from a checkpoint without its
    // geometry history is rebuilt on exact volumes. The drift must go into the void volumes, not
    // into the pressures.
    let mat = ti64(ModelName::JohnsonCook, "");
    let dx = 5.0e-6;
    let mut p = block(7, 7, 5, dx);
    fixed_bottom(&mut p, dx);
    let params = SolverParams { gravity: Vec3::zeros(), geometry_tolerance: 0.002, ..Default::default() };
    let contact = contact_for(&mat, 1.0, 0.0);
    let (mut w, mut s) = setup(p, mat.clone(), params.clone(), contact);
    // Pre-stress: 0.1 % more mass is 105 MPa of pressure.
    for m in w.particles.mass.iter_mut() {
        *m *= 1.001;
    }
    // Motion that makes the amortised volumes drift.
    for i in 0..w.particles.len() {
        let x = w.particles.position[i] / dx;
        if !w.particles.fixed[i] {
            w.particles.velocity[i] = Vec3::new((3.1 * x.y).sin(), (2.3 * x.z).cos(), (1.7 * x.x).sin()) * 2.0;
        }
    }
    for _ in 0..60 {
        let dt = s.stable_dt(&w);
        s.step(&mut w, dt).expect("step");
    }
    for v in w.particles.velocity.iter_mut() {
        *v = Vec3::zeros();
    }
    let tiny = 1e-16;
    s.step(&mut w, tiny).expect("step");
    let p_before = w.particles.pressure.clone();
    let amortised = w.particles.volume.clone();
    // The resume without a history: a fresh solver on exact geometry, the jumps folded in.
    let (mut s, continued) = Solver::resume(params, mat, contact, &mut w, None);
    assert!(!continued);
    let drift =
        (0..amortised.len()).map(|i| ((w.particles.volume[i] - amortised[i]) / amortised[i]).abs()).fold(0.0, f64::max);
    let k = s.material.bulk_modulus();
    eprintln!("largest relative volume drift {drift:.3e} (a pressure jump of up to {:.3e} Pa unfolded)", drift * k);
    assert!(drift > 1e-9, "the test needs drift to be meaningful: {drift:e}");
    for v in w.particles.velocity.iter_mut() {
        *v = Vec3::zeros();
    }
    s.step(&mut w, tiny).expect("step");
    let mut worst = 0.0f64;
    for (p_now, p_then) in w.particles.pressure.iter().zip(&p_before) {
        let rel = (p_now - p_then).abs() / p_then.abs().max(1e6);
        worst = worst.max(rel);
    }
    eprintln!("VERIFY name=conventions.no_pressure_jump_at_reevaluation measured={worst:e} expected=0 tolerance=1e-9 unit=– cmp=le test=an_exact_geometry_re_evaluation_keeps_the_pressures_of_a_prestressed_target_at_rest");
    assert!(worst <= 1e-9, "largest relative pressure change across the re-evaluation {worst:.3e}");
}

#[test]
fn failures_at_the_johnson_cook_strain_floor_are_flagged_and_keep_their_place_and_cauchy_stress() {
    // Set C (D2 0.20, D3 1.5): ε_f ≤ 0 below η = −0.53; the floor is the material value.
    let mat = ti64(ModelName::JohnsonCook, "[johnson-cook.damage]\nd2 = 0.20\nd3 = 1.5\nmin_failure_strain = 0.02\n");
    let dx = 5.0e-6;
    let mut p = block(6, 6, 4, dx);
    fixed_bottom(&mut p, dx);
    let (mut w, mut s) =
        setup(p, mat, SolverParams::exact_geometry(), contact_for(&ti64(ModelName::JohnsonCook, ""), 1.0, 0.0));
    // Uniaxial deviator of von Mises 1 GPa: s = diag(2, −1, −1)/3 · 1 GPa.
    let s_dev = SymTensor3([2.0e9 / 3.0, -1.0e9 / 3.0, -1.0e9 / 3.0, 0.0, 0.0, 0.0]);
    let tension = nearest(&w.particles, Vec3::new(2.0 * dx, 2.0 * dx, 3.0 * dx));
    let neutral = nearest(&w.particles, Vec3::new(4.0 * dx, 3.0 * dx, 3.0 * dx));
    for (i, p) in [(tension, -6.0e8), (neutral, 0.0)] {
        w.particles.stress_dev[i] = s_dev;
        w.particles.pressure[i] = p; // η = p/σ_vm = −0.6 and 0
        w.particles.plastic[i].damage = 1.0;
    }
    let id_tension = w.particles.id[tension];
    let at = |i: usize| (w.particles.id[i], w.particles.position[i]);
    let placed = [at(tension), at(neutral)];
    removal::remove_failed(&mut s, &mut w).expect("removal");
    assert_eq!(w.failures.len(), 2);
    for f in &w.failures {
        // failures.csv's columns: where the particle was, its spacing, and σ = s − pI, whose
        // −tr σ / (3 σ_vm) is the recorded η.
        let x = placed.iter().find(|(id, _)| *id == f.id).map(|(_, x)| [x.x, x.y, x.z]);
        assert_eq!(f.position, x, "particle {}", f.id);
        assert_eq!(f.spacing, Some(dx));
        let p = if f.id == id_tension { -6.0e8 } else { 0.0 };
        let sigma = f.stress.expect("stress recorded");
        let want = s_dev.0;
        for c in 0..6 {
            let expect = want[c] - if c < 3 { p } else { 0.0 };
            assert!((sigma[c] - expect).abs() <= 1e-6 * 1e9, "σ[{c}] = {:e}, expected {expect:e}", sigma[c]);
        }
        let st = SymTensor3(sigma);
        let eta_from_sigma = -st.trace() / 3.0 / st.dev().von_mises();
        assert!((eta_from_sigma - f.triaxiality.unwrap_or(f64::NAN)).abs() < 1e-12, "η from σ {eta_from_sigma}");
        assert_eq!(f.at_strain_floor, f.id == id_tension, "particle {}: at floor {}", f.id, f.at_strain_floor);
        assert!((f.stress_at_failure - 1.0e9).abs() < 1e-3, "stress at failure {:e}", f.stress_at_failure);
        // The failure step's η = p/σ_vm is recorded: −0.6 for the particle in tension, 0 else.
        let eta = if f.id == id_tension { -0.6 } else { 0.0 };
        let got = f.triaxiality.unwrap_or(f64::NAN);
        assert!((got - eta).abs() < 1e-12, "particle {}: η {got} (expected {eta})", f.id);
    }
}
