//! Material-point verification of `fvpm::material`: Hooke, radial return, closed-form
//! uniaxial responses (reference/closed-form/values.txt), flow-stress tables, damage
//! convention, objectivity and the Dienes simple-shear problem.
//!
//! Every tolerance is derived next to its assertion. "values.txt" numbers are embedded here
//! (the tests must not depend on files outside the repository); each is quoted with the
//! precision it is printed with.

use fvpm::material::{
    load_material, Constitutive, ConstitutiveError, Damage, DamageModel, Elastic, FlowStress, LinearHardening,
    Material, ModelName, PointInput, PointUpdate, ReturnMapTolerance, Strength,
};
use fvpm::math::{Mat3, SymTensor3};
use fvpm::particles::PlasticState;
use proptest::prelude::*;
use std::path::Path;

const EPS: f64 = f64::EPSILON;

fn ti(model: ModelName) -> Material {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("materials/ti-6al-4v.toml");
    load_material(&path, model, &toml::Table::new()).unwrap_or_else(|e| panic!("shipped file must load: {e}"))
}

fn input(dt: f64, density: f64, d: SymTensor3, w: Mat3) -> PointInput {
    PointInput { dt, density, strain_rate: d, spin: w }
}

fn advance(state: &mut PlasticState, u: &PointUpdate, dt: f64) {
    state.eqps += u.d_eqps;
    state.eqps_rate = u.d_eqps / dt;
    state.damage += u.d_damage;
    state.plastic_work += u.d_plastic_work;
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

#[test]
fn material_is_send_and_sync() {
    fn check<T: Send + Sync>() {}
    check::<Material>();
}

#[test]
fn wave_speeds_match_values_txt() {
    let m = ti(ModelName::JohnsonCook);
    // values.txt prints speeds to 0.1 m/s: tolerance half a unit, 0.05 m/s.
    for (got, want, what) in [
        (m.bulk_sound_speed(), 4875.7, "c_bulk"),
        (m.longitudinal_wave_speed(), 6128.9, "c_long"),
        (m.shear_wave_speed(), 3216.1, "c_shear"),
        (m.wave_speed(m.density0), 6128.9, "wave_speed(ρ0)"),
    ] {
        eprintln!("VERIFY name=material.{} measured={got:e} expected={want:e} tolerance=0.05 unit=m/s cmp=abs_le test=wave_speeds_match_values_txt", what.replace('ρ', "rho"));
        assert!((got - want).abs() <= 0.05, "{what}: measured {got}, expected {want} ± 0.05 m/s");
    }
    assert_eq!(m.model_name(), "johnson-cook");
}

#[test]
fn elastic_step_below_yield_is_exactly_hookean() {
    let m = ti(ModelName::JohnsonCook);
    let (g, k) = (m.shear_modulus(), m.bulk_modulus());
    let d = SymTensor3([3.0e3, -1.0e3, 0.5e3, 0.7e3, -0.2e3, 0.4e3]); // 1/s
    let dt = 1e-9;
    // From rest: σ = λ tr(ε) I + 2G ε with ε = D Δt, density from linearised continuity.
    let eps = d.scale(dt);
    let rho = m.density0 * (1.0 - eps.trace());
    let u = m.update(&input(dt, rho, d, Mat3::zeros()), &SymTensor3::ZERO, &PlasticState::default()).expect("elastic");
    assert_eq!((u.return_map_iterations, u.d_eqps, u.d_damage, u.d_plastic_work), (0, 0.0, 0.0, 0.0));
    assert_eq!(u.flow_stress, 1098e6, "elastic step reports σ_y(ε̄ᵖ, 0) = A");
    let lambda = k - 2.0 * g / 3.0;
    let hooke = SymTensor3::identity().scale(lambda * eps.trace()).add(&eps.scale(2.0 * g));
    let total = u.stress_dev.add(&SymTensor3::identity().scale(-u.pressure));
    // Each component is a few roundings of terms ≤ |σ| (16 ε |σ|max), plus the driver's own
    // rounding of ρ = ρ₀(1 − tr ε): δρ ≤ ε ρ₀ gives δp ≤ a² ε ρ₀ = K ε, amplified by the
    // cancellation in ρ − ρ₀; allow 2 K ε.
    let scale = hooke.0.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let tol = 16.0 * EPS * scale + 2.0 * k * EPS;
    for c in 0..6 {
        assert!(
            (total.0[c] - hooke.0[c]).abs() <= tol,
            "component {c}: measured {}, Hooke {} (tol {tol})",
            total.0[c],
            hooke.0[c],
        );
    }
    // From a stressed state below yield: s_new = s + 2GΔt dev(D), exactly the increment.
    let s0 = SymTensor3([200e6, -150e6, -50e6, 80e6, 30e6, -60e6]);
    let u = m.update(&input(dt, m.density0, d, Mat3::zeros()), &s0, &PlasticState::default()).expect("elastic");
    let want = s0.add(&d.dev().scale(2.0 * g * dt));
    for c in 0..6 {
        assert!(
            (u.stress_dev.0[c] - want.0[c]).abs() <= 4.0 * EPS * 200e6,
            "component {c}: {} vs {}",
            u.stress_dev.0[c],
            want.0[c]
        );
    }
    assert_eq!(u.pressure, 0.0, "p(ρ0) = 0");
}

fn arb_model() -> impl Strategy<Value = ModelName> {
    prop_oneof![Just(ModelName::LinearHardening), Just(ModelName::CowperSymonds), Just(ModelName::JohnsonCook)]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 600, ..ProptestConfig::default() })]

    /// Random strain increments from random admissible states (inside the yield surface),
    /// all three models. Tolerances: σ_vm(s) = σ_y to 1e-10 relative — s = sᵗʳ σ_y/σ̄ᵗʳ is one
    /// scaling, so the error is a few ulps plus the trace round-off of sᵗʳ (≲ 1e-15); the
    /// 1e-10 bound is the brief's and leaves five orders of margin.
    #[test]
    fn radial_return_lands_on_yield_surface(
        model in arb_model(),
        d in prop::array::uniform6(-1.0e6f64..1.0e6),
        w in prop::array::uniform3(-1.0e6f64..1.0e6),
        dir in prop::array::uniform6(-1.0f64..1.0),
        frac in 0.0f64..0.999,
        eqps in 0.0f64..0.5,
        log_dt in -10.0f64..-7.0,
        compression in -0.02f64..0.02,
    ) {
        let m = ti(model);
        let dt = 10f64.powf(log_dt);
        let state = PlasticState { eqps, ..PlasticState::default() };
        let sy0 = m.strength.flow_stress(eqps, 0.0);
        let s_dir = SymTensor3(dir).dev();
        let vm = s_dir.von_mises();
        prop_assume!(vm > 1e-6);
        let s0 = s_dir.scale(frac * sy0 / vm);
        let spin = Mat3::new(0.0, w[0], w[1], -w[0], 0.0, w[2], -w[1], -w[2], 0.0);
        let inp = input(dt, m.density0 * (1.0 + compression), SymTensor3(d), spin);
        let u = m.update(&inp, &s0, &state).map_err(|e| TestCaseError::fail(format!("{e}")))?;
        prop_assert!(u.d_eqps >= 0.0, "Δε̄ᵖ = {} < 0", u.d_eqps);
        prop_assert!(u.d_plastic_work >= 0.0, "Δwᵖ = {} < 0", u.d_plastic_work);
        prop_assert!(u.d_damage >= 0.0, "ΔD = {} < 0", u.d_damage);
        let vm_new = u.stress_dev.von_mises();
        if u.return_map_iterations > 0 {
            prop_assert!(rel(vm_new, u.flow_stress) <= 1e-10, "σ_vm {vm_new} vs σ_y {} (rel 1e-10)", u.flow_stress);
            let sy = m.strength.flow_stress(eqps + u.d_eqps, u.d_eqps / dt);
            prop_assert!(rel(u.flow_stress, sy) <= 1e-14, "reported σ_y {} vs σ_y(ε+Δ, Δ/Δt) {sy}", u.flow_stress);
            let trial = m.trial_stress(&inp, &s0);
            let trial_eq = 1.5f64.sqrt() * trial.norm();
            let g = trial_eq - 3.0 * m.shear_modulus() * u.d_eqps - sy;
            prop_assert!(g.abs() <= 1e-12 * trial_eq * (1.0 + 1e-3), "residual {g} > 1e-12 σ̄ᵗʳ = {}", 1e-12 * trial_eq);
            prop_assert!(rel(u.d_plastic_work, u.flow_stress * u.d_eqps) <= 1e-15);
        } else {
            prop_assert!(vm_new <= sy0 * (1.0 + 1e-12), "elastic step above yield: σ_vm {vm_new} > σ_y {sy0}");
        }
    }
}

#[test]
fn linear_hardening_converges_in_one_iteration() {
    let m = ti(ModelName::LinearHardening);
    let d = SymTensor3([1e6, -0.5e6, -0.5e6, 2e5, 0.0, 1e5]);
    for (eqps, dt) in [(0.0, 1e-8), (0.1, 2e-8), (0.5, 3e-8)] {
        let st = PlasticState { eqps, ..PlasticState::default() };
        let u = m.update(&input(dt, m.density0, d, Mat3::zeros()), &SymTensor3::ZERO, &st).expect("converges");
        assert!(u.d_eqps > 0.0, "ε̄ᵖ = {eqps}, Δt = {dt}: step must be plastic");
        assert_eq!(u.return_map_iterations, 1, "ε̄ᵖ = {eqps}: {} iterations (expected 1)", u.return_map_iterations);
    }
}

#[test]
fn rate_dependent_models_converge_from_the_virgin_state() {
    for model in [ModelName::JohnsonCook, ModelName::CowperSymonds] {
        let m = ti(model);
        for rate in [1e4, 1e6, 1e8] {
            let d = SymTensor3([rate, -0.5 * rate, -0.5 * rate, 0.0, 0.0, 0.0]);
            // Δt such that the trial overshoots yield by a factor 1.5
            let dt = 1.5 * 1098e6 / (3.0 * m.shear_modulus() * rate);
            let u = m.update(&input(dt, m.density0, d, Mat3::zeros()), &SymTensor3::ZERO, &PlasticState::default());
            let u = u.unwrap_or_else(|e| panic!("{model} rate {rate}: {e}"));
            assert!(u.d_eqps > 0.0 && u.return_map_iterations >= 1, "{model} rate {rate}: {u:?}");
        }
    }
}

#[test]
fn return_map_reports_nonconvergence_instead_of_looping() {
    let mut m = ti(ModelName::JohnsonCook);
    m.tolerance = ReturnMapTolerance { max_iterations: 1, ..ReturnMapTolerance::default() };
    let d = SymTensor3([1e6, -0.5e6, -0.5e6, 0.0, 0.0, 0.0]);
    match m.update(&input(2e-8, m.density0, d, Mat3::zeros()), &SymTensor3::ZERO, &PlasticState::default()) {
        Err(ConstitutiveError::ReturnMapDidNotConverge { residual, iterations }) => {
            assert_eq!(iterations, 1);
            assert!(residual.abs() > 1e-12 * 1098e6, "residual {residual} should exceed the tolerance");
        }
        other => panic!("expected ReturnMapDidNotConverge, got {other:?}"),
    }
}

#[test]
fn non_finite_inputs_are_errors_not_nans() {
    let m = ti(ModelName::JohnsonCook);
    let ok = input(1e-9, m.density0, SymTensor3::ZERO, Mat3::zeros());
    let st = PlasticState::default();
    for bad in [
        PointInput { dt: 0.0, ..ok },
        PointInput { dt: f64::NAN, ..ok },
        PointInput { density: f64::INFINITY, ..ok },
        PointInput { strain_rate: SymTensor3([f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0]), ..ok },
    ] {
        assert!(matches!(m.update(&bad, &SymTensor3::ZERO, &st), Err(ConstitutiveError::NonFinite { .. })), "{bad:?}");
    }
}

// ------------------------------------------------------------- closed-form uniaxial

/// refs.py `ustrain`: uniaxial strain ε_xx = ε, linear hardening σ_y = A + Hε̄ᵖ, small strain,
/// p = −Kε. Returns (σ_xx, σ_yy, ε̄ᵖ).
fn ustrain(eps: f64, g: f64, k: f64, sy: f64, h: f64) -> (f64, f64, f64) {
    let m = k + 4.0 * g / 3.0;
    let lam = k - 2.0 * g / 3.0;
    if 2.0 * g * eps.abs() <= sy {
        return (m * eps, lam * eps, 0.0);
    }
    let ep = (2.0 * g * eps.abs() - sy) / (3.0 * g + h);
    let seq = sy + h * ep;
    let sgn = eps.signum();
    (k * eps + sgn * 2.0 / 3.0 * seq, k * eps - sgn * seq / 3.0, ep)
}

/// refs.py `ustress`: uniaxial stress, returns (σ, ε̄ᵖ, lateral strain).
fn ustress(eps: f64, e: f64, nu: f64, sy: f64, h: f64) -> (f64, f64, f64) {
    let (s, ep) = if eps.abs() <= sy / e {
        (e * eps, 0.0)
    } else {
        let s = (sy + e * h / (e + h) * (eps.abs() - sy / e)).copysign(eps);
        (s, (s.abs() - sy) / h)
    };
    (s, ep, -nu * s / e - 0.5 * ep.copysign(eps))
}

#[test]
fn closed_form_transcriptions_reproduce_values_txt() {
    let el = Elastic { youngs_modulus: 120e9, poisson_ratio: 0.31 };
    let (g, k) = (el.shear_modulus(), el.bulk_modulus());
    // values.txt "uniaxial strain" rows: σ in MPa to 1e-3, ε̄ᵖ to 1e-6 (half-unit tolerances).
    for (eps, sxx, syy, ep) in [
        (0.005, 831.659, 373.644, 0.0),
        (0.02, 2841.122, 1737.334, 0.005300),
        (0.05, 6013.462, 4888.006, 0.025143),
        (0.1, 11300.695, 10139.126, 0.058213),
        (-0.05, -6013.462, -4888.006, 0.025143),
    ] {
        let (a, b, c) = ustrain(eps, g, k, 1098e6, 1092e6);
        assert!(
            (a / 1e6 - sxx).abs() <= 5e-4 && (b / 1e6 - syy).abs() <= 5e-4 && (c - ep).abs() <= 5e-7,
            "ε = {eps}: ({a}, {b}, {c})"
        );
    }
    // "uniaxial stress" rows: σ to 1e-3 MPa, ε̄ᵖ and lateral strain to 1e-6.
    for (eps, s, ep, lat) in
        [(0.005, 600.0, 0.0, -0.001550), (0.02, 1109.741, 0.010752, -0.008243), (0.3, 1412.744, 0.288227, -0.147763)]
    {
        let (a, b, c) = ustress(eps, 120e9, 0.31, 1098e6, 1092e6);
        assert!(
            (a / 1e6 - s).abs() <= 5e-4 && (b - ep).abs() <= 5e-7 && (c - lat).abs() <= 5e-7,
            "ε = {eps}: ({a}, {b}, {c})"
        );
    }
}

/// Uniaxial strain D = diag(ε̇, 0, 0), N equal steps, ε = Σ D_xx Δt. Density from exact
/// continuity, ρ = ρ₀ e^{−ε}. The deviatoric path is radial (fixed direction), and for linear
/// hardening the backward-Euler radial return is then exact, also in the step that crosses
/// yield, so s and ε̄ᵖ equal the closed form up to round-off: ≲ N·ε ≈ 2e-13 for N = 1000, so
/// 1e-10 relative holds with > 100× margin. Pressure: the EOS gives p = a²ρ₀(e^{−ε} − 1),
/// checked to 1e-12; the closed form's p = −Kε is its linearisation, and the difference is
/// the second-order term K(e^{−ε} − 1 + ε) = Kε²/2 (1 ± |ε|) (asserted as that band: the
/// closed-form pressure is not matched, it is shown to differ by exactly the EOS's
/// nonlinearity; 0.5 % of |p| at ε = 0.01, 5 % at ε = 0.1).
#[test]
fn linear_hardening_uniaxial_strain_matches_closed_form() {
    let m = ti(ModelName::LinearHardening);
    let (g, k) = (m.shear_modulus(), m.bulk_modulus());
    let n = 1000;
    for target in [0.005, 0.01, 0.02, 0.05, 0.1, -0.01, -0.05] {
        let rate = 1e4f64.copysign(target);
        let dt = target / (rate * n as f64);
        let d = SymTensor3([rate, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let (mut s, mut st, mut last) = (SymTensor3::ZERO, PlasticState::default(), None);
        for i in 1..=n {
            let eps = target * i as f64 / n as f64;
            let u = m.update(&input(dt, m.density0 * (-eps).exp(), d, Mat3::zeros()), &s, &st).expect("step");
            advance(&mut st, &u, dt);
            s = u.stress_dev;
            last = Some(u);
        }
        let u = last.expect("n ≥ 1");
        let (sxx, syy, ep) = ustrain(target, g, k, 1098e6, 1092e6);
        let s_xx_cf = 2.0 / 3.0 * (sxx - syy);
        eprintln!("VERIFY name=material.lh_uniaxial_strain_sxx_eps_{target} measured={:e} expected={s_xx_cf:e} tolerance=1e-10 unit=Pa cmp=rel_le test=linear_hardening_uniaxial_strain_matches_closed_form", s.0[0]);
        if ep != 0.0 {
            eprintln!("VERIFY name=material.lh_uniaxial_strain_eqps_eps_{target} measured={:e} expected={ep:e} tolerance=1e-10 unit=– cmp=rel_le test=linear_hardening_uniaxial_strain_matches_closed_form", st.eqps);
        }
        assert!(rel(s.0[0], s_xx_cf) <= 1e-10, "ε = {target}: s_xx {} vs closed form {s_xx_cf} (rel 1e-10)", s.0[0]);
        assert!(rel(s.0[1], -0.5 * s_xx_cf) <= 1e-10, "ε = {target}: s_yy {} vs {}", s.0[1], -0.5 * s_xx_cf);
        if ep == 0.0 {
            assert_eq!(st.eqps, 0.0, "ε = {target}: elastic, ε̄ᵖ must stay 0");
        } else {
            assert!(rel(st.eqps, ep) <= 1e-10, "ε = {target}: ε̄ᵖ {} vs closed form {ep} (rel 1e-10)", st.eqps);
        }
        let p_eos = k * ((-target).exp() - 1.0);
        assert!(rel(u.pressure, p_eos) <= 1e-12, "ε = {target}: p {} vs a²ρ₀(e^−ε − 1) = {p_eos}", u.pressure);
        let p_cf = -(sxx + 2.0 * syy) / 3.0;
        // K(e^{−ε} − 1 + ε) = Kε²/2 (1 − ε/3 + …): within Kε²/2 (1 ± |ε|).
        let second_order = k * target * target / 2.0;
        let diff = u.pressure - p_cf;
        assert!(
            diff >= second_order * (1.0 - target.abs()) && diff <= second_order * (1.0 + target.abs()),
            "ε = {target}: p − p_closed = {diff}, expected the second-order EOS term Kε²/2 = {second_order} (1 ± |ε|)"
        );
    }
}

/// Uniaxial stress: each step solves the lateral rate d (D = diag(ε̇, d, d)) by secant
/// iteration until |σ_yy| = |s_yy − p| ≤ 1e-4 Pa. Density ρ = ρ₀(1 − ε_v), ε_v = Σ tr(D)Δt,
/// so p = −Kε_v exactly: the small-strain EOS of the closed form (the material point is
/// driven with the linearised continuity, a driver choice). The deviatoric direction is
/// fixed, so the discrete end state solves the same algebraic system as the closed form; the
/// σ_yy residual does not accumulate (each step re-imposes σ_yy = 0). Errors: constraint
/// 1e-4 Pa / 1e9 Pa ≈ 1e-13 plus round-off N·ε ≈ 1e-13 (N = 500); tolerance 1e-9 relative.
#[test]
fn linear_hardening_uniaxial_stress_matches_closed_form() {
    let m = ti(ModelName::LinearHardening);
    let (e, nu) = (120e9, 0.31);
    let n = 500;
    for target in [0.005, 0.00915, 0.01, 0.02, 0.05, 0.1, 0.2, 0.3] {
        let rate = 1e4;
        let dt = target / (rate * n as f64);
        let (mut s, mut st, mut ev, mut lat) = (SymTensor3::ZERO, PlasticState::default(), 0.0f64, 0.0f64);
        let mut d_prev = -nu * rate;
        let mut sigma_xx = 0.0;
        for _ in 0..n {
            let run = |d: f64| {
                let dd = SymTensor3([rate, d, d, 0.0, 0.0, 0.0]);
                let ev_new = ev + (rate + 2.0 * d) * dt;
                let u = m.update(&input(dt, m.density0 * (1.0 - ev_new), dd, Mat3::zeros()), &s, &st).expect("step");
                (u.stress_dev.0[1] - u.pressure, u)
            };
            let (mut a, mut b) = (d_prev, d_prev * (1.0 + 1e-3) - 1.0);
            let (mut ra, _) = run(a);
            let (mut rb, mut ub) = run(b);
            let mut iters = 0;
            while rb.abs() > 1e-4 {
                iters += 1;
                assert!(iters < 60, "lateral-rate secant did not converge: residual {rb} Pa");
                let c = b - rb * (b - a) / (rb - ra);
                (a, ra) = (b, rb);
                b = c;
                (rb, ub) = run(b);
            }
            advance(&mut st, &ub, dt);
            s = ub.stress_dev;
            ev += (rate + 2.0 * b) * dt;
            lat += b * dt;
            d_prev = b;
            sigma_xx = ub.stress_dev.0[0] - ub.pressure;
        }
        let (sig, ep, lat_cf) = ustress(target, e, nu, 1098e6, 1092e6);
        eprintln!("VERIFY name=material.lh_uniaxial_stress_sxx_eps_{target} measured={sigma_xx:e} expected={sig:e} tolerance=1e-9 unit=Pa cmp=rel_le test=linear_hardening_uniaxial_stress_matches_closed_form");
        assert!(rel(sigma_xx, sig) <= 1e-9, "ε = {target}: σ_xx {sigma_xx} vs closed form {sig} (rel 1e-9)");
        if ep == 0.0 {
            assert!(st.eqps <= 1e-15, "ε = {target}: elastic, ε̄ᵖ = {} should be 0", st.eqps);
        } else {
            assert!(rel(st.eqps, ep) <= 1e-9, "ε = {target}: ε̄ᵖ {} vs closed form {ep} (rel 1e-9)", st.eqps);
        }
        assert!(rel(lat, lat_cf) <= 1e-9, "ε = {target}: lateral strain {lat} vs closed form {lat_cf} (rel 1e-9)");
    }
}

// ------------------------------------------------------------- flow stress and damage tables

/// values.txt "J-C and C-S flow stress (T*=0)", MPa printed to 0.1: tolerance 0.05 MPa
/// (half the last digit). The rate argument is the plastic rate ε̄̇ᵖ (1/s).
#[test]
fn johnson_cook_flow_stress_matches_formula_at_tabulated_points() {
    let jc = ti(ModelName::JohnsonCook).strength;
    let cs = ti(ModelName::CowperSymonds).strength;
    let rates = [1e-3, 1.0, 1e3, 1e5, 1e6];
    let table: [(f64, [f64; 5], [f64; 5]); 4] = [
        (0.0, [1098.0, 1098.0, 1204.2, 1275.0, 1310.4], [1397.4, 1743.0, 2487.7, 3416.1, 4092.0]),
        (0.05, [1165.3, 1165.3, 1278.0, 1353.2, 1390.7], [1483.1, 1849.9, 2640.2, 3625.6, 4342.9]),
        (0.1, [1226.3, 1226.3, 1344.9, 1424.0, 1463.5], [1560.7, 1946.7, 2778.4, 3815.3, 4570.1]),
        (0.2, [1342.4, 1342.4, 1472.3, 1558.8, 1602.1], [1708.5, 2131.1, 3041.5, 4176.7, 5003.0]),
    ];
    for (name, model, col) in [("jc", &jc, 1usize), ("cs", &cs, 2)] {
        eprintln!(
            "VERIFY name=material.{name}_flow_stress_table measured={:e} expected=0 tolerance=0.05 unit=MPa cmp=le test=johnson_cook_flow_stress_matches_formula_at_tabulated_points",
            table
                .iter()
                .flat_map(|row| rates.iter().enumerate().map(move |(i, r)| (row.0, *r, if col == 1 { row.1[i] } else { row.2[i] })))
                .map(|(ep, rate, want)| (model.flow_stress(ep, rate) / 1e6 - want).abs())
                .fold(0.0f64, f64::max)
        );
    }
    for (ep, jcs, css) in table {
        for (i, rate) in rates.iter().enumerate() {
            let got = jc.flow_stress(ep, *rate) / 1e6;
            assert!(
                (got - jcs[i]).abs() <= 0.05,
                "J-C ε̄ᵖ={ep} ε̇={rate}: measured {got} MPa, expected {} ± 0.05",
                jcs[i]
            );
            let formula = (1098e6 + 1092e6 * ep.powf(0.93)) * (1.0 + 0.014 * (rate / 1.0f64).max(1.0).ln());
            assert!(rel(got * 1e6, formula) <= 4.0 * EPS, "J-C: {} vs formula {formula}", got * 1e6);
            let got = cs.flow_stress(ep, *rate) / 1e6;
            assert!(
                (got - css[i]).abs() <= 0.05,
                "C-S ε̄ᵖ={ep} ε̇={rate}: measured {got} MPa, expected {} ± 0.05",
                css[i]
            );
        }
    }
}

#[test]
fn jc_update_uses_pressure_over_von_mises_and_compression_delays_failure() {
    let m = ti(ModelName::JohnsonCook);
    let d = SymTensor3([1e6, -0.5e6, -0.5e6, 0.0, 0.0, 0.0]);
    let dt = 2e-8;
    let mut got = Vec::new();
    for squeeze in [0.01, 0.0, -0.01] {
        let u = m
            .update(
                &input(dt, m.density0 * (1.0 + squeeze), d, Mat3::zeros()),
                &SymTensor3::ZERO,
                &PlasticState::default(),
            )
            .expect("step");
        let eta = u.pressure / u.stress_dev.von_mises();
        assert!((u.triaxiality - eta).abs() <= 1e-15, "η {} vs p/σ_vm {eta}", u.triaxiality);
        let ef = m.damage.failure_strain(eta, u.d_eqps / dt);
        assert!(rel(u.d_damage, u.d_eqps / ef) <= 1e-15, "ΔD {} vs Δε̄ᵖ/ε_f {}", u.d_damage, u.d_eqps / ef);
        got.push((u.triaxiality, u.d_damage));
    }
    assert!(got[0].0 > 0.0 && got[2].0 < 0.0, "compression → η > 0, tension → η < 0: {got:?}");
    assert!(got[0].1 < got[1].1 && got[1].1 < got[2].1, "ΔD must fall with compression: {got:?}");
}

#[test]
fn the_two_triaxiality_conventions_agree_for_the_same_physical_state() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("materials/ti-6al-4v.toml");
    let o: toml::Table =
        "[johnson-cook.damage]\nd3 = -0.48\ntriaxiality = \"mean-stress-over-von-mises\"\n".parse().expect("toml");
    let a = load_material(&path, ModelName::JohnsonCook, &o).expect("loads");
    let b = ti(ModelName::JohnsonCook);
    let d = SymTensor3([1e6, -0.4e6, -0.6e6, 1e5, 0.0, 0.0]);
    for squeeze in [0.01, -0.01] {
        let inp = input(2e-8, b.density0 * (1.0 + squeeze), d, Mat3::zeros());
        let ua = a.update(&inp, &SymTensor3::ZERO, &PlasticState::default()).expect("a");
        let ub = b.update(&inp, &SymTensor3::ZERO, &PlasticState::default()).expect("b");
        assert_eq!(ua, ub, "squeeze {squeeze}: σ_m/σ_vm file with D3 = −0.48 must equal p/σ_vm file with D3 = +0.48");
    }
}

#[test]
fn linear_hardening_and_cowper_symonds_use_the_constant_failure_strain() {
    for model in [ModelName::LinearHardening, ModelName::CowperSymonds] {
        let m = ti(model);
        assert_eq!(m.damage, Damage::MaxPlasticStrain { failure_strain: 0.18 });
        let d = SymTensor3([1e6, -0.5e6, -0.5e6, 0.0, 0.0, 0.0]);
        let u = m
            .update(&input(2e-8, m.density0 * 1.01, d, Mat3::zeros()), &SymTensor3::ZERO, &PlasticState::default())
            .expect("step");
        assert!(rel(u.d_damage, u.d_eqps / 0.18) <= 1e-15, "{model}: ΔD {} vs Δε̄ᵖ/0.18", u.d_damage);
    }
}

// ------------------------------------------------------------- objectivity

fn elastic_only() -> Material {
    let mut m = ti(ModelName::LinearHardening);
    m.strength = Strength::LinearHardening(LinearHardening { a: 1e30, b: 0.0 });
    m
}

/// Spin without stretching (D = 0). (1) A stress-free point stays exactly stress free.
/// (2) The Jaumann increment is orthogonal to s (s:(Ws − sW) = 0), so one step changes s:s
/// only at second order, by exactly Δt²‖Ws − sW‖² (checked to round-off). (3) Over a quarter
/// turn θ = π/2 in N = 10⁴ forward-Euler steps, the modes of s turn at ω or 2ω and grow by
/// √(1 + (λΔt)²) per step, so σ_vm drifts by at most (1 + 4ω²Δt²)^{N/2} − 1 ≈ 2θ²/N = 4.9e-4
/// and s differs from R s₀ Rᵀ by at most that plus the phase error (2θ)³/(3N²). (4) The
/// pressure depends only on ρ and is unchanged bitwise.
#[test]
fn rigid_rotation_produces_no_spurious_stress() {
    let m = elastic_only();
    let omega_axis = nalgebra::Vector3::new(0.3, -0.5, 0.8).normalize();
    let omega = 1e6; // rad/s
    let k =
        Mat3::new(0.0, -omega_axis.z, omega_axis.y, omega_axis.z, 0.0, -omega_axis.x, -omega_axis.y, omega_axis.x, 0.0);
    let w = k * omega;
    let theta = std::f64::consts::FRAC_PI_2;
    let n = 10_000;
    let dt = theta / (omega * n as f64);
    let rho = m.density0 * 1.003;
    let st = PlasticState::default();
    let inp = input(dt, rho, SymTensor3::ZERO, w);

    let u0 = m.update(&inp, &SymTensor3::ZERO, &st).expect("step");
    assert_eq!(u0.stress_dev, SymTensor3::ZERO, "pure spin must not create stress");

    let s0 = SymTensor3([300e6, -100e6, -200e6, 150e6, -80e6, 60e6]);
    let u1 = m.update(&inp, &s0, &st).expect("step");
    let c = s0.to_matrix();
    let comm = w * c - c * w;
    let growth = u1.stress_dev.double_dot(&u1.stress_dev) - s0.double_dot(&s0);
    let want = dt * dt * comm.norm_squared();
    assert!(
        (growth - want).abs() <= 16.0 * EPS * s0.double_dot(&s0),
        "one-step change of s:s {growth} vs Δt²‖Ws − sW‖² {want} (tol 16 ε s:s)"
    );

    let mut s = s0;
    for _ in 0..n {
        let u = m.update(&inp, &s, &st).expect("step");
        assert_eq!(u.pressure, m.pressure(rho));
        s = u.stress_dev;
    }
    let bound = (1.0 + 4.0 * (omega * dt).powi(2)).powf(n as f64 / 2.0) - 1.0;
    let drift = s.von_mises() / s0.von_mises() - 1.0;
    eprintln!("VERIFY name=material.rigid_rotation_vm_drift measured={drift:e} expected=0 tolerance={:e} unit=– cmp=le test=rigid_rotation_produces_no_spurious_stress", bound * (1.0 + 1e-6));
    assert!((0.0..=bound * (1.0 + 1e-6)).contains(&drift), "σ_vm drift {drift} outside [0, {bound}]");
    let r = Mat3::identity() + k * theta.sin() + k * k * (1.0 - theta.cos());
    let rotated = r * c * r.transpose();
    let err = (s.to_matrix() - rotated).norm() / c.norm();
    let tol = bound + (2.0 * theta).powi(3) / (3.0 * (n as f64).powi(2));
    eprintln!("VERIFY name=material.rigid_rotation_vs_rotated measured={err:e} expected=0 tolerance={:e} unit=– cmp=le test=rigid_rotation_produces_no_spurious_stress", tol * 1.01);
    assert!(err <= tol * 1.01, "‖s − R s₀ Rᵀ‖/‖s₀‖ = {err} exceeds {tol}");
}

/// Dienes (1979) simple shear, L = γ̇ e_x ⊗ e_y, hypo-elastic Jaumann rate:
/// s_xy = G sin γ, s_xx = −s_yy = G(1 − cos γ) (values.txt, last table). Forward Euler on this
/// rotation-type system with h = γ/N multiplies the amplitude by √(1 + h²) per step and shifts
/// the phase by N h³/3, so |error|/G ≤ (1 + h²)^{N/2} − 1 + N h³/3 ≈ γ²/(2N) (asserted).
#[test]
fn dienes_simple_shear_matches_closed_form() {
    let m = elastic_only();
    let g = m.shear_modulus();
    let gamma_dot = 1e5;
    let d = SymTensor3([0.0, 0.0, 0.0, 0.5 * gamma_dot, 0.0, 0.0]);
    let w = Mat3::new(0.0, 0.5 * gamma_dot, 0.0, -0.5 * gamma_dot, 0.0, 0.0, 0.0, 0.0, 0.0);
    // values.txt rows (printed to 1e-5): γ, s_xy/G, s_xx/G
    for (gamma, sxy, sxx) in [
        (0.1, 0.09983, 0.00500),
        (0.5, 0.47943, 0.12242),
        (1.0, 0.84147, 0.45970),
        (std::f64::consts::FRAC_PI_2, 1.0, 1.0),
    ] {
        let n = 20_000;
        let h = gamma / n as f64;
        let dt = h / gamma_dot;
        let mut s = SymTensor3::ZERO;
        for _ in 0..n {
            s = m.update(&input(dt, m.density0, d, w), &s, &PlasticState::default()).expect("step").stress_dev;
        }
        let bound = (1.0 + h * h).powf(n as f64 / 2.0) - 1.0 + n as f64 * h.powi(3) / 3.0;
        eprintln!("VERIFY name=material.dienes_sxy_gamma_{gamma:.4} measured={:e} expected={:e} tolerance={:e} unit=– cmp=abs_le test=dienes_simple_shear_matches_closed_form", s.0[3] / g, gamma.sin(), bound * 1.01);
        eprintln!("VERIFY name=material.dienes_sxx_gamma_{gamma:.4} measured={:e} expected={:e} tolerance={:e} unit=– cmp=abs_le test=dienes_simple_shear_matches_closed_form", s.0[0] / g, 1.0 - gamma.cos(), bound * 1.01);
        for (got, exact, what) in [
            (s.0[3] / g, gamma.sin(), "s_xy/G"),
            (s.0[0] / g, 1.0 - gamma.cos(), "s_xx/G"),
            (-s.0[1] / g, 1.0 - gamma.cos(), "−s_yy/G"),
        ] {
            assert!((got - exact).abs() <= bound * 1.01, "γ = {gamma}: {what} {got} vs {exact} (tol {bound})");
        }
        assert!(
            (gamma.sin() - sxy).abs() <= 5e-6 && (1.0 - gamma.cos() - sxx).abs() <= 5e-6,
            "values.txt transcription at γ = {gamma}"
        );
    }
}
