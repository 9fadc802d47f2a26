//! Normal impacts of a 100 µm rigid SiC sphere on Ti-6Al-4V (Johnson–Cook, Table 2) at 10, 30
//! and 60 m/s: the coefficient of restitution falls with velocity and lies between Thornton's
//! (1997) elastic–perfectly-plastic estimate and Johnson's fully plastic estimate
//! (values.txt: Thornton 0.448/0.341/0.287, Johnson 0.863/0.656/0.552).
//! Finest spacing 2.5 µm (≥ 5 particles across the contact radius at 10 m/s), three levels; each
//! impact runs through the real impact loop (`Simulation::run_with`).
mod common;
use common::*;

fn restitution(v0: f64) -> (f64, usize, usize) {
    // Through the real impact loop: the sphere starts 0.1 µm (the case default start gap)
    // above the flat surface, the impact ends when it has left on a clear path. The finest box
    // (40 µm) is narrower than the crater allowance of erosion runs (half a diameter), which is
    // set after parsing: one shallow indent needs no more.
    let text = format!(
        "[target]\nmodel = \"johnson-cook\"\nfinest_spacing = 2.5e-6\nlevels = 3\nfine_width = 5.0e-5\n\
         fine_depth = 15.0e-6\nbuffer_layers = 4\n\
         [erodent]\ndiameter = 1.0e-4\ndensity = 3100.0\nvelocity = {v0:e}\nangle_deg = 90.0\nfriction = 0.0\n\
         impacts = 1\nspot_diameter = 0.0\n\
         [numerics]\npenalty_factor = 100.0\nrelaxation_time = 0.0\n"
    );
    let mut case = fvpm::case::parse_case_str(&text, "restitution.toml").expect("case");
    case.target.fine_width = 40.0e-6;
    let mut probe = ContactProbe::default();
    let (recs, n) = run_impacts(case, &format!("restitution-{v0}"), &mut probe);
    assert!(!recs[0].timed_out, "the sphere did not leave within numerics.max_impact_time");
    (recs[0].v_out_m_per_s[2] / v0, n, probe.steps)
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
