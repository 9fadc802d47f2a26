//! The indentation-based mechanistic model of Dong et al. (Powder Technology, 2020): cutting
//! removal from the indentation left by the particle and its tangential velocity, deformation
//! removal from Coffin–Manson low-cycle fatigue of the indented material (method.md §0).
//!
//! What the source fixes (method.md §0): the cutting volume scales as
//! f(α) m^n w^{1−n} y^{1−n} U_x^{2n}, with w the indentation width, y its depth, U_x the
//! tangential velocity and n an exponent; the deformation volume follows from a Coffin–Manson
//! fatigue life N_f = (ε_f/Δε_p)^{1/β}. The prefactors, the per-impact strain and the angle
//! function below are **assumptions of this implementation**, named as constants of `[dong]`:
//!
//! Cutting (m³ per impact):
//!
//! V_C = λ_c f(α) (m U_x² / (2 p_c))^n (w y R)^{1−n},  f(α) ≡ 1,
//!
//! i.e. the published scaling with m^n U_x^{2n} grouped with a cutting pressure p_c (Pa) into
//! the volume m U_x²/(2p_c) that a rigid-plastic groove of pressure p_c absorbing the tangential
//! kinetic energy would cut, and the erodent radius R supplying the length that makes
//! (w y)^{1−n} a volume. For n = 1 it reduces to V_C = λ_c m U_x²/(2p_c). The angle enters
//! through U_x = V cos α and the indentation (a function of V sin α); Dong's fitted f(α) is not
//! reproduced (f ≡ 1).
//!
//! Deformation (m³ per impact): the indented cap of volume V_cap = π y² (3R − y)/3 takes a
//! plastic strain Δε_p = c_T a/R per impact (Tabor's representative indentation strain,
//! D. Tabor, The Hardness of Metals, 1951: c_T = 0.2, a = w/2 the contact radius), and fails after
//! N_f = max(1, (ε_f/Δε_p)^{1/β}) impacts (Coffin–Manson, L.F. Coffin, Trans. ASME 76 (1954) 931;
//! S.S. Manson, NACA TN 2933, 1953). A fraction λ_d of the cap is removed per fatigue life:
//!
//! V_D = λ_d V_cap / N_f.
//!
//! Indentation: in a run, y is the recorded maximum penetration and w = 2√(2Ry − y²) the chord
//! of the sphere at that depth (2R for y ≥ R, [`indentation_width`]). For given conditions, y
//! comes from the rigid-plastic energy balance ½ m (V sin α)² = ∫₀^y p_d π a² dy' with
//! a² ≈ 2Ry' (I.M. Hutchings, Wear 70 (1981) 269): y = V sin α √(m/(2π R p_d))
//! ([`rigid_plastic_depth`]).
//!
//! Erosion ratio: E = ρ_t (V_C + V_D)/m (kg/kg). Velocity exponents ([`velocity_exponents`]): at
//! fixed indentation the cutting volume goes as U_x^{2n}; with the indentation model
//! (y ∝ V, g = d ln w/d ln y = (R − y)/(2R − y) → ½) cutting goes as 2n + (1 − n)(1 + g) and
//! deformation as 2 − y/(3R − y) + g/β (the last term only while N_f > 1): → 2 + 1/(2β).
#![deny(clippy::unwrap_used, clippy::expect_used)]

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// `[dong]` constants (see the module docs for the equations).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DongConstants {
    /// n: exponent of the cutting law (–), in (0, 1].
    pub cutting_exponent: f64,
    /// λ_c: cutting efficiency, fraction of the rigid-plastic groove volume removed (–), ≥ 0.
    pub cutting_efficiency: f64,
    /// p_c: cutting (flow) pressure resisting the groove (Pa), > 0.
    pub cutting_pressure: f64,
    /// p_d: dynamic hardness of the target, mean indentation pressure (Pa), > 0; sets the
    /// indentation depth for given conditions.
    pub dynamic_hardness: f64,
    /// ε_f: Coffin–Manson fatigue ductility (–), > 0.
    pub fatigue_ductility: f64,
    /// β: Coffin–Manson exponent (–), > 0, in N_f = (ε_f/Δε_p)^{1/β}.
    pub fatigue_exponent: f64,
    /// c_T: Tabor's coefficient of the representative strain Δε_p = c_T a/R (–), > 0.
    pub tabor_coefficient: f64,
    /// λ_d: fraction of the indented cap removed per fatigue life (–), ≥ 0.
    pub deformation_fraction: f64,
}

/// An indentation: depth y and width w (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Indentation {
    /// y: maximum penetration depth (m).
    pub depth_m: f64,
    /// w: indentation width, the chord of the sphere at depth y (m).
    pub width_m: f64,
}

impl Indentation {
    /// The indentation of a sphere of radius `radius` (m) at depth `depth` (m), with
    /// w = [`indentation_width`].
    pub fn from_depth(radius: f64, depth: f64) -> Self {
        let depth = depth.max(0.0);
        Indentation { depth_m: depth, width_m: indentation_width(radius, depth) }
    }
}

/// Width of the indentation of a sphere of radius R at depth y (m): w = 2√(2Ry − y²) for
/// 0 ≤ y ≤ R (chord of the sphere at the surface), 2R for y > R, 0 for y ≤ 0.
pub fn indentation_width(radius: f64, depth: f64) -> f64 {
    if depth <= 0.0 {
        0.0
    } else if depth >= radius {
        2.0 * radius
    } else {
        2.0 * (2.0 * radius * depth - depth * depth).sqrt()
    }
}

/// Rigid-plastic indentation depth y = v_n √(m/(2π R p_d)) (m) of a sphere of mass `mass` (kg)
/// and radius `radius` (m) arriving at normal speed `normal_speed` (m/s) on a target of dynamic
/// hardness `dynamic_hardness` (Pa); Hutchings (1981) with a² ≈ 2Ry.
pub fn rigid_plastic_depth(mass: f64, radius: f64, normal_speed: f64, dynamic_hardness: f64) -> f64 {
    normal_speed.abs() * (mass / (2.0 * PI * radius * dynamic_hardness)).sqrt()
}

/// Volume of the spherical cap of depth y on a sphere of radius R, π y² (3R − y)/3 (m³), y
/// clamped to [0, 2R].
pub fn cap_volume(radius: f64, depth: f64) -> f64 {
    let y = depth.clamp(0.0, 2.0 * radius);
    PI * y * y * (3.0 * radius - y) / 3.0
}

/// Plastic strain per impact, Δε_p = c_T (w/2)/R (–) (Tabor 1951).
pub fn plastic_strain_increment(radius: f64, ind: &Indentation, c: &DongConstants) -> f64 {
    c.tabor_coefficient * 0.5 * ind.width_m / radius
}

/// Coffin–Manson life N_f = max(1, (ε_f/Δε_p)^{1/β}) (impacts); infinite for Δε_p = 0.
pub fn cycles_to_failure(strain_increment: f64, c: &DongConstants) -> f64 {
    if strain_increment <= 0.0 {
        return f64::INFINITY;
    }
    (c.fatigue_ductility / strain_increment).powf(1.0 / c.fatigue_exponent).max(1.0)
}

/// Cutting volume per impact V_C = λ_c (m U_x²/(2p_c))^n (w y R)^{1−n} (m³); `mass` in kg,
/// `radius` in m, `tangential_speed` U_x in m/s.
pub fn cutting_volume(mass: f64, radius: f64, tangential_speed: f64, ind: &Indentation, c: &DongConstants) -> f64 {
    let n = c.cutting_exponent;
    let energy_volume = mass * tangential_speed * tangential_speed / (2.0 * c.cutting_pressure);
    let geometric = ind.width_m * ind.depth_m * radius;
    if energy_volume <= 0.0 || geometric <= 0.0 {
        return 0.0;
    }
    c.cutting_efficiency * energy_volume.powf(n) * geometric.powf(1.0 - n)
}

/// Deformation (fatigue) volume per impact V_D = λ_d V_cap/N_f (m³).
pub fn deformation_volume(radius: f64, ind: &Indentation, c: &DongConstants) -> f64 {
    let nf = cycles_to_failure(plastic_strain_increment(radius, ind, c), c);
    c.deformation_fraction * cap_volume(radius, ind.depth_m) / nf
}

/// The model's erosion in its two parts (kg of target per kg of erodent).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DongErosion {
    /// ρ_t V_C/m (kg/kg).
    pub cutting: f64,
    /// ρ_t V_D/m (kg/kg).
    pub deformation: f64,
}

impl DongErosion {
    /// Cutting + deformation (kg/kg).
    pub fn total(&self) -> f64 {
        self.cutting + self.deformation
    }
}

/// Erosion ratio E = ρ_t (V_C + V_D)/m (kg/kg) for a sphere of mass `mass` (kg) and radius
/// `radius` (m) with tangential speed `tangential_speed` (m/s), indentation `ind`, on a target
/// of density `target_density` (kg/m³).
pub fn erosion(
    mass: f64,
    radius: f64,
    tangential_speed: f64,
    ind: &Indentation,
    target_density: f64,
    c: &DongConstants,
) -> DongErosion {
    DongErosion {
        cutting: target_density * cutting_volume(mass, radius, tangential_speed, ind, c) / mass,
        deformation: target_density * deformation_volume(radius, ind, c) / mass,
    }
}

/// Erosion for given conditions: speed `v` (m/s), angle `alpha` from the surface (rad), with the
/// indentation of [`rigid_plastic_depth`] (returned too).
pub fn erosion_for_conditions(
    mass: f64,
    radius: f64,
    v: f64,
    alpha: f64,
    target_density: f64,
    c: &DongConstants,
) -> (DongErosion, Indentation) {
    let depth = rigid_plastic_depth(mass, radius, v * alpha.sin(), c.dynamic_hardness);
    let ind = Indentation::from_depth(radius, depth);
    (erosion(mass, radius, v * alpha.cos(), &ind, target_density, c), ind)
}

/// d ln w / d ln y = (R − y)/(2R − y) for 0 < y < R, else 0.
fn width_depth_exponent(radius: f64, depth: f64) -> f64 {
    if depth > 0.0 && depth < radius {
        (radius - depth) / (2.0 * radius - depth)
    } else {
        0.0
    }
}

/// Local velocity exponents (cutting, deformation, total) of [`erosion_for_conditions`] at fixed
/// angle, from the formulas (y ∝ V, g = d ln w/d ln y): cutting 2n + (1 − n)(1 + g); deformation
/// 2 − y/(3R − y) + g/β while N_f > 1 (else without the last term); total: mass-weighted mean.
/// A zero part has exponent 0.
pub fn velocity_exponents(mass: f64, radius: f64, v: f64, alpha: f64, c: &DongConstants) -> (f64, f64, f64) {
    let (e, ind) = erosion_for_conditions(mass, radius, v, alpha, 1.0, c);
    let y = ind.depth_m;
    let g = width_depth_exponent(radius, y);
    let n = c.cutting_exponent;
    let e_c = if e.cutting > 0.0 { 2.0 * n + (1.0 - n) * (1.0 + g) } else { 0.0 };
    let raw_nf = (c.fatigue_ductility / plastic_strain_increment(radius, &ind, c)).powf(1.0 / c.fatigue_exponent);
    let fatigue = if raw_nf > 1.0 { g / c.fatigue_exponent } else { 0.0 };
    let e_d = if e.deformation > 0.0 {
        let cap = if y < 2.0 * radius { 2.0 - y / (3.0 * radius - y) } else { 0.0 };
        cap + fatigue
    } else {
        0.0
    };
    let total = if e.total() > 0.0 { (e.cutting * e_c + e.deformation * e_d) / e.total() } else { 0.0 };
    (e_c, e_d, total)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn width_is_the_chord_of_the_sphere() {
        let r = 50e-6;
        assert_eq!(indentation_width(r, 0.0), 0.0);
        assert!((indentation_width(r, r) - 2.0 * r).abs() < 1e-18);
        assert!((indentation_width(r, 2.0 * r) - 2.0 * r).abs() < 1e-18);
        // y = R/2: w = 2√(R² − R²/4) = √3 R.
        let w = indentation_width(r, 0.5 * r);
        assert!((w - 3.0_f64.sqrt() * r).abs() < 1e-15, "w = {w:e}, expected {:e}", 3.0_f64.sqrt() * r);
    }

    #[test]
    fn rigid_plastic_depth_balances_the_energy() {
        let (m, r, v, pd) = (1.623e-9, 50e-6, 55.0, 3.42e9);
        let y = rigid_plastic_depth(m, r, v, pd);
        let work = pd * PI * r * y * y; // ∫ p_d π 2R y' dy'
        assert!((work - 0.5 * m * v * v).abs() < 1e-12 * work, "work {work:e} vs KE {:e}", 0.5 * m * v * v);
    }
}
