//! `docs/reference.md` is generated, and this test fails when it is out of date.
//!
//! The generator below builds the key reference from the code itself:
//!
//! * case keys and defaults: `fvpm::case::parse_case_str("")` (every default) → `to_table()`;
//! * the meaning of every case key: the `///` doc comment of its field in `src/case/mod.rs`
//!   (`Target`, `Erodent`, `Numerics`, `Steady`, `Damage`); the default written in brackets in that comment
//!   must equal the real default;
//! * units of case keys: [`CASE_UNITS`] below, keyed by dotted path (a key without a unit, or a
//!   unit for a key that does not exist, fails);
//! * material keys, shipped values, units and sources: `materials/ti-6al-4v.toml`, parsed with
//!   `toml` and read line by line for the `# unit — source` comments; which keys are required is
//!   found by loading the file with the key removed; meanings from [`MATERIAL_MEANINGS`].
//!
//! Regenerate after changing a key: `FVPM_BLESS=1 cargo test --test docs_reference`
//! (or `scripts/gen-docs`).

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use fvpm::material::{load_material_str, ModelName, StrainRateMeasure, TriaxialityConvention};

/// Unit of every case key, by dotted path. `–` means dimensionless or not a quantity.
const CASE_UNITS: &[(&str, &str)] = &[
    ("target.material", "– (file stem)"),
    ("target.model", "–"),
    ("target.finest_spacing", "m"),
    ("target.levels", "–"),
    ("target.kappa", "–"),
    ("target.fine_width", "m"),
    ("target.fine_depth", "m"),
    ("target.buffer_layers", "layers"),
    ("target.fixed_layers", "layers"),
    ("target.damping_layers", "layers"),
    ("target.damping_rate", "1/s"),
    ("erodent.diameter", "m"),
    ("erodent.density", "kg/m³"),
    ("erodent.rigid", "–"),
    ("erodent.youngs_modulus", "Pa"),
    ("erodent.poisson_ratio", "–"),
    ("erodent.velocity", "m/s"),
    ("erodent.angle_deg", "degrees"),
    ("erodent.friction", "–"),
    ("erodent.rotation", "–"),
    ("erodent.impacts", "–"),
    ("erodent.seed", "–"),
    ("erodent.spot_diameter", "m"),
    ("erodent.start_gap", "m"),
    ("erodent.launch_interval", "s"),
    ("numerics.cfl", "–"),
    ("numerics.output_interval", "steps"),
    ("numerics.penalty_factor", "–"),
    ("numerics.contact_cfl", "–"),
    ("numerics.max_impact_time", "s"),
    ("numerics.relaxation_time", "s"),
    ("numerics.relaxation_damping", "1/s"),
    ("numerics.relaxation_energy_fraction", "–"),
    ("numerics.relaxation_step_factor", "–"),
    ("numerics.geometry_tolerance", "– (fraction of Δx)"),
    ("numerics.ale_shift", "– (per step)"),
    ("numerics.ale_distortion", "– (fraction of Δx)"),
    ("numerics.threads", "–"),
    ("numerics.stress_reconstruction", "– (of the pair jump)"),
    ("numerics.multirate", "–"),
    ("numerics.riemann_dissipation", "– (of ρ̄c)"),
    ("steady.min_impacts", "impacts"),
    ("steady.min_eroded_particles", "particles (ρ₀Δx³)"),
    ("steady.early_stop", "–"),
    ("steady.early_stop_relative_ci", "– (fraction of the rate)"),
    ("steady.confidence", "–"),
    ("damage.regularisation", "–"),
    ("damage.length", "m"),
];

/// Meaning of every material key, by dotted path (the path is also the override path below
/// `material.` in a case file).
const MATERIAL_MEANINGS: &[(&str, &str)] = &[
    ("name", "Display name of the material (written to `summary.json`)."),
    ("density", "Reference density ρ₀ of the EOS `p = a²(ρ − ρ₀)`."),
    ("youngs_modulus", "Young's modulus E; with ν gives G = E/(2(1 + ν)), K = E/(3(1 − 2ν)), a² = K/ρ₀."),
    ("poisson_ratio", "Poisson's ratio ν."),
    ("linear-hardening.a", "Initial yield stress A of σ_y = A + B ε̄ᵖ."),
    ("linear-hardening.b", "Hardening slope B of σ_y = A + B ε̄ᵖ."),
    ("linear-hardening.failure_strain", "Constant failure strain ε_f; damage D = Σ Δε̄ᵖ/ε_f, removal at D ≥ 1."),
    ("cowper-symonds.a", "Initial yield stress A of σ_y = (A + B ε̄ᵖⁿ)[1 + (ε̄̇/R)^(1/p)]."),
    ("cowper-symonds.b", "Hardening modulus B."),
    ("cowper-symonds.n", "Hardening exponent n."),
    ("cowper-symonds.p", "Rate exponent p (the rate factor is (ε̄̇/R)^(1/p))."),
    ("cowper-symonds.r", "Reference rate R of the rate factor."),
    ("cowper-symonds.failure_strain", "Constant failure strain ε_f."),
    (
        "cowper-symonds.rate",
        "Which strain rate drives the rate factor: `\"plastic\"` (ε̄̇ᵖ = Δε̄ᵖ/Δt) or `\"total\"` (√(⅔ ε̇':ε̇'), \
         held fixed over the step; the yield surface then grows with the imposed rate).",
    ),
    ("johnson-cook.a", "Initial yield stress A of σ_y = (A + B ε̄ᵖⁿ)[1 + C ln max(ε̄̇ᵖ/ε̇₀, 1)] (no thermal softening)."),
    ("johnson-cook.b", "Hardening modulus B."),
    ("johnson-cook.n", "Hardening exponent n."),
    ("johnson-cook.c", "Strain-rate coefficient C (the study's J-C \"p\")."),
    ("johnson-cook.reference_rate", "Reference strain rate ε̇₀ (the study's J-C \"R\")."),
    ("johnson-cook.damage.d1", "D1 of ε_f = [D1 + D2 exp(D3 η)][1 + D4 ln max(ε̄̇ᵖ/ε̇₀, 1)]."),
    ("johnson-cook.damage.d2", "D2 of the J-C failure strain."),
    ("johnson-cook.damage.d3", "D3 of the J-C failure strain, for the convention named by `triaxiality`."),
    ("johnson-cook.damage.d4", "D4 (strain-rate term) of the J-C failure strain."),
    (
        "johnson-cook.damage.triaxiality",
        "How the file writes the triaxiality: `\"pressure-over-von-mises\"` (η = p/σ_vm, pressure positive \
         in compression, the study's) or `\"mean-stress-over-von-mises\"` (σ* = σ_m/σ_vm = −η; the loader \
         then uses −D3).",
    ),
    (
        "johnson-cook.damage.min_failure_strain",
        "Floor of the J-C failure strain where D1 + D2 exp(D3 η) ≤ 0 (strong tension, outside the fit's data); \
         a point there fails once Δε̄ᵖ exceeds it. Not from the study; failures at the floor are counted in \
         `summary.json` (`failures_at_strain_floor`).",
    ),
];

/// The material file documented key by key.
const MATERIAL_FILE: &str = "materials/ti-6al-4v.toml";

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The doc comment of every `pub` field of `pub struct NAME {` in `src`, in field order.
fn field_docs(src: &str, name: &str) -> Vec<(String, String)> {
    let start = format!("pub struct {name} {{");
    let at = src.find(&start).unwrap_or_else(|| panic!("`{start}` not found in src/case/mod.rs"));
    let mut out = Vec::new();
    let mut doc: Vec<&str> = Vec::new();
    for line in src[at + start.len()..].lines() {
        let t = line.trim();
        if t == "}" {
            break;
        }
        if let Some(d) = t.strip_prefix("///") {
            doc.push(d.trim());
        } else if let Some(rest) = t.strip_prefix("pub ") {
            let field = rest.split(':').next().unwrap_or("").trim().to_owned();
            assert!(!doc.is_empty(), "field `{name}::{field}` has no doc comment (src/case/mod.rs)");
            // Markdown escapes (`\[3\]`, kept so that rustdoc does not read a link) are plain text here.
            out.push((field, doc.join(" ").replace("\\[", "[").replace("\\]", "]")));
            doc.clear();
        } else if !t.starts_with("#[") && !t.is_empty() {
            doc.clear();
        }
    }
    out
}

/// Innermost `[...]` groups of a doc text, in order.
fn bracket_groups(text: &str) -> Vec<String> {
    let mut stack = Vec::new();
    let mut out = Vec::new();
    for (i, c) in text.char_indices() {
        match c {
            '[' => stack.push(i),
            ']' => {
                if let Some(s) = stack.pop() {
                    let inner = &text[s + 1..i];
                    if !inner.contains('[') {
                        out.push(inner.to_owned());
                    }
                }
            }
            _ => {}
        }
    }
    out
}

/// The default a doc comment states in brackets (`[5.3e-6, ...]`, `[true]`, `[`"x"`]`): the first
/// bracket group that is a literal rather than an intra-doc link.
fn stated_default(doc: &str) -> Option<toml::Value> {
    stated_default_group(doc).map(|(v, _)| v)
}

/// As [`stated_default`], with the bracket group it came from (without the brackets).
fn stated_default_group(doc: &str) -> Option<(toml::Value, String)> {
    for raw in bracket_groups(doc) {
        let g = raw.replace('`', "");
        let first = g.split(',').next().unwrap_or("").trim();
        let value = if let Some(s) = first.strip_prefix('"').and_then(|s| s.strip_suffix('"')) {
            toml::Value::String(s.to_owned())
        } else if first == "true" || first == "false" {
            toml::Value::Boolean(first == "true")
        } else if let Ok(v) = first.parse::<f64>() {
            toml::Value::Float(v)
        } else {
            continue;
        };
        return Some((value, raw));
    }
    None
}

/// The doc text without its default bracket (the default has its own column); a note after the
/// value (`[3100.0, SiC]`) stays, in parentheses.
fn without_default(doc: &str, raw: &str) -> String {
    let note = raw.split_once(',').map(|(_, n)| n.trim()).unwrap_or("");
    let replacement = if note.is_empty() { String::new() } else { format!(" ({note})") };
    let shown = doc.replacen(&format!(" [{raw}]"), &replacement, 1);
    if shown == doc {
        doc.replacen(&format!("[{raw}]"), &replacement, 1)
    } else {
        shown
    }
}

fn same_value(a: &toml::Value, b: &toml::Value) -> bool {
    match (a, b) {
        (toml::Value::Integer(x), toml::Value::Float(y)) | (toml::Value::Float(y), toml::Value::Integer(x)) => {
            *x as f64 == *y
        }
        _ => a == b,
    }
}

/// A default as it is written in a case file.
fn show_value(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(f) => {
            let a = f.abs();
            if a != 0.0 && !(1e-3..1e6).contains(&a) {
                format!("{f:e}")
            } else if *f == f.trunc() {
                format!("{f:.1}")
            } else {
                format!("{f}")
            }
        }
        other => other.to_string(),
    }
}

fn type_name(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::Float(_) => "float",
        toml::Value::Integer(_) => "integer",
        toml::Value::Boolean(_) => "bool",
        toml::Value::String(_) => "string",
        _ => "table",
    }
}

/// Doc text as plain Markdown: intra-doc links `[`X`]` become `X`, with the value of the
/// public constants they name.
fn plain(doc: &str) -> String {
    let consts: [(&str, String); 4] = [
        ("MODEL_NAMES", format!("`{}`", fvpm::case::MODEL_NAMES.join("`, `"))),
        ("MAX_LEVELS", format!("{}", fvpm::case::MAX_LEVELS)),
        ("KAPPA_MIN", format!("{}", fvpm::case::KAPPA_MIN)),
        ("KAPPA_MAX", format!("{}", fvpm::case::KAPPA_MAX)),
    ];
    let mut s = doc.to_owned();
    for (name, value) in &consts {
        s = s.replace(&format!("[`{name}`]"), value);
    }
    // Remaining links to items: [`Erodent::youngs_modulus`] → `erodent.youngs_modulus`.
    while let Some(a) = s.find("[`") {
        let Some(len) = s[a..].find("`]") else { break };
        let inner = s[a + 2..a + len].to_owned();
        let shown = match inner.split_once("::") {
            Some((section, key)) if !inner.starts_with('"') => format!("`{}.{key}`", section.to_lowercase()),
            _ => format!("`{inner}`"),
        };
        s.replace_range(a..a + len + 2, &shown);
    }
    s.replace('|', "\\|")
}

fn case_section(
    out: &mut String,
    src: &str,
    table: &toml::Table,
    section: &str,
    strukt: &str,
    units: &mut BTreeSet<&str>,
) {
    let values = match table.get(section) {
        Some(toml::Value::Table(t)) => t,
        _ => panic!("section `{section}` missing from the resolved default case"),
    };
    let docs = field_docs(src, strukt);
    let doc_keys: BTreeSet<&str> = docs.iter().map(|(k, _)| k.as_str()).collect();
    let value_keys: BTreeSet<&str> = values.keys().map(String::as_str).collect();
    assert_eq!(doc_keys, value_keys, "fields of `{strukt}` and keys of `[{section}]` differ");
    writeln!(out, "### `[{section}]`\n").ok();
    writeln!(out, "| key | type | unit | default | meaning |").ok();
    writeln!(out, "| --- | --- | --- | --- | --- |").ok();
    for (key, doc) in &docs {
        let path = format!("{section}.{key}");
        let value = &values[key];
        let unit = CASE_UNITS
            .iter()
            .find(|(p, _)| *p == path)
            .map(|(_, u)| *u)
            .unwrap_or_else(|| panic!("`{path}` has no unit in CASE_UNITS (tests/docs_reference.rs)"));
        units.remove(path.as_str());
        let (stated, raw) = stated_default_group(doc)
            .unwrap_or_else(|| panic!("the doc comment of `{strukt}::{key}` states no default in brackets: {doc}"));
        assert!(
            same_value(&stated, value),
            "the doc comment of `{strukt}::{key}` says the default is {stated}, the code says {value}"
        );
        writeln!(
            out,
            "| `{path}` | {} | {unit} | `{}` | {} |",
            type_name(value),
            show_value(value),
            plain(&without_default(doc, &raw))
        )
        .ok();
    }
    out.push('\n');
}

/// (dotted path, value, unit, source or note) of every key of the material file, in file order.
fn material_keys(text: &str) -> Vec<(String, toml::Value, String, String)> {
    let parsed: toml::Table = text.parse().unwrap_or_else(|e| panic!("{MATERIAL_FILE}: {e}"));
    let mut section = String::new();
    let mut out = Vec::new();
    for line in text.lines() {
        let t = line.trim();
        if t.starts_with('#') || t.is_empty() {
            continue;
        }
        if let Some(h) = t.strip_prefix('[').and_then(|h| h.strip_suffix(']')) {
            section = h.trim().to_owned();
            continue;
        }
        let (code, comment) = match t.split_once('#') {
            Some((c, m)) if !c.contains('"') || c.matches('"').count() % 2 == 0 => (c.trim(), m.trim()),
            _ => (t, ""),
        };
        let key = code.split('=').next().unwrap_or("").trim();
        let path = if section.is_empty() { key.to_owned() } else { format!("{section}.{key}") };
        let mut node = &parsed;
        for part in section.split('.').filter(|p| !p.is_empty()) {
            node = node.get(part).and_then(toml::Value::as_table).unwrap_or_else(|| panic!("[{section}]"));
        }
        let value = node.get(key).cloned().unwrap_or_else(|| panic!("{MATERIAL_FILE}: cannot read `{path}`"));
        let (unit, source) = match comment.split_once('—') {
            Some((u, s)) => (u.trim().to_owned(), s.trim().to_owned()),
            None => ("–".to_owned(), comment.to_owned()),
        };
        out.push((path, value, unit, source));
    }
    // Every key of the parsed file was seen by the line reader.
    fn count(t: &toml::Table) -> usize {
        t.values().map(|v| if let toml::Value::Table(s) = v { count(s) } else { 1 }).sum()
    }
    assert_eq!(count(&parsed), out.len(), "{MATERIAL_FILE}: keys the line reader missed");
    out
}

/// The model whose table holds `path` (top-level keys: every model needs them).
fn model_of(path: &str) -> ModelName {
    match path.split('.').next() {
        Some("linear-hardening") => ModelName::LinearHardening,
        Some("cowper-symonds") => ModelName::CowperSymonds,
        _ => ModelName::JohnsonCook,
    }
}

/// The material text with `path` removed.
fn without(text: &str, path: &str) -> String {
    let mut t: toml::Table = text.parse().unwrap_or_else(|e| panic!("{e}"));
    let parts: Vec<&str> = path.split('.').collect();
    let (leaf, sections) = parts.split_last().unwrap_or_else(|| panic!("empty path"));
    let mut node = &mut t;
    for s in sections {
        node = node.get_mut(*s).and_then(toml::Value::as_table_mut).unwrap_or_else(|| panic!("{path}"));
    }
    node.remove(*leaf);
    toml::to_string(&t).unwrap_or_else(|e| panic!("{e}"))
}

fn material_section(out: &mut String) {
    let text = std::fs::read_to_string(root().join(MATERIAL_FILE)).unwrap_or_else(|e| panic!("{MATERIAL_FILE}: {e}"));
    let keys = material_keys(&text);
    let mut meanings: BTreeSet<&str> = MATERIAL_MEANINGS.iter().map(|(p, _)| *p).collect();
    let defaults = [
        ("cowper-symonds.rate", StrainRateMeasure::default().as_str()),
        ("johnson-cook.damage.triaxiality", TriaxialityConvention::default().as_str()),
        ("johnson-cook.damage.min_failure_strain", "1e-6"),
    ];
    let mut current = String::from("\u{0}");
    for (path, value, unit, source) in &keys {
        let table = path.rsplit_once('.').map_or("", |(t, _)| t).to_owned();
        if table != current {
            let title = if table.is_empty() { "top level".to_owned() } else { format!("`[{table}]`") };
            writeln!(out, "\n### {title}\n").ok();
            writeln!(out, "| key | unit | required | Ti-6Al-4V value | meaning | source |").ok();
            writeln!(out, "| --- | --- | --- | --- | --- | --- |").ok();
            current = table;
        }
        let meaning = MATERIAL_MEANINGS
            .iter()
            .find(|(p, _)| p == path)
            .map(|(_, m)| *m)
            .unwrap_or_else(|| panic!("material key `{path}` has no meaning in MATERIAL_MEANINGS"));
        meanings.remove(path.as_str());
        // Required: the file no longer loads for the key's model without it.
        let model = model_of(path);
        let none = toml::Table::new();
        let full = load_material_str(&text, MATERIAL_FILE, model, &none).unwrap_or_else(|e| panic!("{e}"));
        let required = match load_material_str(&without(&text, path), MATERIAL_FILE, model, &none) {
            Err(_) => "yes".to_owned(),
            Ok(m) => {
                let (_, d) = defaults
                    .iter()
                    .find(|(p, _)| p == path)
                    .unwrap_or_else(|| panic!("optional material key `{path}` has no default in the generator"));
                // The stated default is what the loader uses when the key is absent.
                let mut over = toml::Table::new();
                let mut node = &mut over;
                let parts: Vec<&str> = path.split('.').collect();
                for s in &parts[..parts.len() - 1] {
                    node = node
                        .entry((*s).to_owned())
                        .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                        .as_table_mut()
                        .unwrap_or_else(|| panic!("{path}"));
                }
                let value =
                    d.parse::<f64>().map(toml::Value::Float).unwrap_or_else(|_| toml::Value::String((*d).to_owned()));
                let shown = if matches!(value, toml::Value::Float(_)) { (*d).to_owned() } else { format!("\"{d}\"") };
                node.insert(parts[parts.len() - 1].to_owned(), value);
                let with_default = load_material_str(&without(&text, path), MATERIAL_FILE, model, &over)
                    .unwrap_or_else(|e| panic!("{e}"));
                assert_eq!(format!("{m:?}"), format!("{with_default:?}"), "`{path}`: absent ≠ {shown}");
                format!("no (default `{shown}`)")
            }
        };
        let _ = full;
        let source = if source.is_empty() { "–".to_owned() } else { source.replace('|', "\\|") };
        writeln!(out, "| `{path}` | {unit} | {required} | `{}` | {meaning} | {source} |", show_value(value)).ok();
    }
    assert!(meanings.is_empty(), "MATERIAL_MEANINGS names keys that {MATERIAL_FILE} lacks: {meanings:?}");
}

/// The whole of `docs/reference.md`.
fn generate() -> String {
    let src = std::fs::read_to_string(root().join("src/case/mod.rs")).unwrap_or_else(|e| panic!("{e}"));
    let resolved = fvpm::case::parse_case_str("", "reference").unwrap_or_else(|e| panic!("{e}"));
    let table = resolved.to_table().unwrap_or_else(|e| panic!("{e}"));
    let mut out = String::new();
    out.push_str(
        "<!-- GENERATED by tests/docs_reference.rs from src/case/mod.rs and materials/ti-6al-4v.toml. \
         Do not edit by hand: run `FVPM_BLESS=1 cargo test --test docs_reference` (or scripts/gen-docs); \
         `cargo test --test docs_reference` fails while this file is out of date. -->\n\n",
    );
    out.push_str("# Key reference\n\n");
    out.push_str(
        "Every key of a case file (`cases/*.toml`) and of a material file (`materials/*.toml`), with its \
         unit, default and meaning. All quantities are SI unless the name carries a unit (`_deg`). Unknown \
         keys are errors. `fvpm check CASE.toml` prints the fully resolved case; a run writes it to \
         `DIR/case.toml`.\n\n",
    );
    out.push_str("## Case files\n\n");
    out.push_str(
        "Every key is optional; a missing key takes the default below (the default case is the study's \
         converged setup: a 100 µm SiC sphere at 55 m/s and 45° on Ti-6Al-4V, Johnson–Cook, 5.3 µm). \
         Meanings are the doc comments of `fvpm::case::{Target, Erodent, Numerics, Steady, Damage}`.\n\n",
    );
    let mut units: BTreeSet<&str> = CASE_UNITS.iter().map(|(p, _)| *p).collect();
    for (section, strukt) in [
        ("target", "Target"),
        ("erodent", "Erodent"),
        ("numerics", "Numerics"),
        ("steady", "Steady"),
        ("damage", "Damage"),
    ] {
        case_section(&mut out, &src, &table, section, strukt, &mut units);
    }
    assert!(units.is_empty(), "CASE_UNITS names keys the case does not have: {units:?}");
    let known: BTreeSet<&str> = table.keys().map(String::as_str).collect();
    let expected: BTreeSet<&str> =
        ["target", "erodent", "numerics", "steady", "damage", "material"].into_iter().collect();
    assert_eq!(known, expected, "case sections changed: document the new one");
    out.push_str("### `[material]` (overrides)\n\n");
    out.push_str(
        "Any key of the material file named by `target.material` can be overridden from the case, by its \
         path below `material` — e.g. `material.johnson-cook.damage.d3 = 1.2`, or a table \
         `[material.johnson-cook.damage]` with `d3 = 1.2`. Default: no overrides. The override must name a \
         key of the material schema below (otherwise the material loader rejects it) and the result is \
         validated like the file itself. Sweeps vary the same paths.\n\n",
    );
    out.push_str("## Material files\n\n");
    out.push_str(&format!(
        "Keys, units and sources as in `{MATERIAL_FILE}` (the shipped Ti-6Al-4V set of Leguizamón et al. \
         2016, Table 2); the value column is that file's value, not a default — a material file has no \
         defaults except where *required* says so. A key is *required* when the file does not load without it \
         for the model whose table holds it (top-level keys: every model). A model table is needed only when \
         `target.model` selects it; `materials/sic.toml` (the erodent) has the top-level keys only.\n"
    ));
    material_section(&mut out);
    out
}

#[test]
fn reference_md_is_up_to_date() {
    let path: &Path = &root().join("docs/reference.md");
    let now = generate();
    if std::env::var_os("FVPM_BLESS").is_some() {
        std::fs::create_dir_all(root().join("docs")).unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(path, &now).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        return;
    }
    let on_disk = std::fs::read_to_string(path).unwrap_or_default();
    if on_disk != now {
        let line = on_disk.lines().zip(now.lines()).position(|(a, b)| a != b).map_or_else(
            || format!("length differs ({} vs {} lines)", on_disk.lines().count(), now.lines().count()),
            |i| format!("first difference at line {}", i + 1),
        );
        panic!(
            "docs/reference.md is out of date ({line}); regenerate with `FVPM_BLESS=1 cargo test --test docs_reference`"
        );
    }
}

#[test]
fn stated_defaults_are_parsed_from_doc_brackets() {
    assert_eq!(stated_default("Spacing, m [5.3e-6, the study's]"), Some(toml::Value::Float(5.3e-6)));
    assert_eq!(
        stated_default("one of [`MODEL_NAMES`] [`\"johnson-cook\"`]."),
        Some(toml::Value::String("johnson-cook".into()))
    );
    assert_eq!(stated_default("in [[`KAPPA_MIN`], [`KAPPA_MAX`]] [1.05]. More"), Some(toml::Value::Float(1.05)));
    assert_eq!(stated_default("in [0, 1) that ... [0.002]. See"), Some(toml::Value::Float(0.002)));
    assert_eq!(stated_default("`true`: rigid [`Erodent::x`] [true]."), Some(toml::Value::Boolean(true)));
    assert_eq!(stated_default("no default here"), None);
    assert_eq!(without_default("Sphere density, kg/m³ [3100.0, SiC].", "3100.0, SiC"), "Sphere density, kg/m³ (SiC).");
    assert_eq!(without_default("Number of impacts, ≥ 1 [200].", "200"), "Number of impacts, ≥ 1.");
}
