//! Constants of the correlations, read from a TOML file (`correlations/ti64-sic.toml` by
//! default, embedded in the binary as [`DEFAULT_CONSTANTS_TOML`]).
//!
//! Sections `[target]`, `[erodent]`, `[finnie]`, `[bitter]`, `[semi_empirical]`, `[dong]`; every
//! key is required, unknown keys are rejected (serde `deny_unknown_fields`), and every value is
//! range-checked. Problems are [`InputError`]s naming the file and the dotted key
//! (`finnie.k: must be > 0, got -1`), which the CLI reports with exit code 2.
#![deny(clippy::unwrap_used, clippy::expect_used)]

use super::bitter::BitterConstants;
use super::dong::DongConstants;
use super::finnie::FinnieConstants;
use super::semi_empirical::SemiEmpiricalConstants;
use crate::case::{one_line, parse_table, read_input_file};
use crate::error::InputError;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The default constants file (Ti-6Al-4V target, SiC erodent), embedded at compile time.
pub const DEFAULT_CONSTANTS_TOML: &str = include_str!("../../correlations/ti64-sic.toml");

/// File name shown in errors for the embedded default constants.
pub const DEFAULT_CONSTANTS_LABEL: &str = "correlations/ti64-sic.toml (built in)";

/// `[target]`: the eroded material.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetConstants {
    /// ρ_t: target density (kg/m³), > 0; converts removed volumes into masses.
    pub density: f64,
    /// E_t: target Young's modulus (Pa), > 0; enters E* of Bitter's K and K₁.
    pub youngs_modulus: f64,
    /// ν_t: target Poisson's ratio (–), in (0, 0.5).
    pub poisson_ratio: f64,
}

/// `[erodent]`: the impacting sphere (defaults of `--diameter` / `--density`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ErodentConstants {
    /// Sphere diameter (m), > 0.
    pub diameter: f64,
    /// Sphere density (kg/m³), > 0.
    pub density: f64,
    /// Rigid sphere: E* = E_t/(1 − ν_t²); otherwise the sphere's E and ν enter E*.
    pub rigid: bool,
    /// Sphere Young's modulus (Pa), > 0 (used when not rigid).
    pub youngs_modulus: f64,
    /// Sphere Poisson's ratio (–), in (0, 0.5) (used when not rigid).
    pub poisson_ratio: f64,
}

/// All constants of the correlations (one TOML file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Constants {
    /// `[target]`.
    pub target: TargetConstants,
    /// `[erodent]`.
    pub erodent: ErodentConstants,
    /// `[finnie]`, see [`super::finnie`].
    pub finnie: FinnieConstants,
    /// `[bitter]`, see [`super::bitter`].
    pub bitter: BitterConstants,
    /// `[semi_empirical]`, see [`super::semi_empirical`].
    pub semi_empirical: SemiEmpiricalConstants,
    /// `[dong]`, see [`super::dong`].
    pub dong: DongConstants,
}

impl Constants {
    /// The embedded default constants ([`DEFAULT_CONSTANTS_TOML`]).
    pub fn builtin() -> Result<Self, InputError> {
        parse_constants_str(DEFAULT_CONSTANTS_TOML, DEFAULT_CONSTANTS_LABEL)
    }

    /// Contact modulus E* (Pa) of the erodent on the target, [`super::contact_modulus`].
    pub fn contact_modulus(&self) -> f64 {
        let t = (self.target.youngs_modulus, self.target.poisson_ratio);
        let e = (!self.erodent.rigid).then_some((self.erodent.youngs_modulus, self.erodent.poisson_ratio));
        super::contact_modulus(t, e)
    }

    /// Checks every value's range; the error names `file_label` and the dotted key.
    pub fn validate(&self, file_label: &str) -> Result<(), InputError> {
        type Check = (&'static str, f64, Rule);
        let t = &self.target;
        let e = &self.erodent;
        let f = &self.finnie;
        let b = &self.bitter;
        let s = &self.semi_empirical;
        let d = &self.dong;
        let checks: [Check; 26] = [
            ("target.density", t.density, Rule::Positive),
            ("target.youngs_modulus", t.youngs_modulus, Rule::Positive),
            ("target.poisson_ratio", t.poisson_ratio, Rule::Poisson),
            ("erodent.diameter", e.diameter, Rule::Positive),
            ("erodent.density", e.density, Rule::Positive),
            ("erodent.youngs_modulus", e.youngs_modulus, Rule::Positive),
            ("erodent.poisson_ratio", e.poisson_ratio, Rule::Poisson),
            ("finnie.k", f.k, Rule::Positive),
            ("finnie.psi", f.psi, Rule::Positive),
            ("finnie.c", f.c, Rule::Fraction),
            ("finnie.flow_pressure", f.flow_pressure, Rule::Positive),
            ("bitter.elastic_load_limit", b.elastic_load_limit, Rule::Positive),
            ("bitter.deformation_wear_factor", b.deformation_wear_factor, Rule::Positive),
            ("bitter.cutting_wear_factor", b.cutting_wear_factor, Rule::Positive),
            ("semi_empirical.elastic_limit_velocity", s.elastic_limit_velocity, Rule::NonNegative),
            ("semi_empirical.deformation_wear_factor", s.deformation_wear_factor, Rule::Positive),
            ("semi_empirical.cutting_efficiency", s.cutting_efficiency, Rule::NonNegative),
            ("semi_empirical.projected_area_ratio", s.projected_area_ratio, Rule::Positive),
            ("dong.cutting_exponent", d.cutting_exponent, Rule::Fraction),
            ("dong.cutting_efficiency", d.cutting_efficiency, Rule::NonNegative),
            ("dong.cutting_pressure", d.cutting_pressure, Rule::Positive),
            ("dong.dynamic_hardness", d.dynamic_hardness, Rule::Positive),
            ("dong.fatigue_ductility", d.fatigue_ductility, Rule::Positive),
            ("dong.fatigue_exponent", d.fatigue_exponent, Rule::Positive),
            ("dong.tabor_coefficient", d.tabor_coefficient, Rule::Positive),
            ("dong.deformation_fraction", d.deformation_fraction, Rule::NonNegative),
        ];
        for (key, value, rule) in checks {
            rule.check(value).map_err(|reason| InputError::new(file_label, key, reason))?;
        }
        Ok(())
    }
}

/// Range rules of the constants.
#[derive(Debug, Clone, Copy)]
enum Rule {
    Positive,
    NonNegative,
    Fraction,
    Poisson,
}

impl Rule {
    fn check(self, v: f64) -> Result<(), String> {
        let (ok, rule) = match self {
            Rule::Positive => (v > 0.0, "must be > 0"),
            Rule::NonNegative => (v >= 0.0, "must be ≥ 0"),
            Rule::Fraction => (v > 0.0 && v <= 1.0, "must be in (0, 1]"),
            Rule::Poisson => (v > 0.0 && v < 0.5, "must be in (0, 0.5)"),
        };
        if !v.is_finite() {
            return Err(format!("must be finite, got {v}"));
        }
        if ok {
            Ok(())
        } else {
            Err(format!("{rule}, got {v}"))
        }
    }
}

/// Parses and validates constants from TOML text; `file_label` is the file named in errors.
///
/// Errors: syntax as `file: line L, column C: message`; unknown, missing or mistyped keys as
/// `file: section.key: message`; out-of-range values as `file: section.key: must be …, got …`.
pub fn parse_constants_str(text: &str, file_label: &str) -> Result<Constants, InputError> {
    let table = parse_table(text, file_label)?;
    let constants: Constants = toml::Value::Table(table).try_into().map_err(|e: toml::de::Error| {
        let message = one_line(e.message());
        let mut key = crate::case::error_key_path(&e).unwrap_or_default();
        // Unknown and missing fields are reported on their section: append the field's name.
        for prefix in ["unknown field `", "missing field `"] {
            if let Some(field) = message.strip_prefix(prefix).and_then(|r| r.split('`').next()) {
                key = if key.is_empty() { field.to_owned() } else { format!("{key}.{field}") };
            }
        }
        if key.is_empty() {
            key = "constants".to_owned();
        }
        InputError::new(file_label, key, message)
    })?;
    constants.validate(file_label)?;
    Ok(constants)
}

/// Reads, parses and validates a constants file; errors name `path` as the file.
pub fn load_constants(path: &Path) -> Result<Constants, InputError> {
    let label = path.display().to_string();
    let text = read_input_file(path, &label)?;
    parse_constants_str(&text, &label)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_constants_parse_and_validate() {
        let c = Constants::builtin();
        assert!(c.is_ok(), "{c:?}");
    }

    fn error_for(edit: impl Fn(&str) -> String) -> InputError {
        match parse_constants_str(&edit(DEFAULT_CONSTANTS_TOML), "x.toml") {
            Ok(_) => panic!("accepted an invalid file"),
            Err(e) => e,
        }
    }

    #[test]
    fn unknown_missing_mistyped_and_out_of_range_keys_are_named() {
        let e = error_for(|t| t.replace("psi = 2.0", "psi = 2.0\nkk = 1.0"));
        assert_eq!((e.file.as_str(), e.key.as_str()), ("x.toml", "finnie.kk"), "{e}");
        let e = error_for(|t| t.replace("psi = 2.0", ""));
        assert_eq!(e.key, "finnie.psi", "{e}");
        let e = error_for(|t| t.replace("psi = 2.0", "psi = \"two\""));
        assert_eq!(e.key, "finnie.psi", "{e}");
        let e = error_for(|t| t.replace("k = 2.0 ", "k = -1.0 "));
        assert_eq!(e.key, "finnie.k", "{e}");
        assert!(e.reason.contains("must be > 0, got -1"), "{e}");
        let e = error_for(|t| t.replace("[dong]", "[dongg]"));
        assert!(e.key.starts_with("dong"), "{e}");
        let e = error_for(|t| format!("{t}\n[["));
        assert!(e.key.starts_with("line "), "{e}");
    }
}
