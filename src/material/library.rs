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
//! checked against the schema (the file's own keys here, each model's table in the model's
//! file, [`super::table::ModelTable`]), so errors carry the dotted key
//! (`johnson-cook.damage.d3`); (3) serde builds the typed values and the range checks run,
//! for every model table the file has, and the selected model is built from its table. Every error is an [`InputError`] (exit code 2); nothing panics.

use super::elastic::Elastic;
use super::table::{positive, Kind, Spec};
use super::{Material, ModelName, ReturnMapTolerance};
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
    let file: MaterialFile = toml::Value::Table(table.clone())
        .try_into()
        .map_err(|e: toml::de::Error| err("(material)", e.message().trim().to_string()))?;
    build(&table, &file, model).map_err(|(k, r)| err(&k, r))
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

/// The file's own keys; each model's table (named by [`ModelName::as_str`]) follows them, its
/// schema in the model's file ([`ModelName::table`]).
const TOP: Spec = &[
    ("name", Kind::Text, true),
    ("density", Kind::Number, true),
    ("youngs_modulus", Kind::Number, true),
    ("poisson_ratio", Kind::Number, true),
];

/// The kind of `key` in the table at `path` (`""`: the file), `None` for a key the schema
/// does not have; `Err` for a path that is not a table of the schema.
fn kind_of(path: &str, key: &str) -> Result<Option<Kind>, ()> {
    if path.is_empty() {
        let top = TOP.iter().find(|(k, _, _)| *k == key).map(|(_, kind, _)| *kind);
        return Ok(top.or_else(|| ModelName::parse(key).map(|_| Kind::Table)));
    }
    let spec = model_spec(path).ok_or(())?;
    Ok(spec.iter().find(|(k, _, _)| *k == key).map(|(_, kind, _)| *kind))
}

/// The spec of a model's table or sub-table at `path` (`"johnson-cook"`, `"johnson-cook.damage"`).
fn model_spec(path: &str) -> Option<Spec> {
    let (model, sub) = path.split_once('.').unwrap_or((path, ""));
    ModelName::parse(model)?.table().spec(sub)
}

/// The keys of the table at `path`, in schema order (for "expected one of").
fn key_names(path: &str) -> Vec<&'static str> {
    if path.is_empty() {
        TOP.iter().map(|(k, _, _)| *k).chain(ModelName::ALL.iter().map(|m| m.as_str())).collect()
    } else {
        model_spec(path).map_or_else(Vec::new, |spec| spec.iter().map(|(k, _, _)| *k).collect())
    }
}

/// The required keys of the table at `path`.
fn required(path: &str) -> Vec<&'static str> {
    let spec = if path.is_empty() { Some(TOP) } else { model_spec(path) };
    spec.map_or_else(Vec::new, |spec| spec.iter().filter(|(_, _, r)| *r).map(|(k, _, _)| *k).collect())
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

fn lookup(path: &str, key: &str) -> Result<Kind, (String, String)> {
    let kind = kind_of(path, key).map_err(|()| (path.to_string(), "not a table of the material schema".to_string()))?;
    kind.ok_or_else(|| (join(path, key), format!("unknown key (expected one of: {})", key_names(path).join(", "))))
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
    for key in required(path) {
        if !table.contains_key(key) {
            return Err((join(path, key), "missing".to_string()));
        }
    }
    Ok(())
}

// ---------------------------------------------------------------- typed file

/// The file's own values (the model tables are read by their models, [`build`]).
#[derive(Deserialize)]
struct MaterialFile {
    name: String,
    density: f64,
    youngs_modulus: f64,
    poisson_ratio: f64,
}

fn validate(f: &MaterialFile) -> Result<(), (String, String)> {
    if f.name.trim().is_empty() {
        return Err(("name".into(), "must not be empty".into()));
    }
    positive("density", f.density)?;
    positive("youngs_modulus", f.youngs_modulus)?;
    if !(f.poisson_ratio > -1.0 && f.poisson_ratio < 0.5) {
        return Err(("poisson_ratio".into(), format!("must be in (-1, 0.5), got {}", f.poisson_ratio)));
    }
    Ok(())
}

/// A model's error with its key made absolute (`"damage.d3"` → `"johnson-cook.damage.d3"`).
fn in_model(model: ModelName, (key, reason): (String, String)) -> (String, String) {
    (join(model.as_str(), &key).trim_end_matches('.').to_string(), reason)
}

/// Checks the file's values and every model table it has (in the study's order), then builds
/// the material of `model` from its table.
fn build(table: &toml::Table, f: &MaterialFile, model: ModelName) -> Result<Material, (String, String)> {
    validate(f)?;
    for m in ModelName::ALL {
        if let Some(t) = table.get(m.as_str()) {
            (m.table().check)(t).map_err(|e| in_model(m, e))?;
        }
    }
    let present: Vec<String> =
        ModelName::ALL.iter().filter(|m| table.contains_key(m.as_str())).map(|m| format!("[{m}]")).collect();
    let own = table.get(model.as_str()).ok_or_else(|| {
        let present = if present.is_empty() { "none".to_string() } else { present.join(", ") };
        (
            model.as_str().to_string(),
            format!("no [{model}] table in this material file (model tables present: {present})"),
        )
    })?;
    let (strength, damage) = (model.table().build)(own).map_err(|e| in_model(model, e))?;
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
    use crate::material::{Damage, DamageModel, FlowStress};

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
        for m in ModelName::ALL {
            assert!(matches!(kind_of("", m.as_str()), Ok(Some(Kind::Table))), "{m}: not a table of the file");
            assert!(model_spec(m.as_str()).is_some(), "{m}: no schema for its table");
            assert_eq!(ModelName::parse(m.as_str()), Some(m));
        }
        assert!(key_names("").ends_with(&ModelName::ALL.map(|m| m.as_str())));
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
