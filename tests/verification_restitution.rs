//! Normal impacts of a 100 µm rigid SiC sphere on Ti-6Al-4V (Johnson–Cook, Table 2) at 10, 30
//! and 60 m/s: the coefficient of restitution falls with velocity and lies between Thornton's
//! (1997) elastic–perfectly-plastic estimate and Johnson's fully plastic estimate
//! (values.txt: Thornton 0.448/0.341/0.287, Johnson 0.863/0.656/0.552).
//! Finest spacing 2.5 µm (≥ 5 particles across the contact radius at 10 m/s), three levels.
mod common;
use common::*;
use fvpm::contact::RigidSphere;
use fvpm::material::ModelName;
use fvpm::math::Vec3;
use fvpm::particles::lattice::TargetSpec;
use fvpm::solver::SolverParams;

fn restitution(v0: f64) -> (f64, usize, usize) {
    let mat = ti64(ModelName::JohnsonCook, "");
    let dx = 2.5e-6;
    let spec = TargetSpec {
        finest_spacing: dx,
        levels: 3,
        kappa: 1.05,
        fine_width: 40.0e-6,
        fine_depth: 15.0e-6,
        buffer_layers: 4,
        fixed_layers: 1,
        damping_layers: 2,
    };
    let c = contact_for(&mat, 100.0, 0.0);
    let params = SolverParams {
        gravity: Vec3::zeros(),
        geometry_tolerance: 0.002,
        boundary_damping: mat.longitudinal_wave_speed() / (2.0 * 4.0 * dx),
        ..Default::default()
    };
    let (mut w, mut s) = setup(spec.build(), mat, params, c);
    let n = w.particles.len();
    let top =
        w.particles.position.iter().zip(&w.particles.support_radius).map(|(x, h)| x.z + h).fold(f64::MIN, f64::max);
    let r = 50.0e-6;
    let mut sphere = RigidSphere::new(Vec3::new(0.0, 0.0, top + r + 0.1e-6), 2.0 * r, 3100.0);
    sphere.velocity = Vec3::new(0.0, 0.0, -v0);
    w.sphere = Some(sphere);
    let (mut touched, mut free, mut steps) = (false, 0, 0);
    while steps < 50_000 {
        let dt = s.stable_dt(&w);
        let info = s.step(&mut w, dt).expect("step");
        steps += 1;
        touched |= info.contacts > 0;
        free = if touched && info.contacts == 0 { free + 1 } else { 0 };
        if free > 20 {
            break;
        }
    }
    (w.sphere.as_ref().expect("sphere").velocity.z / v0, n, steps)
}

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn restitution_falls_with_velocity_within_elastic_plastic_theory_band() {
    let band = [(10.0, 0.4477, 0.8633), (30.0, 0.3407, 0.6560), (60.0, 0.2866, 0.5516)];
    let mut last = f64::INFINITY;
    for (v, lo, hi) in band {
        let (e, n, steps) = restitution(v);
        eprintln!("restitution at {v} m/s: {e:.4} in [{lo}, {hi}] ({n} particles, {steps} steps)");
        eprintln!("VERIFY name=restitution.{v}mps.above_thornton measured={e:e} expected={lo} tolerance={lo} unit=– cmp=gt test=restitution_falls_with_velocity_within_elastic_plastic_theory_band");
        eprintln!("VERIFY name=restitution.{v}mps.below_johnson measured={e:e} expected={hi} tolerance={hi} unit=– cmp=lt test=restitution_falls_with_velocity_within_elastic_plastic_theory_band");
        assert!(e > lo && e < hi, "e({v} m/s) = {e:.3} outside [Thornton {lo}, Johnson {hi}]");
        assert!(e < last, "restitution must fall with velocity: e({v}) = {e:.3} after {last:.3}");
        last = e;
    }
}
