//! Elastic waves: longitudinal (uniaxial-strain) wave speed, dissipation vs resolution, and the
//! damping of odd–even modes by the Riemann flux.
mod common;
use common::*;
use fvpm::material::ModelName;
use fvpm::math::{SymTensor3, Vec3};
use fvpm::solver::{Solver, SolverParams};

/// A plane wave packet of wavelength `ppw`·Δx on an `nyz`×`nyz` column, its velocity held to x
/// (uniaxial strain), with the production geometry amortisation and the curvature correction
/// clipped at `curvature_clip` (0 = central traction); masses are ρ₀Vᵢ of the undisplaced
/// lattice, particle `i` taking that of particle `mass_of(i, nx)`. Returns the world, the
/// solver, c_L, the wavenumber k and the period λ/c_L.
fn packet_setup(
    ppw: f64,
    curvature_clip: f64,
    travel_wavelengths: f64,
    nyz: usize,
    mass_of: impl Fn(usize, usize) -> usize,
) -> (fvpm::solver::World, Solver, f64, f64, f64) {
    let mat = ti64(ModelName::LinearHardening, "[linear-hardening]\na = 1.0e13\n");
    let dx = 5.0e-6;
    let lambda = ppw * dx;
    let width = 1.2 * lambda;
    let nx = ((6.0 * width + travel_wavelengths * lambda) / dx).ceil() as usize;
    let mut p = block(nx, nyz, nyz, dx);
    let c = (mat.elastic.p_wave_modulus() / mat.density0).sqrt();
    let x0 = 3.0 * width;
    let k = 2.0 * std::f64::consts::PI / lambda;
    let amp = 1.0e-4 * dx; // displacement amplitude: strain ~ 1e-4·2π/ppw
    let xi = |x: f64| amp * (k * (x - x0)).sin() * (-((x - x0) / width).powi(2)).exp();
    let dxi = |x: f64| (xi(x + 1e-3 * dx) - xi(x - 1e-3 * dx)) / (2e-3 * dx);
    let g = mat.shear_modulus();
    let p_ref = p.clone();
    for i in 0..p.len() {
        let x = p.position[i].x;
        let e = dxi(x);
        p.position[i].x += xi(x);
        p.velocity[i] = Vec3::new(-c * e, 0.0, 0.0);
        p.stress_dev[i] = SymTensor3([e, 0.0, 0.0, 0.0, 0.0, 0.0]).dev().scale(2.0 * g);
    }
    let params = SolverParams {
        gravity: Vec3::zeros(),
        velocity_constraint: Vec3::new(1.0, 0.0, 0.0),
        geometry_tolerance: 0.002,
        curvature_clip,
        ..Default::default()
    };
    let cc = contact_for(&mat, 1.0, 0.0);
    let (w_ref, _) = setup(p_ref, mat.clone(), params.clone(), cc);
    let (mut w, s) = setup(p, mat, params, cc);
    for i in 0..w.particles.len() {
        w.particles.mass[i] = w_ref.particles.mass[mass_of(i, nx)];
    }
    w.initial_mass = w.particles.total_mass();
    (w, s, c, k, lambda / c)
}

/// Relative energy lost by a packet ([`packet_setup`]) over `travel_wavelengths` of travel,
/// after one period of start-up, on an `nyz`×`nyz` column with free lateral surfaces.
fn packet_energy_loss(ppw: f64, travel_wavelengths: f64, nyz: usize) -> f64 {
    let clip = SolverParams::default().curvature_clip;
    let (mut w, mut s, _, _, period) = packet_setup(ppw, clip, travel_wavelengths, nyz, |i, _| i);
    while w.time < period {
        let dt = s.stable_dt(&w);
        s.step(&mut w, dt).expect("step");
    }
    let (t1, e1) = (w.time, Solver::kinetic_energy(&w) + s.elastic_energy(&w));
    while w.time < t1 + travel_wavelengths * period {
        let dt = s.stable_dt(&w);
        s.step(&mut w, dt).expect("step");
    }
    let e2 = Solver::kinetic_energy(&w) + s.elastic_energy(&w);
    (e1 - e2) / e1
}

/// Phase speed of a wave packet of wavelength `ppw`·Δx in the bulk: a column `ny`×`ny` wide
/// whose every line follows its central line (particle state copied after each step), so the
/// central line is interior and sees an unbounded lattice in uniaxial strain, with no free
/// lateral surfaces (whose bumpy union-of-spheres boundary gives M_xx < 1 and slower waves).
/// The phase is the carrier's, `arg Σ uₓ e^{−ikx}` over the central line (`u ∝ sin(k(x − ct))`
/// gives `−kct + const`). Returns (phase speed, c_L).
fn bulk_phase_speed(ppw: f64, curvature_clip: f64, travel_wavelengths: f64) -> (f64, f64) {
    let ny = 9; // 4 image layers on each side of the central line: beyond 2h = 2.1 Δx twice
                // Every particle takes the mass, and after each step the state, of the central-line
                // particle with the same x index (block order: i + nx (j + ny k)).
    let centre_of = move |i: usize, nx: usize| i % nx + nx * (ny / 2 + ny * (ny / 2));
    let (mut w, mut s, c, k, period) = packet_setup(ppw, curvature_clip, travel_wavelengths, ny, centre_of);
    let nx = w.particles.len() / (ny * ny);
    let centre = |i: usize| centre_of(i, nx);
    let follow = |w: &mut fvpm::solver::World| {
        for i in 0..w.particles.len() {
            let c = centre(i);
            if c == i {
                continue;
            }
            let p = &mut w.particles;
            p.position[i].x = p.position[c].x;
            p.velocity[i] = p.velocity[c];
            p.pressure[i] = p.pressure[c];
            p.stress_dev[i] = p.stress_dev[c];
            p.density[i] = p.density[c];
            p.volume[i] = p.volume[c];
            w.acceleration[i] = w.acceleration[c];
        }
    };
    let line: Vec<usize> = (0..nx).map(centre).collect();
    let phase = |w: &fvpm::solver::World| {
        let p = &w.particles;
        let (mut re, mut im) = (0.0, 0.0);
        for &i in &line {
            let (sn, cs) = (k * p.position[i].x).sin_cos();
            re += p.velocity[i].x * cs;
            im -= p.velocity[i].x * sn;
        }
        im.atan2(re)
    };
    while w.time < period {
        let dt = s.stable_dt(&w);
        s.step(&mut w, dt).expect("step");
        follow(&mut w);
    }
    let t1 = w.time;
    let (mut last, mut unwrapped) = (phase(&w), 0.0);
    while w.time < t1 + travel_wavelengths * period {
        let dt = s.stable_dt(&w);
        s.step(&mut w, dt).expect("step");
        follow(&mut w);
        let ph = phase(&w);
        let mut d = ph - last;
        while d > std::f64::consts::PI {
            d -= 2.0 * std::f64::consts::PI;
        }
        while d < -std::f64::consts::PI {
            d += 2.0 * std::f64::consts::PI;
        }
        unwrapped += d;
        last = ph;
    }
    (-unwrapped / (k * (w.time - t1)), c)
}

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn elastic_plane_wave_in_bulk_travels_at_longitudinal_speed_within_one_percent_at_20_ppw() {
    // Phase speed of the bulk lattice at 20 and 40 particles per wavelength, with the default
    // curvature-corrected traction and, for comparison, the central traction alone. On a
    // nearest-neighbour lattice the central stencil lags by ≈ θ²/6 (θ = 2π/ppw: 1.6 % at
    // 20 ppw), the corrected one by ≈ θ²/24 (0.4 %); both converge at second order.
    let clip = SolverParams::default().curvature_clip;
    let (v20, c) = bulk_phase_speed(20.0, clip, 1.0);
    let (v40, _) = bulk_phase_speed(40.0, clip, 1.0);
    let (w20, _) = bulk_phase_speed(20.0, 0.0, 1.0);
    let (w40, _) = bulk_phase_speed(40.0, 0.0, 1.0);
    let rel = |v: f64| (v - c) / c;
    let (e20, e40, f20, f40) = (rel(v20), rel(v40), rel(w20), rel(w40));
    let (order, order_central) = ((e20 / e40).log2(), (f20 / f40).log2());
    eprintln!(
        "bulk phase speed vs c_L {c:.1}: corrected 20 ppw {v20:.1} ({e20:+.4}), 40 ppw {v40:.1} ({e40:+.4}), order {order:.2}; \
         central 20 ppw {w20:.1} ({f20:+.4}), 40 ppw {w40:.1} ({f40:+.4}), order {order_central:.2}"
    );
    eprintln!(
        "VERIFY name=waves.phase_speed_20ppw measured={v20:e} expected={c:e} tolerance=0.01 unit=m/s cmp=rel_lt test=elastic_plane_wave_in_bulk_travels_at_longitudinal_speed_within_one_percent_at_20_ppw"
    );
    eprintln!(
        "VERIFY name=waves.phase_speed_40ppw measured={v40:e} expected={c:e} tolerance=0.01 unit=m/s cmp=rel_lt test=elastic_plane_wave_in_bulk_travels_at_longitudinal_speed_within_one_percent_at_20_ppw"
    );
    eprintln!("VERIFY name=waves.phase_speed_order measured={order:e} expected=2 tolerance=1.7 unit=– cmp=gt test=elastic_plane_wave_in_bulk_travels_at_longitudinal_speed_within_one_percent_at_20_ppw");
    eprintln!("VERIFY name=waves.phase_speed_20ppw_central measured={w20:e} expected={c:e} tolerance=0 unit=m/s cmp=info test=elastic_plane_wave_in_bulk_travels_at_longitudinal_speed_within_one_percent_at_20_ppw");
    eprintln!("VERIFY name=waves.phase_speed_order_central measured={order_central:e} expected=2 tolerance=1.7 unit=– cmp=gt test=elastic_plane_wave_in_bulk_travels_at_longitudinal_speed_within_one_percent_at_20_ppw");
    assert!(
        e20.abs() < 0.01 && e40.abs() < 0.01,
        "phase speed at 20 / 40 ppw {v20:.1} / {v40:.1} vs c_L = sqrt((K+4G/3)/ρ) = {c:.1}: {e20:+.4} / {e40:+.4} (tolerance 1 %)"
    );
    assert!(
        e20.abs() < 0.5 * f20.abs(),
        "the curvature correction must at least halve the central traction's lag at 20 ppw: {e20:+.4} vs {f20:+.4}"
    );
    assert!(order > 1.7, "phase-speed error must converge at second order or faster: measured {order:.2}");
    assert!(
        order_central > 1.7 && order_central < 2.5,
        "central traction's phase error must converge at second order: measured {order_central:.2}"
    );
}

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn elastic_wave_dissipation_falls_with_resolution() {
    // Numerical dissipation over two wavelengths of travel at 10 and 20 ppw (3×3 column).
    let loss10 = packet_energy_loss(10.0, 2.0, 3);
    let loss20 = packet_energy_loss(20.0, 2.0, 3);
    let dorder = (loss10 / loss20).log2();
    eprintln!("energy lost over 2 λ: 10 ppw {loss10:.4}, 20 ppw {loss20:.4}; dissipation order {dorder:.2}");
    eprintln!("VERIFY name=waves.energy_loss_10ppw measured={loss10:e} expected=0 tolerance=0 unit=– cmp=info test=elastic_wave_dissipation_falls_with_resolution");
    eprintln!("VERIFY name=waves.energy_loss_20ppw measured={loss20:e} expected=0 tolerance={loss10:e} unit=– cmp=lt test=elastic_wave_dissipation_falls_with_resolution");
    eprintln!("VERIFY name=waves.dissipation_order measured={dorder:e} expected=2 tolerance=1 unit=– cmp=gt test=elastic_wave_dissipation_falls_with_resolution");
    assert!(
        loss20 > 0.0 && loss20 < loss10,
        "dissipation must fall with resolution: {loss10} (10 ppw) vs {loss20} (20 ppw)"
    );
    assert!(dorder > 1.0, "measured dissipation order {dorder:.2} ≤ 1");
}

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn odd_even_velocity_mode_decays() {
    // u_x = (−1)^i on a free block: the central gradient vanishes, only the Riemann term acts.
    let mat = ti64(ModelName::LinearHardening, "[linear-hardening]\na = 1.0e13\n");
    let dx = 5.0e-6;
    let mut p = block(8, 8, 8, dx);
    for i in 0..p.len() {
        let ix = (p.position[i].x / dx).round() as i64;
        p.velocity[i] = Vec3::new(if ix % 2 == 0 { 1.0 } else { -1.0 }, 0.0, 0.0);
    }
    let params = SolverParams { gravity: Vec3::zeros(), ..SolverParams::exact_geometry() };
    let cc = contact_for(&mat, 1.0, 0.0);
    let (mut w, mut s) = setup(p, mat, params, cc);
    let mode = |w: &fvpm::solver::World| {
        let p = &w.particles;
        (0..p.len())
            .map(|i| {
                let ix = (p.position[i].x / dx).round() as i64;
                let sg = if ix % 2 == 0 { 1.0 } else { -1.0 };
                sg * p.velocity[i].x
            })
            .sum::<f64>()
            / p.len() as f64
    };
    let a0 = mode(&w);
    for _ in 0..100 {
        let dt = s.stable_dt(&w);
        s.step(&mut w, dt).expect("step");
    }
    let a1 = mode(&w);
    eprintln!("odd-even amplitude {a0:.3} -> {a1:.3e} after 100 steps");
    eprintln!("VERIFY name=waves.odd_even_decay measured={:e} expected=0 tolerance=0.1 unit=– cmp=lt test=odd_even_velocity_mode_decays", a1.abs() / a0);
    assert!(a1.abs() < 0.1 * a0, "odd–even mode amplitude {a1:e} after 100 steps (start {a0}): not damped by 10×");
}
