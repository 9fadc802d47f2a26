//! Conservation of mass, momentum and energy by the FVPM solver.
mod common;
use common::*;
use fvpm::material::ModelName;
use fvpm::math::Vec3;
use fvpm::solver::{Solver, SolverParams};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn free_params() -> SolverParams {
    SolverParams { gravity: Vec3::zeros(), ..SolverParams::exact_geometry() }
}

#[test]
fn mass_and_momentum_conserved_to_round_off_in_a_free_block() {
    let mat = ti64(ModelName::JohnsonCook, "");
    let c = contact_for(&mat, 1.0, 0.0);
    let mut p = block(6, 6, 6, 5.0e-6);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for v in p.velocity.iter_mut() {
        *v = Vec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5) * 20.0;
    }
    let (mut w, mut s) = setup(p, mat, free_params(), c);
    let m0 = w.particles.total_mass();
    let p0 = w.particles.total_momentum();
    let scale: f64 = w.particles.mass.iter().zip(&w.particles.velocity).map(|(m, v)| m * v.norm()).sum();
    for _ in 0..200 {
        let dt = s.stable_dt(&w);
        s.step(&mut w, dt).expect("step");
    }
    let m1 = w.particles.total_mass();
    eprintln!("VERIFY name=conservation.mass measured={:e} expected=0 tolerance=0 unit=– cmp=le test=mass_and_momentum_conserved_to_round_off_in_a_free_block", (m1 - m0).abs() / m0);
    eprintln!("VERIFY name=conservation.momentum measured={:e} expected=0 tolerance=1e-13 unit=– cmp=lt test=mass_and_momentum_conserved_to_round_off_in_a_free_block", (w.particles.total_momentum() - p0).norm() / scale);
    assert_eq!(m0, m1, "mass must be exactly constant in the Lagrangian scheme");
    let dp = (w.particles.total_momentum() - p0).norm() / scale;
    assert!(dp < 1e-13, "momentum drift {dp:e} of Σ m|u| (> 1e-13)");
}

/// Largest relative imbalance of E_kin + E_el + the work of the flux's non-adjoint parts over
/// 1000 steps of an elastic vibration (two standing modes plus noise) at Courant number `cfl`;
/// also the dissipated, reconstruction and plastic energies over E₀.
fn energy_balance_of_elastic_vibration(cfl: f64) -> (f64, f64, f64, f64) {
    let mat = ti64(ModelName::LinearHardening, "[linear-hardening]\na = 1.0e12\n");
    let c = contact_for(&mat, 1.0, 0.0);
    let mut p = block(6, 6, 6, 5.0e-6);
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for (x, v) in p.position.iter().zip(p.velocity.iter_mut()) {
        let k = std::f64::consts::PI / 30.0e-6;
        *v = Vec3::new((k * x.y).sin(), (k * x.z).cos(), (k * x.x).sin()) * 5.0
            + Vec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5);
    }
    let (mut w, mut s) = setup(p, mat, SolverParams { cfl, ..free_params() }, c);
    let e0 = Solver::kinetic_energy(&w) + s.elastic_energy(&w);
    let mut worst = 0.0f64;
    for _ in 0..1000 {
        let dt = s.stable_dt(&w);
        s.step(&mut w, dt).expect("step");
        let e = Solver::kinetic_energy(&w)
            + s.elastic_energy(&w)
            + w.energy.flux_dissipation
            + w.energy.flux_reconstruction
            + w.energy.plastic_work;
        worst = worst.max((e - e0).abs() / e0);
    }
    (worst, w.energy.flux_dissipation / e0, w.energy.flux_reconstruction / e0, w.energy.plastic_work)
}

/// The energy book closes up to the time integration's error: below 1 % at C = 0.3; the
/// imbalance falls with Δt at least at first order between C = 0.3 and 0.15 (measured
/// log₂(e₀.₃/e₀.₁₅) = 1.25; the same at equal physical time instead of equal steps, so it is a
/// transient that does not grow with the duration, not a leak of the spatial scheme); at the
/// default C it stays within the 1 % of C = 0.3 scaled at that first order, 1 % · C/0.3.
#[test]
fn total_energy_balanced_within_one_percent_over_1000_elastic_steps() {
    let (e15, ..) = energy_balance_of_elastic_vibration(0.15);
    let (e30, dissipated, reconstruction, plastic) = energy_balance_of_elastic_vibration(0.3);
    let c = fvpm::solver::DEFAULT_CFL;
    let (e_default, ..) = energy_balance_of_elastic_vibration(c);
    let bound_default = 0.01 * c / 0.3;
    eprintln!("energy balance: {e15:.3e} at C = 0.15, {e30:.3e} at 0.3, {e_default:.3e} at the default {c} (bound {bound_default:.3e}); order log2(e30/e15) = {:.2}", (e30 / e15).log2());
    eprintln!("VERIFY name=conservation.energy_balance measured={e30:e} expected=0 tolerance=0.01 unit=– cmp=lt test=total_energy_balanced_within_one_percent_over_1000_elastic_steps");
    eprintln!("VERIFY name=conservation.energy_balance_order measured={:e} expected=2 tolerance=1 unit=– cmp=ge test=total_energy_balanced_within_one_percent_over_1000_elastic_steps", (e30 / e15).log2());
    eprintln!("VERIFY name=conservation.energy_balance_default_cfl measured={e_default:e} expected=0 tolerance={bound_default:e} unit=– cmp=lt test=total_energy_balanced_within_one_percent_over_1000_elastic_steps");
    eprintln!("VERIFY name=conservation.energy_dissipated measured={dissipated:e} expected=0 tolerance=0 unit=– cmp=gt test=total_energy_balanced_within_one_percent_over_1000_elastic_steps");
    eprintln!("VERIFY name=conservation.energy_reconstruction measured={reconstruction:e} expected=0 tolerance=0 unit=– cmp=info test=total_energy_balanced_within_one_percent_over_1000_elastic_steps");
    eprintln!("VERIFY name=conservation.energy_plastic_work measured={plastic:e} expected=0 tolerance=0 unit=J cmp=le test=total_energy_balanced_within_one_percent_over_1000_elastic_steps");
    assert!(plastic == 0.0, "the vibration must stay elastic");
    assert!(dissipated > 0.0, "the Riemann flux must dissipate");
    assert!(e30 < 0.01, "energy balance error {e30:.4} > 1 % at C = 0.3");
    assert!(
        (e30 / e15).log2() >= 1.0,
        "imbalance {e15:.3e} at C = 0.15, {e30:.3e} at 0.3: falls slower than first order in Δt"
    );
    assert!(
        e_default < bound_default,
        "energy balance error {e_default:.4} at the default C = {c} > {bound_default:.4}"
    );
}

#[test]
fn results_bitwise_identical_for_1_and_2_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
        pool.install(|| {
            let mat = ti64(ModelName::JohnsonCook, "");
            let c = contact_for(&mat, 1.0, 0.0);
            let mut p = block(5, 5, 5, 5.0e-6);
            let mut rng = ChaCha8Rng::seed_from_u64(9);
            for v in p.velocity.iter_mut() {
                *v = Vec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5) * 50.0;
            }
            let (mut w, mut s) = setup(p, mat, free_params(), c);
            for _ in 0..50 {
                let dt = s.stable_dt(&w);
                s.step(&mut w, dt).expect("step");
            }
            (w.particles.position.clone(), w.particles.stress_dev.clone(), w.energy)
        })
    };
    let a = run(1);
    let b = run(2);
    eprintln!(
        "VERIFY name=determinism.threads_1_vs_2 measured={} expected=0 tolerance=0 unit=values cmp=le test=results_bitwise_identical_for_1_and_2_threads",
        a.0.iter().zip(&b.0).flat_map(|(x, y)| x.iter().zip(y.iter())).filter(|(p, q)| p.to_bits() != q.to_bits()).count()
            + a.1.iter().zip(&b.1).filter(|(x, y)| x != y).count()
            + usize::from(a.2 != b.2)
    );
    assert!(
        a.0.iter().zip(&b.0).all(|(x, y)| x.iter().zip(y.iter()).all(|(p, q)| p.to_bits() == q.to_bits())),
        "positions differ"
    );
    assert_eq!(a.1, b.1, "stresses differ");
    assert_eq!(a.2, b.2, "energy books differ");
}
