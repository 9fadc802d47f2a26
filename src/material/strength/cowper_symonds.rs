//! Cowper-Symonds rate-dependent power-law hardening,
//! `σ_y = (A + B ε̄ᵖⁿ) [1 + (ε̄̇ᵖ/R)^{1/p}]`.
//!
//! Leguizamón et al. 2016, Table 1 ("C-S"), Ti-6Al-4V: A 1098 MPa, B 1092 MPa, n 0.93,
//! p 9.0, R 120 1/s (Table 2). The study does not say whether ε̇ is the plastic or the
//! total equivalent strain rate (`method.md` §4.3); the material-file key `rate` chooses:
//!
//! * `"plastic"` (default): ε̄̇ᵖ = Δε̄ᵖ/Δt of the step, so the rate factor is 1 in elastic steps,
//!   the elastic test `σ̄ᵗʳ ≤ σ_y(ε̄ᵖ, 0)` is consistent with the return map, and the factor
//!   enters the Newton slope;
//! * `"total"`: the total equivalent strain rate `ε̇_eq = √(⅔ ε̇':ε̇')`, ε̇' = dev D, known before
//!   the return map and held fixed over the step ([`AtFixedRate`]): the yield surface itself
//!   grows with the imposed rate, elastic steps included. With p = 9 the factor is 1.6 at 1 1/s
//!   and 4 at 3×10⁶ 1/s, so the choice matters.

use super::{power_law_hardening, power_law_hardening_slope, FlowStress, Strength};
use crate::material::table::{non_negative, positive, typed, Kind, ModelTable, TableError};
use crate::material::Damage;

/// Which equivalent strain rate drives the rate factor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum StrainRateMeasure {
    /// The equivalent plastic strain rate of the step, ε̄̇ᵖ = Δε̄ᵖ/Δt (1/s).
    #[default]
    Plastic,
    /// The total equivalent strain rate √(⅔ ε̇':ε̇') of the step's deformation rate (1/s).
    Total,
}

impl StrainRateMeasure {
    /// The material-file spelling (`"plastic"`, `"total"`).
    pub fn as_str(&self) -> &'static str {
        match self {
            StrainRateMeasure::Plastic => "plastic",
            StrainRateMeasure::Total => "total",
        }
    }
}

/// Cowper–Symonds evaluated at a rate fixed over the step (the `"total"` rate measure):
/// `σ_y(ε̄ᵖ) = (A + B ε̄ᵖⁿ)[1 + (ε̇/R)^{1/p}]` with ε̇ = `rate`, whatever the plastic increment.
#[derive(Clone, Copy, Debug)]
pub struct AtFixedRate<'a> {
    /// The model.
    pub model: &'a CowperSymonds,
    /// The equivalent strain rate of the step (1/s).
    pub rate: f64,
}

impl FlowStress for AtFixedRate<'_> {
    /// `σ_y = (A + B ε̄ᵖⁿ)(1 + (ε̇/R)^{1/p})` at the fixed ε̇ (the second argument is ignored).
    #[inline]
    fn flow_stress(&self, eqps: f64, _eqps_rate: f64) -> f64 {
        let m = self.model;
        power_law_hardening(m.a, m.b, m.n, eqps) * cowper_symonds_rate_factor(self.rate, m.r, m.p)
    }

    /// `dσ_y/dΔ = σ₀'(ε + Δ)(1 + (ε̇/R)^{1/p})` (Pa): the rate is not a function of Δ.
    #[inline]
    fn flow_stress_slope(&self, eqps: f64, d_eqps: f64, _dt: f64) -> f64 {
        let m = self.model;
        power_law_hardening_slope(m.b, m.n, eqps + d_eqps) * cowper_symonds_rate_factor(self.rate, m.r, m.p)
    }
}

/// Cowper-Symonds parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CowperSymonds {
    /// Static yield stress A (Pa), > 0.
    pub a: f64,
    /// Hardening coefficient B (Pa), ≥ 0.
    pub b: f64,
    /// Hardening exponent n (–), > 0.
    pub n: f64,
    /// Rate exponent p (–), > 0 (the factor uses 1/p).
    pub p: f64,
    /// Reference rate R (1/s), > 0.
    pub r: f64,
    /// Which equivalent strain rate enters the rate factor.
    pub rate: StrainRateMeasure,
}

/// Smallest rate ratio ε̇/R at which the derivative of the rate factor is evaluated (–).
/// d/dε̇ (ε̇/R)^{1/p−1}/(pR) is infinite at ε̇ = 0 only; the floor 1e-300 keeps it finite
/// there (≈ 1e266/(pR) for p = 9, no overflow after multiplying by σ₀/Δt) and leaves the
/// slope exact at every Δ > 0 the return map visits, including the roots at Δ ~ 1e-35 that a
/// trial stress 0.1 % above yield produces (Newton then converges; with a floor of 1e-12
/// the slope there was wrong and the iteration fell back to bisection, 37 iterations).
pub const RATE_SLOPE_RATIO_FLOOR: f64 = 1e-300;

/// Cowper-Symonds rate factor `1 + (ε̇/R)^{1/p}` (–), with the guard ε̇ ≥ 0
/// (a negative rate, which a plastic rate never is, is treated as 0 → factor 1).
#[inline]
pub fn cowper_symonds_rate_factor(rate: f64, r: f64, p: f64) -> f64 {
    1.0 + (rate.max(0.0) / r).powf(1.0 / p)
}

/// Derivative of the rate factor with respect to the rate, `(ε̇/R)^{1/p − 1} / (p R)` (s),
/// evaluated at `max(ε̇/R, RATE_SLOPE_RATIO_FLOOR)` (see [`RATE_SLOPE_RATIO_FLOOR`]).
#[inline]
pub fn cowper_symonds_rate_factor_derivative(rate: f64, r: f64, p: f64) -> f64 {
    let x = (rate / r).max(RATE_SLOPE_RATIO_FLOOR);
    x.powf(1.0 / p - 1.0) / (p * r)
}

impl FlowStress for CowperSymonds {
    /// `σ_y = (A + B ε̄ᵖⁿ)(1 + (ε̄̇ᵖ/R)^{1/p})` (Pa).
    #[inline]
    fn flow_stress(&self, eqps: f64, eqps_rate: f64) -> f64 {
        power_law_hardening(self.a, self.b, self.n, eqps) * cowper_symonds_rate_factor(eqps_rate, self.r, self.p)
    }

    /// `dσ_y/dΔ = σ₀'(ε+Δ) f(Δ/Δt) + σ₀(ε+Δ) f'(Δ/Δt)/Δt` (Pa), both factors guarded.
    #[inline]
    fn flow_stress_slope(&self, eqps: f64, d_eqps: f64, dt: f64) -> f64 {
        let e = eqps + d_eqps;
        let rate = d_eqps / dt;
        power_law_hardening_slope(self.b, self.n, e) * cowper_symonds_rate_factor(rate, self.r, self.p)
            + power_law_hardening(self.a, self.b, self.n, e)
                * cowper_symonds_rate_factor_derivative(rate, self.r, self.p)
                / dt
    }
}

/// The `[cowper-symonds]` table of a material file: `a`, `b` (Pa), `n`, `p` (–), `r` (1/s), the
/// damage model's `failure_strain` (–) and the optional `rate` measure (`"plastic"`, the
/// default, or `"total"`).
pub(crate) const TABLE: ModelTable = ModelTable {
    schema: &[(
        "",
        &[
            ("a", Kind::Number, true),
            ("b", Kind::Number, true),
            ("n", Kind::Number, true),
            ("p", Kind::Number, true),
            ("r", Kind::Number, true),
            ("failure_strain", Kind::Number, true),
            ("rate", Kind::Choice(&["plastic", "total"]), false),
        ],
    )],
    check: |t| checked(t).map(|_| ()),
    build: |t| {
        let t = checked(t)?;
        Ok((
            Strength::CowperSymonds(CowperSymonds { a: t.a, b: t.b, n: t.n, p: t.p, r: t.r, rate: t.rate }),
            Damage::MaxPlasticStrain { failure_strain: t.failure_strain },
        ))
    },
};

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Table {
    a: f64,
    b: f64,
    n: f64,
    p: f64,
    r: f64,
    failure_strain: f64,
    #[serde(default)]
    rate: StrainRateMeasure,
}

fn checked(t: &toml::Value) -> Result<Table, TableError> {
    let t: Table = typed(t)?;
    positive("a", t.a)?;
    non_negative("b", t.b)?;
    positive("n", t.n)?;
    positive("p", t.p)?;
    positive("r", t.r)?;
    positive("failure_strain", t.failure_strain)?;
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table2() -> CowperSymonds {
        CowperSymonds { a: 1098e6, b: 1092e6, n: 0.93, p: 9.0, r: 120.0, rate: StrainRateMeasure::Plastic }
    }

    #[test]
    fn cowper_symonds_rate_factor_matches_formula() {
        // (ε̇/R)^{1/p} at ε̇ = R is 1, at ε̇ = 120·2⁹ it is 2: exact powers, round-off only.
        for (rate, want) in [(0.0, 1.0), (120.0, 2.0), (120.0 * 512.0, 3.0), (-5.0, 1.0)] {
            let got = cowper_symonds_rate_factor(rate, 120.0, 9.0);
            assert!((got - want).abs() <= 4.0 * f64::EPSILON * want, "rate {rate}: measured {got}, expected {want}");
        }
        let got = cowper_symonds_rate_factor(1e5, 120.0, 9.0);
        let want = 1.0 + (1e5f64 / 120.0).powf(1.0 / 9.0);
        assert!((got - want).abs() <= 4.0 * f64::EPSILON * want, "measured {got}, expected {want}");
    }

    #[test]
    fn cowper_symonds_slope_matches_central_difference() {
        crate::material::strength::tests::assert_slope_matches_central_difference(&table2());
    }

    #[test]
    fn cowper_symonds_slope_is_finite_at_virgin_state() {
        let s = table2().flow_stress_slope(0.0, 0.0, 1e-9);
        assert!(s.is_finite() && s > 0.0, "slope at Δ = 0, ε̄ᵖ = 0 must be finite and positive, got {s}");
    }
}
