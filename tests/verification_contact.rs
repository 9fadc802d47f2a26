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
    /// ∫Σᵢ fₙ,ᵢ dt and ∫Σᵢ |f_t,ᵢ| dt (N s): each particle's friction is at most μ times its own
    /// normal force, so these obey the Coulomb bound exactly. The projected impulses above
    /// (vertical normal, horizontal friction) differ from them by the tilt of the normals over
    /// the indent, O((a/R)²).
    magnitude_impulses: [f64; 2],
    momentum_error: f64,
    mass: f64,
    radius: f64,
}

/// The block of these tests: 4 µm finest spacing, 2 levels, 64 × 24 µm fine region (≈ 2 k
/// particles), no absorbing layers.
fn elastic_block() -> TargetSpec {
    TargetSpec {
        finest_spacing: 4.0e-6,
        levels: 2,
        kappa: 1.05,
        fine_width: 64.0e-6,
        fine_depth: 24.0e-6,
        buffer_layers: 3,
        fixed_layers: 1,
        damping_layers: 0,
    }
}

/// A 60 µm rigid SiC sphere at `speed` and `angle_deg` on an elastic Ti-6Al-4V block
/// (yield out of reach), friction `mu`; ≈ 2 k particles. Translating only (the default).
fn oblique(speed: f64, angle_deg: f64, mu: f64) -> Outcome {
    oblique_with(speed, angle_deg, mu, false, 0.3)
}

/// As [`oblique`], with the sphere's spin switched on or off and the acoustic CFL number given.
fn oblique_with(speed: f64, angle_deg: f64, mu: f64, rotation: bool, cfl: f64) -> Outcome {
    let mat = ti64(ModelName::LinearHardening, "[linear-hardening]\na = 1.0e13\n");
    let spec = elastic_block();
    let c = fvpm::contact::ContactParams { rotation, ..contact_for(&mat, 100.0, mu) };
    let params = SolverParams { gravity: Vec3::zeros(), geometry_tolerance: 0.002, cfl, ..Default::default() };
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
    w.erodents = vec![fvpm::solver::Erodent::new(0, sphere)];
    let p0 = w.particles.total_momentum() + v_in * m_s;
    let (mut jn, mut jt, mut touched, mut free) = (0.0, Vec3::zeros(), false, 0);
    let mut jm = [0.0f64; 2];
    for _ in 0..20_000 {
        let dt = s.stable_dt(&w);
        let info = s.step(&mut w, dt).expect("step");
        let ft = info.friction_force;
        jn += (info.contact_force.z - ft.z) * dt;
        jt += Vec3::new(ft.x, ft.y, 0.0) * dt;
        jm[0] += info.contact_force_magnitudes[0] * dt;
        jm[1] += info.contact_force_magnitudes[1] * dt;
        touched |= info.contacts > 0;
        free = if touched && info.contacts == 0 { free + 1 } else { 0 };
        if free > 20 {
            break;
        }
    }
    let sp = w.sphere().cloned().expect("sphere");
    let p1 = w.particles.total_momentum() + sp.velocity * m_s + w.support_impulse;
    let scale = m_s * speed;
    Outcome {
        v_in,
        v_out: sp.velocity,
        spin: sp.angular_velocity,
        normal_impulse: jn,
        tangential_impulse: jt,
        magnitude_impulses: jm,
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
fn friction_impulse_is_bounded_by_mu_times_normal_impulse_and_spins_a_rotating_sphere_up() {
    let mu = 0.3;
    let o = oblique_with(20.0, 30.0, mu, true, 0.3);
    let jt = o.tangential_impulse.norm();
    eprintln!("mu={mu}: J_t {jt:.3e}, mu J_n {:.3e}, spin {:?}", mu * o.normal_impulse, o.spin);
    assert!(o.normal_impulse > 0.0);
    let [jn_abs, jt_abs] = o.magnitude_impulses;
    assert!(jt_abs <= mu * jn_abs * (1.0 + 1e-12), "friction impulse {jt_abs:e} > μ Σfₙ impulse {:e}", mu * jn_abs);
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

#[test]
fn a_translating_sphere_does_not_spin_and_friction_slows_it_as_mu_times_the_normal_impulse() {
    // The study's erodent only translates: m dC/dt = mg + f_c. At 30° and μ = 0.3 the sphere
    // slides throughout (tan 60° > μ(1 + e)...): J_t = μ J_n to the stick spring's few per cent.
    let mu = 0.3;
    let o = oblique(20.0, 30.0, mu);
    let jt = o.tangential_impulse.norm();
    eprintln!("translating, mu={mu}: J_t {jt:.4e}, mu J_n {:.4e}, spin {:?}", mu * o.normal_impulse, o.spin);
    assert_eq!(o.spin.norm(), 0.0, "a translating sphere keeps ω = 0");
    let [jn_abs, jt_abs] = o.magnitude_impulses;
    assert!(jt_abs <= mu * jn_abs * (1.0 + 1e-12), "Σ|f_t| impulse {jt_abs:.5e} vs μ Σfₙ impulse {:.5e}", mu * jn_abs);
    assert!(jt_abs >= 0.97 * mu * jn_abs, "sliding: Σ|f_t| impulse {jt_abs:.4e} vs μ Σfₙ impulse {:.4e}", mu * jn_abs);
    let dvt = o.v_in.x - o.v_out.x;
    // The rest of the slow-down is the horizontal part of the tilted normal forces (ploughing):
    // 1.6 % of m v_t without friction (test above), ≈ 4 % of J_t here.
    assert!(
        ((dvt * o.mass - jt) / jt).abs() < 0.06,
        "tangential slow-down m Δv_t {:.4e} vs J_t {jt:.4e}",
        dvt * o.mass
    );
    assert!(o.momentum_error < 1e-10, "momentum error {:.2e} of m v", o.momentum_error);
}

#[test]
fn the_tangential_impulse_of_an_oblique_impact_does_not_depend_on_the_time_step() {
    // In the stick regime the friction is the tangential spring's, a function of the slip
    // history: halving Δt (CFL 0.3 → 0.15) changes the friction impulse by < 2 %. μ = 1 at 45°
    // makes the contact stick for part of the impact (the earlier cap mᵢ|v_t|/Δt made it a
    // Δt-dependent dashpot there).
    let mu = 1.0;
    let a = oblique_with(20.0, 45.0, mu, false, 0.3);
    let b = oblique_with(20.0, 45.0, mu, false, 0.15);
    let (ja, jb) = (a.tangential_impulse.norm(), b.tangential_impulse.norm());
    let rel = (ja - jb) / jb;
    eprintln!(
        "mu={mu}, 45°: J_t {ja:.5e} (CFL 0.3), {jb:.5e} (CFL 0.15), {rel:+.4}; μJ_n {:.5e}, {:.5e}",
        mu * a.normal_impulse,
        mu * b.normal_impulse
    );
    eprintln!("VERIFY name=contact.friction_impulse_dt_independent measured={ja:e} expected={jb:e} tolerance=0.02 unit=N·s cmp=rel_lt test=the_tangential_impulse_of_an_oblique_impact_does_not_depend_on_the_time_step");
    assert!(rel.abs() < 0.02, "tangential impulse changed by {rel:+.4} when Δt was halved (tolerance 2 %)");
    // Partly stuck: below the sliding bound.
    assert!(ja < 0.99 * mu * a.normal_impulse, "J_t {ja:.4e} vs μ J_n {:.4e}", mu * a.normal_impulse);
}

#[test]
fn a_spinning_sphere_takes_less_friction_impulse_than_a_translating_one() {
    // With spin the contact point starts rolling once v_t − ωR = 0 (after J_t = (2/7) m v_t),
    // so friction stops acting; a translating sphere slides on. μ = 1, 30°, 20 m/s.
    let (t, r) = (oblique_with(20.0, 30.0, 1.0, false, 0.3), oblique_with(20.0, 30.0, 1.0, true, 0.3));
    let (jt, jr) = (t.tangential_impulse.norm(), r.tangential_impulse.norm());
    let rolling = 2.0 / 7.0 * r.mass * r.v_in.x;
    eprintln!("mu=1, 30°: J_t translating {jt:.4e}, spinning {jr:.4e}, (2/7) m v_t = {rolling:.4e}");
    eprintln!("VERIFY name=contact.rolling_caps_friction measured={jr:e} expected={rolling:e} tolerance=0.05 unit=N·s cmp=info test=a_spinning_sphere_takes_less_friction_impulse_than_a_translating_one");
    assert!(jr < 0.9 * jt, "spin must cap the friction impulse: {jr:.4e} vs {jt:.4e}");
    assert!(jr <= rolling * 1.05, "spinning: J_t {jr:.4e} above the rolling bound {rolling:.4e}");
}

/// Two spheres in contact with the block at once (overlapping impacts, `erodent.launch_interval`):
/// normal impacts at the mirror points x = ±18 µm of the symmetric block. The momentum of
/// target, both spheres and support is conserved to round-off, each sphere takes exactly its
/// own contact reaction, and the rebounds are mirror images of each other.
#[test]
fn two_spheres_in_contact_at_once_conserve_momentum_and_rebound_as_mirror_images() {
    let mat = ti64(ModelName::LinearHardening, "[linear-hardening]\na = 1.0e13\n");
    let spec = elastic_block();
    let params = SolverParams { gravity: Vec3::zeros(), geometry_tolerance: 0.002, cfl: 0.3, ..Default::default() };
    let (mut w, mut s): (World, Solver) = setup(spec.build(), mat.clone(), params, contact_for(&mat, 100.0, 0.0));
    let top =
        w.particles.position.iter().zip(&w.particles.support_radius).map(|(x, h)| x.z + h).fold(f64::MIN, f64::max);
    let r = 15.0e-6;
    let launch = |x: f64, k: usize| {
        let mut sp = RigidSphere::new(Vec3::new(x, 0.0, top + r + 0.2e-6), 2.0 * r, 3100.0);
        sp.velocity = Vec3::new(0.0, 0.0, -55.0);
        fvpm::solver::Erodent::new(k, sp)
    };
    w.erodents = vec![launch(-18.0e-6, 0), launch(18.0e-6, 1)];
    let m_s = w.erodents[0].sphere.mass;
    let spheres = |w: &World| w.erodents.iter().map(|e| e.sphere.velocity * m_s).sum::<Vec3>();
    let p0 = w.particles.total_momentum() + spheres(&w);
    let (mut both, mut touched, mut free) = (0, false, 0);
    for _ in 0..20_000 {
        let dt = s.stable_dt(&w);
        let info = s.step(&mut w, dt).expect("step");
        let c: Vec<u32> = w.erodents.iter().map(|e| e.contact.contacts).collect();
        both += usize::from(c.iter().all(|&n| n > 0));
        // The step's sums are the two spheres' own figures added.
        assert_eq!(info.contacts, c.iter().sum::<u32>());
        let f: Vec3 = w.erodents.iter().map(|e| e.force).sum();
        assert!((info.contact_force - f).norm() <= 1e-12 * f.norm().max(1e-30));
        touched |= info.contacts > 0;
        free = if touched && info.contacts == 0 { free + 1 } else { 0 };
        if free > 20 {
            break;
        }
    }
    assert!(both > 50, "the spheres were in contact together for only {both} steps");
    let p1 = w.particles.total_momentum() + spheres(&w) + w.support_impulse;
    let err = (p1 - p0).norm() / (2.0 * m_s * 55.0);
    assert!(err < 1e-12, "momentum error {err:e} of the incoming momentum");
    let (a, b) = (w.erodents[0].sphere.velocity, w.erodents[1].sphere.velocity);
    assert!(a.z > 0.0 && b.z > 0.0, "both rebound: {a:?} {b:?}");
    let mirror = (Vec3::new(-a.x, a.y, a.z) - b).norm() / b.norm();
    assert!(mirror < 1e-6, "rebounds not mirror images: {a:?} vs {b:?} ({mirror:e})");
}
