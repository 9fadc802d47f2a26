//! Flow-stress (yield) laws σ_y(ε̄ᵖ, ε̄̇ᵖ): the extension contract a new plasticity model
//! implements ([`FlowStress`]), the closed set the solver dispatches on ([`Strength`]) and the
//! shared power-law hardening term `A + B ε̄ᵖⁿ` with its slope guard.
//!
//! The models are those of Leguizamón et al. 2016, IOP Conf. Ser. Earth Environ. Sci. 49
//! 122010, Table 1 (see `method.md` §0 and §4.3); thermal softening is not modelled.

pub mod cowper_symonds;
pub mod johnson_cook;
pub mod linear_hardening;

pub use cowper_symonds::{CowperSymonds, StrainRateMeasure};
pub use johnson_cook::JohnsonCook;
pub use linear_hardening::LinearHardening;

/// What a plasticity model supplies to the radial return (`method.md` §4.3).
///
/// Contract used by [`crate::material::return_map::radial_return`]: σ_y > 0 and σ_y is
/// non-decreasing in both ε̄ᵖ and ε̄̇ᵖ, so `g(Δε̄ᵖ) = σ̄ᵗʳ − 3GΔε̄ᵖ − σ_y` is strictly
/// decreasing and has exactly one root in `[0, σ̄ᵗʳ/3G]`.
pub trait FlowStress {
    /// Flow stress σ_y (Pa) at equivalent plastic strain `eqps` (–) and equivalent plastic
    /// strain rate `eqps_rate` (1/s).
    fn flow_stress(&self, eqps: f64, eqps_rate: f64) -> f64;

    /// `d/dΔ σ_y(eqps + Δ, Δ/dt)` at `Δ = d_eqps` (Pa), the Newton slope of the return map:
    /// the hardening slope plus the rate slope divided by `dt` (s). Infinite analytic slopes
    /// (power law at ε̄ᵖ = 0 with n < 1, C-S at zero rate) are replaced by the slope at a small
    /// floor, documented in each model; the bracket of the return map keeps that safe.
    fn flow_stress_slope(&self, eqps: f64, d_eqps: f64, dt: f64) -> f64;
}

/// The strength models the study compares; serde/table names are `linear-hardening`,
/// `cowper-symonds`, `johnson-cook`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Strength {
    /// σ_y = A + B ε̄ᵖ.
    LinearHardening(LinearHardening),
    /// σ_y = (A + B ε̄ᵖⁿ)(1 + (ε̄̇ᵖ/R)^{1/p}).
    CowperSymonds(CowperSymonds),
    /// σ_y = (A + B ε̄ᵖⁿ)(1 + C ln max(ε̄̇ᵖ/ε̇₀, 1)).
    JohnsonCook(JohnsonCook),
}

impl Strength {
    /// The model this strength law belongs to.
    pub fn model(&self) -> crate::material::ModelName {
        use crate::material::ModelName;
        match self {
            Strength::LinearHardening(_) => ModelName::LinearHardening,
            Strength::CowperSymonds(_) => ModelName::CowperSymonds,
            Strength::JohnsonCook(_) => ModelName::JohnsonCook,
        }
    }

    /// Kebab-case model name, as in material and case files ([`crate::material::ModelName::as_str`]).
    pub fn model_name(&self) -> &'static str {
        self.model().as_str()
    }
}

impl FlowStress for Strength {
    #[inline]
    fn flow_stress(&self, eqps: f64, eqps_rate: f64) -> f64 {
        match self {
            Strength::LinearHardening(m) => m.flow_stress(eqps, eqps_rate),
            Strength::CowperSymonds(m) => m.flow_stress(eqps, eqps_rate),
            Strength::JohnsonCook(m) => m.flow_stress(eqps, eqps_rate),
        }
    }

    #[inline]
    fn flow_stress_slope(&self, eqps: f64, d_eqps: f64, dt: f64) -> f64 {
        match self {
            Strength::LinearHardening(m) => m.flow_stress_slope(eqps, d_eqps, dt),
            Strength::CowperSymonds(m) => m.flow_stress_slope(eqps, d_eqps, dt),
            Strength::JohnsonCook(m) => m.flow_stress_slope(eqps, d_eqps, dt),
        }
    }
}

/// Smallest equivalent plastic strain at which the power-law slope `B n ε^{n−1}` is
/// evaluated (–). For n < 1 the analytic slope is infinite at ε = 0 (virgin material);
/// 1e-12 is far below any plastic increment that matters (the return map resolves
/// Δε̄ᵖ to ~1e-12 · σ̄ᵗʳ/3G) and keeps the Newton slope finite: for Table 2 (B = 1092 MPa,
/// n = 0.93) it is 7.0 GPa, below 3G = 137 GPa.
pub const POWER_LAW_SLOPE_STRAIN_FLOOR: f64 = 1e-12;

/// Static (rate-free) power-law hardening `σ₀(ε) = A + B εⁿ` (Pa), ε clamped at ≥ 0.
///
/// Leguizamón et al. 2016, Table 1 (the bracket shared by C-S and J-C).
#[inline]
pub fn power_law_hardening(a: f64, b: f64, n: f64, eqps: f64) -> f64 {
    a + b * eqps.max(0.0).powf(n)
}

/// Guarded slope `dσ₀/dε = B n εⁿ⁻¹` (Pa), evaluated at `max(ε, POWER_LAW_SLOPE_STRAIN_FLOOR)`
/// so it is finite at ε = 0 when n < 1 (see [`POWER_LAW_SLOPE_STRAIN_FLOOR`]).
#[inline]
pub fn power_law_hardening_slope(b: f64, n: f64, eqps: f64) -> f64 {
    b * n * eqps.max(POWER_LAW_SLOPE_STRAIN_FLOOR).powf(n - 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Asserts that `m`'s return-map slope `dσ_y/dΔε̄ᵖ` at ε̄ᵖ = 0.02, Δt = 1 ns, matches a central
    /// difference of its flow stress (with the rate Δε̄ᵖ/Δt) to 1e-6 relative, for Δε̄ᵖ of 1e-5 to
    /// 1e-3: truncation O((h/Δ)²) = 1e-10 plus round-off ε·σ/h over the slope, ≲ 1e-8.
    pub(super) fn assert_slope_matches_central_difference(m: &impl FlowStress) {
        let (e, dt) = (0.02, 1e-9);
        for d in [1e-5, 1e-4, 1e-3] {
            let h = d * 1e-5;
            let f = |x: f64| m.flow_stress(e + x, x / dt);
            let fd = (f(d + h) - f(d - h)) / (2.0 * h);
            let s = m.flow_stress_slope(e, d, dt);
            assert!(((fd - s) / s).abs() < 1e-6, "Δ = {d}: slope {s} vs central difference {fd} (rel 1e-6)");
        }
    }

    #[test]
    fn power_law_slope_is_finite_at_zero_strain_for_n_below_one() {
        let s = power_law_hardening_slope(1092e6, 0.93, 0.0);
        let want = 1092e6 * 0.93 * 1e-12f64.powf(-0.07);
        assert!(s.is_finite(), "slope at ε = 0 must be finite, got {s}");
        assert!((s - want).abs() <= 1e-12 * want, "measured {s}, expected {want} (rel 1e-12)");
    }

    #[test]
    fn power_law_slope_matches_central_difference_away_from_zero() {
        let (b, n, e, h) = (1092e6, 0.93, 0.05, 1e-6);
        let fd = (power_law_hardening(0.0, b, n, e + h) - power_law_hardening(0.0, b, n, e - h)) / (2.0 * h);
        let s = power_law_hardening_slope(b, n, e);
        // Central-difference truncation error ≈ |σ'''| h²/6 = B n (1−n)(2−n) e^{n−3} h²/6 ≈ 2e-2 Pa;
        // round-off ≈ eps · σ / h ≈ 2.2e-16 · 7e7 / 1e-6 ≈ 2e-2 Pa. Bound 1 Pa.
        assert!((fd - s).abs() < 1.0, "slope {s} vs central difference {fd} (tol 1 Pa)");
    }
}
