//! Analytical erosion correlations (`fvpm correlations`, contracts.md): Finnie's cutting model,
//! Bitter's deformation + cutting model, the Bitter/Finnie semi-empirical form with an
//! elastic-limit velocity and a critical angle θ_c = arctan(K/2), and the indentation-based
//! mechanistic model of Dong et al. (method.md §0, "Other erosion models").
//!
//! Every model is a set of pure functions of the impact conditions (speed v in m/s, angle α from
//! the surface in radians, 90° = normal) and of its constants, returning the **erosion ratio in kg
//! of target per kg of erodent** (kg/kg). [`kg_per_kg_to_mg_per_g`] converts to the mg/g of
//! `summary.json` (1 kg/kg = 1000 mg/g). One file per model:
//!
//! | module | model | velocity exponent d ln E / d ln v |
//! | --- | --- | --- |
//! | [`finnie`] | Finnie (1960), E = c ρ_t v² Z(α)/(ψ p) | 2 exactly |
//! | [`bitter`] | Bitter (1963), deformation + cutting | deformation 2v sinα/(v sinα − K) → 2; cutting ≈ 2–2.5 |
//! | [`semi_empirical`] | Finnie cutting angle function + Bitter deformation | cutting 2; deformation → 2 |
//! | [`dong`] | Dong et al. (2020), indentation cutting + Coffin–Manson fatigue | 2n at fixed indentation; see module |
//!
//! The constants are read from a TOML file ([`constants`]; the default, `correlations/ti64-sic.toml`,
//! is embedded in the binary). [`evaluate`] applies all models to given conditions or to each
//! recorded impact of a finished run (`impacts.csv`).
#![deny(clippy::unwrap_used, clippy::expect_used)]

pub mod bitter;
pub mod constants;
pub mod dong;
pub mod evaluate;
pub mod finnie;
pub mod semi_empirical;

pub use constants::{load_constants, parse_constants_str, Constants, DEFAULT_CONSTANTS_LABEL, DEFAULT_CONSTANTS_TOML};
pub use evaluate::{
    correlations_csv_text, evaluate_conditions, evaluate_impact, evaluate_run, run_totals, write_correlations_csv,
    ConditionsEvaluation, CorrelationRow, ModelErosion, RunTotals, CORRELATIONS_FILE,
};

pub use crate::run::steady::kg_per_kg_to_mg_per_g;

/// Mass of a solid sphere, m = ρ π d³ / 6 (kg), from its diameter `d` (m) and density `ρ`
/// (kg/m³). A 100 µm SiC sphere at 3100 kg/m³ has 1.623×10⁻⁹ kg (method.md §0).
pub fn sphere_mass(diameter: f64, density: f64) -> f64 {
    density * std::f64::consts::PI * diameter.powi(3) / 6.0
}

/// Contact (plane-strain) modulus E* of a sphere on a half-space (Pa), Hertz:
/// 1/E* = (1 − ν_t²)/E_t + (1 − ν_e²)/E_e; with `erodent = None` the sphere is rigid and
/// E* = E_t/(1 − ν_t²). Bitter (1963) writes the same sum as ((1 − q₁²)/E₁ + (1 − q₂²)/E₂).
/// `target` and `erodent` are (Young's modulus in Pa, Poisson's ratio).
pub fn contact_modulus(target: (f64, f64), erodent: Option<(f64, f64)>) -> f64 {
    let (e_t, nu_t) = target;
    let mut compliance = (1.0 - nu_t * nu_t) / e_t;
    if let Some((e_e, nu_e)) = erodent {
        compliance += (1.0 - nu_e * nu_e) / e_e;
    }
    1.0 / compliance
}

/// Impact speed |v| (m/s) and angle from the surface α = atan(|v_z| / |v_t|) (rad), with z
/// the surface normal and v_t = (v_x, v_y) the tangential part, from an incoming velocity
/// vector (m/s). α is in [0, π/2]; a zero vector gives (0, 0).
pub fn speed_and_angle(v: [f64; 3]) -> (f64, f64) {
    let vt = v[0].hypot(v[1]);
    let vn = v[2].abs();
    let speed = vt.hypot(vn);
    if speed == 0.0 {
        return (0.0, 0.0);
    }
    (speed, vn.atan2(vt))
}

/// Maximiser of a unimodal `f` on [a, b] by golden-section search, to within `tol` (same unit as
/// a and b): the bracket shrinks by 1/φ = 0.618… per evaluation (Kiefer 1953). Used to locate
/// the peak of the angle functions numerically.
pub fn golden_section_max(f: impl Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> f64 {
    let inv_phi = (5.0_f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (a.min(b), a.max(b));
    let mut x1 = b - inv_phi * (b - a);
    let mut x2 = a + inv_phi * (b - a);
    let (mut f1, mut f2) = (f(x1), f(x2));
    let tol = tol.abs().max(f64::EPSILON * (a.abs() + b.abs()));
    while b - a > tol {
        if f1 < f2 {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + inv_phi * (b - a);
            f2 = f(x2);
        } else {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - inv_phi * (b - a);
            f1 = f(x1);
        }
    }
    0.5 * (a + b)
}

/// Local log–log slope d ln f / d ln x at `x` by a central difference in ln x with step `h`
/// (relative): [ln f(x e^h) − ln f(x e^−h)] / (2h). Exact for a power law (up to rounding); for
/// other forms its error is O(h²). Used to check the velocity exponents of the models.
pub fn log_log_slope(f: impl Fn(f64) -> f64, x: f64, h: f64) -> f64 {
    let up = f(x * h.exp());
    let down = f(x * (-h).exp());
    (up.ln() - down.ln()) / (2.0 * h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_mass_matches_method_md() {
        let m = sphere_mass(100e-6, 3100.0);
        assert!((m - 1.623156e-9).abs() < 1e-14, "m = {m:e}, expected 1.623156e-9 kg (values.txt)");
    }

    #[test]
    fn rigid_contact_modulus_matches_values_txt() {
        let e = contact_modulus((120e9, 0.31), None);
        assert!((e / 1e9 - 132.7580).abs() < 1e-4, "E* = {} GPa, expected 132.7580", e / 1e9);
        let e2 = contact_modulus((120e9, 0.31), Some((410e9, 0.14)));
        assert!((e2 / 1e9 - 100.7687).abs() < 1e-4, "E* = {} GPa, expected 100.7687", e2 / 1e9);
    }

    #[test]
    fn speed_and_angle_of_a_45_degree_impact() {
        let (s, a) = speed_and_angle([3.0, 4.0, -5.0]);
        assert!((s - 50.0_f64.sqrt()).abs() < 1e-12, "speed {s}");
        assert!((a.to_degrees() - 45.0).abs() < 1e-12, "angle {}", a.to_degrees());
        assert_eq!(speed_and_angle([0.0; 3]), (0.0, 0.0));
    }

    #[test]
    fn golden_section_finds_a_parabola_peak() {
        let x = golden_section_max(|x| -(x - 0.3) * (x - 0.3), 0.0, 1.0, 1e-9);
        assert!((x - 0.3).abs() < 1e-8, "peak at {x}, expected 0.3");
    }

    #[test]
    fn log_log_slope_of_a_power_law() {
        let s = log_log_slope(|x| 3.0 * x.powf(2.35), 55.0, 1e-3);
        assert!((s - 2.35).abs() < 1e-9, "slope {s}, expected 2.35");
    }
}
