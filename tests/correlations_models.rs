//! The analytical erosion models: angle functions, Bitter's threshold velocity against
//! shared/reference/closed-form/values.txt, and each model's velocity exponent from a log–log
//! fit against the exponent its formula implies.

use fvpm::correlations::bitter::{self, BitterParameters};
use fvpm::correlations::dong::{self, Indentation};
use fvpm::correlations::{
    contact_modulus, finnie, golden_section_max, log_log_slope, semi_empirical, sphere_mass, Constants,
};
use std::f64::consts::FRAC_PI_2;

fn constants() -> Constants {
    match Constants::builtin() {
        Ok(c) => c,
        Err(e) => panic!("built-in constants: {e}"),
    }
}

fn rigid_e_star() -> f64 {
    contact_modulus((120e9, 0.31), None)
}

#[test]
fn finnie_k12_peaks_at_38_degrees_by_golden_section() {
    let k = 12.0;
    let a = golden_section_max(|a| finnie::angle_function(a, k), 1e-6, FRAC_PI_2, 1e-9);
    let measured = a.to_degrees();
    assert!((measured - 38.0).abs() <= 0.05, "Finnie k = 12 peak at {measured:.4}°, expected 38.0° ± 0.05°");
    let closed = finnie::peak_angle(k).to_degrees();
    assert!((measured - closed).abs() < 1e-6, "golden section {measured}° vs ½ arctan(k/3) = {closed}°");
}

#[test]
fn finnie_vanishes_at_normal_incidence() {
    for k in [1.0, 2.0, 6.0, 12.0] {
        let z = finnie::angle_function(FRAC_PI_2, k);
        assert!(z.abs() < 1e-30, "k = {k}: Z(90°) = {z:e}, expected 0");
        let e = finnie::erosion(55.0, FRAC_PI_2, 4428.0, &constants().finnie);
        assert!(e.abs() < 1e-30, "E(90°) = {e:e}, expected 0");
    }
}

#[test]
fn finnie_is_continuous_with_continuous_slope_at_tan_alpha_k_over_6() {
    for k in [0.5, 2.0, 6.0, 12.0] {
        let at = finnie::transition_angle(k);
        assert!((at.tan() - k / 6.0).abs() < 1e-12, "transition tan = {}, expected {}", at.tan(), k / 6.0);
        let first = ((2.0 * at).sin() - 6.0 / k * at.sin().powi(2)) / k;
        let second = at.cos().powi(2) / 6.0;
        assert!((first - second).abs() < 1e-14, "k = {k}: branch 1 {first} vs branch 2 {second} at the transition");
        let h = 1e-6;
        let (below, above) = (finnie::angle_function(at - h, k), finnie::angle_function(at + h, k));
        assert!((below - above).abs() < 1e-5 * h.max(first), "k = {k}: jump {} across the transition", above - below);
        let d1 = (finnie::angle_function(at - h, k) - finnie::angle_function(at - 3.0 * h, k)) / (2.0 * h);
        let d2 = (finnie::angle_function(at + 3.0 * h, k) - finnie::angle_function(at + h, k)) / (2.0 * h);
        assert!((d1 - d2).abs() < 1e-4, "k = {k}: slope {d1} below vs {d2} above the transition");
    }
}

#[test]
fn bitter_threshold_velocity_matches_values_txt() {
    // values.txt, "Bitter threshold velocity": rigid sphere 0.2030 m/s, elastic SiC 0.3524 m/s,
    // y = 1.6 × 1098 MPa = 1757 MPa, ρ = 3100 kg/m³.
    let y = 1.6 * 1098e6;
    let rigid = bitter::threshold_velocity(y, 3100.0, rigid_e_star());
    assert!((rigid - 0.2030).abs() < 5e-5, "rigid sphere K = {rigid:.6} m/s, expected 0.2030");
    let elastic = bitter::threshold_velocity(y, 3100.0, contact_modulus((120e9, 0.31), Some((410e9, 0.14))));
    assert!((elastic - 0.3524).abs() < 5e-5, "elastic SiC sphere K = {elastic:.6} m/s, expected 0.3524");
    // The built-in constants give the same K.
    let c = constants();
    let p = BitterParameters::new(&c.bitter, c.erodent.density, c.contact_modulus());
    assert!((p.threshold_velocity - 0.2030).abs() < 5e-5, "built-in K = {}", p.threshold_velocity);
}

#[test]
fn finnie_velocity_exponent_is_2() {
    let c = constants();
    for deg in [10.0_f64, 30.0, 60.0] {
        let a = deg.to_radians();
        for v in [5.0, 55.0, 300.0] {
            let s = log_log_slope(|v| finnie::erosion(v, a, 4428.0, &c.finnie), v, 1e-3);
            assert!((s - finnie::velocity_exponent()).abs() < 1e-6, "α = {deg}°, v = {v}: slope {s}, expected 2");
        }
    }
}

#[test]
fn bitter_velocity_exponents_match_their_formulas_and_tend_to_2() {
    let c = constants();
    let p = BitterParameters::new(&c.bitter, c.erodent.density, c.contact_modulus());
    // Deformation: d ln W_D/d ln V = 2V sin α/(V sin α − K), checked at several points.
    for (deg, v) in [(90.0_f64, 1.0), (90.0, 55.0), (45.0, 10.0), (20.0, 100.0)] {
        let a = deg.to_radians();
        let fit = log_log_slope(|v| bitter::deformation_volume_per_erodent_mass(v, a, &p), v, 1e-4);
        let (e_d, _, _) = bitter::velocity_exponents(v, a, &p);
        let formula = 2.0 * v * a.sin() / (v * a.sin() - p.threshold_velocity);
        assert!((e_d - formula).abs() < 1e-12, "analytic helper {e_d} vs formula {formula}");
        // Central difference of a non-power law: error O(h²) relative; 1e-6 is ample at h = 1e-4.
        assert!((fit - formula).abs() < 1e-6, "α = {deg}°, V = {v}: log–log slope {fit}, formula {formula}");
    }
    let (e_far, _, _) = bitter::velocity_exponents(1.0e5, FRAC_PI_2, &p);
    assert!((e_far - 2.0).abs() < 1e-5, "V ≫ K: deformation exponent {e_far}, expected → 2");
    // Cutting, both branches, and the total: numerical slope = analytic exponent (tolerance 1e-5,
    // O(h²) of the central difference on a non-power law).
    for (deg, v) in [(10.0_f64, 55.0), (20.0, 55.0), (40.0, 55.0), (60.0, 30.0)] {
        let a = deg.to_radians();
        let (_, e_c, e_t) = bitter::velocity_exponents(v, a, &p);
        let fit_c = log_log_slope(|v| bitter::cutting_volume_per_erodent_mass(v, a, &p), v, 1e-5);
        let fit_t = log_log_slope(|v| bitter::erosion(v, a, 1.0, &p).total(), v, 1e-5);
        assert!((fit_c - e_c).abs() < 1e-5, "α = {deg}°, V = {v}: cutting slope {fit_c} vs formula {e_c}");
        assert!((fit_t - e_t).abs() < 1e-5, "α = {deg}°, V = {v}: total slope {fit_t} vs formula {e_t}");
    }
    // Branch 2 (tangential motion stopped) tends to 2 for V ≫ K.
    let (_, e_c2, _) = bitter::velocity_exponents(500.0, 60f64.to_radians(), &p);
    assert!((e_c2 - 2.0).abs() < 1e-3, "branch-2 cutting exponent {e_c2}, expected ≈ 2");
}

#[test]
fn semi_empirical_velocity_exponents_match_their_formulas() {
    let c = constants().semi_empirical;
    for deg in [10.0_f64, 30.0, 70.0] {
        let a = deg.to_radians();
        let fit_c = log_log_slope(|v| semi_empirical::erosion(v, a, 4428.0, &c).cutting, 55.0, 1e-3);
        assert!((fit_c - 2.0).abs() < 1e-6, "α = {deg}°: cutting slope {fit_c}, expected 2");
        let (_, e_d, e_t) = semi_empirical::velocity_exponents(55.0, a, &c);
        let fit_d = log_log_slope(|v| semi_empirical::erosion(v, a, 4428.0, &c).deformation, 55.0, 1e-4);
        let fit_t = log_log_slope(|v| semi_empirical::erosion(v, a, 4428.0, &c).total(), 55.0, 1e-4);
        assert!((fit_d - e_d).abs() < 1e-6, "α = {deg}°: deformation slope {fit_d} vs formula {e_d}");
        assert!((fit_t - e_t).abs() < 1e-6, "α = {deg}°: total slope {fit_t} vs formula {e_t}");
    }
    let (_, e_far, _) = semi_empirical::velocity_exponents(1.0e5, FRAC_PI_2, &c);
    assert!((e_far - 2.0).abs() < 1e-5, "V ≫ V_el: deformation exponent {e_far}, expected → 2");
}

#[test]
fn semi_empirical_branches_meet_at_arctan_k_over_2() {
    let k = constants().semi_empirical.projected_area_ratio;
    let tc = semi_empirical::critical_angle(k);
    assert!((tc.tan() - k / 2.0).abs() < 1e-12);
    let h = 1e-7;
    let jump = semi_empirical::cutting_angle_function(tc + h, k) - semi_empirical::cutting_angle_function(tc - h, k);
    assert!(jump.abs() < 1e-6, "jump {jump} across θ_c");
    let z90 = semi_empirical::cutting_angle_function(FRAC_PI_2, k);
    assert!(z90.abs() < 1e-30, "f(90°) = {z90:e}, expected 0");
}

#[test]
fn dong_cutting_exponent_at_fixed_indentation_is_2n() {
    let c = constants().dong;
    let (m, r) = (sphere_mass(1e-4, 3100.0), 5e-5);
    let ind = Indentation::from_depth(r, 1.5e-6);
    for ux in [5.0, 40.0, 200.0] {
        let fit = log_log_slope(|u| dong::cutting_volume(m, r, u, &ind, &c), ux, 1e-3);
        let expected = 2.0 * c.cutting_exponent;
        assert!((fit - expected).abs() < 1e-6, "U_x = {ux}: slope {fit}, expected 2n = {expected}");
    }
}

#[test]
fn dong_velocity_exponents_with_the_indentation_model_match_their_formulas() {
    let c = constants().dong;
    let (m, r) = (sphere_mass(1e-4, 3100.0), 5e-5);
    for (deg, v) in [(30.0_f64, 55.0), (45.0, 20.0), (80.0, 100.0)] {
        let a = deg.to_radians();
        let (e_c, e_d, e_t) = dong::velocity_exponents(m, r, v, a, &c);
        let f = |v: f64| dong::erosion_for_conditions(m, r, v, a, 1.0, &c).0;
        let (fc, fd, ft) = (
            log_log_slope(|v| f(v).cutting, v, 1e-5),
            log_log_slope(|v| f(v).deformation, v, 1e-5),
            log_log_slope(|v| f(v).total(), v, 1e-5),
        );
        assert!((fc - e_c).abs() < 1e-6, "α = {deg}°, v = {v}: cutting slope {fc} vs formula {e_c}");
        assert!((fd - e_d).abs() < 1e-6, "α = {deg}°, v = {v}: deformation slope {fd} vs formula {e_d}");
        assert!((ft - e_t).abs() < 1e-6, "α = {deg}°, v = {v}: total slope {ft} vs formula {e_t}");
    }
    // Shallow indentation (y ≪ R): cutting → 2n + 1.5(1 − n), deformation → 2 + 1/(2β).
    let (e_c, e_d, _) = dong::velocity_exponents(m, r, 0.5, 45f64.to_radians(), &c);
    let n = c.cutting_exponent;
    let (lim_c, lim_d) = (2.0 * n + 1.5 * (1.0 - n), 2.0 + 0.5 / c.fatigue_exponent);
    assert!((e_c - lim_c).abs() < 1e-3, "cutting exponent {e_c}, limit {lim_c}");
    assert!((e_d - lim_d).abs() < 1e-3, "deformation exponent {e_d}, limit {lim_d}");
}

#[test]
fn models_are_zero_or_positive_over_the_angle_range() {
    let c = constants();
    for i in 1..=90 {
        let deg = f64::from(i);
        let ev = match fvpm::correlations::evaluate_conditions(55.0, deg, 1e-4, 3100.0, &c) {
            Ok(ev) => ev,
            Err(e) => panic!("{deg}°: {e}"),
        };
        for (name, v) in ev.erosion_kg_per_kg.named() {
            assert!(v.is_finite() && v >= 0.0, "{name} at {deg}°: {v}");
        }
    }
}
