//! Bitter's deformation + cutting model.
//!
//! Sources: J.G.A. Bitter, "A study of erosion phenomena, part I", Wear 6 (1963) 5–21
//! (deformation wear) and "part II", Wear 6 (1963) 169–190 (cutting wear); the forms below are
//! those commonly quoted from them (e.g. J.H. Neilson and A. Gilchrist, "Erosion by a stream of
//! solid particles", Wear 11 (1968) 111–122, and later reviews). All W are **target volumes** (m³)
//! for a particle of mass M (kg) at speed V (m/s) and angle α from the surface; the erosion
//! ratio is E = ρ_t W / M (kg/kg).
//!
//! Constants (SI):
//! * y — elastic load limit of the target, the contact pressure at which it first yields (Pa);
//! * K — threshold velocity: the normal speed below which the impact stays elastic (m/s),
//!   K = 1.54 y^{5/2} ρ^{−1/2} (1/E*)², ρ the erodent density (kg/m³), 1/E* = (1 − q₁²)/E₁ +
//!   (1 − q₂²)/E₂ ([`threshold_velocity`]; the Hertz first-yield speed has 1.5605 = π²/(2√10) in
//!   place of Bitter's rounded 1.54);
//! * ε — deformation wear factor, the energy to remove a unit volume by deformation wear (J/m³);
//! * φ — cutting wear factor, the energy to remove a unit volume by cutting (J/m³);
//! * C = 0.288/y · (ρ/y)^{1/4} ((m/s)^{−1/2} Pa^{−1}) and K₁ = 0.82 y² (ρ/y)^{1/4} (1/E*)²
//!   ((s/m)^{1/2}), Bitter's cutting constants ([`cutting_constant_c`], [`cutting_constant_k1`]).
//!
//! Deformation wear (zero while V sin α ≤ K):
//!
//! W_D = M (V sin α − K)² / (2ε).
//!
//! Cutting wear, with Q = C (V sin α − K)² / √(V sin α) (m/s per Pa; zero while V sin α ≤ K):
//!
//! W_C1 = 2 M Q (V cos α − Q φ)                       for α ≤ α₀,
//! W_C2 = M [V² cos²α − K₁ (V sin α − K)^{3/2}] / (2φ)   for α ≥ α₀.
//!
//! W_C1 = M (V² cos²α − v_p²)/(2φ) with v_p = V cos α − 2Qφ the tangential speed with which the
//! particle leaves the surface ([`residual_tangential_velocity`]); α₀ is the angle at which v_p
//! reaches zero, i.e. V cos α₀ = 2 Q(α₀) φ (Bitter: "the angle at which the horizontal velocity
//! component has just become zero when the particle leaves the body"). Branch 1 is used while
//! v_p > 0, branch 2 otherwise; [`critical_angle`] solves for α₀ by bisection. At α₀ the two
//! branches differ by M K₁ (V sin α₀ − K)^{3/2}/(2φ), a jump Bitter's model has (negligible for
//! hard erodents: K₁ ∝ (y/E*)²). W_C2 is clamped at 0 where the K₁ term exceeds V² cos²α (near
//! normal incidence). E = ρ_t (W_D + W_C)/M.
#![deny(clippy::unwrap_used, clippy::expect_used)]

use serde::{Deserialize, Serialize};

/// `[bitter]` constants (see the module docs for the equations).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BitterConstants {
    /// y: elastic load limit of the target, contact pressure at first yield (Pa), > 0.
    pub elastic_load_limit: f64,
    /// ε: deformation wear factor, energy per unit volume removed by deformation (J/m³), > 0.
    pub deformation_wear_factor: f64,
    /// φ: cutting wear factor, energy per unit volume removed by cutting (J/m³), > 0.
    pub cutting_wear_factor: f64,
}

/// Bitter's constants resolved for one erodent: K, C, K₁ depend on the erodent density and the
/// contact modulus, ε and φ are copied.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BitterParameters {
    /// K: threshold (elastic-limit) velocity (m/s), [`threshold_velocity`].
    pub threshold_velocity: f64,
    /// C: cutting constant ((m/s)^{−1/2} Pa^{−1}), [`cutting_constant_c`].
    pub c: f64,
    /// K₁: cutting constant ((s/m)^{1/2}), [`cutting_constant_k1`].
    pub k1: f64,
    /// ε: deformation wear factor (J/m³).
    pub epsilon: f64,
    /// φ: cutting wear factor (J/m³).
    pub phi: f64,
}

impl BitterParameters {
    /// Resolves the constants for an erodent of density `erodent_density` (kg/m³) and a contact
    /// modulus `e_star` (Pa, [`super::contact_modulus`]).
    pub fn new(c: &BitterConstants, erodent_density: f64, e_star: f64) -> Self {
        let y = c.elastic_load_limit;
        BitterParameters {
            threshold_velocity: threshold_velocity(y, erodent_density, e_star),
            c: cutting_constant_c(y, erodent_density),
            k1: cutting_constant_k1(y, erodent_density, e_star),
            epsilon: c.deformation_wear_factor,
            phi: c.cutting_wear_factor,
        }
    }
}

/// Bitter's threshold velocity K = 1.54 y^{5/2} ρ^{−1/2} (1/E*)² (m/s), y the elastic load limit
/// (Pa), ρ the erodent density (kg/m³), E* the contact modulus (Pa). Bitter 1963 part I.
/// values.txt: 0.2030 m/s for a rigid sphere (E* = 132.758 GPa), y = 1757 MPa, ρ = 3100.
pub fn threshold_velocity(y: f64, erodent_density: f64, e_star: f64) -> f64 {
    1.54 * y.powf(2.5) / erodent_density.sqrt() / (e_star * e_star)
}

/// Bitter's cutting constant C = 0.288/y · (ρ/y)^{1/4} ((m/s)^{−1/2} Pa^{−1}); Bitter 1963 part II.
pub fn cutting_constant_c(y: f64, erodent_density: f64) -> f64 {
    0.288 / y * (erodent_density / y).powf(0.25)
}

/// Bitter's cutting constant K₁ = 0.82 y² (ρ/y)^{1/4} (1/E*)² ((s/m)^{1/2}); Bitter 1963 part II.
pub fn cutting_constant_k1(y: f64, erodent_density: f64, e_star: f64) -> f64 {
    0.82 * y * y * (erodent_density / y).powf(0.25) / (e_star * e_star)
}

/// Normal speed above the threshold, V sin α − K, clamped at 0 (m/s).
fn excess_normal_speed(v: f64, alpha: f64, p: &BitterParameters) -> f64 {
    (v * alpha.sin() - p.threshold_velocity).max(0.0)
}

/// Q = C (V sin α − K)²/√(V sin α) (m/s per Pa), 0 at or below the threshold.
fn q_factor(v: f64, alpha: f64, p: &BitterParameters) -> f64 {
    let u = excess_normal_speed(v, alpha, p);
    if u <= 0.0 {
        return 0.0;
    }
    p.c * u * u / (v * alpha.sin()).sqrt()
}

/// Tangential speed at which the particle leaves the surface in Bitter's branch 1,
/// v_p = V cos α − 2 Q φ (m/s); negative means the tangential motion stopped (branch 2).
pub fn residual_tangential_velocity(v: f64, alpha: f64, p: &BitterParameters) -> f64 {
    v * alpha.cos() - 2.0 * q_factor(v, alpha, p) * p.phi
}

/// Bitter's α₀ (rad): the root of v_p(α) = 0 in (0, π/2), found by bisection (v_p decreases
/// monotonically with α above the threshold). `None` when V ≤ K (no plastic impact at any angle).
pub fn critical_angle(v: f64, p: &BitterParameters) -> Option<f64> {
    if v <= p.threshold_velocity {
        return None;
    }
    let (mut lo, mut hi) = (0.0_f64, std::f64::consts::FRAC_PI_2);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if residual_tangential_velocity(v, mid, p) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-15 {
            break;
        }
    }
    Some(0.5 * (lo + hi))
}

/// Deformation wear volume per kg of erodent, W_D/M = (V sin α − K)²/(2ε) (m³/kg), 0 below K.
pub fn deformation_volume_per_erodent_mass(v: f64, alpha: f64, p: &BitterParameters) -> f64 {
    let u = excess_normal_speed(v, alpha, p);
    u * u / (2.0 * p.epsilon)
}

/// Cutting wear volume per kg of erodent (m³/kg): W_C1/M = 2Q(V cos α − Qφ) while
/// v_p > 0, else W_C2/M = max(0, V² cos²α − K₁ (V sin α − K)^{3/2})/(2φ).
pub fn cutting_volume_per_erodent_mass(v: f64, alpha: f64, p: &BitterParameters) -> f64 {
    let q = q_factor(v, alpha, p);
    let vt = v * alpha.cos();
    if vt - 2.0 * q * p.phi > 0.0 {
        2.0 * q * (vt - q * p.phi)
    } else {
        let u = excess_normal_speed(v, alpha, p);
        ((vt * vt - p.k1 * u.powf(1.5)) / (2.0 * p.phi)).max(0.0)
    }
}

/// Bitter's erosion split into its two parts, kg of target per kg of erodent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BitterErosion {
    /// ρ_t W_D / M (kg/kg).
    pub deformation: f64,
    /// ρ_t W_C / M (kg/kg).
    pub cutting: f64,
}

impl BitterErosion {
    /// Deformation + cutting (kg/kg).
    pub fn total(&self) -> f64 {
        self.deformation + self.cutting
    }
}

/// Erosion ratio E = ρ_t (W_D + W_C)/M in its two parts (kg/kg); `target_density` in kg/m³.
pub fn erosion(v: f64, alpha: f64, target_density: f64, p: &BitterParameters) -> BitterErosion {
    BitterErosion {
        deformation: target_density * deformation_volume_per_erodent_mass(v, alpha, p),
        cutting: target_density * cutting_volume_per_erodent_mass(v, alpha, p),
    }
}

/// Local velocity exponents (d ln W_D/d ln V, d ln W_C/d ln V, d ln E/d ln V) implied by the
/// formulas, differentiated analytically (u = V sin α − K, q = d ln Q/d ln V = 2V sin α/u − ½):
/// deformation 2V sin α/u (→ 2 for V ≫ K); branch 1 [(q+1)V cos α − 2qQφ]/(V cos α − Qφ)
/// (→ 2.5 while Qφ ≪ V cos α); branch 2 (2V²cos²α − 1.5K₁V sin α √u)/(V²cos²α − K₁u^{3/2})
/// (→ 2); the total is the mass-weighted mean of the parts. A part that is zero has exponent 0.
pub fn velocity_exponents(v: f64, alpha: f64, p: &BitterParameters) -> (f64, f64, f64) {
    let (s, c) = (alpha.sin(), alpha.cos());
    let u = excess_normal_speed(v, alpha, p);
    let e = erosion(v, alpha, 1.0, p);
    if u <= 0.0 {
        return (0.0, 0.0, 0.0);
    }
    let e_d = 2.0 * v * s / u;
    let q = q_factor(v, alpha, p);
    let vt = v * c;
    let e_c = if e.cutting <= 0.0 {
        0.0
    } else if vt - 2.0 * q * p.phi > 0.0 {
        let qe = 2.0 * v * s / u - 0.5;
        ((qe + 1.0) * vt - 2.0 * qe * q * p.phi) / (vt - q * p.phi)
    } else {
        (2.0 * vt * vt - 1.5 * p.k1 * v * s * u.sqrt()) / (vt * vt - p.k1 * u.powf(1.5))
    };
    let total = (e.deformation * e_d + e.cutting * e_c) / e.total();
    (e_d, e_c, total)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> BitterParameters {
        let c = BitterConstants {
            elastic_load_limit: 1.7568e9,
            deformation_wear_factor: 1.5e11,
            cutting_wear_factor: 4e10,
        };
        BitterParameters::new(&c, 3100.0, super::super::contact_modulus((120e9, 0.31), None))
    }

    #[test]
    fn critical_angle_zeroes_the_residual_velocity() {
        let p = params();
        let a0 = critical_angle(55.0, &p).unwrap_or(f64::NAN);
        assert!(a0 > 0.0 && a0 < std::f64::consts::FRAC_PI_2, "alpha0 = {a0}");
        let vp = residual_tangential_velocity(55.0, a0, &p);
        assert!(vp.abs() < 1e-9, "v_p(alpha0) = {vp}");
        assert!(critical_angle(0.1, &p).is_none());
    }

    #[test]
    fn below_threshold_nothing_is_removed() {
        let p = params();
        let e = erosion(0.15, 1.2, 4428.0, &p);
        assert_eq!(e.total(), 0.0, "V = 0.15 m/s < K = {}", p.threshold_velocity);
    }

    #[test]
    fn branch_jump_at_alpha0_is_the_k1_term() {
        let p = params();
        let v = 55.0;
        let a0 = critical_angle(v, &p).unwrap_or(f64::NAN);
        let below = cutting_volume_per_erodent_mass(v, a0 - 1e-9, &p);
        let above = cutting_volume_per_erodent_mass(v, a0 + 1e-9, &p);
        let u = v * a0.sin() - p.threshold_velocity;
        let jump = p.k1 * u.powf(1.5) / (2.0 * p.phi);
        assert!(((below - above) - jump).abs() < 1e-6 * below, "jump {} vs K1 term {jump}", below - above);
    }
}
