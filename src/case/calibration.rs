//! Calibration files (`cases/calibration/*.toml`) for `fvpm calibrate`: a base case, a measured
//! erosion-against-angle table, and the parameters to fit with their ranges.
//!
//! ```toml
//! base = "../ti64-jc-45deg.toml"   # as in a sweep file: a case path relative to this file, or
//!                                  # an inline [base] table (written last: keys after a table
//!                                  # header belong to that table)
//! measured = "erosion.csv"         # angle_deg,erosion_rate_mg_per_g[,weight | ,uncertainty_mg_per_g]
//! residual = "log"                 # "log" (default) or "relative"
//! max_evaluations = 30             # objective evaluations, each one sweep over the angles
//! x_tolerance = 0.01               # simplex size to stop at, fraction of each range [0.01]
//! f_tolerance = 0.001              # objective spread to stop at [0.001]
//! initial_step = 0.2               # initial simplex, fraction of each range [0.2]
//! # rate_floor_mg_per_g = 1.0e-3   # log residual: simulated rates below this count as this
//!                                  # [1e-3 × the smallest measured rate]
//!
//! [[parameter]]
//! key = "material.johnson-cook.damage.d2"
//! min = 0.05
//! max = 1.0
//! start = 0.27                     # [the middle of the range]
//! ```
//!
//! A parameter is any key path a sweep axis accepts that takes a number
//! (`material.johnson-cook.damage.d3`, `erodent.friction`, …) except `erodent.angle_deg`, which
//! each measured row sets. Every evaluation is the base case with the parameters' values, swept
//! over the measured angles ([`Calibration::sweep_at`]).
//!
//! # The measured table
//!
//! A CSV file with a header line; blank lines and lines starting with `#` are skipped. Columns:
//! `angle_deg` (in (0, 90], each angle once), `erosion_rate_mg_per_g` (> 0, mg of target per g
//! of erodent), and at most one of `weight` (> 0, default 1) or `uncertainty_mg_per_g` (σ > 0,
//! giving the weight `(m/σ)²`, the inverse variance of the relative or log residual to first
//! order). Other columns are errors, like unknown keys in a case.
#![deny(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::sweep::{expand_sweep, folder_value, load_base, Sweep, SweepAxis, SweepMode};
use super::{apply_override, one_line, parse_table, read_input_file};
use crate::error::InputError;

/// Most parameters one calibration may fit (Nelder–Mead slows down quickly beyond a handful).
pub const MAX_PARAMETERS: usize = 6;

/// The key every measured row sets.
pub const ANGLE_KEY: &str = "erodent.angle_deg";

/// How a simulated rate `s` is compared with a measured rate `m`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ResidualKind {
    /// `r = ln(max(s, floor) / m)`: erosion rates span orders of magnitude over angle and model,
    /// and a factor 2 too high or too low weighs the same at every angle.
    #[default]
    Log,
    /// `r = (s − m) / m`.
    Relative,
}

impl ResidualKind {
    /// The name in the calibration file (`log`, `relative`).
    pub fn as_str(self) -> &'static str {
        match self {
            ResidualKind::Log => "log",
            ResidualKind::Relative => "relative",
        }
    }
}

/// One `[[parameter]]` entry.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Parameter {
    /// Key path of the fitted value (`material.johnson-cook.damage.d2`).
    pub key: String,
    /// Lower bound.
    pub min: f64,
    /// Upper bound (> `min`).
    pub max: f64,
    /// Start value in `[min, max]`; the middle of the range when not given.
    #[serde(default)]
    pub start: Option<f64>,
}

impl Parameter {
    /// The start value: `start`, else `(min + max) / 2`.
    pub fn start_value(&self) -> f64 {
        self.start.unwrap_or(0.5 * (self.min + self.max))
    }
}

/// A measured point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measured {
    /// Impact angle from the surface, degrees.
    pub angle_deg: f64,
    /// Measured erosion rate, mg/g.
    pub rate_mg_per_g: f64,
    /// Weight of its squared residual (> 0).
    pub weight: f64,
}

/// A calibration file as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct CalibrationFile {
    base: toml::Value,
    measured: String,
    #[serde(default)]
    residual: ResidualKind,
    max_evaluations: u32,
    #[serde(default)]
    x_tolerance: Option<f64>,
    #[serde(default)]
    f_tolerance: Option<f64>,
    #[serde(default)]
    initial_step: Option<f64>,
    #[serde(default)]
    rate_floor_mg_per_g: Option<f64>,
    #[serde(default)]
    parameter: Vec<Parameter>,
}

/// Default of `x_tolerance`.
pub const DEFAULT_X_TOLERANCE: f64 = 0.01;
/// Default of `f_tolerance`.
pub const DEFAULT_F_TOLERANCE: f64 = 1e-3;
/// Default of `initial_step`.
pub const DEFAULT_INITIAL_STEP: f64 = 0.2;
/// Default floor of the log residual, as a fraction of the smallest measured rate.
pub const DEFAULT_FLOOR_FRACTION: f64 = 1e-3;

/// A parsed and validated calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// The calibration file as named (errors and labels).
    pub file_label: String,
    /// Where the base case came from (as [`Sweep::base_label`]).
    pub base_label: String,
    /// The base case table as written.
    pub base_table: toml::Table,
    /// The measured table's path (relative to the calibration file's folder when written so).
    pub measured_path: PathBuf,
    /// The measured points, in file order.
    pub measured: Vec<Measured>,
    /// How residuals are formed.
    pub residual: ResidualKind,
    /// Floor of simulated rates in the log residual, mg/g (> 0).
    pub rate_floor_mg_per_g: f64,
    /// The fitted parameters.
    pub parameters: Vec<Parameter>,
    /// Most objective evaluations (≥ 1).
    pub max_evaluations: usize,
    /// Simplex size to stop at (fraction of each range).
    pub x_tolerance: f64,
    /// Objective spread to stop at.
    pub f_tolerance: f64,
    /// Initial simplex step (fraction of each range, in (0, 1]).
    pub initial_step: f64,
}

impl Calibration {
    /// The sweep of one evaluation: the base case with parameter `i` set to `x[i]`, one case per
    /// measured angle (in the measured table's order, folders `erodent.angle_deg=15`, …).
    pub fn sweep_at(&self, x: &[f64]) -> Result<Sweep, InputError> {
        let mut table = self.base_table.clone();
        for (p, &v) in self.parameters.iter().zip(x) {
            apply_override(&mut table, &p.key, toml::Value::Float(v))
                .map_err(|reason| InputError::new(&self.file_label, &p.key, reason))?;
        }
        let axis = SweepAxis {
            key: ANGLE_KEY.to_owned(),
            values: self.measured.iter().map(|m| toml::Value::Float(m.angle_deg)).collect(),
            group: None,
        };
        expand_sweep(&self.file_label, self.base_label.clone(), &table, SweepMode::Cartesian, &[axis])
    }

    /// The parameters' start values.
    pub fn start(&self) -> Vec<f64> {
        self.parameters.iter().map(Parameter::start_value).collect()
    }
}

/// Reads and validates a calibration file and its measured table. Errors name the calibration
/// file (or the measured CSV, or the base case file) with the key and the reason.
pub fn load_calibration(path: &Path) -> Result<Calibration, InputError> {
    let label = path.display().to_string();
    let text = read_input_file(path, &label)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    parse_calibration_str(&text, &label, &dir)
}

/// Parses a calibration file's text; `file_label` names it in errors, and `base` and `measured`
/// paths are taken relative to `base_dir`.
pub fn parse_calibration_str(text: &str, file_label: &str, base_dir: &Path) -> Result<Calibration, InputError> {
    let table = parse_table(text, file_label)?;
    let file: CalibrationFile = toml::Value::Table(table).try_into().map_err(|e: toml::de::Error| {
        let key = super::error_key_path(&e).unwrap_or_else(|| "calibration".to_owned());
        InputError::new(file_label, key, one_line(e.message()))
    })?;
    let err = |key: &str, reason: String| InputError::new(file_label, key, reason);

    let (base_label, base_table) = load_base(file.base, file_label, base_dir)?;

    // Optimiser settings.
    if file.max_evaluations == 0 {
        return Err(err("max_evaluations", "must be ≥ 1, got 0".to_owned()));
    }
    let positive_or = |key: &str, v: Option<f64>, default: f64, allow_zero: bool| -> Result<f64, InputError> {
        let v = v.unwrap_or(default);
        let ok = v.is_finite() && (v > 0.0 || (allow_zero && v == 0.0));
        if ok {
            Ok(v)
        } else {
            Err(err(key, format!("must be {} and finite, got {v}", if allow_zero { "≥ 0" } else { "> 0" })))
        }
    };
    let x_tolerance = positive_or("x_tolerance", file.x_tolerance, DEFAULT_X_TOLERANCE, true)?;
    let f_tolerance = positive_or("f_tolerance", file.f_tolerance, DEFAULT_F_TOLERANCE, true)?;
    let initial_step = positive_or("initial_step", file.initial_step, DEFAULT_INITIAL_STEP, false)?;
    if initial_step > 1.0 {
        return Err(err("initial_step", format!("is a fraction of each range and must be ≤ 1, got {initial_step}")));
    }

    // Parameters.
    if file.parameter.is_empty() {
        return Err(err("parameter", "a calibration needs at least one [[parameter]]".to_owned()));
    }
    if file.parameter.len() > MAX_PARAMETERS {
        return Err(err(
            "parameter",
            format!("{} parameters, at most {MAX_PARAMETERS} can be fitted", file.parameter.len()),
        ));
    }
    for (i, p) in file.parameter.iter().enumerate() {
        let key = p.key.as_str();
        if file.parameter[..i].iter().any(|q| q.key == p.key) {
            return Err(err(key, "the same key is fitted twice".to_owned()));
        }
        if key == ANGLE_KEY {
            return Err(err(key, "the angle is set by each measured row and cannot be fitted".to_owned()));
        }
        let mut probe = toml::Table::new();
        apply_override(&mut probe, key, toml::Value::Float(p.min)).map_err(|reason| err(key, reason))?;
        if !(p.min.is_finite() && p.max.is_finite() && p.min < p.max) {
            return Err(err(key, format!("min and max must be finite with min < max, got [{}, {}]", p.min, p.max)));
        }
        let start = p.start_value();
        if !(start.is_finite() && p.min <= start && start <= p.max) {
            return Err(err(key, format!("start {start} is outside [{}, {}]", p.min, p.max)));
        }
    }

    // The measured table.
    let measured_path = base_dir.join(&file.measured);
    let measured = load_measured(&measured_path)?;
    let min_rate = measured.iter().map(|m| m.rate_mg_per_g).fold(f64::INFINITY, f64::min);
    let rate_floor_mg_per_g =
        positive_or("rate_floor_mg_per_g", file.rate_floor_mg_per_g, DEFAULT_FLOOR_FRACTION * min_rate, false)?;

    let cal = Calibration {
        file_label: file_label.to_owned(),
        base_label,
        base_table,
        measured_path,
        measured,
        residual: file.residual,
        rate_floor_mg_per_g,
        parameters: file.parameter,
        max_evaluations: usize::try_from(file.max_evaluations).unwrap_or(usize::MAX),
        x_tolerance,
        f_tolerance,
        initial_step,
    };
    // Every case of the start point and of the two corners of the box must be a valid case
    // (the material values are checked when the run loads its material).
    let corners: [(&str, Vec<f64>); 3] = [
        ("start", cal.start()),
        ("min", cal.parameters.iter().map(|p| p.min).collect()),
        ("max", cal.parameters.iter().map(|p| p.max).collect()),
    ];
    for (which, x) in corners {
        cal.sweep_at(&x).map_err(|e| {
            InputError::new(e.file, e.key, format!("{} (with every parameter at its {which})", e.reason))
        })?;
    }
    Ok(cal)
}

/// Columns of the measured table.
const ANGLE_COLUMN: &str = "angle_deg";
const RATE_COLUMN: &str = "erosion_rate_mg_per_g";
const WEIGHT_COLUMN: &str = "weight";
const UNCERTAINTY_COLUMN: &str = "uncertainty_mg_per_g";

/// Reads the measured table (see the module docs).
pub fn load_measured(path: &Path) -> Result<Vec<Measured>, InputError> {
    let label = path.display().to_string();
    let text = read_input_file(path, &label)?;
    parse_measured_str(&text, &label)
}

/// Parses the measured table's text; `file_label` names it in errors (keys are
/// `line L, <column>`).
pub fn parse_measured_str(text: &str, file_label: &str) -> Result<Vec<Measured>, InputError> {
    let mut lines =
        text.lines().enumerate().map(|(i, l)| (i + 1, l.trim())).filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((header_line, header)) = lines.next() else {
        return Err(InputError::new(file_label, "header", "the table is empty (expected a header line)"));
    };
    let columns: Vec<&str> = header.split(',').map(str::trim).collect();
    let at = |line: usize, col: &str| format!("line {line}, {col}");
    for (i, c) in columns.iter().enumerate() {
        if ![ANGLE_COLUMN, RATE_COLUMN, WEIGHT_COLUMN, UNCERTAINTY_COLUMN].contains(c) {
            return Err(InputError::new(
                file_label,
                at(header_line, c),
                format!(
                    "unknown column (expected {ANGLE_COLUMN}, {RATE_COLUMN} and at most one of {WEIGHT_COLUMN}, \
                     {UNCERTAINTY_COLUMN})"
                ),
            ));
        }
        if columns[..i].contains(c) {
            return Err(InputError::new(file_label, at(header_line, c), "column appears twice"));
        }
    }
    let find = |c: &str| columns.iter().position(|h| *h == c);
    let (Some(angle_at), Some(rate_at)) = (find(ANGLE_COLUMN), find(RATE_COLUMN)) else {
        return Err(InputError::new(
            file_label,
            at(header_line, "header"),
            format!("needs the columns {ANGLE_COLUMN} and {RATE_COLUMN}, got {header:?}"),
        ));
    };
    let (weight_at, sigma_at) = (find(WEIGHT_COLUMN), find(UNCERTAINTY_COLUMN));
    if weight_at.is_some() && sigma_at.is_some() {
        return Err(InputError::new(
            file_label,
            at(header_line, "header"),
            format!("give {WEIGHT_COLUMN} or {UNCERTAINTY_COLUMN}, not both"),
        ));
    }

    let mut points: Vec<Measured> = Vec::new();
    for (line, row) in lines {
        let fields: Vec<&str> = row.split(',').map(str::trim).collect();
        if fields.len() != columns.len() {
            return Err(InputError::new(
                file_label,
                format!("line {line}"),
                format!("{} fields, the header has {}", fields.len(), columns.len()),
            ));
        }
        let number = |k: usize| -> Result<f64, InputError> {
            let text = fields[k];
            let v: f64 = text
                .parse()
                .map_err(|_| InputError::new(file_label, at(line, columns[k]), format!("not a number: {text:?}")))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(InputError::new(file_label, at(line, columns[k]), format!("must be finite, got {text}")))
            }
        };
        let angle_deg = number(angle_at)?;
        if !(angle_deg > 0.0 && angle_deg <= 90.0) {
            return Err(InputError::new(
                file_label,
                at(line, ANGLE_COLUMN),
                format!("must be in (0, 90], got {angle_deg}"),
            ));
        }
        // Angles name the case folders: two that give the same name would share one run.
        let name = folder_value(&toml::Value::Float(angle_deg));
        if points.iter().any(|p| folder_value(&toml::Value::Float(p.angle_deg)) == name) {
            return Err(InputError::new(
                file_label,
                at(line, ANGLE_COLUMN),
                format!("angle {angle_deg} appears twice"),
            ));
        }
        let rate = number(rate_at)?;
        if rate <= 0.0 {
            return Err(InputError::new(file_label, at(line, RATE_COLUMN), format!("must be > 0, got {rate}")));
        }
        let weight = match (weight_at, sigma_at) {
            (Some(k), _) => {
                let w = number(k)?;
                if w <= 0.0 {
                    return Err(InputError::new(file_label, at(line, WEIGHT_COLUMN), format!("must be > 0, got {w}")));
                }
                w
            }
            (None, Some(k)) => {
                let sigma = number(k)?;
                if sigma <= 0.0 {
                    return Err(InputError::new(
                        file_label,
                        at(line, UNCERTAINTY_COLUMN),
                        format!("must be > 0, got {sigma}"),
                    ));
                }
                (rate / sigma).powi(2)
            }
            (None, None) => 1.0,
        };
        points.push(Measured { angle_deg, rate_mg_per_g: rate, weight });
    }
    if points.is_empty() {
        return Err(InputError::new(file_label, at(header_line, "header"), "the table has no data rows"));
    }
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;

    const CSV: &str = "# synthetic\nangle_deg,erosion_rate_mg_per_g\n30, 2.0\n\n90,0.5\n";

    fn parse(text: &str) -> Result<Calibration, InputError> {
        // One folder per call: tests run in parallel and would otherwise rewrite each other's
        // table while it is read.
        static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let k = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("fvpm-calibration-unit-{}-{k}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(dir.join("m.csv"), CSV).unwrap_or_else(|e| panic!("{e}"));
        parse_calibration_str(text, "c.toml", &dir)
    }

    const GOOD: &str = "measured = \"m.csv\"\nmax_evaluations = 5\n\
        [[parameter]]\nkey = \"material.johnson-cook.damage.d2\"\nmin = 0.1\nmax = 0.5\nstart = 0.27\n\
        [[parameter]]\nkey = \"erodent.friction\"\nmin = 0.0\nmax = 1.0\n\
        [base.erodent]\nimpacts = 2\n";

    #[test]
    fn a_calibration_expands_to_one_sweep_case_per_angle() {
        let c = parse(GOOD).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(c.start(), [0.27, 0.5]);
        assert_eq!(c.measured.len(), 2);
        assert_eq!(c.measured[0], Measured { angle_deg: 30.0, rate_mg_per_g: 2.0, weight: 1.0 });
        assert_eq!(c.residual, ResidualKind::Log);
        assert_eq!(c.rate_floor_mg_per_g, 0.5e-3);
        assert_eq!((c.x_tolerance, c.f_tolerance, c.initial_step), (0.01, 1e-3, 0.2));
        let s = c.sweep_at(&[0.3, 0.25]).unwrap_or_else(|e| panic!("{e}"));
        let names: Vec<&str> = s.cases.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["erodent.angle_deg=30", "erodent.angle_deg=90"]);
        let case = &s.cases[1].case;
        assert_eq!((case.erodent.angle_deg, case.erodent.friction, case.erodent.impacts), (90.0, 0.25, 2));
        let d2 = case.material.get("johnson-cook").and_then(|t| t.get("damage")).and_then(|t| t.get("d2"));
        assert_eq!(d2, Some(&toml::Value::Float(0.3)));
    }

    #[test]
    fn bad_calibrations_name_the_key() {
        let p2 = "[[parameter]]\nkey = \"erodent.friction\"\nmin = 0.0\nmax = 1.0\n";
        let cases: Vec<(String, &str, &str)> = vec![
            (GOOD.replace("max_evaluations = 5", "max_evaluations = 0"), "max_evaluations", "≥ 1"),
            (GOOD.replace("max_evaluations = 5\n", ""), "calibration", "max_evaluations"),
            (GOOD.replace("max = 0.5", "max = 0.05"), "material.johnson-cook.damage.d2", "min < max"),
            (GOOD.replace("start = 0.27", "start = 0.7"), "material.johnson-cook.damage.d2", "outside"),
            (GOOD.replace("\"erodent.friction\"", "\"erodent.angle_deg\""), "erodent.angle_deg", "cannot be fitted"),
            (GOOD.replace("\"erodent.friction\"", "\"erodent.frction\""), "erodent.frction", "unknown key path"),
            (GOOD.replace("min = 0.0\nmax = 1.0", "min = -1.0\nmax = 1.0"), "erodent.friction", "at its min"),
            (
                GOOD.replace("\"erodent.friction\"", "\"material.johnson-cook.damage.d2\""),
                "material.johnson-cook.damage.d2",
                "twice",
            ),
            (GOOD.replace("\"erodent.friction\"", "\"erodent.impacts\""), "erodent.impacts", "invalid type"),
            (format!("residual = \"square\"\n{GOOD}"), "residual", "unknown variant"),
            (format!("x_tolerance = -1.0\n{GOOD}"), "x_tolerance", "≥ 0"),
            (format!("initial_step = 2.0\n{GOOD}"), "initial_step", "≤ 1"),
            (format!("rate_floor_mg_per_g = 0.0\n{GOOD}"), "rate_floor_mg_per_g", "> 0"),
            (format!("colour = 1\n{GOOD}"), "colour", "unknown field"),
            (GOOD.replace("m.csv", "no-such.csv"), "file", "cannot be read"),
            (
                "measured = \"m.csv\"\nmax_evaluations = 5\n[base.erodent]\nimpacts = 2\n".to_owned(),
                "parameter",
                "at least one",
            ),
            (
                format!(
                    "{}{p2}{p2}{p2}{p2}{p2}[base.erodent]\nimpacts = 2\n",
                    GOOD.split("[base").next().unwrap_or_default()
                ),
                "parameter",
                "at most",
            ),
        ];
        for (text, key, reason) in cases {
            match parse(&text) {
                Ok(c) => panic!("accepted ({key}): {c:?}"),
                Err(e) => {
                    assert!(e.key == key || e.reason.contains(key), "{e} (expected key {key})");
                    assert!(e.reason.contains(reason), "{e}: expected {reason:?}");
                }
            }
        }
    }

    #[test]
    fn measured_tables_are_checked_row_by_row() {
        let ok = parse_measured_str("angle_deg,erosion_rate_mg_per_g,uncertainty_mg_per_g\n15,4.0,1.0\n", "m.csv")
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(ok[0].weight, 16.0);
        let w = parse_measured_str("erosion_rate_mg_per_g,angle_deg,weight\n4.0,15,0.5\n", "m.csv")
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(w[0], Measured { angle_deg: 15.0, rate_mg_per_g: 4.0, weight: 0.5 });
        let h = "angle_deg,erosion_rate_mg_per_g\n";
        for (text, key, reason) in [
            ("", "header", "empty"),
            ("# only a comment\n", "header", "empty"),
            (h, "line 1, header", "no data rows"),
            ("angle,erosion_rate_mg_per_g\n", "line 1, angle", "unknown column"),
            ("angle_deg,angle_deg\n", "line 1, angle_deg", "twice"),
            ("angle_deg,weight\n", "line 1, header", "needs the columns"),
            ("angle_deg,erosion_rate_mg_per_g,weight,uncertainty_mg_per_g\n", "line 1, header", "not both"),
            ("angle_deg,erosion_rate_mg_per_g\n15\n", "line 2", "1 fields"),
            ("angle_deg,erosion_rate_mg_per_g\n#\n15,x\n", "line 3, erosion_rate_mg_per_g", "not a number"),
            ("angle_deg,erosion_rate_mg_per_g\n95,1\n", "line 2, angle_deg", "(0, 90]"),
            ("angle_deg,erosion_rate_mg_per_g\n0,1\n", "line 2, angle_deg", "(0, 90]"),
            ("angle_deg,erosion_rate_mg_per_g\nnan,1\n", "line 2, angle_deg", "finite"),
            ("angle_deg,erosion_rate_mg_per_g\n15,1\n15.0,2\n", "line 3, angle_deg", "twice"),
            ("angle_deg,erosion_rate_mg_per_g\n15,0\n", "line 2, erosion_rate_mg_per_g", "> 0"),
            ("angle_deg,erosion_rate_mg_per_g,weight\n15,1,-1\n", "line 2, weight", "> 0"),
            ("angle_deg,erosion_rate_mg_per_g,uncertainty_mg_per_g\n15,1,0\n", "line 2, uncertainty_mg_per_g", "> 0"),
        ] {
            match parse_measured_str(text, "m.csv") {
                Ok(p) => panic!("accepted {text:?}: {p:?}"),
                Err(e) => {
                    assert_eq!((e.file.as_str(), e.key.as_str()), ("m.csv", key), "{e}");
                    assert!(e.reason.contains(reason), "{e}: expected {reason:?}");
                    assert!(!e.to_string().contains('\n'));
                }
            }
        }
    }
}
