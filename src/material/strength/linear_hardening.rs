//! Linear isotropic hardening, `σ_y = A + B ε̄ᵖ` (rate independent).
//!
//! Leguizamón et al. 2016, Table 1 ("L-H"); Ti-6Al-4V values in Table 2 (A 1098 MPa,
//! B 1092 MPa). `g(Δ)` of the return map is then exactly linear, so Newton from Δ = 0
//! converges in one iteration.

use super::{FlowStress, Strength};
use crate::material::table::{non_negative, positive, typed, Kind::Number, ModelTable, TableError};
use crate::material::Damage;

/// Linear-hardening flow stress parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearHardening {
    /// Initial yield stress A (Pa), > 0.
    pub a: f64,
    /// Hardening modulus B = dσ_y/dε̄ᵖ (Pa), ≥ 0.
    pub b: f64,
}

impl FlowStress for LinearHardening {
    /// `σ_y = A + B ε̄ᵖ` (Pa); the rate is ignored.
    #[inline]
    fn flow_stress(&self, eqps: f64, _eqps_rate: f64) -> f64 {
        self.a + self.b * eqps
    }

    /// `dσ_y/dΔ = B` (Pa).
    #[inline]
    fn flow_stress_slope(&self, _eqps: f64, _d_eqps: f64, _dt: f64) -> f64 {
        self.b
    }
}

/// The `[linear-hardening]` table of a material file: `a`, `b` (Pa) and the damage model's
/// `failure_strain` (the largest equivalent plastic strain, –).
pub(crate) const TABLE: ModelTable = ModelTable {
    schema: &[("", &[("a", Number, true), ("b", Number, true), ("failure_strain", Number, true)])],
    check: |t| checked(t).map(|_| ()),
    build: |t| {
        let t = checked(t)?;
        Ok((
            Strength::LinearHardening(LinearHardening { a: t.a, b: t.b }),
            Damage::MaxPlasticStrain { failure_strain: t.failure_strain },
        ))
    },
};

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Table {
    a: f64,
    b: f64,
    failure_strain: f64,
}

fn checked(t: &toml::Value) -> Result<Table, TableError> {
    let t: Table = typed(t)?;
    positive("a", t.a)?;
    non_negative("b", t.b)?;
    positive("failure_strain", t.failure_strain)?;
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_hardening_flow_stress_is_a_plus_b_eqps() {
        let m = LinearHardening { a: 1098e6, b: 1092e6 };
        let got = m.flow_stress(0.1, 1e6);
        let want = 1098e6 + 109.2e6;
        assert!((got - want).abs() <= 1e-15 * want, "measured {got}, expected {want}");
        assert_eq!(m.flow_stress_slope(0.3, 0.01, 1e-9), 1092e6);
    }
}
