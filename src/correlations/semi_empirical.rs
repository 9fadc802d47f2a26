//! The Bitter/Finnie semi-empirical model: a Finnie-type cutting term with a critical angle
//! θ_c = arctan(K/2) plus Bitter's deformation term with an elastic-limit velocity.
//!
//! Source of the structure and of the constant names: H. Arabnejad, A. Mansouri, S.A. Shirazi,
//! B.S. McLaury, "Development of mechanistic erosion equation for solid particles", Wear 332–333
//! (2015) 1044–1050 (elastic-limit velocity V_el, deformation wear factor ε, cutting efficiency
//! C, projected-area ratio K, critical angle θ_c = arctan(K/2); method.md §0), which builds on
//! Finnie (1960) and Bitter (1963). Their published normalisation (and their sharpness factor)
//! could not be checked here, so this module implements a form derived from the two parents and
//! **states it as an assumption**:
//!
//! E = E_C + E_D   (kg of target per kg of erodent),
//!
//! E_C = ½ C ρ_t V² f(θ),
//! f(θ) = 4 sin θ (K cos θ − sin θ)/K²   for tan θ ≤ K/2,
//! f(θ) = cos²θ                          for tan θ ≥ K/2,
//!
//! E_D = ρ_t (V sin θ − V_el)² / (2ε)   for V sin θ > V_el, else 0.
//!
//! f is Finnie's angle function with his force ratio k/6 replaced by K/2 and scaled so that the
//! high-angle branch is cos²θ: there E_C = C ρ_t · ½(V cos θ)², C being the target volume cut per
//! joule of tangential kinetic energy (Pa⁻¹; C = 1/φ of Bitter's W_C2 without its K₁ term). The
//! branches meet at θ_c = arctan(K/2) with equal value and slope (divided by cos²θ, branch 1
//! minus branch 2 is −4(t − K/2)²/K² with t = tan θ: a double root), and the cutting maximum is
//! at ½ arctan K. E_D is Bitter's deformation wear with
//! K → V_el. Velocity exponents: E_C exactly 2; E_D 2V sin θ/(V sin θ − V_el) → 2.
#![deny(clippy::unwrap_used, clippy::expect_used)]

use serde::{Deserialize, Serialize};

/// `[semi_empirical]` constants (see the module docs for the equations).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SemiEmpiricalConstants {
    /// V_el: elastic-limit velocity, normal speed below which no deformation wear occurs (m/s), ≥ 0.
    pub elastic_limit_velocity: f64,
    /// ε: deformation wear factor, energy per unit volume removed by deformation (J/m³), > 0.
    pub deformation_wear_factor: f64,
    /// C: cutting efficiency, target volume cut per joule of tangential kinetic energy (Pa⁻¹), ≥ 0.
    pub cutting_efficiency: f64,
    /// K: projected-area (vertical-to-horizontal force) ratio (–), > 0; θ_c = arctan(K/2).
    pub projected_area_ratio: f64,
}

/// Critical angle θ_c = arctan(K/2) (rad) where the cutting branches meet.
pub fn critical_angle(k: f64) -> f64 {
    (0.5 * k).atan()
}

/// Angle of the cutting maximum, ½ arctan K (rad) (df/dθ = 0 on the first branch: K cos 2θ = sin 2θ).
pub fn peak_angle(k: f64) -> f64 {
    0.5 * k.atan()
}

/// Cutting angle function f(θ) (–): 4 sin θ (K cos θ − sin θ)/K² for tan θ ≤ K/2, cos²θ above.
pub fn cutting_angle_function(theta: f64, k: f64) -> f64 {
    if theta.tan() <= 0.5 * k {
        4.0 * theta.sin() * (k * theta.cos() - theta.sin()) / (k * k)
    } else {
        theta.cos().powi(2)
    }
}

/// The model's erosion in its two parts (kg of target per kg of erodent).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SemiEmpiricalErosion {
    /// E_C = ½ C ρ_t V² f(θ) (kg/kg).
    pub cutting: f64,
    /// E_D = ρ_t (V sin θ − V_el)²/(2ε) (kg/kg).
    pub deformation: f64,
}

impl SemiEmpiricalErosion {
    /// E_C + E_D (kg/kg).
    pub fn total(&self) -> f64 {
        self.cutting + self.deformation
    }
}

/// Erosion at speed `v` (m/s) and angle `theta` from the surface (rad) for a target of density
/// `target_density` (kg/m³) (kg/kg, see the module docs).
pub fn erosion(v: f64, theta: f64, target_density: f64, c: &SemiEmpiricalConstants) -> SemiEmpiricalErosion {
    let u = (v * theta.sin() - c.elastic_limit_velocity).max(0.0);
    SemiEmpiricalErosion {
        cutting: 0.5
            * c.cutting_efficiency
            * target_density
            * v
            * v
            * cutting_angle_function(theta, c.projected_area_ratio),
        deformation: target_density * u * u / (2.0 * c.deformation_wear_factor),
    }
}

/// Local velocity exponents (cutting, deformation, total) implied by the formulas: 2,
/// 2V sin θ/(V sin θ − V_el) (0 below V_el), and their mass-weighted mean.
pub fn velocity_exponents(v: f64, theta: f64, c: &SemiEmpiricalConstants) -> (f64, f64, f64) {
    let e = erosion(v, theta, 1.0, c);
    let u = v * theta.sin() - c.elastic_limit_velocity;
    let e_d = if u > 0.0 { 2.0 * v * theta.sin() / u } else { 0.0 };
    let e_c = if e.cutting > 0.0 { 2.0 } else { 0.0 };
    let total = if e.total() > 0.0 { (e.cutting * e_c + e.deformation * e_d) / e.total() } else { 0.0 };
    (e_c, e_d, total)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn branches_meet_with_equal_value_and_slope_at_theta_c() {
        for k in [0.4, 0.8, 2.0] {
            let tc = critical_angle(k);
            let h = 1e-7;
            let first = |t: f64| 4.0 * t.sin() * (k * t.cos() - t.sin()) / (k * k);
            let second = |t: f64| t.cos().powi(2);
            assert!((first(tc) - second(tc)).abs() < 1e-12, "K = {k}: {} vs {}", first(tc), second(tc));
            let d1 = (first(tc + h) - first(tc - h)) / (2.0 * h);
            let d2 = (second(tc + h) - second(tc - h)) / (2.0 * h);
            assert!((d1 - d2).abs() < 1e-6, "K = {k}: slopes {d1} vs {d2}");
        }
    }

    #[test]
    fn cutting_peak_is_half_arctan_k() {
        let k = 0.8;
        let num = super::super::golden_section_max(|t| cutting_angle_function(t, k), 0.0, 1.5, 1e-10);
        assert!((num - peak_angle(k)).abs() < 1e-7, "golden {num} vs closed form {}", peak_angle(k));
    }
}
