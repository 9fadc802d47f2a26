//! Johnson-Cook strength without thermal softening,
//! `σ_y = (A + B ε̄ᵖⁿ)(1 + C ln ε̇*)`, `ε̇* = max(ε̄̇ᵖ/ε̇₀, 1)`.
//!
//! Leguizamón et al. 2016, Table 1 ("J-C", the study calls C "p"), Ti-6Al-4V Table 2:
//! A 1098 MPa, B 1092 MPa, n 0.93, C 0.014, ε̇₀ = 1.0 1/s. The rate is the plastic rate
//! ε̄̇ᵖ = Δε̄ᵖ/Δt (`method.md` §4.3). The clamp of the ratio at 1 is that of LAMMPS
//! `smd_material_models.cpp` (`epdot_ratio`), see `architecture.md` B3.2.

use super::{power_law_hardening, power_law_hardening_slope, FlowStress, Strength};
use crate::material::damage::{JohnsonCookDamage, TriaxialityConvention, MIN_FAILURE_STRAIN};
use crate::material::table::{non_negative, positive, typed, Kind, ModelTable, TableError};
use crate::material::Damage;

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

/// The `[johnson-cook]` table of a material file: `a`, `b` (Pa), `n`, `c` (–),
/// `reference_rate` (1/s), and its `[johnson-cook.damage]` table (needed when the model is
/// selected): `d1`…`d4` (–), the optional `triaxiality` convention of D3 and
/// `min_failure_strain` (–, default [`MIN_FAILURE_STRAIN`]).
pub(crate) const TABLE: ModelTable = ModelTable {
    schema: &[
        (
            "",
            &[
                ("a", Kind::Number, true),
                ("b", Kind::Number, true),
                ("n", Kind::Number, true),
                ("c", Kind::Number, true),
                ("reference_rate", Kind::Number, true),
                ("damage", Kind::Table, false),
            ],
        ),
        (
            "damage",
            &[
                ("d1", Kind::Number, true),
                ("d2", Kind::Number, true),
                ("d3", Kind::Number, true),
                ("d4", Kind::Number, true),
                ("triaxiality", Kind::Choice(&["pressure-over-von-mises", "mean-stress-over-von-mises"]), false),
                ("min_failure_strain", Kind::Number, false),
            ],
        ),
    ],
    check: |t| checked(t).map(|_| ()),
    build: |t| {
        let t = checked(t)?;
        let d = t.damage.as_ref().ok_or_else(|| {
            ("damage".to_string(), "missing table (the J-C model needs its failure strain)".to_string())
        })?;
        Ok((
            Strength::JohnsonCook(JohnsonCook { a: t.a, b: t.b, n: t.n, c: t.c, reference_rate: t.reference_rate }),
            Damage::JohnsonCook(JohnsonCookDamage {
                d1: d.d1,
                d2: d.d2,
                d3: d.triaxiality.d3_in_study_convention(d.d3),
                d4: d.d4,
                reference_rate: t.reference_rate,
                min_failure_strain: d.min_failure_strain,
            }),
        ))
    },
};

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Table {
    a: f64,
    b: f64,
    n: f64,
    c: f64,
    reference_rate: f64,
    damage: Option<DamageTable>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct DamageTable {
    d1: f64,
    d2: f64,
    d3: f64,
    d4: f64,
    #[serde(default)]
    triaxiality: TriaxialityConvention,
    #[serde(default = "default_min_failure_strain")]
    min_failure_strain: f64,
}

fn default_min_failure_strain() -> f64 {
    MIN_FAILURE_STRAIN
}

fn checked(t: &toml::Value) -> Result<Table, TableError> {
    let t: Table = typed(t)?;
    positive("a", t.a)?;
    non_negative("b", t.b)?;
    positive("n", t.n)?;
    non_negative("c", t.c)?;
    positive("reference_rate", t.reference_rate)?;
    if let Some(d) = &t.damage {
        if !(d.min_failure_strain >= MIN_FAILURE_STRAIN && d.min_failure_strain < 1.0) {
            return Err((
                "damage.min_failure_strain".into(),
                format!("must be in [1e-6, 1), got {}", d.min_failure_strain),
            ));
        }
    }
    Ok(t)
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
