//! Rigid sphere on an elastic Ti-6Al-4V block against Hertz theory (method.md §9 step 3).
//!
//! Normal impact of a rigid sphere (D = 2 mm, ρ = 3100 kg/m³, 10 m/s) on a block whose yield
//! stress is raised out of reach. Hertz (rigid sphere, E* = E/(1 − ν²) = 132.8 GPa):
//! δ_max = (15 m v²/(16 E* √R))^{2/5} = 9.66 µm, a = √(R δ_max) = 98 µm,
//! t_c = 2.87 (m²/(R E*² v))^{1/5} = 2.84 µs, F_max = (4/3) E* √R δ_max^{3/2} = 168 N.
//! The impacts run through the real impact loop (`Simulation::run_with`, a contact probe as its
//! observer).
//!
//! What sets the error (issue 15 item 10; docs/verification-runs.md, "Hertz contact with
//! resolution and block depth"):
//! - **the block's depth**: a block H deep on a fixed bottom is stiffer than the half-space, by
//!   an amount that falls as the block deepens (F_max +3.6 % at 14.7 a, −0.5 % at 32 a); the
//!   lattice's boxes are counted in spacings, so at a fixed
//!   number of levels and buffer layers a finer contact (a/Δx up) sits on a *shallower* block
//!   (H/a down) — that is why the error did not fall with a/Δx at three levels;
//! - **the surface layer**: at the same force the sphere's approach is shorter than Hertz's by
//!   an offset δ₀ ≈ 0.017–0.022 Δx, the same through the loading (a/Δx = 3 to 8): the
//!   caps of the surface particles' supports, above their centres, carry the contact pressure
//!   without deforming. The force–approach curve is Hertz's shifted by δ₀ (peak force within
//!   0.5 %), and the contact time loses about 2δ₀/v: −3.2 %, −2.1 %, −0.7 % at a/Δx = 3, 5, 8;
//! - the penalty factor: 1000 instead of 100 moves t_c by −0.7 % and F_max by +0.2 %.
mod common;
use common::hertz::{hertz_impact, HertzSetup};

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn rigid_sphere_on_elastic_block_contact_time_and_peak_force_match_hertz() {
    // Four finest spacings per contact radius on a block 24 contact radii deep (four levels,
    // 20 800 particles); three levels (11 a deep) gave −4.8 % / +4.0 %.
    let setup = HertzSetup { per_radius: 4.0, levels: 4, ..HertzSetup::default() };
    let r = hertz_impact(&setup, "hertz");
    let (t_c, tc, fpeak, fmax, e) = (r.t_c, r.tc_hertz, r.f_peak, r.f_hertz, r.restitution);
    let (rel_t, rel_f) = (r.rel_t(), r.rel_f());
    eprintln!("VERIFY name=hertz.contact_time measured={t_c:e} expected={tc:e} tolerance=0.03 unit=s cmp=rel_lt test=rigid_sphere_on_elastic_block_contact_time_and_peak_force_match_hertz");
    eprintln!("VERIFY name=hertz.peak_force measured={fpeak:e} expected={fmax:e} tolerance=0.03 unit=N cmp=rel_lt test=rigid_sphere_on_elastic_block_contact_time_and_peak_force_match_hertz");
    eprintln!("VERIFY name=hertz.restitution measured={e:e} expected=1 tolerance=0.95 unit=– cmp=ge test=rigid_sphere_on_elastic_block_contact_time_and_peak_force_match_hertz");
    eprintln!("VERIFY name=hertz.surface_offset measured={:e} expected=0 tolerance=0 unit=Δx cmp=info test=rigid_sphere_on_elastic_block_contact_time_and_peak_force_match_hertz", r.offset_in_dx());
    assert!(rel_t.abs() < 0.03, "contact time {t_c:e} s vs Hertz {tc:e} s: {rel_t:+.4} (tolerance 3 %)");
    assert!(rel_f.abs() < 0.03, "peak force {fpeak} N vs Hertz {fmax} N: {rel_f:+.4} (tolerance 3 %)");
    assert!(e >= 0.95, "restitution {e:.3} < 0.95 for an elastic impact");
}

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn multirate_stepping_keeps_the_hertz_contact_time_and_peak_force() {
    // The same four-level block with level l stepped at 2ˡ Δt (the coarsest at 8Δt): the
    // contact sits on the finest level, the pressure wave crosses all four.
    let setup = HertzSetup { per_radius: 4.0, levels: 4, multirate: true, ..HertzSetup::default() };
    let r = hertz_impact(&setup, "hertz-multirate");
    let (t_c, tc, fpeak, fmax, e) = (r.t_c, r.tc_hertz, r.f_peak, r.f_hertz, r.restitution);
    let (rel_t, rel_f) = (r.rel_t(), r.rel_f());
    eprintln!("VERIFY name=hertz.multirate.contact_time measured={t_c:e} expected={tc:e} tolerance=0.03 unit=s cmp=rel_lt test=multirate_stepping_keeps_the_hertz_contact_time_and_peak_force");
    eprintln!("VERIFY name=hertz.multirate.peak_force measured={fpeak:e} expected={fmax:e} tolerance=0.03 unit=N cmp=rel_lt test=multirate_stepping_keeps_the_hertz_contact_time_and_peak_force");
    eprintln!("VERIFY name=hertz.multirate.restitution measured={e:e} expected=1 tolerance=0.95 unit=– cmp=ge test=multirate_stepping_keeps_the_hertz_contact_time_and_peak_force");
    eprintln!("multirate Hertz: {} particles, {} steps", r.particles, r.steps);
    assert!(rel_t.abs() < 0.03, "contact time {t_c:e} s vs Hertz {tc:e} s: {rel_t:+.4} (tolerance 3 %)");
    assert!(rel_f.abs() < 0.03, "peak force {fpeak} N vs Hertz {fmax} N: {rel_f:+.4} (tolerance 3 %)");
    assert!(e >= 0.95, "restitution {e:.3} < 0.95 for an elastic impact");
}
