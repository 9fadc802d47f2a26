//! ALE particle shifting (`solver::ale`): no shift where nothing distorts, conservation of mass
//! and momentum to round-off through the upwind remap, bounded (monotone) history variables,
//! and a distorted particle arrangement restored towards the reference.
mod common;
use common::*;
use fvpm::material::ModelName;
use fvpm::math::Vec3;
use fvpm::solver::ale::AleParams;
use fvpm::solver::{Solver, SolverParams};

/// A deterministic pseudo-random number in [−1, 1) from an integer (no RNG state to carry).
fn hash(i: usize, salt: u64) -> f64 {
    let mut z = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ salt;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

fn ale_params(constraint: Vec3) -> SolverParams {
    SolverParams {
        gravity: Vec3::zeros(),
        velocity_constraint: constraint,
        geometry_tolerance: 0.002,
        ale: AleParams { shift: 0.05, distortion: 0.02 },
        ..Default::default()
    }
}

/// Mean and max |cᵢ − cᵢ⁰| / Δx over the interior particles of an 8³ block (cᵢ: the
/// area-weighted neighbour centroid, cᵢ⁰ of the regular lattice).
fn distortion(s: &Solver, w: &fvpm::solver::World, reference: &[Vec3], dx: f64) -> (f64, f64) {
    let mut c = Vec::new();
    fvpm::solver::ale::centroid_offsets_into(&s.geometry, s.neighbours.exact(), &w.particles.position, &mut c);
    let (mut sum, mut max, mut n) = (0.0, 0.0f64, 0);
    for i in 0..c.len() {
        if s.geometry.boundary_area[i] > 0.0 {
            continue;
        }
        let e = (c[i] - reference[i]).norm() / dx;
        sum += e;
        max = max.max(e);
        n += 1;
    }
    (sum / n as f64, max)
}

#[test]
fn ale_shift_leaves_an_undistorted_block_and_a_uniform_stretch_unshifted() {
    let mat = ti64(ModelName::LinearHardening, "[linear-hardening]\na = 1.0e13\n");
    let dx = 5.0e-6;
    let mut p = block(8, 8, 8, dx);
    // Homogeneous stretch u = ε̇ (x − x_c): an affine motion keeps every neighbourhood similar.
    let xc = Vec3::new(3.5, 3.5, 3.5) * dx;
    for i in 0..p.len() {
        p.velocity[i] = (p.position[i] - xc) * 2.0e4;
    }
    let (mut w, mut s) = setup(p, mat.clone(), ale_params(Vec3::new(1.0, 1.0, 1.0)), contact_for(&mat, 1.0, 0.0));
    let mut shifted = 0;
    for _ in 0..100 {
        let dt = s.stable_dt(&w);
        shifted += s.step(&mut w, dt).expect("step").shifted;
    }
    eprintln!("uniform stretch: {shifted} shifts in 100 steps, ALE energy {:e} J", w.energy.ale_diffusion);
    assert_eq!(shifted, 0, "an undistorted (affinely moving) block must not be shifted");
    assert_eq!(w.energy.ale_diffusion, 0.0);
}

#[test]
fn ale_remap_restores_a_distorted_arrangement_and_conserves_mass_exactly() {
    // Material held in place (velocity mask 0): only the shifting moves particles, so the
    // arrangement relaxes towards the lattice while the material state is remapped upwind.
    let mat = ti64(ModelName::LinearHardening, "[linear-hardening]\na = 1.0e13\n");
    let dx = 5.0e-6;
    let (nx, ny, nz) = (8, 8, 8);
    let p = block(nx, ny, nz, dx);
    let (mut w, mut s) = setup(p, mat.clone(), ale_params(Vec3::zeros()), contact_for(&mat, 1.0, 0.0));
    let mut reference = Vec::new();
    fvpm::solver::ale::centroid_offsets_into(&s.geometry, s.neighbours.exact(), &w.particles.position, &mut reference);
    // Distort the interior by ±0.1 Δx and give every particle its own plastic history.
    for i in 0..w.particles.len() {
        let x = w.particles.position[i] / dx;
        let interior = [x.x, x.y, x.z].iter().zip([nx, ny, nz]).all(|(c, n)| *c > 0.5 && *c < n as f64 - 1.5);
        if interior {
            w.particles.position[i] += Vec3::new(hash(i, 1), hash(i, 2), hash(i, 3)) * (0.1 * dx);
        }
        w.particles.plastic[i].eqps = 0.5 + 0.5 * hash(i, 4);
        w.particles.plastic[i].damage = 0.25 + 0.25 * hash(i, 5);
    }
    s.refresh_geometry(&mut w);
    let (m0, e0) = (w.particles.total_mass(), w.particles.plastic.iter().map(|p| p.eqps));
    let (lo, hi) = e0.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), e| (a.min(e), b.max(e)));
    let (d0_mean, d0_max) = distortion(&s, &w, &reference, dx);
    let mut shifted = 0;
    for _ in 0..200 {
        let dt = s.stable_dt(&w);
        shifted += s.step(&mut w, dt).expect("step").shifted;
    }
    let (d1_mean, d1_max) = distortion(&s, &w, &reference, dx);
    let m1 = w.particles.total_mass();
    let (lo1, hi1) =
        w.particles.plastic.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.eqps), b.max(p.eqps)));
    let dmass = (m1 - m0).abs() / m0;
    eprintln!(
        "distortion |c − c⁰|/Δx: mean {d0_mean:.4} → {d1_mean:.4}, max {d0_max:.4} → {d1_max:.4}; {shifted} shifts; \
         mass change {dmass:.2e}; eqps range [{lo:.4}, {hi:.4}] → [{lo1:.4}, {hi1:.4}]"
    );
    assert!(shifted > 0, "the distorted block must be shifted");
    // The shift stops below the threshold d₀ = 0.02 and is partial up to 2 d₀: the largest
    // distortion must come down to the threshold band, the mean below its start.
    assert!(d1_max < 1.25 * 0.02 && d1_max < 0.5 * d0_max, "max distortion {d0_max:.4} → {d1_max:.4}");
    assert!(d1_mean < d0_mean, "mean distortion {d0_mean:.4} → {d1_mean:.4}");
    assert!(dmass < 1e-13, "total mass changed by {dmass:e} (relative)");
    assert!(lo1 >= lo - 1e-12 && hi1 <= hi + 1e-12, "upwind remap made new extrema: [{lo}, {hi}] → [{lo1}, {hi1}]");
}

#[test]
fn ale_remap_conserves_momentum_and_books_its_diffusion() {
    // A free, distorted block with random velocities: shifting and dynamics together.
    let mat = ti64(ModelName::LinearHardening, "[linear-hardening]\na = 1.0e13\n");
    let dx = 5.0e-6;
    let p = block(8, 8, 8, dx);
    let (mut w, mut s) = setup(p, mat.clone(), ale_params(Vec3::new(1.0, 1.0, 1.0)), contact_for(&mat, 1.0, 0.0));
    for i in 0..w.particles.len() {
        w.particles.position[i] += Vec3::new(hash(i, 6), hash(i, 7), hash(i, 8)) * (0.08 * dx);
        w.particles.velocity[i] = Vec3::new(hash(i, 9), hash(i, 10), hash(i, 11)) * 2.0;
    }
    s.refresh_geometry(&mut w);
    let (m0, q0) = (w.particles.total_mass(), w.particles.total_momentum());
    let scale: f64 = (0..w.particles.len()).map(|i| w.particles.mass[i] * w.particles.velocity[i].norm()).sum();
    let mut shifted = 0;
    for _ in 0..100 {
        let dt = s.stable_dt(&w);
        shifted += s.step(&mut w, dt).expect("step").shifted;
    }
    let dq = (w.particles.total_momentum() - q0).norm() / scale;
    let dm = (w.particles.total_mass() - m0).abs() / m0;
    eprintln!(
        "{shifted} shifts; momentum change {dq:.2e} of Σm|u|, mass change {dm:.2e}; ALE diffusion {:.3e} J of E_k0 {:.3e} J",
        w.energy.ale_diffusion,
        Solver::kinetic_energy(&w)
    );
    assert!(shifted > 0);
    assert!(dq < 1e-13, "momentum changed by {dq:e} of Σ m|u|");
    assert!(dm < 1e-13, "mass changed by {dm:e}");
    assert!(w.energy.ale_diffusion > 0.0, "the upwind remap must book a positive energy loss");
}
