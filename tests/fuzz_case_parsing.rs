//! Fuzzing of the case and material parsers with proptest.
//!
//! Inputs: random TOML documents built from the real case schema's sections and keys mixed
//! with junk keys and values of every type (NaN, ±inf, negative, huge, strings, arrays, inline
//! tables), and random truncations and byte flips of the shipped case and material files. They
//! go to `parse_case_str` (+ `validate` on what it accepts) and to `load_material_str` for every
//! model. Property: nothing panics, and every error displays as one line starting with the
//! file label (the `file: key: reason` contract). An accepted case also goes through what
//! `fvpm check` and the set-up of `fvpm run` do before building anything: the summary lines
//! (`report_lines`) and the size guard (`check_target_size`, which must refuse a target no
//! machine holds instead of letting the allocation abort). A further strategy puts hostile
//! values (1e-20, 1e6, 1e300, NaN, ±inf, 0, −1, huge integers) into one key of a shipped case.
//!
//! Default 256 cases per property so it takes seconds in the suite; `FVPM_FUZZ_CASES=N` raises
//! it (see README, "Reliability and fuzzing", for the long run).

use fvpm::case::{parse_case_str, validate, ResolvedCase};
use fvpm::cli::check::report_lines;
use fvpm::material::library::load_material_str;
use fvpm::material::ModelName;
use fvpm::run::setup::check_target_size;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::OnceLock;

const CASE_LABEL: &str = "fuzz/case.toml";
const MATERIAL_LABEL: &str = "fuzz/material.toml";

fn cases() -> u32 {
    std::env::var("FVPM_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(256)
}

fn config() -> Config {
    Config { cases: cases(), failure_persistence: None, ..Config::default() }
}

/// (section, keys) of the real case schema, from the resolved defaults.
fn schema() -> &'static Vec<(String, Vec<String>)> {
    static S: OnceLock<Vec<(String, Vec<String>)>> = OnceLock::new();
    S.get_or_init(|| {
        let table = match ResolvedCase::default().to_table() {
            Ok(t) => t,
            Err(e) => panic!("the default case does not serialise: {e}"),
        };
        let mut out: Vec<(String, Vec<String>)> =
            table.iter().filter_map(|(k, v)| v.as_table().map(|t| (k.clone(), t.keys().cloned().collect()))).collect();
        // Material overrides: the keys of the material file's tables.
        out.push(("material".into(), vec!["density".into(), "youngs_modulus".into(), "poisson_ratio".into()]));
        for (t, keys) in [
            ("material.linear-hardening", &["a", "b", "failure_strain"][..]),
            ("material.cowper-symonds", &["a", "b", "n", "p", "r", "failure_strain", "rate"][..]),
            ("material.johnson-cook", &["a", "b", "n", "c", "reference_rate"][..]),
            ("material.johnson-cook.damage", &["d1", "d2", "d3", "d4", "triaxiality"][..]),
        ] {
            out.push((t.into(), keys.iter().map(|k| k.to_string()).collect()));
        }
        out
    })
}

/// The shipped case and material files (name, text).
fn shipped() -> &'static Vec<(String, String)> {
    static S: OnceLock<Vec<(String, String)>> = OnceLock::new();
    S.get_or_init(|| {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut out = Vec::new();
        for dir in ["cases", "cases/tests", "cases/sweeps", "materials"] {
            let Ok(entries) = std::fs::read_dir(root.join(dir)) else { continue };
            let mut paths: Vec<_> = entries.flatten().map(|e| e.path()).collect();
            paths.sort();
            for p in paths {
                if p.extension().is_some_and(|e| e == "toml") {
                    match std::fs::read_to_string(&p) {
                        Ok(t) => out.push((p.display().to_string(), t)),
                        Err(e) => panic!("cannot read {}: {e}", p.display()),
                    }
                }
            }
        }
        assert!(out.iter().any(|(n, _)| n.ends_with("materials/ti-6al-4v.toml")), "ti-6al-4v.toml not found");
        assert!(out.len() >= 6, "only {} shipped files found", out.len());
        out
    })
}

fn float_text() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("nan".to_string()),
        Just("+nan".to_string()),
        Just("-nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("0.0".to_string()),
        Just("-0.0".to_string()),
        Just("1e308".to_string()),
        Just("-1e308".to_string()),
        Just("5e-324".to_string()),
        Just("1e-300".to_string()),
        any::<f64>().prop_filter("finite", |v| v.is_finite()).prop_map(|v| format!("{v:e}")),
        (-1.0e3f64..1.0e3).prop_map(|v| format!("{v:?}")),
    ]
}

fn scalar_text() -> impl Strategy<Value = String> {
    prop_oneof![
        float_text(),
        any::<i64>().prop_map(|v| v.to_string()),
        (-5i64..200).prop_map(|v| v.to_string()),
        Just("18446744073709551615".to_string()),
        Just("0".to_string()),
        any::<bool>().prop_map(|v| v.to_string()),
        "[ -~&&[^\"\\\\]]{0,16}".prop_map(|s| format!("\"{s}\"")),
        prop::sample::select(vec![
            "\"johnson-cook\"",
            "\"cowper-symonds\"",
            "\"linear-hardening\"",
            "\"ti-6al-4v\"",
            "\"sic\"",
            "\"../etc/passwd\"",
            "\"plastic\"",
            "\"pressure-over-von-mises\"",
            "\"mean-stress-over-von-mises\"",
            "\"\"",
            "1979-05-27T07:32:00Z",
            "'''multi\nline'''",
        ])
        .prop_map(str::to_string),
    ]
}

fn value_text() -> impl Strategy<Value = String> {
    scalar_text().prop_recursive(3, 16, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(|v| format!("[{}]", v.join(", "))),
            prop::collection::vec(("[a-z_]{1,8}", inner), 0..3).prop_map(|v| {
                let body: Vec<String> = v.iter().map(|(k, x)| format!("{k} = {x}")).collect();
                format!("{{ {} }}", body.join(", "))
            }),
        ]
    })
}

/// A key for a section: mostly a real key, sometimes junk or a dotted key.
fn key_text(real: Vec<String>) -> impl Strategy<Value = String> {
    let real = if real.is_empty() { vec!["x".to_string()] } else { real };
    prop_oneof![
        6 => prop::sample::select(real.clone()),
        1 => "[a-z_]{1,10}",
        1 => (prop::sample::select(real), "[a-z]{1,4}").prop_map(|(a, b)| format!("{a}.{b}")),
        1 => "\"[ -~&&[^\"\\\\]]{0,6}\"",
    ]
}

/// A random TOML document over the schema's sections.
fn document() -> impl Strategy<Value = String> {
    let sections = schema().clone();
    let n = sections.len();
    let section = (0..n + 2).prop_flat_map(move |k| {
        let (name, keys) = if k < n {
            sections[k].clone()
        } else if k == n {
            ("".to_string(), sections.iter().map(|(s, _)| s.clone()).collect())
        } else {
            ("wind".to_string(), vec!["speed".to_string()])
        };
        (Just(name), prop::collection::vec((key_text(keys), value_text()), 0..6))
    });
    prop::collection::vec(section, 0..6).prop_map(|secs| {
        let mut top = String::new();
        let mut rest = String::new();
        for (name, entries) in secs {
            let body: String = entries.iter().map(|(k, v)| format!("{k} = {v}\n")).collect();
            if name.is_empty() {
                top.push_str(&body);
            } else {
                rest.push_str(&format!("[{name}]\n{body}"));
            }
        }
        top + &rest
    })
}

/// A shipped file, truncated at a random byte and with a few random bytes flipped.
fn mutated_file() -> impl Strategy<Value = String> {
    let files = shipped().clone();
    (
        0..files.len(),
        any::<prop::sample::Index>(),
        prop::collection::vec((any::<prop::sample::Index>(), 1u8..=255), 0..6),
        any::<bool>(),
    )
        .prop_map(move |(f, cut, flips, truncate)| {
            let mut bytes = files[f].1.clone().into_bytes();
            if truncate && !bytes.is_empty() {
                bytes.truncate(cut.index(bytes.len() + 1));
            }
            for (at, x) in flips {
                if !bytes.is_empty() {
                    let i = at.index(bytes.len());
                    bytes[i] ^= x;
                }
            }
            String::from_utf8_lossy(&bytes).into_owned()
        })
}

/// A sweep file is a case table under `base` plus axes: the base part, lifted to the top, is a
/// case; the fuzzer only needs it as text (whatever it parses to).
fn any_input() -> impl Strategy<Value = String> {
    prop_oneof![3 => document(), 2 => mutated_file()]
}

fn check_error(what: &str, label: &str, input: &str, shown: &str) -> Result<(), TestCaseError> {
    prop_assert!(
        shown.starts_with(&format!("{label}: ")),
        "{what}: error {shown:?} does not start with {label:?}; input:\n{input}"
    );
    let one_line = !shown.contains('\n') && !shown.contains('\r');
    prop_assert!(one_line, "{what}: multi-line error {shown:?}; input:\n{input}");
    Ok(())
}

/// The whole property for one input text.
fn check_text(text: &str) -> Result<(), TestCaseError> {
    // Case parser, then validate on what it accepts.
    let parsed = catch_unwind(AssertUnwindSafe(|| parse_case_str(text, CASE_LABEL)));
    let overrides = match parsed {
        Err(_) => return Err(TestCaseError::fail(format!("parse_case_str panicked on:\n{text}"))),
        Ok(Err(e)) => {
            check_error("parse_case_str", CASE_LABEL, text, &e.to_string())?;
            toml::Table::new()
        }
        Ok(Ok(case)) => {
            match catch_unwind(AssertUnwindSafe(|| validate(&case, CASE_LABEL))) {
                Err(_) => return Err(TestCaseError::fail(format!("validate panicked on:\n{text}"))),
                Ok(Err(e)) => {
                    // parse_case_str validates, so an accepted case must stay valid.
                    return Err(TestCaseError::fail(format!(
                        "parse_case_str accepted a case validate rejects: {e}\n{text}"
                    )));
                }
                Ok(Ok(())) => {}
            }
            let limit = Some((8.0 * 1024f64.powi(3), "the test's 8 GiB"));
            match catch_unwind(AssertUnwindSafe(|| check_target_size(&case, CASE_LABEL, limit))) {
                Err(_) => return Err(TestCaseError::fail(format!("check_target_size panicked on:\n{text}"))),
                Ok(Err(e)) => check_error("check_target_size", CASE_LABEL, text, &e.to_string())?,
                Ok(Ok(())) => {
                    if catch_unwind(AssertUnwindSafe(|| report_lines(&case))).is_err() {
                        return Err(TestCaseError::fail(format!("report_lines panicked on:\n{text}")));
                    }
                }
            }
            case.material.clone()
        }
    };
    let ti = shipped().iter().find(|(n, _)| n.ends_with("materials/ti-6al-4v.toml")).map(|(_, t)| t.clone());
    let ti = ti.unwrap_or_default();
    for model in ModelName::ALL {
        // The text as a material file, and the real material with the case's overrides.
        for (what, mat_text, ov) in
            [("material text", text, toml::Table::new()), ("material overrides", ti.as_str(), overrides.clone())]
        {
            let r = catch_unwind(AssertUnwindSafe(|| load_material_str(mat_text, MATERIAL_LABEL, model, &ov)));
            match r {
                Err(_) => {
                    return Err(TestCaseError::fail(format!(
                        "load_material_str ({what}, {}) panicked; text:\n{mat_text}\noverrides: {ov:?}",
                        model.as_str()
                    )))
                }
                Ok(Err(e)) => check_error(what, MATERIAL_LABEL, mat_text, &e.to_string())?,
                Ok(Ok(_)) => {}
            }
        }
    }
    Ok(())
}

/// Random material override tables (as a case's `[material]` would give) applied to the real
/// material file.
fn override_table() -> impl Strategy<Value = String> {
    let sections: Vec<(String, Vec<String>)> =
        schema().iter().filter(|(s, _)| s.starts_with("material")).cloned().collect();
    prop::collection::vec(
        (0..sections.len()).prop_flat_map(move |k| {
            let (s, keys) = sections[k].clone();
            (Just(s), key_text(keys), value_text())
        }),
        1..5,
    )
    .prop_map(|entries| {
        // One table header per entry: repeated headers are themselves a test of the parser.
        entries.iter().map(|(s, k, v)| format!("[{s}]\n{k} = {v}\n")).collect::<String>()
    })
}

/// One key of a shipped case file set to a hostile value of its own type (floats: tiny, huge,
/// zero, negative, NaN, ±inf; integers: 0, −1, 40, 2³², i64::MAX).
fn hostile_shipped() -> impl Strategy<Value = String> {
    let cases: Vec<toml::Table> = shipped()
        .iter()
        .filter(|(n, _)| !n.contains("materials/") && !n.contains("sweeps/"))
        .filter_map(|(_, t)| t.parse::<toml::Table>().ok())
        .collect();
    let slots: Vec<(usize, String, String)> = cases
        .iter()
        .enumerate()
        .flat_map(|(k, _)| {
            schema()
                .iter()
                .filter(|(s, _)| !s.starts_with("material"))
                .flat_map(move |(s, keys)| keys.iter().map(move |key| (k, s.clone(), key.clone())))
        })
        .collect();
    let floats = prop_oneof![
        Just(1e-20),
        Just(1e6),
        Just(1e300),
        Just(-1.0),
        Just(0.0),
        Just(5e-324),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        any::<f64>(),
    ];
    let ints = prop_oneof![Just(0i64), Just(-1), Just(40), Just(1i64 << 32), Just(i64::MAX)];
    (0..slots.len(), floats, ints).prop_map(move |(k, f, i)| {
        let (c, section, key) = &slots[k];
        let mut t = cases[*c].clone();
        let defaults = ResolvedCase::default().to_table().unwrap_or_default();
        let is_int = defaults.get(section).and_then(|s| s.get(key)).is_some_and(toml::Value::is_integer);
        let v = if is_int { toml::Value::Integer(i) } else { toml::Value::Float(f) };
        if let Some(toml::Value::Table(sec)) = t.get_mut(section) {
            sec.insert(key.clone(), v);
        } else {
            let mut sec = toml::Table::new();
            sec.insert(key.clone(), v);
            t.insert(section.clone(), toml::Value::Table(sec));
        }
        toml::to_string(&t).unwrap_or_default()
    })
}

fn run_property(name: &str, strategy: impl Strategy<Value = String>) {
    let mut runner = TestRunner::new(config());
    let started = std::time::Instant::now();
    let result = runner.run(&strategy, |text| check_text(&text));
    let n = cases();
    eprintln!("{name}: {n} cases in {:.1} s", started.elapsed().as_secs_f64());
    if let Err(e) = result {
        panic!("{name}: {e}");
    }
}

#[test]
fn random_documents_never_panic_and_errors_are_one_line() {
    run_property("random documents", document());
}

#[test]
fn truncated_and_flipped_shipped_files_never_panic_and_errors_are_one_line() {
    run_property("mutated shipped files", mutated_file());
}

#[test]
fn random_material_overrides_never_panic_and_errors_are_one_line() {
    run_property("material overrides", override_table());
}

#[test]
fn hostile_values_in_the_shipped_cases_never_panic_and_errors_are_one_line() {
    run_property("hostile values in shipped cases", hostile_shipped());
}

#[test]
fn mixed_inputs_never_panic() {
    run_property("mixed", any_input());
}

#[test]
fn the_shipped_files_themselves_pass_the_property() {
    // The unmutated inputs: cases parse (sweeps and materials are errors, but one-line ones).
    for (name, text) in shipped() {
        if let Err(e) = check_text(text) {
            panic!("{name}: {e}");
        }
    }
    let quick = shipped().iter().find(|(n, _)| n.ends_with("cases/quickstart.toml"));
    match quick.map(|(_, t)| parse_case_str(t, CASE_LABEL)) {
        Some(Ok(_)) => {}
        other => panic!("cases/quickstart.toml should parse, got {other:?}"),
    }
}

#[test]
fn known_tricky_inputs() {
    // Hand-picked corners; each must satisfy the same property.
    let inputs = [
        "[erodent]\nvelocity = nan\n",
        "[erodent]\nimpacts = 18446744073709551615\n",
        "[erodent]\nseed = -1\n",
        "[target]\nlevels = 4294967296\n",
        "[target]\nfinest_spacing = 5e-324\n",
        "[target]\nfinest_spacing = 1e308\nfine_width = 1e308\nfine_depth = 1e308\n",
        "[target]\nbuffer_layers = 4294967295\n",
        "[material]\ndensity = -1.0\n",
        "[material.johnson-cook.damage]\nd3 = inf\n",
        "[material.johnson-cook]\nn = nan\n",
        "[material]\njohnson-cook = 3\n",
        "[material.cowper-symonds]\np = 0.0\n",
        "material = 1\n",
        "[numerics]\nthreads = 18446744073709551615\n",
        "\u{feff}[target]\n",
        "[target]\nmodel = \"\u{0}\"\n",
    ];
    for text in inputs {
        if let Err(e) = check_text(text) {
            panic!("{text:?}: {e}");
        }
    }
}

#[test]
fn material_syntax_errors_are_one_line() {
    // Minimal inputs from the fuzzer: a duplicate table and a bad string.
    let ti = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/materials/ti-6al-4v.toml"));
    let ti = ti.unwrap_or_else(|e| panic!("materials/ti-6al-4v.toml: {e}"));
    let bad_rate: toml::Table = "[cowper-symonds]\nrate = \"multi\\nline\"\n".parse().unwrap_or_default();
    assert!(!bad_rate.is_empty(), "override table did not parse");
    let inputs =
        [("[a]\n[a]\n", toml::Table::new()), ("name = \"x\"\nb =#1\n", toml::Table::new()), (ti.as_str(), bad_rate)];
    for (text, overrides) in &inputs {
        for model in ModelName::ALL {
            match load_material_str(text, MATERIAL_LABEL, model, overrides) {
                Ok(_) if model != ModelName::CowperSymonds && !overrides.is_empty() => {} // rate is C-S only
                Ok(_) => panic!("{text:?} with {overrides:?} accepted as a {} material", model.as_str()),
                Err(e) => {
                    let shown = e.to_string();
                    assert!(shown.starts_with(&format!("{MATERIAL_LABEL}: ")), "{shown:?}");
                    assert!(
                        !shown.contains('\n'),
                        "{} ({}): multi-line error {shown:?}",
                        &text[..text.len().min(40)],
                        model.as_str()
                    );
                }
            }
        }
    }
}
