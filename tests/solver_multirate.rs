//! Multi-rate stepping of the refinement levels (`SolverParams::multirate`, solver::multirate):
//! exact conservation of mass and momentum, the energy balance of an elastic vibration across
//! the level interfaces, and results independent of the thread count.
mod common;
use common::*;
use fvpm::material::ModelName;
use fvpm::math::Vec3;
use fvpm::particles::lattice::TargetSpec;
use fvpm::particles::Particles;
use fvpm::solver::{Solver, SolverParams};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A free (unsupported) three-level block: 2.5 µm finest spacing, 6 × 6 × 4 finest cells, two
/// buffer layers per coarser level.
fn three_level_block() -> Particles {
    let spec = TargetSpec {
        finest_spacing: 2.5e-6,
        levels: 3,
        kappa: 1.05,
        fine_width: 1.5e-5,
        fine_depth: 1.0e-5,
        buffer_layers: 2,
        fixed_layers: 0,
        damping_layers: 0,
    };
    let p = spec.build();
    assert!(p.level.windows(2).all(|w| w[0] <= w[1]), "levels stored in order");
    assert_eq!(p.level.last().copied(), Some(2));
    p
}

fn multirate_params() -> SolverParams {
    SolverParams { gravity: Vec3::zeros(), multirate: true, ..SolverParams::default() }
}

fn random_velocities(p: &mut Particles, seed: u64, scale: f64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for v in p.velocity.iter_mut() {
        *v = Vec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5) * scale;
    }
}

#[test]
fn multirate_cycles_conserve_mass_and_momentum_to_round_off_on_a_three_level_block() {
    let mat = ti64(ModelName::JohnsonCook, "");
    let c = contact_for(&mat, 1.0, 0.0);
    let mut p = three_level_block();
    random_velocities(&mut p, 3, 20.0);
    let (mut w, mut s) = setup(p, mat, multirate_params(), c);
    let m0 = w.particles.total_mass();
    let p0 = w.particles.total_momentum();
    let scale: f64 = w.particles.mass.iter().zip(&w.particles.velocity).map(|(m, v)| m * v.norm()).sum();
    let mut substeps = 0;
    for _ in 0..25 {
        let info = s.advance(&mut w).expect("cycle");
        assert_eq!(info.substeps, 4, "a cycle of a three-level block is four substeps");
        substeps += info.substeps;
    }
    assert_eq!(w.steps, u64::from(substeps));
    let dp = (w.particles.total_momentum() - p0).norm() / scale;
    eprintln!("VERIFY name=multirate.momentum measured={dp:e} expected=0 tolerance=1e-13 unit=– cmp=lt test=multirate_cycles_conserve_mass_and_momentum_to_round_off_on_a_three_level_block");
    assert_eq!(w.particles.total_mass(), m0, "mass must be exactly constant");
    assert!(dp < 1e-13, "momentum drift {dp:e} of Σ m|u| (> 1e-13)");
}

/// An elastic vibration of the three-level block (two standing modes plus noise, the
/// single-rate energy test's field) over 1 000 fine substeps: the mechanical energy
/// `E_kin + E_el` over E₀ every 40 substeps, and the largest imbalance of `E_kin + E_el + books`.
fn vibration(multirate: bool) -> (Vec<f64>, f64) {
    let mat = ti64(ModelName::LinearHardening, "[linear-hardening]\na = 1.0e12\n");
    let c = contact_for(&mat, 1.0, 0.0);
    let mut p = three_level_block();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for (x, v) in p.position.iter().zip(p.velocity.iter_mut()) {
        let k = std::f64::consts::PI / 30.0e-6;
        *v = Vec3::new((k * x.y).sin(), (k * x.z).cos(), (k * x.x).sin()) * 5.0
            + Vec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5);
    }
    let (mut w, mut s) = setup(p, mat, SolverParams { multirate, ..multirate_params() }, c);
    let e0 = Solver::kinetic_energy(&w) + s.elastic_energy(&w);
    let (mut samples, mut worst) = (Vec::new(), 0.0f64);
    while w.steps < 1000 {
        s.advance(&mut w).expect("step");
        let mech = Solver::kinetic_energy(&w) + s.elastic_energy(&w);
        let books = w.energy.flux_dissipation + w.energy.flux_reconstruction + w.energy.plastic_work + w.energy.damping;
        worst = worst.max((mech + books - e0).abs() / e0);
        if w.steps % 40 == 0 {
            samples.push(mech / e0);
        }
    }
    assert!(w.energy.plastic_work.abs() < 1e-9 * e0, "the vibration must stay elastic");
    (samples, worst)
}

#[test]
fn multirate_elastic_vibration_loses_its_energy_like_the_single_rate_step() {
    // The mechanical energy of the multi-rate run follows the single-rate one, sample by sample,
    // within 1 % of E₀ (no energy pumped in or lost at the level interfaces). The balance of
    // the books is only reported: the dissipation book samples each class's power once per
    // class step (a rectangle rule over 2ᶜΔt), so it is coarser than the single-rate book.
    let (single, single_balance) = vibration(false);
    let (multi, multi_balance) = vibration(true);
    assert_eq!(single.len(), multi.len());
    let worst = single.iter().zip(&multi).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let left = (single.last().copied().unwrap_or(0.0), multi.last().copied().unwrap_or(0.0));
    eprintln!("VERIFY name=multirate.mechanical_energy_vs_single_rate measured={worst:e} expected=0 tolerance=0.01 unit=E0 cmp=lt test=multirate_elastic_vibration_loses_its_energy_like_the_single_rate_step");
    eprintln!("VERIFY name=multirate.energy_books_balance measured={multi_balance:e} expected=0 tolerance=0 unit=E0 cmp=info test=multirate_elastic_vibration_loses_its_energy_like_the_single_rate_step");
    eprintln!("single-rate balance {single_balance:e}, energy left {:.4} (single) {:.4} (multi-rate)", left.0, left.1);
    assert!(left.0 < 0.2, "the vibration must have decayed (left {:.3} of E₀)", left.0);
    assert!(worst < 0.01, "mechanical energy differs from the single-rate run by {worst:.4} E₀ (> 1 %)");
}

#[test]
fn multirate_results_are_bitwise_identical_for_1_and_2_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
        pool.install(|| {
            let mat = ti64(ModelName::JohnsonCook, "");
            let c = contact_for(&mat, 1.0, 0.0);
            let mut p = three_level_block();
            random_velocities(&mut p, 9, 50.0);
            let (mut w, mut s) = setup(p, mat, multirate_params(), c);
            for _ in 0..12 {
                s.advance(&mut w).expect("cycle");
            }
            (w.particles.position.clone(), w.particles.stress_dev.clone(), w.energy, w.class_acceleration.clone())
        })
    };
    let (a, b) = (run(1), run(2));
    let bits =
        |v: &[Vec3]| v.iter().flat_map(|x| x.iter().map(|c| c.to_bits()).collect::<Vec<_>>()).collect::<Vec<_>>();
    assert_eq!(bits(&a.0), bits(&b.0), "positions differ");
    assert_eq!(a.1, b.1, "stresses differ");
    assert_eq!(a.2, b.2, "energy books differ");
    assert_eq!(a.3.len(), 2, "classes 1 and 2 are carried");
    for (x, y) in a.3.iter().zip(&b.3) {
        assert_eq!(bits(x), bits(y), "class accelerations differ");
    }
}

/// Particles removed per impact in the first seven impacts of the coarse validation case
/// (cases/validation/coarse.toml: 10 µm, two levels, four fine layers above the interface).
fn coarse_removals(multirate: bool) -> Vec<usize> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/validation/coarse.toml");
    let mut case = fvpm::case::load_case(std::path::Path::new(path)).expect("case");
    case.erodent.impacts = 7;
    case.numerics.multirate = multirate;
    let name = if multirate { "coarse-multirate" } else { "coarse-single-rate" };
    let (recs, _) = run_impacts(case, name, &mut ContactProbe::default());
    recs.iter().map(|r| r.failed_particles).collect()
}

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn multirate_removes_as_many_particles_as_the_single_rate_step_near_a_level_interface() {
    // The damage beside the level interface: a coarse row's kinematics from its neighbours'
    // velocities at the end of its step (instead of their mean over it) aliased the fine
    // level's fast motion into the coarse stresses; the bottom fine layer then failed, and
    // impacts 5–7 removed 4, 8 and 58 particles (single-rate: 2, 3, 5).
    let single = coarse_removals(false);
    let multi = coarse_removals(true);
    let (a, b) = (single.iter().sum::<usize>() as f64, multi.iter().sum::<usize>() as f64);
    let rel = (b - a) / a;
    eprintln!("VERIFY name=multirate.coarse_removals_7_impacts measured={b} expected={a} tolerance=0.3 unit=particles cmp=rel_lt test=multirate_removes_as_many_particles_as_the_single_rate_step_near_a_level_interface");
    eprintln!("removed per impact: single-rate {single:?}, multi-rate {multi:?}");
    assert!(a >= 10.0, "the single-rate run must erode ({a} particles in 7 impacts)");
    assert!(rel.abs() < 0.3, "multi-rate removed {b} particles against {a} single-rate ({rel:+.2})");
}
