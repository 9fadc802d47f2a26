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
    let p = block_on_fixed_base(8, 8, 6, dx);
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

#[test]
fn a_removal_re_evaluates_only_the_touched_spheres_and_matches_the_full_exact_geometry() {
    // Two copies of a block at rest (nothing moves, so the amortised geometry is the exact one):
    // in one the removal re-evaluates only the spheres it touched (amortised geometry), in the
    // other the whole target (exact geometry). Both must give the same Γ, volumes and void
    // volumes to round-off, and the local one must evaluate a small part of the target.
    let mat = ti64(ModelName::JohnsonCook, "");
    let c = contact_for(&mat, 1.0, 0.0);
    let dx = 5.0e-6;
    let p = block_on_fixed_base(10, 10, 6, dx);
    let amortised = SolverParams { gravity: Vec3::zeros(), ..SolverParams::default() };
    assert!(amortised.geometry_tolerance > 0.0);
    let exact = SolverParams { gravity: Vec3::zeros(), ..SolverParams::exact_geometry() };
    let (mut wa, mut sa) = setup(p.clone(), mat.clone(), amortised, c);
    let (mut we, mut se) = setup(p, mat, exact, c);
    // Two failures: one in the top surface, one inside.
    for (w, _) in [(&mut wa, 0), (&mut we, 1)] {
        for at in [Vec3::new(4.5 * dx, 4.5 * dx, 5.0 * dx), Vec3::new(6.5 * dx, 3.5 * dx, 3.0 * dx)] {
            let i = (0..w.particles.len())
                .min_by(|&a, &b| {
                    (w.particles.position[a] - at).norm().total_cmp(&(w.particles.position[b] - at).norm())
                })
                .unwrap();
            w.particles.plastic[i].damage = 1.0;
        }
    }
    let (evaluated_before, _) = sa.geometry_evaluation_counts();
    let dt = sa.stable_dt(&wa);
    assert_eq!(sa.step(&mut wa, dt).expect("step").removed, 2);
    assert_eq!(se.step(&mut we, dt).expect("step").removed, 2);
    let (evaluated_after, _) = sa.geometry_evaluation_counts();
    let n = wa.particles.len();
    let local = (evaluated_after - evaluated_before) as usize;
    assert!(local > 0 && local < n / 2, "the removal evaluated {local} of {n} spheres");
    assert_eq!(wa.particles.position, we.particles.position, "nothing moved");
    let (na, ne) = (sa.neighbours.exact(), se.neighbours.exact());
    assert_eq!((&na.ptr, &na.index), (&ne.ptr, &ne.index), "same neighbour lists");
    let g_max = se.geometry.gamma_on.iter().map(|g| g.norm()).fold(0.0, f64::max);
    for (s, (a, e)) in sa.geometry.gamma_on.iter().zip(&se.geometry.gamma_on).enumerate() {
        assert!((a - e).norm() <= 1e-12 * g_max, "slot {s}: Γ {a:?} against the full evaluation's {e:?}");
    }
    for i in 0..n {
        let (a, e) = (&wa.particles, &we.particles);
        assert!((a.volume[i] - e.volume[i]).abs() <= 1e-12 * e.volume[i], "volume of {i}");
        assert!((a.void_volume[i] - e.void_volume[i]).abs() <= 1e-12 * e.volume[i], "void volume of {i}");
        assert_eq!(a.density[i], e.density[i], "density of {i}");
    }
    assert_eq!(wa.eroded_mass, we.eroded_mass);
    assert!((wa.lost_domain_mass - we.lost_domain_mass).abs() <= 1e-12 * wa.eroded_mass);
}
