//! Removal of a failed particle: exact mass book, no NaN, no removal shock.
mod common;
use common::*;
use fvpm::material::ModelName;
use fvpm::math::Vec3;
use fvpm::solver::SolverParams;

#[test]
fn particle_forced_to_damage_one_is_removed_without_mass_loss_nan_or_stress_shock() {
    let mat = ti64(ModelName::JohnsonCook, "");
    let k = mat.bulk_modulus();
    let c = contact_for(&mat, 1.0, 0.0);
    let dx = 5.0e-6;
    let mut p = block(8, 8, 6, dx);
    for i in 0..p.len() {
        p.fixed[i] = p.position[i].z < 0.5 * dx;
    }
    let params = SolverParams { gravity: Vec3::zeros(), ..SolverParams::exact_geometry() };
    let (mut w, mut s) = setup(p, mat, params, c);
    let m0 = w.initial_mass;
    // A top-surface particle near the centre fails.
    let target = (0..w.particles.len())
        .min_by(|&a, &b| {
            let d = |i: usize| (w.particles.position[i] - Vec3::new(3.5 * dx, 3.5 * dx, 5.0 * dx)).norm();
            d(a).total_cmp(&d(b))
        })
        .unwrap();
    let id = w.particles.id[target];
    let n0 = w.particles.len();
    let m_target = w.particles.mass[target];
    w.particles.plastic[target].damage = 1.0;
    let dt = s.stable_dt(&w);
    let info = s.step(&mut w, dt).expect("step");
    assert_eq!(info.removed, 1, "exactly the failed particle is removed");
    assert_eq!(w.particles.len(), n0 - 1);
    assert!(!w.particles.id.contains(&id));
    let book = w.particles.total_mass() + w.eroded_mass;
    assert!((book - m0).abs() <= 1e-14 * m0, "remaining + eroded = {book:e} vs initial {m0:e}");
    assert_eq!(w.eroded_mass, m_target, "the eroded mass is the removed particle's mass");
    assert_eq!(w.failures.len(), 1);
    // The neighbours keep their density, so no tension pulse follows.
    let mut worst = 0.0f64;
    for _ in 0..50 {
        let dt = s.stable_dt(&w);
        s.step(&mut w, dt).expect("step");
        for i in 0..w.particles.len() {
            assert!(w.particles.pressure[i].is_finite() && w.particles.velocity[i].iter().all(|v| v.is_finite()));
            worst = worst.max(w.particles.pressure[i].abs()).max(w.particles.stress_dev[i].von_mises());
        }
    }
    // A density jump of 0.1 % would already be K·1e-3 ≈ 105 MPa.
    assert!(worst < 1.0e-4 * k, "largest stress after removal {worst:.3e} Pa (bound 1e-4 K = {:.3e} Pa)", 1.0e-4 * k);
    let book = w.particles.total_mass() + w.eroded_mass;
    assert!((book - m0).abs() <= 1e-14 * m0);
}
