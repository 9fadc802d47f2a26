//! Finnie's cutting model for ductile targets.
//!
//! Source: I. Finnie, "Erosion of surfaces by solid particles", Wear 3 (1960) 87–103. A rigid
//! particle of mass m cuts the surface like a machine tool; the ratio of the vertical to the
//! horizontal force on it is `k` (Finnie: ≈ 2) and the ratio of the depth of contact to the depth
//! of cut is ψ (Finnie: ≈ 2); the surface yields at a constant horizontal flow pressure p. The
//! volume removed by one particle is
//!
//! Q = c m v² / (ψ p) · Z(α),
//!
//! Z(α) = [sin 2α − (6/k) sin²α] / k   for tan α ≤ k/6 (the particle leaves the surface while
//!        still cutting),
//! Z(α) = cos²α / 6                    for tan α ≥ k/6 (the horizontal motion stops during the cut),
//!
//! which is Finnie's eq. with his [·]/(pψK) grouping written as Z(α)/(pψ) (method.md §0 form
//! W = K_F m v² Z(α) with K_F = c ρ_t/(ψ p) for the mass). `c` is the fraction of the particles
//! that cut in the idealised manner (Finnie found about half; an assumption of
//! `correlations/ti64-sic.toml`). The mass eroded per kg of erodent is therefore
//!
//! E = c ρ_t v² Z(α) / (ψ p)   (kg/kg),
//!
//! exactly quadratic in v (velocity exponent 2) and zero at normal incidence (Z(90°) = 0).
//! Both branches agree at tan α = k/6 (value and slope). The maximum always falls in the first
//! branch (tan(½ arctan x) = x/(1 + √(1 + x²)) < x/2 for x = k/3 > 0) and lies at
//! α_max = ½ arctan(k/3): 16.85° for k = 2 (values.txt) and 37.98° for k = 12.
#![deny(clippy::unwrap_used, clippy::expect_used)]

use serde::{Deserialize, Serialize};

/// `[finnie]` constants (see the module docs for the equation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FinnieConstants {
    /// k: ratio of the vertical to the horizontal force component on the particle (–), > 0.
    pub k: f64,
    /// ψ: ratio of the depth of contact to the depth of cut (–), > 0.
    pub psi: f64,
    /// c: fraction of the particles cutting in the idealised manner (–), in (0, 1].
    pub c: f64,
    /// p: horizontal plastic flow pressure of the target (Pa), > 0.
    pub flow_pressure: f64,
}

/// Finnie's angle function Z(α) (–), α from the surface in rad:
/// Z = [sin 2α − (6/k) sin²α]/k for tan α ≤ k/6, cos²α/6 otherwise (Finnie 1960).
pub fn angle_function(alpha: f64, k: f64) -> f64 {
    if alpha.tan() <= k / 6.0 {
        ((2.0 * alpha).sin() - 6.0 / k * alpha.sin().powi(2)) / k
    } else {
        alpha.cos().powi(2) / 6.0
    }
}

/// Angle where the two branches of Z(α) meet, α_t = arctan(k/6) (rad).
pub fn transition_angle(k: f64) -> f64 {
    (k / 6.0).atan()
}

/// Closed-form maximiser of Z(α) (rad): dZ/dα = 0 on the first branch gives tan 2α = k/3, so
/// α_max = ½ arctan(k/3) (Finnie 1960); it lies below [`transition_angle`] for every k > 0.
pub fn peak_angle(k: f64) -> f64 {
    0.5 * (k / 3.0).atan()
}

/// Target volume removed per kg of erodent, Q/m = c v² Z(α)/(ψ p) (m³/kg), v in m/s, α in rad.
pub fn volume_per_erodent_mass(v: f64, alpha: f64, c: &FinnieConstants) -> f64 {
    c.c * v * v * angle_function(alpha, c.k) / (c.psi * c.flow_pressure)
}

/// Erosion ratio E = ρ_t c v² Z(α)/(ψ p) (kg of target per kg of erodent), with the target
/// density `target_density` (kg/m³).
pub fn erosion(v: f64, alpha: f64, target_density: f64, c: &FinnieConstants) -> f64 {
    target_density * volume_per_erodent_mass(v, alpha, c)
}

/// Velocity exponent d ln E / d ln v implied by the model: 2, at every angle.
pub fn velocity_exponent() -> f64 {
    2.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finnie_k2_matches_values_txt() {
        // values.txt: transition atan(1/3) = 18.435°, max at 16.845°, f_max = 0.30278 with
        // f = sin 2α − (6/K) sin²α, i.e. Z = f/k.
        assert!((transition_angle(2.0).to_degrees() - 18.435).abs() < 5e-4);
        let a = peak_angle(2.0);
        assert!((a.to_degrees() - 16.845).abs() < 5e-4, "peak {}", a.to_degrees());
        assert!((angle_function(a, 2.0) * 2.0 - 0.30278).abs() < 5e-6);
    }
}
