//! Rigid sphere on an elastic Ti-6Al-4V block against Hertz theory (method.md §9 step 3).
//!
//! Normal impact of a rigid sphere (D = 2 mm, ρ = 3100 kg/m³, 10 m/s) on a block whose yield
//! stress is raised out of reach. Hertz (rigid sphere, E* = E/(1 − ν²) = 132.8 GPa):
//! δ_max = (15 m v²/(16 E* √R))^{2/5} = 9.66 µm, a = √(R δ_max) = 98 µm,
//! t_c = 2.87 (m²/(R E*² v))^{1/5} = 2.84 µs, F_max = (4/3) E* √R δ_max^{3/2} = 168 N.
//! The finest spacing is a/4 (8 particles across the contact diameter), three levels, ≈ 8k
//! particles, ≈ 2.6k steps: about 40 s on 2 cores in the test profile.
mod common;
use common::*;
use fvpm::contact::RigidSphere;
use fvpm::material::ModelName;
use fvpm::math::Vec3;
use fvpm::particles::lattice::TargetSpec;
use fvpm::solver::SolverParams;

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn rigid_sphere_on_elastic_block_contact_time_and_peak_force_match_hertz() {
    let mat = ti64(ModelName::LinearHardening, "[linear-hardening]\na = 1.0e13\n");
    let (rs, rho_s, v0) = (1.0e-3, 3100.0, 10.0);
    let e_star = mat.elastic.youngs_modulus / (1.0 - mat.elastic.poisson_ratio.powi(2));
    let m = rho_s * 4.0 / 3.0 * std::f64::consts::PI * rs * rs * rs;
    let dmax = (15.0 * m * v0 * v0 / (16.0 * e_star * rs.sqrt())).powf(0.4);
    let a = (rs * dmax).sqrt();
    let tc = 2.87 * (m * m / (rs * e_star * e_star * v0)).powf(0.2);
    let fmax = 4.0 / 3.0 * e_star * rs.sqrt() * dmax.powf(1.5);
    let dx = a / 4.0;
    let spec = TargetSpec {
        finest_spacing: dx,
        levels: 3,
        kappa: 1.05,
        fine_width: 3.0 * a,
        fine_depth: 1.5 * a,
        buffer_layers: 6,
        fixed_layers: 1,
        damping_layers: 2,
    };
    let p = spec.build();
    let n = p.len();
    let c = contact_for(&mat, 100.0, 0.0);
    let params = SolverParams {
        gravity: Vec3::zeros(),
        geometry_tolerance: 0.002,
        boundary_damping: mat.longitudinal_wave_speed() / (2.0 * 4.0 * dx),
        ..Default::default()
    };
    let (mut w, mut s) = setup(p, mat, params, c);
    let top =
        w.particles.position.iter().zip(&w.particles.support_radius).map(|(x, h)| x.z + h).fold(f64::MIN, f64::max);
    let mut sphere = RigidSphere::new(Vec3::new(0.0, 0.0, top + rs + 0.02 * dmax), 2.0 * rs, rho_s);
    sphere.velocity = Vec3::new(0.0, 0.0, -v0);
    w.sphere = Some(sphere);
    let (mut t_on, mut t_off, mut fpeak) = (None, 0.0, 0.0f64);
    let mut steps = 0;
    loop {
        let dt = s.stable_dt(&w);
        let info = s.step(&mut w, dt).expect("step");
        steps += 1;
        if info.contacts > 0 {
            t_on.get_or_insert(w.time - dt);
            t_off = w.time;
            fpeak = fpeak.max(info.contact_force.z);
        }
        let sp = w.sphere.as_ref().expect("sphere");
        if (t_on.is_some() && info.contacts == 0 && sp.velocity.z > 0.0) || steps > 20_000 {
            break;
        }
    }
    let t_c = t_off - t_on.expect("contact happened");
    let vout = w.sphere.as_ref().expect("sphere").velocity.z;
    let e = vout / v0;
    let rel_t = (t_c - tc) / tc;
    let rel_f = (fpeak - fmax) / fmax;
    eprintln!("hertz: {n} particles, {steps} steps; t_c {t_c:.4e} vs {tc:.4e} ({rel_t:+.3}); F_max {fpeak:.2} vs {fmax:.2} N ({rel_f:+.3}); e = {e:.3}");
    eprintln!("VERIFY name=hertz.contact_time measured={t_c:e} expected={tc:e} tolerance=0.05 unit=s cmp=rel_lt test=rigid_sphere_on_elastic_block_contact_time_and_peak_force_match_hertz");
    eprintln!("VERIFY name=hertz.peak_force measured={fpeak:e} expected={fmax:e} tolerance=0.05 unit=N cmp=rel_lt test=rigid_sphere_on_elastic_block_contact_time_and_peak_force_match_hertz");
    eprintln!("VERIFY name=hertz.restitution measured={e:e} expected=1 tolerance=0.95 unit=– cmp=ge test=rigid_sphere_on_elastic_block_contact_time_and_peak_force_match_hertz");
    assert!(rel_t.abs() < 0.05, "contact time {t_c:e} s vs Hertz {tc:e} s: {rel_t:+.3} (tolerance 5 %)");
    assert!(rel_f.abs() < 0.05, "peak force {fpeak} N vs Hertz {fmax} N: {rel_f:+.3} (tolerance 5 %)");
    assert!(e >= 0.95, "restitution {e:.3} < 0.95 for an elastic impact");
}
