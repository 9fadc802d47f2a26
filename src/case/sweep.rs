//! Sweep files (`cases/sweeps/*.toml`): a base case plus the axes to vary → one resolved case per
//! point of the study.
//!
//! ```toml
//! base = "../ti64-jc-45deg.toml"   # path relative to the sweep file, or an inline [base] table
//! mode = "cartesian"               # or "zip"; default "cartesian"
//!
//! [[axis]]
//! key = "target.model"
//! values = ["linear-hardening", "cowper-symonds", "johnson-cook"]
//!
//! [[axis]]
//! key = "erodent.angle_deg"
//! values = [15, 30, 45, 60, 90]
//! ```
//!
//! An optional `[set]` table gives keys every case of the sweep takes, without making them part
//! of the case names (`"steady.min_impacts" = 60`: a rule for one study's runs that its base file
//! does not have). A key may not be both set and swept.
//!
//! Axes are combined by *group*. In `cartesian` mode every axis is its own group unless it names
//! one (`group = "damage-set"`); axes of one group are zipped (equal lengths, value `i` of each
//! taken together). In `zip` mode all axes form one group. Groups are combined as a cartesian
//! product, the first group (in file order of first appearance) varying slowest.
//!
//! Each point gets a sub-folder name made of its `key=value` pairs in axis order, joined by `,`:
//! `target.model=johnson-cook,erodent.angle_deg=15`. Values are written as in the sweep file
//! (`15`, `0.96`, `johnson-cook`); characters other than letters, digits, `.`, `-`, `_`, `+` are
//! replaced by `_`.
#![deny(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::{apply_override, parse_table, read_input_file, resolve_table, ResolvedCase};
use crate::error::InputError;

/// Largest number of cases one sweep may expand to (a guard against typos such as a 1000-value
/// axis crossed with another).
pub const MAX_SWEEP_CASES: usize = 10_000;

/// How the axes of a sweep are combined.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SweepMode {
    /// Every combination of the values of the groups (each axis is a group unless it names one).
    #[default]
    Cartesian,
    /// All axes zipped together: value `i` of every axis forms case `i`.
    Zip,
}

/// One `[[axis]]` entry as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepAxis {
    /// Key path varied by the axis, e.g. `erodent.angle_deg` or `material.johnson-cook.damage.d3`.
    pub key: String,
    /// The values the key takes (numbers, strings or booleans), in the order they run.
    pub values: Vec<toml::Value>,
    /// Axes with the same group name are zipped together (cartesian mode only).
    #[serde(default)]
    pub group: Option<String>,
}

/// A sweep file as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    /// Path of the base case (relative to the sweep file) or an inline case table.
    base: toml::Value,
    /// How the axes combine.
    #[serde(default)]
    mode: SweepMode,
    /// The axes.
    #[serde(default)]
    axis: Vec<SweepAxis>,
    /// Key paths (dotted, quoted) every case takes, applied to the base before the axes.
    #[serde(default)]
    set: toml::Table,
}

/// One point of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepCase {
    /// Sub-folder name, e.g. `erodent.angle_deg=15` (unique within the sweep).
    pub name: String,
    /// The base case with this point's values applied, resolved and validated.
    pub case: ResolvedCase,
    /// `(key path, value)` of every axis at this point, in axis order (the columns of
    /// `sweep.csv`).
    pub values: Vec<(String, toml::Value)>,
}

/// An expanded sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// Where the base case came from: the base file's path as resolved, or `<sweep file> [base]`
    /// for an inline base.
    pub base_label: String,
    /// How the axes were combined.
    pub mode: SweepMode,
    /// The axis key paths, in file order.
    pub keys: Vec<String>,
    /// The cases, in run order.
    pub cases: Vec<SweepCase>,
}

/// Reads and expands a sweep file. Errors name `path` as given (or the base file, for problems
/// in the base case itself).
pub fn load_sweep(path: &Path) -> Result<Sweep, InputError> {
    let label = path.display().to_string();
    let text = read_input_file(path, &label)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    parse_sweep_str(&text, &label, &dir)
}

/// Parses and expands sweep text; `file_label` names the sweep file in errors, and a `base`
/// path is taken relative to `base_dir`.
pub fn parse_sweep_str(text: &str, file_label: &str, base_dir: &Path) -> Result<Sweep, InputError> {
    let table = parse_table(text, file_label)?;
    let file: SweepFile = toml::Value::Table(table).try_into().map_err(|e: toml::de::Error| {
        let key = super::error_key_path(&e).unwrap_or_else(|| "sweep".to_owned());
        InputError::new(file_label, key, super::one_line(e.message()))
    })?;
    let (base_label, mut base_table) = load_base(file.base, file_label, base_dir)?;
    for (key, value) in file.set {
        let err = |reason: String| InputError::new(file_label, format!("set.{key}"), reason);
        if file.axis.iter().any(|a| a.key == key) {
            return Err(err("is also an axis: a key is either set for every case or swept".to_owned()));
        }
        if !matches!(
            value,
            toml::Value::Integer(_) | toml::Value::Float(_) | toml::Value::String(_) | toml::Value::Boolean(_)
        ) {
            return Err(err(format!("must be a number, string or boolean, got a {}", value.type_str())));
        }
        apply_override(&mut base_table, &key, value).map_err(err)?;
    }
    expand_sweep(file_label, base_label, &base_table, file.mode, &file.axis)
}

/// The base case of a sweep (or calibration) file: `base` is a path relative to `base_dir` or an
/// inline table. The base is resolved and validated on its own (its errors name its own file);
/// returns its label (the path as resolved, or `<file> [base]`) and its table as written.
pub(crate) fn load_base(
    base: toml::Value,
    file_label: &str,
    base_dir: &Path,
) -> Result<(String, toml::Table), InputError> {
    let (base_label, base_table, base_text) = match base {
        toml::Value::String(rel) => {
            let base_path: PathBuf = base_dir.join(&rel);
            let label = base_path.display().to_string();
            let text = read_input_file(&base_path, &label)?;
            (label.clone(), parse_table(&text, &label)?, Some(text))
        }
        toml::Value::Table(t) => (format!("{file_label} [base]"), t, None),
        other => {
            return Err(InputError::new(
                file_label,
                "base",
                format!("must be a case file path or a [base] table, got a {}", other.type_str()),
            ))
        }
    };
    resolve_table(base_table.clone(), &base_label, base_text.as_deref())?;
    Ok((base_label, base_table))
}

/// Expands `axes` over `base_table` into the cases of a sweep (the rules of the module docs);
/// `file_label` names the sweep (or calibration) file in errors, `base_label` is kept as
/// [`Sweep::base_label`].
pub fn expand_sweep(
    file_label: &str,
    base_label: String,
    base_table: &toml::Table,
    mode: SweepMode,
    axes: &[SweepAxis],
) -> Result<Sweep, InputError> {
    let err = |key: &str, reason: String| InputError::new(file_label, key, reason);
    // Axes: valid paths, scalar values, no duplicates.
    if axes.is_empty() {
        return Err(err("axis", "a sweep needs at least one [[axis]]".to_owned()));
    }
    for (i, axis) in axes.iter().enumerate() {
        if axes[..i].iter().any(|a| a.key == axis.key) {
            return Err(err(&axis.key, "the same key is swept by two axes".to_owned()));
        }
        if axis.values.is_empty() {
            return Err(err(&axis.key, "axis has no values".to_owned()));
        }
        if let Some(v) = axis.values.iter().find(|v| {
            !matches!(
                v,
                toml::Value::Integer(_) | toml::Value::Float(_) | toml::Value::String(_) | toml::Value::Boolean(_)
            )
        }) {
            return Err(err(&axis.key, format!("values must be numbers, strings or booleans, got a {}", v.type_str())));
        }
        let mut probe = toml::Table::new();
        apply_override(&mut probe, &axis.key, axis.values[0].clone()).map_err(|reason| err(&axis.key, reason))?;
        if mode == SweepMode::Zip && axis.group.is_some() {
            return Err(err(
                &axis.key,
                "`group` is only meaningful in cartesian mode (zip mode zips all axes)".to_owned(),
            ));
        }
    }

    // Groups in order of first appearance; each a list of axis indices of equal length.
    let mut groups: Vec<(String, Vec<usize>)> = Vec::new();
    for (i, axis) in axes.iter().enumerate() {
        let name = match (mode, &axis.group) {
            (SweepMode::Zip, _) => "zip".to_owned(),
            (SweepMode::Cartesian, Some(g)) => format!("group:{g}"),
            (SweepMode::Cartesian, None) => format!("axis:{i}"),
        };
        match groups.iter_mut().find(|(n, _)| *n == name) {
            Some((_, members)) => {
                let first = &axes[members[0]];
                if first.values.len() != axis.values.len() {
                    return Err(err(
                        &axis.key,
                        format!(
                            "zipped axis has {} values, but {} has {}",
                            axis.values.len(),
                            first.key,
                            first.values.len()
                        ),
                    ));
                }
                members.push(i);
            }
            None => groups.push((name, vec![i])),
        }
    }
    let lengths: Vec<usize> = groups.iter().map(|(_, m)| axes[m[0]].values.len()).collect();
    let total = lengths.iter().try_fold(1usize, |acc, &l| acc.checked_mul(l)).unwrap_or(usize::MAX);
    if total > MAX_SWEEP_CASES {
        return Err(err("axis", format!("the sweep expands to {total} cases, more than {MAX_SWEEP_CASES}")));
    }

    // Expand: odometer over the groups, last group fastest.
    let mut cases = Vec::with_capacity(total);
    let mut index = vec![0usize; groups.len()];
    for _ in 0..total {
        let mut chosen = vec![0usize; axes.len()];
        for (g, (_, members)) in groups.iter().enumerate() {
            for &a in members {
                chosen[a] = index[g];
            }
        }
        let values: Vec<(String, toml::Value)> =
            axes.iter().zip(&chosen).map(|(axis, &k)| (axis.key.clone(), axis.values[k].clone())).collect();
        let name = values.iter().map(|(k, v)| format!("{k}={}", folder_value(v))).collect::<Vec<_>>().join(",");
        let mut table = base_table.clone();
        for (key, value) in &values {
            apply_override(&mut table, key, value.clone()).map_err(|reason| err(key, reason))?;
        }
        let case = resolve_table(table, file_label, None).map_err(|e| {
            let reason = format!("{} (in sweep case {name})", e.reason);
            InputError::new(file_label, e.key, reason)
        })?;
        if cases.iter().any(|c: &SweepCase| c.name == name) {
            return Err(err(&values[0].0, format!("two sweep cases share the folder name {name}")));
        }
        cases.push(SweepCase { name, case, values });
        // Advance the odometer.
        for g in (0..groups.len()).rev() {
            index[g] += 1;
            if index[g] < lengths[g] {
                break;
            }
            index[g] = 0;
        }
    }
    Ok(Sweep { base_label, mode, keys: axes.iter().map(|a| a.key.clone()).collect(), cases })
}

/// A value as written in a folder name: integers and floats in shortest form, strings as they
/// are; characters outside `[A-Za-z0-9.+_-]` become `_`.
pub fn folder_value(value: &toml::Value) -> String {
    let raw = match value {
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Float(f) => format!("{f}"),
        toml::Value::String(s) => s.clone(),
        toml::Value::Boolean(b) => b.to_string(),
        other => other.to_string(),
    };
    raw.chars().map(|c| if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_' | '+') { c } else { '_' }).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Sweep, InputError> {
        parse_sweep_str(text, "s.toml", Path::new("."))
    }

    fn names(s: &Sweep) -> Vec<&str> {
        s.cases.iter().map(|c| c.name.as_str()).collect()
    }

    const INLINE: &str = "[base.erodent]\nimpacts = 3\n";

    #[test]
    fn set_keys_reach_every_case_but_not_the_names_and_may_not_be_swept() {
        let axis = "[[axis]]\nkey = \"erodent.angle_deg\"\nvalues = [15, 90]\n";
        let s = parse(&format!("{INLINE}[set]\n\"steady.min_impacts\" = 60\n{axis}")).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(names(&s), ["erodent.angle_deg=15", "erodent.angle_deg=90"]);
        assert!(s.cases.iter().all(|c| c.case.steady.min_impacts == 60 && c.case.erodent.impacts == 3));
        let both = parse(&format!("{INLINE}[set]\n\"erodent.angle_deg\" = 30\n{axis}"));
        assert_eq!(both.map_err(|e| e.key), Err("set.erodent.angle_deg".to_owned()));
        let table = parse(&format!("{INLINE}[set]\n\"steady\" = {{ min_impacts = 60 }}\n{axis}"));
        assert_eq!(table.map_err(|e| e.key), Err("set.steady".to_owned()));
        assert!(parse(&format!("{INLINE}[set]\n\"steady.no_such_key\" = 1\n{axis}")).is_err());
    }

    #[test]
    fn cartesian_product_runs_first_axis_slowest() {
        let s = parse(&format!(
            "{INLINE}[[axis]]\nkey = \"target.model\"\nvalues = [\"cowper-symonds\", \"johnson-cook\"]\n\
             [[axis]]\nkey = \"erodent.angle_deg\"\nvalues = [15, 90]\n"
        ))
        .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            names(&s),
            [
                "target.model=cowper-symonds,erodent.angle_deg=15",
                "target.model=cowper-symonds,erodent.angle_deg=90",
                "target.model=johnson-cook,erodent.angle_deg=15",
                "target.model=johnson-cook,erodent.angle_deg=90",
            ]
        );
        assert_eq!(s.cases[2].case.model_name(), "johnson-cook");
        assert_eq!(s.cases[2].case.erodent.angle_deg, 15.0);
        assert_eq!(s.cases[2].case.erodent.impacts, 3, "base value lost");
        assert_eq!(s.keys, ["target.model", "erodent.angle_deg"]);
    }

    #[test]
    fn zip_mode_pairs_values() {
        let s = parse(&format!(
            "{INLINE}mode = \"zip\"\n[[axis]]\nkey = \"material.johnson-cook.damage.d2\"\nvalues = [0.27, 0.20]\n\
             [[axis]]\nkey = \"material.johnson-cook.damage.d3\"\nvalues = [0.48, 1.5]\n"
        ));
        // `mode` after an inline [base] table would belong to the table: the file must be rejected
        // with the key named, not silently read.
        assert!(s.is_err(), "{s:?}");
        let s = parse(&format!(
            "mode = \"zip\"\n{INLINE}[[axis]]\nkey = \"material.johnson-cook.damage.d2\"\nvalues = [0.27, 0.20]\n\
             [[axis]]\nkey = \"material.johnson-cook.damage.d3\"\nvalues = [0.48, 1.5]\n"
        ))
        .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            names(&s),
            [
                "material.johnson-cook.damage.d2=0.27,material.johnson-cook.damage.d3=0.48",
                "material.johnson-cook.damage.d2=0.2,material.johnson-cook.damage.d3=1.5",
            ]
        );
        let d3 = s.cases[1].case.material.get("johnson-cook").and_then(|t| t.get("damage")).and_then(|t| t.get("d3"));
        assert_eq!(d3, Some(&toml::Value::Float(1.5)));
    }

    #[test]
    fn groups_zip_inside_and_cross_outside() {
        let s = parse(&format!(
            "{INLINE}[[axis]]\nkey = \"material.johnson-cook.damage.d2\"\ngroup = \"set\"\nvalues = [0.27, 0.20]\n\
             [[axis]]\nkey = \"material.johnson-cook.damage.d3\"\ngroup = \"set\"\nvalues = [0.48, 1.5]\n\
             [[axis]]\nkey = \"erodent.velocity\"\nvalues = [30, 55, 80]\n"
        ))
        .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(s.cases.len(), 6);
        assert_eq!(
            s.cases[4].name,
            "material.johnson-cook.damage.d2=0.2,material.johnson-cook.damage.d3=1.5,erodent.velocity=55"
        );
        assert_eq!(s.cases[4].values[2], ("erodent.velocity".to_owned(), toml::Value::Integer(55)));
    }

    #[test]
    fn errors_name_the_axis_key() {
        let cases = [
            ("[[axis]]\nkey = \"erodent.angle_deg\"\nvalues = [45, 95]\n", "erodent.angle_deg", "must be in (0, 90]"),
            ("[[axis]]\nkey = \"erodent.angel_deg\"\nvalues = [45]\n", "erodent.angel_deg", "unknown key path"),
            ("[[axis]]\nkey = \"erodent.angle_deg\"\nvalues = []\n", "erodent.angle_deg", "no values"),
            ("[[axis]]\nkey = \"erodent.angle_deg\"\nvalues = [\"steep\"]\n", "erodent.angle_deg", "invalid type"),
            ("[[axis]]\nkey = \"erodent.angle_deg\"\nvalues = [[1]]\n", "erodent.angle_deg", "numbers, strings or booleans"),
            (
                "[[axis]]\nkey = \"erodent.angle_deg\"\nvalues = [15]\n[[axis]]\nkey = \"erodent.angle_deg\"\nvalues = [30]\n",
                "erodent.angle_deg",
                "two axes",
            ),
            (
                "[[axis]]\nkey = \"erodent.angle_deg\"\ngroup = \"g\"\nvalues = [15, 30]\n\
                 [[axis]]\nkey = \"erodent.velocity\"\ngroup = \"g\"\nvalues = [30]\n",
                "erodent.velocity",
                "zipped axis has 1 values",
            ),
            ("[[axis]]\nkey = \"erodent.angle_deg\"\nvalues = [45, 45.0]\n", "erodent.angle_deg", "folder name"),
        ];
        for (axes, key, reason) in cases {
            match parse(&format!("{INLINE}{axes}")) {
                Ok(s) => panic!("accepted: {axes}\n{:?}", names(&s)),
                Err(e) => {
                    assert_eq!(e.file, "s.toml", "{e}");
                    assert_eq!(e.key, key, "{e}");
                    assert!(e.reason.contains(reason), "{e}: expected {reason:?}");
                }
            }
        }
    }

    #[test]
    fn invalid_base_is_reported_against_the_base() {
        let e = parse("[base.erodent]\nvelocity = -1\n[[axis]]\nkey = \"erodent.seed\"\nvalues = [1, 2]\n");
        assert_eq!(e.map_err(|e| (e.file, e.key)), Err(("s.toml [base]".to_owned(), "erodent.velocity".to_owned())));
        let e = parse("base = \"no-such-case.toml\"\n[[axis]]\nkey = \"erodent.seed\"\nvalues = [1]\n");
        assert_eq!(e.map_err(|e| e.key), Err("file".to_owned()));
        let e = parse("base = 3\n[[axis]]\nkey = \"erodent.seed\"\nvalues = [1]\n");
        assert_eq!(e.map_err(|e| e.key), Err("base".to_owned()));
        let e = parse(INLINE);
        assert_eq!(e.map_err(|e| e.key), Err("axis".to_owned()));
        let e = parse(&format!("{INLINE}[[axis]]\nkey = \"erodent.seed\"\nvalue = [1]\n"));
        assert!(e.is_err());
    }

    #[test]
    fn folder_values_are_safe_names() {
        assert_eq!(folder_value(&toml::Value::Float(1.0e-4)), "0.0001");
        assert_eq!(folder_value(&toml::Value::Float(45.0)), "45");
        assert_eq!(folder_value(&toml::Value::String("a/b c".into())), "a_b_c");
    }
}
