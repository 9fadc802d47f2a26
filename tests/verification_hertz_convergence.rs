//! Issue 15 item 10: a normal elastic impact (the set-up of tests/verification_hertz.rs) as the
//! contact is resolved and as the block deepens — the long validation behind the second-tier
//! Hertz test. The figures and what they show are in docs/verification-runs.md ("Hertz contact
//! with resolution and block depth"), not in the generated report: these runs are too long for it.
mod common;
use common::hertz::{hertz_impact, HertzSetup};

/// Issue 15 item 10: on a block of a fixed depth in contact radii (≈ 30 a, levels and buffer
/// layers chosen per resolution), the error of a normal elastic impact falls as the contact is
/// resolved, and at 5 finest spacings per contact radius both contact time and peak force are
/// within 3 % of Hertz.
#[test]
#[ignore = "long validation (≈ 2 core-hours): cargo test --release --test verification_hertz_convergence -- --ignored --nocapture hertz_error_falls"]
fn hertz_error_falls_with_resolution_on_a_block_thirty_contact_radii_deep() {
    let setups = [(3.0, 4, 6), (5.0, 5, 4), (8.0, 5, 8)];
    let mut errors = Vec::new();
    for (k, &(per_radius, levels, buffer_layers)) in setups.iter().enumerate() {
        let s = HertzSetup { per_radius, levels, buffer_layers, ..HertzSetup::default() };
        let r = hertz_impact(&s, &format!("hertz-resolution-{k}"));
        assert!((26.0..=33.0).contains(&r.depth_radii), "block depth {:.1} a", r.depth_radii);
        errors.push((per_radius, r.rel_t(), r.rel_f()));
    }
    let worst = |e: &(f64, f64, f64)| e.1.abs().max(e.2.abs());
    for w in errors.windows(2) {
        assert!(worst(&w[1]) < worst(&w[0]), "the error does not fall with resolution: {errors:?}");
    }
    let at5 = errors.iter().find(|e| e.0 == 5.0).expect("a/Δx = 5");
    assert!(
        worst(at5) < 0.03,
        "at 5 spacings per contact radius: t_c {:+.4}, F_max {:+.4} (tolerance 3 %)",
        at5.1,
        at5.2
    );
}

/// Issue 15 item 10: at 3 finest spacings per contact radius, a deeper block (more levels)
/// removes the stiffening of the fixed bottom: the peak force falls towards Hertz's and the
/// contact time lengthens towards it, from 15 a to 32 a deep.
#[test]
#[ignore = "long validation (≈ 40 core-minutes): cargo test --release --test verification_hertz_convergence -- --ignored --nocapture a_deeper_block"]
fn a_deeper_block_removes_the_stiffening_of_the_fixed_bottom() {
    let mut rows = Vec::new();
    for (k, levels) in [3u32, 4, 5].into_iter().enumerate() {
        let s = HertzSetup { per_radius: 3.0, levels, ..HertzSetup::default() };
        let r = hertz_impact(&s, &format!("hertz-depth-{k}"));
        rows.push((r.depth_radii, r.rel_t(), r.rel_f()));
    }
    // 15 a -> 32 a: the fixed bottom's stiffening (F_max +3.6 %) is gone.
    assert!(rows[1].2 < rows[0].2 - 0.02, "peak force does not fall with depth: {rows:?}");
    assert!(rows[1].1 > rows[0].1 + 0.01, "contact time does not lengthen with depth: {rows:?}");
    // Beyond, the peak force stays within 1 % of Hertz.
    assert!(rows[1].2.abs() < 0.01 && rows[2].2.abs() < 0.01, "{rows:?}");
}
