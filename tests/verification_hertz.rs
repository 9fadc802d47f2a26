//! Rigid sphere on an elastic Ti-6Al-4V block against Hertz theory (method.md §9 step 3).
//!
//! Normal impact of a rigid sphere (D = 2 mm, ρ = 3100 kg/m³, 10 m/s) on a block whose yield
//! stress is raised out of reach. Hertz (rigid sphere, E* = E/(1 − ν²) = 132.8 GPa):
//! δ_max = (15 m v²/(16 E* √R))^{2/5} = 9.66 µm, a = √(R δ_max) = 98 µm,
//! t_c = 2.87 (m²/(R E*² v))^{1/5} = 2.84 µs, F_max = (4/3) E* √R δ_max^{3/2} = 168 N.
//! The finest spacing is a/4 (8 particles across the contact diameter), three levels, ≈ 8k
//! particles, ≈ 2.6k steps: about 40 s on 2 cores in the test profile. The impact runs through
//! the real impact loop (`Simulation::run_with`, a contact probe as its observer).
mod common;
use common::*;
use fvpm::material::ModelName;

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
    // The study's block shape around a shallow elastic indent: the finest box holds 3a, so it is
    // narrower than the crater allowance the case check asks of erosion runs (half a sphere
    // diameter), which is set after parsing.
    let text = format!(
        "[target]\nmodel = \"linear-hardening\"\nfinest_spacing = {dx:e}\nlevels = 3\nfine_width = 1.0e-3\n\
         fine_depth = {fd:e}\nbuffer_layers = 6\n\
         [erodent]\ndiameter = {d:e}\ndensity = {rho_s:e}\nvelocity = {v0:e}\nangle_deg = 90.0\nfriction = 0.0\n\
         impacts = 1\nspot_diameter = 0.0\nstart_gap = {gap:e}\n\
         [numerics]\npenalty_factor = 100.0\nmax_impact_time = 2.0e-5\nrelaxation_time = 0.0\n\
         [material.linear-hardening]\na = 1.0e13\n",
        fd = 1.5 * a,
        d = 2.0 * rs,
        gap = 0.02 * dmax,
    );
    let mut case = fvpm::case::parse_case_str(&text, "hertz.toml").expect("case");
    case.target.fine_width = 3.0 * a;
    let mut probe = ContactProbe::default();
    let (recs, n) = run_impacts(case, "hertz", &mut probe);
    let rec = &recs[0];
    let (t_on, t_off, fpeak, steps) = (probe.t_on, probe.t_off, probe.f_peak, probe.steps);
    // The loop's own record of the impact agrees with the per-step history.
    assert!((rec.contact_time_s - (t_off - t_on.expect("contact"))).abs() <= 2.0 * rec.contact_time_s / steps as f64);
    assert!((rec.max_normal_force_n - fpeak).abs() <= 1e-3 * fpeak, "{} vs {fpeak}", rec.max_normal_force_n);
    let t_c = t_off - t_on.expect("contact happened");
    let e = rec.restitution;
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
