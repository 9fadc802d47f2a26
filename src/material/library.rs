//! Material files: parsing, case overrides, validation, and the embedded shipped files.
//!
//! Layout (`architecture.md` B6, `contracts.md` "Case and material files"): top-level
//! `name`, `density` (kg/m³), `youngs_modulus` (Pa), `poisson_ratio` (–); then one table
//! per model, `[linear-hardening]` (a, b, failure_strain), `[cowper-symonds]` (a, b, n, p,
//! r, failure_strain, rate), `[johnson-cook]` (a, b, n, c, reference_rate) and
//! `[johnson-cook.damage]` (d1, d2, d3, d4, triaxiality). Unknown keys are errors.
//!
//! Loading is three steps: (1) TOML syntax (errors located as `line L, column C`);
//! (2) overrides merged into the parsed table, then every key, type and required key is
//! checked against the schema below, so errors carry the dotted key
//! (`johnson-cook.damage.d3`); (3) serde (`deny_unknown_fields`) builds the typed file and
//! the range checks run. Every error is an [`InputError`] (exit code 2); nothing panics.

use super::elastic::Elastic;
use super::{
    CowperSymonds, Damage, JohnsonCook, JohnsonCookDamage, LinearHardening, Material, ModelName, ReturnMapTolerance,
    StrainRateMeasure, Strength, TriaxialityConvention,
};
use crate::error::InputError;
use serde::Deserialize;
use std::path::Path;

/// Shipped Ti-6Al-4V file (Leguizamón et al. 2016, Table 2).
const TI_6AL_4V: &str = include_str!("../../materials/ti-6al-4v.toml");
/// Shipped SiC file (elastic constants only).
const SIC: &str = include_str!("../../materials/sic.toml");

/// Embedded copy of a shipped material file by stem (`"ti-6al-4v"`, `"sic"`), so the
/// binary works from any folder; `None` for an unknown stem.
pub fn embedded_material(stem: &str) -> Option<&'static str> {
    match stem {
        "ti-6al-4v" => Some(TI_6AL_4V),
        "sic" => Some(SIC),
        _ => None,
    }
}

/// Loads `path` (a material TOML), applies the case's overrides (a nested table such as
/// `{"johnson-cook": {"damage": {"d3": 1.2}}}`), builds the material for `model`,
/// validates it. Errors name the file and the dotted key (`johnson-cook.damage.d3`).
pub fn load_material(path: &Path, model: ModelName, overrides: &toml::Table) -> Result<Material, InputError> {
    let label = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError::new(label.clone(), "(file)", format!("cannot read material file: {e}")))?;
    load_material_str(&text, &label, model, overrides)
}

/// As [`load_material`], from the file's text; `file_label` names it in errors.
pub fn load_material_str(
    text: &str,
    file_label: &str,
    model: ModelName,
    overrides: &toml::Table,
) -> Result<Material, InputError> {
    let err = |key: &str, reason: String| InputError::new(file_label, key, reason);
    let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
        let key = match e.span() {
            Some(span) => line_column(text, span.start),
            None => "(syntax)".to_string(),
        };
        err(&key, format!("TOML syntax error: {}", e.message().trim()))
    })?;
    merge_overrides(&mut table, overrides, "").map_err(|(k, r)| err(&k, r))?;
    check_schema(&table, "").map_err(|(k, r)| err(&k, r))?;
    let file: MaterialFile = toml::Value::Table(table)
        .try_into()
        .map_err(|e: toml::de::Error| err("(material)", e.message().trim().to_string()))?;
    build(&file, model).map_err(|(k, r)| err(&k, r))
}

/// `line L, column C` (1-based; column counted in characters) of byte offset `at`.
fn line_column(text: &str, at: usize) -> String {
    let at = at.min(text.len());
    let before = text.get(..at).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    format!("line {line}, column {col}")
}

// ---------------------------------------------------------------- schema

#[derive(Clone, Copy, Debug)]
enum Kind {
    Number,
    Text,
    Choice(&'static [&'static str]),
    Table,
}

/// (key, kind, required)
type Spec = &'static [(&'static str, Kind, bool)];

const RATE_CHOICES: &[&str] = &["plastic", "total"];
const TRIAXIALITY_CHOICES: &[&str] = &["pressure-over-von-mises", "mean-stress-over-von-mises"];

fn schema(path: &str) -> Option<Spec> {
    use Kind::*;
    Some(match path {
        "" => &[
            ("name", Text, true),
            ("density", Number, true),
            ("youngs_modulus", Number, true),
            ("poisson_ratio", Number, true),
            ("linear-hardening", Table, false),
            ("cowper-symonds", Table, false),
            ("johnson-cook", Table, false),
        ],
        "linear-hardening" => &[("a", Number, true), ("b", Number, true), ("failure_strain", Number, true)],
        "cowper-symonds" => &[
            ("a", Number, true),
            ("b", Number, true),
            ("n", Number, true),
            ("p", Number, true),
            ("r", Number, true),
            ("failure_strain", Number, true),
            ("rate", Choice(RATE_CHOICES), false),
        ],
        "johnson-cook" => &[
            ("a", Number, true),
            ("b", Number, true),
            ("n", Number, true),
            ("c", Number, true),
            ("reference_rate", Number, true),
            ("damage", Table, false),
        ],
        "johnson-cook.damage" => &[
            ("d1", Number, true),
            ("d2", Number, true),
            ("d3", Number, true),
            ("d4", Number, true),
            ("triaxiality", Choice(TRIAXIALITY_CHOICES), false),
            ("min_failure_strain", Number, false),
        ],
        _ => return None,
    })
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

fn lookup(path: &str, key: &str) -> Result<Kind, (String, String)> {
    let spec = schema(path).ok_or_else(|| (path.to_string(), "not a table of the material schema".to_string()))?;
    spec.iter().find(|(k, _, _)| *k == key).map(|(_, kind, _)| *kind).ok_or_else(|| {
        let names: Vec<&str> = spec.iter().map(|(k, _, _)| *k).collect();
        (join(path, key), format!("unknown key (expected one of: {})", names.join(", ")))
    })
}

fn type_name(v: &toml::Value) -> &'static str {
    v.type_str()
}

/// Merges `over` into `base`; every override key must be a key of the material schema.
fn merge_overrides(base: &mut toml::Table, over: &toml::Table, path: &str) -> Result<(), (String, String)> {
    for (key, value) in over {
        let full = join(path, key);
        match (lookup(path, key)?, value) {
            (Kind::Table, toml::Value::Table(sub)) => {
                let entry = base.entry(key.clone()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
                if !entry.is_table() {
                    *entry = toml::Value::Table(toml::Table::new());
                }
                if let toml::Value::Table(t) = entry {
                    merge_overrides(t, sub, &full)?;
                }
            }
            (Kind::Table, v) => return Err((full, format!("override must be a table, got a {}", type_name(v)))),
            (_, toml::Value::Table(_)) => return Err((full, "override must be a value, got a table".to_string())),
            (_, v) => {
                base.insert(key.clone(), v.clone());
            }
        }
    }
    Ok(())
}

/// Checks keys, types, finiteness, choices and required keys of `table` at `path`.
fn check_schema(table: &toml::Table, path: &str) -> Result<(), (String, String)> {
    for (key, value) in table {
        let full = join(path, key);
        match (lookup(path, key)?, value) {
            (Kind::Number, toml::Value::Integer(_)) => {}
            (Kind::Number, toml::Value::Float(f)) if f.is_finite() => {}
            (Kind::Number, toml::Value::Float(f)) => return Err((full, format!("must be a finite number, got {f}"))),
            (Kind::Text, toml::Value::String(_)) => {}
            (Kind::Choice(choices), toml::Value::String(s)) => {
                if !choices.contains(&s.as_str()) {
                    let list: Vec<String> = choices.iter().map(|c| format!("\"{c}\"")).collect();
                    return Err((full, format!("must be one of {}, got {s:?}", list.join(", "))));
                }
            }
            (Kind::Table, toml::Value::Table(sub)) => check_schema(sub, &full)?,
            (kind, v) => {
                let want = match kind {
                    Kind::Number => "a number",
                    Kind::Text | Kind::Choice(_) => "a string",
                    Kind::Table => "a table",
                };
                return Err((full, format!("must be {want}, got a {}", type_name(v))));
            }
        }
    }
    if let Some(spec) = schema(path) {
        for (key, _, required) in spec {
            if *required && !table.contains_key(*key) {
                return Err((join(path, key), "missing".to_string()));
            }
        }
    }
    Ok(())
}

// ---------------------------------------------------------------- typed file

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MaterialFile {
    name: String,
    density: f64,
    youngs_modulus: f64,
    poisson_ratio: f64,
    #[serde(rename = "linear-hardening")]
    linear_hardening: Option<LinearHardeningTable>,
    #[serde(rename = "cowper-symonds")]
    cowper_symonds: Option<CowperSymondsTable>,
    #[serde(rename = "johnson-cook")]
    johnson_cook: Option<JohnsonCookTable>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LinearHardeningTable {
    a: f64,
    b: f64,
    failure_strain: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CowperSymondsTable {
    a: f64,
    b: f64,
    n: f64,
    p: f64,
    r: f64,
    failure_strain: f64,
    #[serde(default)]
    rate: StrainRateMeasure,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JohnsonCookTable {
    a: f64,
    b: f64,
    n: f64,
    c: f64,
    reference_rate: f64,
    damage: Option<JohnsonCookDamageTable>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JohnsonCookDamageTable {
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
    crate::material::damage::MIN_FAILURE_STRAIN
}

// ---------------------------------------------------------------- validation

type Check = Result<(), (String, String)>;

fn positive(key: &str, v: f64) -> Check {
    if v > 0.0 {
        Ok(())
    } else {
        Err((key.to_string(), format!("must be > 0, got {v}")))
    }
}

fn non_negative(key: &str, v: f64) -> Check {
    if v >= 0.0 {
        Ok(())
    } else {
        Err((key.to_string(), format!("must be ≥ 0, got {v}")))
    }
}

fn validate(f: &MaterialFile) -> Check {
    if f.name.trim().is_empty() {
        return Err(("name".into(), "must not be empty".into()));
    }
    positive("density", f.density)?;
    positive("youngs_modulus", f.youngs_modulus)?;
    if !(f.poisson_ratio > -1.0 && f.poisson_ratio < 0.5) {
        return Err(("poisson_ratio".into(), format!("must be in (-1, 0.5), got {}", f.poisson_ratio)));
    }
    if let Some(t) = &f.linear_hardening {
        positive("linear-hardening.a", t.a)?;
        non_negative("linear-hardening.b", t.b)?;
        positive("linear-hardening.failure_strain", t.failure_strain)?;
    }
    if let Some(t) = &f.cowper_symonds {
        positive("cowper-symonds.a", t.a)?;
        non_negative("cowper-symonds.b", t.b)?;
        positive("cowper-symonds.n", t.n)?;
        positive("cowper-symonds.p", t.p)?;
        positive("cowper-symonds.r", t.r)?;
        positive("cowper-symonds.failure_strain", t.failure_strain)?;
    }
    if let Some(t) = &f.johnson_cook {
        positive("johnson-cook.a", t.a)?;
        non_negative("johnson-cook.b", t.b)?;
        positive("johnson-cook.n", t.n)?;
        // C < 0 would make σ_y fall with rate, breaking the monotone return map.
        non_negative("johnson-cook.c", t.c)?;
        positive("johnson-cook.reference_rate", t.reference_rate)?;
        if let Some(d) = &t.damage {
            if !(d.min_failure_strain >= crate::material::damage::MIN_FAILURE_STRAIN && d.min_failure_strain < 1.0) {
                return Err((
                    "johnson-cook.damage.min_failure_strain".into(),
                    format!("must be in [1e-6, 1), got {}", d.min_failure_strain),
                ));
            }
        }
    }
    Ok(())
}

fn tables_present(f: &MaterialFile) -> String {
    let mut v = Vec::new();
    if f.linear_hardening.is_some() {
        v.push("[linear-hardening]");
    }
    if f.cowper_symonds.is_some() {
        v.push("[cowper-symonds]");
    }
    if f.johnson_cook.is_some() {
        v.push("[johnson-cook]");
    }
    if v.is_empty() {
        "none".to_string()
    } else {
        v.join(", ")
    }
}

fn build(f: &MaterialFile, model: ModelName) -> Result<Material, (String, String)> {
    validate(f)?;
    let missing = || {
        (
            model.as_str().to_string(),
            format!("no [{model}] table in this material file (model tables present: {})", tables_present(f)),
        )
    };
    let (strength, damage) = match model {
        ModelName::LinearHardening => {
            let t = f.linear_hardening.as_ref().ok_or_else(missing)?;
            (
                Strength::LinearHardening(LinearHardening { a: t.a, b: t.b }),
                Damage::MaxPlasticStrain { failure_strain: t.failure_strain },
            )
        }
        ModelName::CowperSymonds => {
            let t = f.cowper_symonds.as_ref().ok_or_else(missing)?;
            (
                Strength::CowperSymonds(CowperSymonds { a: t.a, b: t.b, n: t.n, p: t.p, r: t.r, rate: t.rate }),
                Damage::MaxPlasticStrain { failure_strain: t.failure_strain },
            )
        }
        ModelName::JohnsonCook => {
            let t = f.johnson_cook.as_ref().ok_or_else(missing)?;
            let d = t.damage.as_ref().ok_or_else(|| {
                (
                    "johnson-cook.damage".to_string(),
                    "missing table (the J-C model needs its failure strain)".to_string(),
                )
            })?;
            (
                Strength::JohnsonCook(JohnsonCook { a: t.a, b: t.b, n: t.n, c: t.c, reference_rate: t.reference_rate }),
                Damage::JohnsonCook(JohnsonCookDamage {
                    d1: d.d1,
                    d2: d.d2,
                    d3: d.triaxiality.d3_in_study_convention(d.d3),
                    d4: d.d4,
                    reference_rate: t.reference_rate,
                    min_failure_strain: d.min_failure_strain,
                }),
            )
        }
    };
    Ok(Material {
        name: f.name.clone(),
        density0: f.density,
        elastic: Elastic { youngs_modulus: f.youngs_modulus, poisson_ratio: f.poisson_ratio },
        strength,
        damage,
        tolerance: ReturnMapTolerance::default(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::{DamageModel, FlowStress};

    fn ti(model: ModelName, overrides: &toml::Table) -> Result<Material, InputError> {
        load_material_str(TI_6AL_4V, "materials/ti-6al-4v.toml", model, overrides)
    }

    fn ov(text: &str) -> toml::Table {
        text.parse().expect("test override table parses")
    }

    #[test]
    fn shipped_ti_file_loads_for_all_three_models_with_table_2_values() {
        for model in ModelName::ALL {
            let m = ti(model, &toml::Table::new()).unwrap_or_else(|e| panic!("{model}: {e}"));
            assert_eq!(m.density0, 4428.0);
            assert_eq!(m.elastic, Elastic { youngs_modulus: 120e9, poisson_ratio: 0.31 });
            assert_eq!(m.strength.model_name(), model.as_str());
            assert_eq!(m.strength.flow_stress(0.0, 0.0), 1098e6, "{model}: σ_y(0, 0) must be A");
            assert!((m.damage.failure_strain(0.0, 0.0) - 0.18).abs() < 1e-15, "{model}: ε_f(0) must be 0.18");
        }
    }

    #[test]
    fn the_material_schema_has_one_table_per_model_name() {
        let top = schema("").expect("top-level schema");
        let tables: Vec<&str> = top.iter().filter(|(_, k, _)| matches!(k, Kind::Table)).map(|(n, _, _)| *n).collect();
        assert_eq!(tables, ModelName::ALL.map(|m| m.as_str()), "model tables of the schema vs ModelName::ALL");
        for m in ModelName::ALL {
            assert!(schema(m.as_str()).is_some(), "{m}: no schema for its table");
            assert_eq!(ModelName::parse(m.as_str()), Some(m));
        }
        assert_eq!(ModelName::parse("johnson_cook"), None);
    }

    #[test]
    fn shipped_sic_file_loads_elastics_but_rejects_a_strength_model() {
        for model in ModelName::ALL {
            let e = load_material_str(SIC, "materials/sic.toml", model, &toml::Table::new())
                .expect_err("SiC has no strength data");
            assert_eq!(e.file, "materials/sic.toml");
            assert_eq!(e.key, model.as_str());
            assert!(e.reason.contains("no [") && e.reason.contains("none"), "reason: {}", e.reason);
        }
    }

    #[test]
    fn override_changes_the_value() {
        let m = ti(ModelName::JohnsonCook, &ov("[johnson-cook.damage]\nd3 = 1.2\n")).expect("loads");
        match m.damage {
            Damage::JohnsonCook(d) => assert_eq!(d.d3, 1.2),
            other => panic!("expected J-C damage, got {other:?}"),
        }
        let m = ti(ModelName::LinearHardening, &ov("[linear-hardening]\na = 2.0e9\n")).expect("loads");
        assert_eq!(m.strength.flow_stress(0.0, 0.0), 2.0e9);
    }

    #[test]
    fn unknown_override_key_names_its_dotted_path() {
        let e = ti(ModelName::JohnsonCook, &ov("[johnson-cook.damage]\nd9 = 1.0\n")).expect_err("d9 is unknown");
        assert_eq!((e.file.as_str(), e.key.as_str()), ("materials/ti-6al-4v.toml", "johnson-cook.damage.d9"));
        assert!(e.reason.starts_with("unknown key"), "reason: {}", e.reason);
        let e = ti(ModelName::JohnsonCook, &ov("[johnson-cook]\ndamage = 3\n")).expect_err("damage must be a table");
        assert_eq!(e.key, "johnson-cook.damage");
    }

    #[test]
    fn unknown_key_in_file_is_rejected() {
        let text = TI_6AL_4V.replace("d4 = 0.014", "d4 = 0.014\nd5 = 3.87");
        let e = load_material_str(&text, "f.toml", ModelName::LinearHardening, &toml::Table::new())
            .expect_err("d5 unknown");
        assert_eq!(e.key, "johnson-cook.damage.d5");
    }

    #[test]
    fn bad_values_are_rejected_with_their_key() {
        let cases: &[(&str, ModelName, &str, &str)] = &[
            ("poisson_ratio = 0.5\n", ModelName::JohnsonCook, "poisson_ratio", "(-1, 0.5)"),
            ("youngs_modulus = -1.0\n", ModelName::JohnsonCook, "youngs_modulus", "> 0"),
            ("density = 0\n", ModelName::JohnsonCook, "density", "> 0"),
            ("[linear-hardening]\na = -1.0\n", ModelName::LinearHardening, "linear-hardening.a", "> 0"),
            ("[linear-hardening]\nb = -1.0\n", ModelName::LinearHardening, "linear-hardening.b", "≥ 0"),
            ("[cowper-symonds]\np = 0.0\n", ModelName::CowperSymonds, "cowper-symonds.p", "> 0"),
            ("[cowper-symonds]\nr = -120.0\n", ModelName::CowperSymonds, "cowper-symonds.r", "> 0"),
            ("[cowper-symonds]\nrate = \"elastic\"\n", ModelName::CowperSymonds, "cowper-symonds.rate", "\"plastic\""),
            ("[johnson-cook]\nn = 0.0\n", ModelName::JohnsonCook, "johnson-cook.n", "> 0"),
            ("[johnson-cook.damage]\nd3 = \"abc\"\n", ModelName::JohnsonCook, "johnson-cook.damage.d3", "number"),
            ("[johnson-cook.damage]\nd1 = nan\n", ModelName::JohnsonCook, "johnson-cook.damage.d1", "finite"),
            ("[johnson-cook]\na = inf\n", ModelName::JohnsonCook, "johnson-cook.a", "finite"),
            (
                "[linear-hardening]\nfailure_strain = 0.0\n",
                ModelName::LinearHardening,
                "linear-hardening.failure_strain",
                "> 0",
            ),
        ];
        for (text, model, key, reason) in cases {
            let e = ti(*model, &ov(text)).expect_err(text);
            assert_eq!(e.key, *key, "override {text:?}: {e}");
            assert!(e.reason.contains(reason), "override {text:?}: reason {:?} should mention {reason:?}", e.reason);
        }
    }

    #[test]
    fn missing_key_is_reported_with_its_path() {
        let text = TI_6AL_4V.replace(
            "b = 1092.0e6               # Pa — Leguizamón et al. 2016, Table 2 (B, used as the linear slope)",
            "",
        );
        let e =
            load_material_str(&text, "f.toml", ModelName::LinearHardening, &toml::Table::new()).expect_err("b missing");
        assert_eq!((e.key.as_str(), e.reason.as_str()), ("linear-hardening.b", "missing"));
    }

    #[test]
    fn toml_syntax_error_reports_line_and_column() {
        let text = "name = \"x\"\ndensity = = 3\n";
        let e = load_material_str(text, "bad.toml", ModelName::JohnsonCook, &toml::Table::new()).expect_err("syntax");
        assert_eq!(e.file, "bad.toml");
        assert!(e.key.starts_with("line 2, column "), "key {:?} should locate line 2", e.key);
        assert!(e.reason.starts_with("TOML syntax error"), "reason {:?}", e.reason);
    }

    #[test]
    fn mean_stress_convention_is_converted_to_the_study_convention() {
        let o = ov("[johnson-cook.damage]\nd3 = -0.48\ntriaxiality = \"mean-stress-over-von-mises\"\n");
        let a = ti(ModelName::JohnsonCook, &o).expect("loads");
        let b = ti(ModelName::JohnsonCook, &toml::Table::new()).expect("loads");
        assert_eq!(a.damage, b.damage, "σ_m/σ_vm with D3 = −0.48 must equal p/σ_vm with D3 = +0.48");
    }

    #[test]
    fn integer_values_are_accepted_as_numbers() {
        let m = ti(ModelName::LinearHardening, &ov("density = 4430\n")).expect("integer density");
        assert_eq!(m.density0, 4430.0);
    }

    #[test]
    fn embedded_files_are_the_shipped_files_and_unknown_stems_are_none() {
        assert_eq!(embedded_material("ti-6al-4v"), Some(TI_6AL_4V));
        assert_eq!(embedded_material("sic"), Some(SIC));
        assert_eq!(embedded_material("steel"), None);
    }
}
