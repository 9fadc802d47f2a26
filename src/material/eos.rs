//! Equation of state of the reference study: linear in density.
//!
//! `p = a² (ρ − ρ₀)` with `a² = K/ρ₀ = E / (3ρ₀(1 − 2ν))` (Leguizamón et al. 2016, §2;
//! `method.md` §4.2). Pressure is positive in compression.

/// Pressure of the linear EOS, `p = a² (ρ − ρ₀)` (Pa).
///
/// `density` ρ and `density0` ρ₀ in kg/m³, `bulk_sound_speed_sq` a² in m²/s².
/// First-order accurate in the volumetric strain: with ρ = ρ₀ e^{−ε_v} it gives
/// `p = −K ε_v + K ε_v²/2 + O(ε_v³)`, while small-strain closed forms use `p = −K ε_v`.
#[inline]
pub fn linear_pressure(density: f64, density0: f64, bulk_sound_speed_sq: f64) -> f64 {
    bulk_sound_speed_sq * (density - density0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_pressure_is_zero_at_reference_density_and_positive_in_compression() {
        let (rho0, a2) = (4428.0, 4875.7f64.powi(2));
        assert_eq!(linear_pressure(rho0, rho0, a2), 0.0);
        let p = linear_pressure(rho0 * 1.01, rho0, a2);
        let want = a2 * rho0 * 0.01;
        assert!(p > 0.0 && ((p - want) / want).abs() < 1e-12, "p = {p}, expected {want} (rel 1e-12)");
    }
}
