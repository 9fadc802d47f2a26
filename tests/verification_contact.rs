//! Oblique impacts: friction bounds and spin-up, tangential velocity without friction, and the
//! momentum balance of target + sphere + support over an impact.
mod common;
use common::*;
use fvpm::contact::RigidSphere;
use fvpm::material::ModelName;
use fvpm::math::Vec3;
use fvpm::particles::lattice::TargetSpec;
use fvpm::solver::{Solver, SolverParams, World};

struct Outcome {
    v_in: Vec3,
    v_out: Vec3,
    spin: Vec3,
    normal_impulse: f64,
    tangential_impulse: Vec3,
    momentum_error: f64,
    mass: f64,
    radius: f64,
}

/// A 60 µm rigid SiC sphere at `speed` and `angle_deg` on an elastic Ti-6Al-4V block
/// (yield out of reach), friction `mu`; ≈ 2 k particles.
fn oblique(speed: f64, angle_deg: f64, mu: f64) -> Outcome {
    let mat = ti64(ModelName::LinearHardening, "[linear-hardening]\na = 1.0e13\n");
    let dx = 4.0e-6;
    let spec = TargetSpec {
        finest_spacing: dx,
        levels: 2,
        kappa: 1.05,
        fine_width: 64.0e-6,
        fine_depth: 24.0e-6,
        buffer_layers: 3,
        fixed_layers: 1,
        damping_layers: 0,
    };
    let c = contact_for(&mat, 100.0, mu);
    let params = SolverParams { gravity: Vec3::zeros(), geometry_tolerance: 0.002, ..Default::default() };
    let (mut w, mut s): (World, Solver) = setup(spec.build(), mat, params, c);
    let top =
        w.particles.position.iter().zip(&w.particles.support_radius).map(|(x, h)| x.z + h).fold(f64::MIN, f64::max);
    let r = 30.0e-6;
    let a = angle_deg.to_radians();
    let dir = Vec3::new(a.cos(), 0.0, -a.sin());
    let gap = 0.2e-6;
    let mut sphere = RigidSphere::new(Vec3::new(0.0, 0.0, top + r) - dir * (gap / a.sin()), 2.0 * r, 3100.0);
    sphere.velocity = dir * speed;
    let v_in = sphere.velocity;
    let m_s = sphere.mass;
    w.sphere = Some(sphere);
    let p0 = w.particles.total_momentum() + v_in * m_s;
    let (mut jn, mut jt, mut touched, mut free) = (0.0, Vec3::zeros(), false, 0);
    for _ in 0..20_000 {
        let dt = s.stable_dt(&w);
        let info = s.step(&mut w, dt).expect("step");
        let ft = info.friction_force;
        jn += (info.contact_force.z - ft.z) * dt;
        jt += Vec3::new(ft.x, ft.y, 0.0) * dt;
        touched |= info.contacts > 0;
        free = if touched && info.contacts == 0 { free + 1 } else { 0 };
        if free > 20 {
            break;
        }
    }
    let sp = w.sphere.clone().expect("sphere");
    let p1 = w.particles.total_momentum() + sp.velocity * m_s + w.support_impulse;
    let scale = m_s * speed;
    Outcome {
        v_in,
        v_out: sp.velocity,
        spin: sp.angular_velocity,
        normal_impulse: jn,
        tangential_impulse: jt,
        momentum_error: (p1 - p0).norm() / scale,
        mass: m_s,
        radius: r,
    }
}

#[test]
fn frictionless_oblique_impact_keeps_tangential_velocity_and_spin_zero() {
    let o = oblique(20.0, 30.0, 0.0);
    let rel = (o.v_out.x - o.v_in.x) / o.v_in.x;
    eprintln!(
        "mu=0: v_t in {:.3} out {:.3} ({rel:+.4}), spin {:?}, e = {:.3}",
        o.v_in.x,
        o.v_out.x,
        o.spin,
        -o.v_out.z / o.v_in.z
    );
    // Only the tilt of the contact normals over the discrete, indented surface can act
    // tangentially: allow 3 % of the tangential velocity.
    assert!(rel.abs() < 0.03, "tangential velocity changed by {rel:+.4} without friction (tolerance 3 %)");
    // Normal penalty forces point through the sphere centre: no torque at all.
    assert!(o.spin.norm() * o.radius < 1e-9 * o.v_in.norm(), "spin {:?} without friction", o.spin);
    assert!(o.momentum_error < 1e-10, "momentum error {:.2e} of m v", o.momentum_error);
}

#[test]
fn friction_impulse_is_bounded_by_mu_times_normal_impulse_and_spins_the_sphere_up() {
    let mu = 0.3;
    let o = oblique(20.0, 30.0, mu);
    let jt = o.tangential_impulse.norm();
    eprintln!("mu={mu}: J_t {jt:.3e}, mu J_n {:.3e}, spin {:?}", mu * o.normal_impulse, o.spin);
    assert!(o.normal_impulse > 0.0);
    assert!(
        jt <= mu * o.normal_impulse * (1.0 + 1e-12),
        "tangential impulse {jt:e} > μ J_n = {:e}",
        mu * o.normal_impulse
    );
    // Friction slows the sphere tangentially by J_t/m ...
    let dvt = o.v_in.x - o.v_out.x;
    assert!(dvt > 0.0, "friction must slow the tangential motion");
    // ... and spins it up about +y (the friction at the bottom point, along −x, has the lever
    // −R ẑ): I ω = R J_t with I = ⅖ m R².
    let expect = 5.0 * jt / (2.0 * o.mass * o.radius);
    let got = o.spin.y;
    assert!(((got - expect) / expect).abs() < 0.02, "spin {got:.4e} rad/s vs 5 J_t/(2 m R) = {expect:.4e}");
    assert!(o.momentum_error < 1e-10, "momentum error {:.2e} of m v", o.momentum_error);
}
