//! Isotropic linear elasticity: the two moduli the stress update needs.
//!
//! Source: standard isotropic relations (e.g. Timoshenko & Goodier); the study
//! (Leguizamón et al. 2016, §2) gives `a = √(E / (3ρ₀(1 − 2ν)))`, i.e. `K = E / (3(1 − 2ν))`.

/// Isotropic elastic constants of a material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Elastic {
    /// Young's modulus E (Pa), > 0.
    pub youngs_modulus: f64,
    /// Poisson's ratio ν (–), in (−1, 0.5).
    pub poisson_ratio: f64,
}

impl Elastic {
    /// Shear modulus `G = E / (2(1 + ν))` (Pa).
    #[inline]
    pub fn shear_modulus(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// Bulk modulus `K = E / (3(1 − 2ν))` (Pa).
    #[inline]
    pub fn bulk_modulus(&self) -> f64 {
        self.youngs_modulus / (3.0 * (1.0 - 2.0 * self.poisson_ratio))
    }

    /// P-wave (constrained, uniaxial-strain) modulus `M = K + 4G/3 = λ + 2G` (Pa).
    #[inline]
    pub fn p_wave_modulus(&self) -> f64 {
        self.bulk_modulus() + 4.0 / 3.0 * self.shear_modulus()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table 2 of the study: E = 120 GPa, ν = 0.31. `values.txt` (closed-form reference):
    /// G = 45.8015 GPa, K = 105.2632 GPa, M = 166.3319 GPa (printed to 0.1 MPa, so the
    /// tolerance is half of the last printed digit, 0.05 MPa).
    #[test]
    fn moduli_of_table_2_match_values_txt() {
        let e = Elastic { youngs_modulus: 120.0e9, poisson_ratio: 0.31 };
        for (got, want, what) in [
            (e.shear_modulus(), 45.8015e9, "G"),
            (e.bulk_modulus(), 105.2632e9, "K"),
            (e.p_wave_modulus(), 166.3319e9, "M"),
        ] {
            assert!((got - want).abs() <= 0.05e6, "{what}: measured {got}, expected {want} ± 0.05 MPa");
        }
    }
}
