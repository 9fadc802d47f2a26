//! Johnson-Cook strength without thermal softening,
//! `σ_y = (A + B ε̄ᵖⁿ)(1 + C ln ε̇*)`, `ε̇* = max(ε̄̇ᵖ/ε̇₀, 1)`.
//!
//! Leguizamón et al. 2016, Table 1 ("J-C", the study calls C "p"), Ti-6Al-4V Table 2:
//! A 1098 MPa, B 1092 MPa, n 0.93, C 0.014, ε̇₀ = 1.0 1/s. The rate is the plastic rate
//! ε̄̇ᵖ = Δε̄ᵖ/Δt (`method.md` §4.3). The clamp of the ratio at 1 is that of LAMMPS
//! `smd_material_models.cpp` (`epdot_ratio`), see `architecture.md` B3.2.

use super::{power_law_hardening, power_law_hardening_slope, FlowStress};

/// Johnson-Cook strength parameters (isothermal).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JohnsonCook {
    /// Static yield stress A (Pa), > 0.
    pub a: f64,
    /// Hardening coefficient B (Pa), ≥ 0.
    pub b: f64,
    /// Hardening exponent n (–), > 0.
    pub n: f64,
    /// Rate sensitivity C (–), ≥ 0.
    pub c: f64,
    /// Reference strain rate ε̇₀ (1/s), > 0.
    pub reference_rate: f64,
}

/// Guarded dimensionless rate `ε̇* = max(ε̇/ε̇₀, 1)` (–): below the reference rate the
/// logarithm would be negative (and −∞ at ε̇ = 0), which J-C fits do not cover.
#[inline]
pub fn clamped_rate_ratio(rate: f64, reference_rate: f64) -> f64 {
    (rate / reference_rate).max(1.0)
}

/// J-C rate factor `1 + C ln max(ε̇/ε̇₀, 1)` (–), ≥ 1 for C ≥ 0.
#[inline]
pub fn johnson_cook_rate_factor(rate: f64, reference_rate: f64, c: f64) -> f64 {
    1.0 + c * clamped_rate_ratio(rate, reference_rate).ln()
}

impl FlowStress for JohnsonCook {
    /// `σ_y = (A + B ε̄ᵖⁿ)(1 + C ln max(ε̄̇ᵖ/ε̇₀, 1))` (Pa).
    #[inline]
    fn flow_stress(&self, eqps: f64, eqps_rate: f64) -> f64 {
        power_law_hardening(self.a, self.b, self.n, eqps)
            * johnson_cook_rate_factor(eqps_rate, self.reference_rate, self.c)
    }

    /// `dσ_y/dΔ = σ₀'(ε+Δ)(1 + C ln ε̇*) + σ₀(ε+Δ) C/Δ` where ε̇* > 1, the second term 0
    /// where the clamp is active (the one-sided slope at the kink Δ = ε̇₀Δt is the left one).
    #[inline]
    fn flow_stress_slope(&self, eqps: f64, d_eqps: f64, dt: f64) -> f64 {
        let e = eqps + d_eqps;
        let rate = d_eqps / dt;
        let hard =
            power_law_hardening_slope(self.b, self.n, e) * johnson_cook_rate_factor(rate, self.reference_rate, self.c);
        let rate_term = if rate > self.reference_rate && d_eqps > 0.0 {
            power_law_hardening(self.a, self.b, self.n, e) * self.c / d_eqps
        } else {
            0.0
        };
        hard + rate_term
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn johnson_cook_log_rate_term_clamped_below_reference_rate() {
        for rate in [0.0, 1e-9, 0.5, 1.0, -3.0] {
            let f = johnson_cook_rate_factor(rate, 1.0, 0.014);
            assert_eq!(f, 1.0, "rate {rate} ≤ ε̇₀: factor must be exactly 1, measured {f}");
        }
        let f = johnson_cook_rate_factor(std::f64::consts::E * 10.0, 10.0, 0.014);
        assert!((f - 1.014).abs() <= 4.0 * f64::EPSILON, "ε̇* = e: measured {f}, expected 1.014");
    }

    #[test]
    fn johnson_cook_slope_matches_central_difference() {
        let m = JohnsonCook { a: 1098e6, b: 1092e6, n: 0.93, c: 0.014, reference_rate: 1.0 };
        crate::material::strength::tests::assert_slope_matches_central_difference(&m);
    }
}
