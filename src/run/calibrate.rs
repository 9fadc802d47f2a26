//! `fvpm calibrate`: fitting parameters of a case (Johnson–Cook D2, D3, optionally the friction
//! μ, …) to a measured erosion-against-angle table with Nelder–Mead over sweep runs.
//!
//! # Objective
//!
//! One evaluation at the parameter values `x` is one sweep ([`Calibration::sweep_at`]) of the
//! base case with `x` over the measured angles, run by [`run_sweep`] into `DIR/eval-NNN/`
//! (`NNN` = the evaluation's index from 000, a normal sweep folder with its `sweep.csv`). With the
//! simulated steady erosion rates `sᵢ` (each case's `summary.json`) and the measured `mᵢ` with
//! weights `wᵢ`, the objective is the weighted mean of the squared residuals
//!
//! ```text
//! J(x) = Σᵢ wᵢ rᵢ² / Σᵢ wᵢ,   rᵢ = ln(max(sᵢ, s_floor) / mᵢ)   (residual = "log", the default)
//!                             rᵢ = (sᵢ − mᵢ) / mᵢ             (residual = "relative")
//! ```
//!
//! Log residuals because erosion rates span orders of magnitude over angle and model: a factor
//! 2 off weighs the same at a grazing and at a normal angle, and the fit is not decided by the
//! largest rate alone. The floor `s_floor` (`rate_floor_mg_per_g`, default 10⁻³ × the smallest
//! measured rate) keeps a case that eroded nothing finite (`ln(s_floor/m)`, a large but ordered
//! penalty). `√J` is reported as the RMS residual (for log residuals, `exp(√J)` is the typical
//! factor between simulation and measurement).
//!
//! # Optimiser
//!
//! [`super::nelder_mead`] (why: its module docs) in the box of the parameters' `min`/`max`,
//! from their `start`. Points that Nelder–Mead asks for twice (it can, when clamping to a bound
//! maps two trial points onto one) are not run again: the first evaluation's value is reused.
//!
//! # Outputs (`DIR/`)
//!
//! * `calibration.csv`: one row per evaluated point in evaluation order — `evaluation`,
//!   `folder`, one column per parameter key, `objective`, `rms_residual`, the simulated rate at
//!   each angle (`erosion_rate_mg_per_g_at_<angle>deg`), `status` (`completed`, `interrupted`,
//!   `failed`);
//! * `calibration.json`: the state (`running`, `converged`, `max_evaluations`, `interrupted`,
//!   `failed`), the settings, and the best point with its objective, RMS residual and
//!   per-angle rates and residuals.
//!
//! Both are rewritten atomically after every evaluation, so a killed calibration still shows
//! every point evaluated so far and the best one.
//!
//! # Resuming
//!
//! Running the same calibration again into the same folder repeats Nelder–Mead from the start:
//! it is deterministic, so it asks for the same points, and each evaluation's sweep skips its
//! completed cases (reading their rates from `summary.json`) and resumes interrupted ones; new
//! work starts where the last run stopped. A raised `max_evaluations` continues a calibration
//! that ran out of evaluations. A case folder whose `case.toml` differs from what the
//! evaluation would run (the calibration file, its base case or the measured angles changed) is
//! an input error rather than a silently reused result.
//!
//! SIGINT/SIGTERM stop the running evaluation's cases at their next step with a checkpoint (the
//! sweep's own handling), or, between two evaluations, before the next one; the state is then
//! `interrupted`. A failed case stops the calibration (state `failed`): a failure (non-finite
//! values, a return map that does not converge) is a problem to look at, not a value to
//! optimise around.
#![deny(clippy::unwrap_used, clippy::expect_used)]

use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use serde::Serialize;

use super::nelder_mead::{minimize, NelderMeadError, NelderMeadOptions, Termination};
use super::sweep_runner::{
    case_dir, csv_field, material_anchor_of, recorded_case_differs, run_sweep, CaseOutcome, SweepOptions,
};
use crate::case::calibration::{Calibration, Measured, ResidualKind};
use crate::case::sweep::folder_value;
use crate::error::{FvpmError, InputError};
use crate::io::atomic::{write_atomic, write_atomic_or_in_place};
use crate::io::summary::{format_f64, read_summary};

/// File name of the table of evaluated points.
pub const CALIBRATION_CSV: &str = "calibration.csv";
/// File name of the calibration's result.
pub const CALIBRATION_JSON: &str = "calibration.json";

/// How to run a calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrateOptions {
    /// The calibration folder `DIR`.
    pub out_dir: PathBuf,
    /// The calibration file (labels the cases' `summary.json`, locates `materials/` for an
    /// inline base case).
    pub calibration_path: PathBuf,
    /// Cases (angles) run at the same time in each evaluation's sweep (≥ 1).
    pub jobs: usize,
    /// Verbosity: ≥ 0 one line per evaluation; ≥ 1 also the sweeps' own lines; −1 silent.
    pub verbosity: i8,
}

/// What happened to one evaluated point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum EvaluationStatus {
    /// Every angle's case completed; the objective is known.
    Completed,
    /// A signal stopped its sweep; it resumes when the calibration runs again.
    Interrupted,
    /// A case failed; the calibration stopped.
    Failed,
}

/// One evaluated point (a row of `calibration.csv`).
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// Index (folder `eval-NNN`).
    pub index: usize,
    /// The parameter values, in the calibration's parameter order.
    pub parameters: Vec<f64>,
    /// Simulated erosion rate per measured angle (mg/g), `None` where no completed case says.
    pub simulated: Vec<Option<f64>>,
    /// `J` (module docs), when every case completed.
    pub objective: Option<f64>,
    /// What happened.
    pub status: EvaluationStatus,
}

/// Where a calibration stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CalibrationStatus {
    /// Evaluations under way (what a killed calibration's files say).
    Running,
    /// Nelder–Mead met both tolerances.
    Converged,
    /// `max_evaluations` were spent before the tolerances were met.
    MaxEvaluations,
    /// A signal stopped it; run the same command again to continue.
    Interrupted,
    /// A case failed; the calibration stopped (`failure` says which).
    Failed,
}

/// The result of [`run_calibration`].
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationReport {
    /// Final state.
    pub status: CalibrationStatus,
    /// The evaluated points, in order.
    pub evaluations: Vec<Evaluation>,
    /// Index into `evaluations` of the best completed point.
    pub best: Option<usize>,
    /// Objective values Nelder–Mead asked for (repeated points included).
    pub objective_calls: usize,
    /// Completed Nelder–Mead iterations (0 when an interruption or a failure stopped it).
    pub iterations: usize,
    /// Why it failed, for [`CalibrationStatus::Failed`].
    pub failure: Option<String>,
    /// Where `calibration.csv` and `calibration.json` are.
    pub out_dir: PathBuf,
}

/// The residuals `rᵢ` of simulated rates against the measured points (module docs); `NaN`
/// where a simulated rate is missing.
pub fn residuals(kind: ResidualKind, floor: f64, measured: &[Measured], simulated: &[Option<f64>]) -> Vec<f64> {
    measured
        .iter()
        .zip(simulated)
        .map(|(m, s)| match (kind, s) {
            (_, None) => f64::NAN,
            (ResidualKind::Log, Some(s)) => (s.max(floor) / m.rate_mg_per_g).ln(),
            (ResidualKind::Relative, Some(s)) => (s - m.rate_mg_per_g) / m.rate_mg_per_g,
        })
        .collect()
}

/// `J = Σᵢ wᵢ rᵢ² / Σᵢ wᵢ` (module docs).
pub fn objective(measured: &[Measured], residuals: &[f64]) -> f64 {
    let (num, den) =
        measured.iter().zip(residuals).fold((0.0, 0.0), |(n, d), (m, r)| (n + m.weight * r * r, d + m.weight));
    num / den
}

/// The folder name of evaluation `index`.
pub fn eval_folder(index: usize) -> String {
    format!("eval-{index:03}")
}

/// Why the objective could not be computed.
enum Stop {
    Interrupted,
    Failed(String),
    Error(FvpmError),
}

/// Runs the calibration (module docs) into `opts.out_dir`.
///
/// Returns `Err` for input errors found before anything runs (a material value out of range at
/// the start or a corner of the box, a recorded case that differs) and for I/O errors; an
/// interrupted or failed calibration is a [`CalibrationReport`] with that status, its files
/// written.
pub fn run_calibration(cal: &Calibration, opts: &CalibrateOptions) -> Result<CalibrationReport, FvpmError> {
    check_materials(cal, opts)?;
    super::sweep_runner::create_out_dir(&opts.out_dir)?;
    // SIGINT/SIGTERM between two evaluations (each sweep has its own handlers while it runs):
    // stop before the next one instead of being killed or ignored.
    let stop = Arc::new(AtomicBool::new(false));
    let sig_ids: Vec<_> = [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM]
        .into_iter()
        .filter_map(|s| signal_hook::flag::register(s, Arc::clone(&stop)).ok())
        .collect();
    let mut state = State { evaluations: Vec::new(), seen: HashMap::new(), stop };
    let n_opt = NelderMeadOptions {
        initial_step: cal.initial_step,
        x_tolerance: cal.x_tolerance,
        f_tolerance: cal.f_tolerance,
        max_evaluations: cal.max_evaluations,
    };
    let lower: Vec<f64> = cal.parameters.iter().map(|p| p.min).collect();
    let upper: Vec<f64> = cal.parameters.iter().map(|p| p.max).collect();
    let mut calls = 0usize;
    let result = minimize(
        |x: &[f64]| {
            calls += 1;
            evaluate(cal, opts, &mut state, x, calls)
        },
        &cal.start(),
        &lower,
        &upper,
        &n_opt,
    );
    for id in sig_ids {
        signal_hook::low_level::unregister(id);
    }
    let mut error = None;
    let (status, iterations, failure) = match result {
        Ok(r) => {
            let status = match r.termination {
                Termination::Converged => CalibrationStatus::Converged,
                Termination::MaxEvaluations => CalibrationStatus::MaxEvaluations,
            };
            (status, r.iterations, None)
        }
        Err(NelderMeadError::Objective(Stop::Interrupted)) => (CalibrationStatus::Interrupted, 0, None),
        Err(NelderMeadError::Objective(Stop::Failed(why))) => (CalibrationStatus::Failed, 0, Some(why)),
        Err(NelderMeadError::Objective(Stop::Error(e))) => {
            let why = e.to_string();
            error = Some(e);
            (CalibrationStatus::Failed, 0, Some(why))
        }
        Err(NelderMeadError::Setup(reason)) => {
            return Err(FvpmError::Input(InputError::new(&cal.file_label, "parameter", reason)))
        }
    };
    let report = CalibrationReport {
        status,
        best: best_index(&state.evaluations),
        evaluations: state.evaluations,
        objective_calls: calls,
        iterations,
        failure,
        out_dir: opts.out_dir.clone(),
    };
    if let Some(e) = error {
        // An I/O error (a full disk) stopped an evaluation: calibration.json must not go on
        // saying `running`. The error itself is what the caller reports.
        if let Err(w) = write_outputs(cal, opts, &report) {
            eprintln!("calibrate: recording the failure: {w}");
        }
        return Err(e);
    }
    write_outputs(cal, opts, &report)?;
    Ok(report)
}

/// Evaluations so far, the index of each distinct point (by the bits of its values), and the
/// flag a signal raises.
struct State {
    evaluations: Vec<Evaluation>,
    seen: HashMap<Vec<u64>, usize>,
    stop: Arc<AtomicBool>,
}

/// The objective at `x` (one sweep, or a repeated point's earlier value); writes the outputs.
fn evaluate(
    cal: &Calibration,
    opts: &CalibrateOptions,
    state: &mut State,
    x: &[f64],
    call: usize,
) -> Result<f64, Stop> {
    let key: Vec<u64> = x.iter().map(|v| v.to_bits()).collect();
    if let Some(&k) = state.seen.get(&key) {
        // Only completed evaluations are in `seen`.
        return Ok(state.evaluations[k].objective.unwrap_or(f64::INFINITY));
    }
    if state.stop.load(Ordering::Relaxed) {
        return Err(Stop::Interrupted);
    }
    let index = state.evaluations.len();
    let dir = opts.out_dir.join(eval_folder(index));
    let sweep = cal.sweep_at(x).map_err(|e| Stop::Error(e.into()))?;
    for sc in &sweep.cases {
        if let Some(path) = recorded_case_differs(&dir, sc) {
            return Err(Stop::Error(FvpmError::Input(InputError::new(
                path.display().to_string(),
                "case",
                format!(
                    "was run with other inputs than evaluation {index} of {} would run (the calibration file, its base \
                     case or the measured table changed?); calibrate into another --out folder or delete {}",
                    cal.file_label,
                    opts.out_dir.display()
                ),
            ))));
        }
    }
    let mut sweep_opts = SweepOptions::new(&dir, &opts.calibration_path, opts.jobs);
    sweep_opts.verbosity = opts.verbosity.saturating_sub(1);
    let report = run_sweep(&sweep, &sweep_opts).map_err(Stop::Error)?;
    let simulated: Vec<Option<f64>> = sweep
        .cases
        .iter()
        .zip(&report.outcomes)
        .map(|(sc, o)| match o {
            CaseOutcome::Completed { .. } | CaseOutcome::Skipped => {
                read_summary(&case_dir(&dir, sc)).ok().map(|s| s.erosion_rate_mg_per_g)
            }
            _ => None,
        })
        .collect();
    let failed = report.failed_names(&sweep);
    let status = if !failed.is_empty() {
        EvaluationStatus::Failed
    } else if report.interrupted || simulated.iter().any(Option::is_none) {
        EvaluationStatus::Interrupted
    } else {
        EvaluationStatus::Completed
    };
    let objective_value = (status == EvaluationStatus::Completed).then(|| {
        let r = residuals(cal.residual, cal.rate_floor_mg_per_g, &cal.measured, &simulated);
        objective(&cal.measured, &r)
    });
    state.evaluations.push(Evaluation { index, parameters: x.to_vec(), simulated, objective: objective_value, status });
    let best = best_index(&state.evaluations);
    let progress = CalibrationReport {
        status: CalibrationStatus::Running,
        evaluations: state.evaluations.clone(),
        best,
        objective_calls: call,
        iterations: 0,
        failure: None,
        out_dir: opts.out_dir.clone(),
    };
    write_outputs(cal, opts, &progress).map_err(Stop::Error)?;
    let point = cal.parameters.iter().zip(x).map(|(p, v)| format!("{}={v}", p.key)).collect::<Vec<_>>().join(", ");
    match (status, objective_value) {
        (EvaluationStatus::Completed, Some(j)) => {
            state.seen.insert(key, index);
            if opts.verbosity >= 0 {
                let (bj, bk) =
                    best.and_then(|b| state.evaluations[b].objective.map(|j| (j, b))).unwrap_or((f64::NAN, index));
                eprintln!(
                    "calibrate [{}/{}] {point}: objective {j:.4e} (rms residual {:.3}); best {bj:.4e} at {}",
                    call,
                    cal.max_evaluations,
                    j.sqrt(),
                    eval_folder(bk)
                );
            }
            Ok(j)
        }
        (EvaluationStatus::Failed, _) => Err(Stop::Failed(format!(
            "evaluation {index} ({point}): {} failed; see {}",
            failed.join("; "),
            dir.join(super::sweep_runner::SWEEP_CSV).display()
        ))),
        _ => Err(Stop::Interrupted),
    }
}

/// The completed evaluation with the smallest objective (the first one on ties).
fn best_index(evaluations: &[Evaluation]) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (k, e) in evaluations.iter().enumerate() {
        if let Some(j) = e.objective {
            if best.is_none_or(|(_, b)| j < b) {
                best = Some((k, j));
            }
        }
    }
    best.map(|(k, _)| k)
}

/// Loads the material of the start point and of both corners of the box, so that a material
/// value out of range (`d2` < 0, …) is an input error before any run rather than a failed case.
fn check_materials(cal: &Calibration, opts: &CalibrateOptions) -> Result<(), FvpmError> {
    let anchor = material_anchor_of(&cal.base_label, &opts.calibration_path);
    let corners: [(&str, Vec<f64>); 3] = [
        ("start", cal.start()),
        ("min", cal.parameters.iter().map(|p| p.min).collect()),
        ("max", cal.parameters.iter().map(|p| p.max).collect()),
    ];
    for (which, x) in corners {
        let sweep = cal.sweep_at(&x)?;
        let Some(first) = sweep.cases.first() else { continue };
        if let Err(e) = super::setup::load_material(&first.case, Some(&anchor), &cal.file_label) {
            // The material loader names the material file and its own key (`johnson-cook.damage.d2`);
            // the user wrote the parameter's key path in the calibration file.
            let key = cal
                .parameters
                .iter()
                .find(|p| p.key.strip_prefix("material.") == Some(e.key.as_str()))
                .map_or_else(|| e.key.clone(), |p| p.key.clone());
            return Err(FvpmError::Input(InputError::new(
                &cal.file_label,
                key,
                format!("{} (with every parameter at its {which}; material file {})", e.reason, e.file),
            )));
        }
    }
    Ok(())
}

/// Header of `calibration.csv`.
pub fn calibration_csv_header(cal: &Calibration) -> Vec<String> {
    let mut h = vec!["evaluation".to_owned(), "folder".to_owned()];
    h.extend(cal.parameters.iter().map(|p| p.key.clone()));
    h.push("objective".to_owned());
    h.push("rms_residual".to_owned());
    h.extend(
        cal.measured
            .iter()
            .map(|m| format!("erosion_rate_mg_per_g_at_{}deg", folder_value(&toml::Value::Float(m.angle_deg)))),
    );
    h.push("status".to_owned());
    h
}

/// The whole text of `calibration.csv` (module docs).
pub fn calibration_csv_text(cal: &Calibration, evaluations: &[Evaluation]) -> String {
    let opt = |v: Option<f64>| v.map(format_f64).unwrap_or_default();
    let mut text = calibration_csv_header(cal).iter().map(|h| csv_field(h)).collect::<Vec<_>>().join(",");
    text.push('\n');
    for e in evaluations {
        let mut row = vec![e.index.to_string(), eval_folder(e.index)];
        row.extend(e.parameters.iter().map(|v| format_f64(*v)));
        row.push(opt(e.objective));
        row.push(opt(e.objective.map(f64::sqrt)));
        row.extend(e.simulated.iter().map(|s| opt(*s)));
        row.push(
            match e.status {
                EvaluationStatus::Completed => "completed",
                EvaluationStatus::Interrupted => "interrupted",
                EvaluationStatus::Failed => "failed",
            }
            .to_owned(),
        );
        text.push_str(&row.iter().map(|f| csv_field(f)).collect::<Vec<_>>().join(","));
        text.push('\n');
    }
    text
}

/// `calibration.json` (module docs).
#[derive(Debug, Serialize)]
struct CalibrationJson<'a> {
    status: CalibrationStatus,
    converged: bool,
    failure: Option<&'a str>,
    calibration: &'a str,
    base: &'a str,
    measured: String,
    residual: &'static str,
    objective: &'static str,
    rate_floor_mg_per_g: f64,
    optimiser: OptimiserJson,
    parameters: Vec<ParameterJson<'a>>,
    evaluations: usize,
    objective_calls: usize,
    iterations: usize,
    best: Option<BestJson>,
}

#[derive(Debug, Serialize)]
struct OptimiserJson {
    method: &'static str,
    initial_step: f64,
    x_tolerance: f64,
    f_tolerance: f64,
    max_evaluations: usize,
}

#[derive(Debug, Serialize)]
struct ParameterJson<'a> {
    key: &'a str,
    min: f64,
    max: f64,
    start: f64,
}

#[derive(Debug, Serialize)]
struct BestJson {
    evaluation: usize,
    folder: String,
    parameters: BTreeMap<String, f64>,
    objective: f64,
    rms_residual: f64,
    points: Vec<PointJson>,
}

#[derive(Debug, Serialize)]
struct PointJson {
    angle_deg: f64,
    measured_mg_per_g: f64,
    weight: f64,
    simulated_mg_per_g: Option<f64>,
    residual: f64,
}

/// The text of `calibration.json`.
pub fn calibration_json_text(cal: &Calibration, report: &CalibrationReport) -> Result<String, FvpmError> {
    let best = report.best.and_then(|b| report.evaluations.get(b)).and_then(|e| {
        let j = e.objective?;
        let r = residuals(cal.residual, cal.rate_floor_mg_per_g, &cal.measured, &e.simulated);
        Some(BestJson {
            evaluation: e.index,
            folder: eval_folder(e.index),
            parameters: cal.parameters.iter().zip(&e.parameters).map(|(p, v)| (p.key.clone(), *v)).collect(),
            objective: j,
            rms_residual: j.sqrt(),
            points: cal
                .measured
                .iter()
                .zip(&e.simulated)
                .zip(&r)
                .map(|((m, s), r)| PointJson {
                    angle_deg: m.angle_deg,
                    measured_mg_per_g: m.rate_mg_per_g,
                    weight: m.weight,
                    simulated_mg_per_g: *s,
                    residual: *r,
                })
                .collect(),
        })
    });
    let doc = CalibrationJson {
        status: report.status,
        converged: report.status == CalibrationStatus::Converged,
        failure: report.failure.as_deref(),
        calibration: &cal.file_label,
        base: &cal.base_label,
        measured: cal.measured_path.display().to_string(),
        residual: cal.residual.as_str(),
        objective: match cal.residual {
            ResidualKind::Log => "J = sum w_i r_i^2 / sum w_i, r_i = ln(max(s_i, rate_floor) / m_i)",
            ResidualKind::Relative => "J = sum w_i r_i^2 / sum w_i, r_i = (s_i - m_i) / m_i",
        },
        rate_floor_mg_per_g: cal.rate_floor_mg_per_g,
        optimiser: OptimiserJson {
            method: "nelder-mead",
            initial_step: cal.initial_step,
            x_tolerance: cal.x_tolerance,
            f_tolerance: cal.f_tolerance,
            max_evaluations: cal.max_evaluations,
        },
        parameters: cal
            .parameters
            .iter()
            .map(|p| ParameterJson { key: &p.key, min: p.min, max: p.max, start: p.start_value() })
            .collect(),
        evaluations: report.evaluations.len(),
        objective_calls: report.objective_calls,
        iterations: report.iterations,
        best,
    };
    let mut text = serde_json::to_string_pretty(&doc)
        .map_err(|e| FvpmError::Run(format!("cannot encode {CALIBRATION_JSON}: {e}")))?;
    text.push('\n');
    Ok(text)
}

/// Writes `calibration.json` (the status record: in place where an atomic replacement is
/// impossible, [`write_atomic_or_in_place`]) and `calibration.csv` (atomically).
fn write_outputs(cal: &Calibration, opts: &CalibrateOptions, report: &CalibrationReport) -> Result<(), FvpmError> {
    let json = calibration_json_text(cal, report)?;
    write_atomic_or_in_place(&opts.out_dir.join(CALIBRATION_JSON), json.as_bytes())?;
    write_atomic(&opts.out_dir.join(CALIBRATION_CSV), calibration_csv_text(cal, &report.evaluations).as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(angle_deg: f64, rate: f64, weight: f64) -> Measured {
        Measured { angle_deg, rate_mg_per_g: rate, weight }
    }

    #[test]
    fn log_and_relative_residuals_and_the_weighted_objective() {
        let measured = [m(15.0, 2.0, 1.0), m(90.0, 0.5, 3.0)];
        let sim = [Some(4.0), Some(0.5)];
        let r = residuals(ResidualKind::Log, 1e-3, &measured, &sim);
        assert!((r[0] - 2f64.ln()).abs() < 1e-15 && r[1] == 0.0, "{r:?}");
        // J = (1·ln²2 + 3·0) / 4.
        assert!((objective(&measured, &r) - 2f64.ln().powi(2) / 4.0).abs() < 1e-15);
        // A case that eroded nothing counts as the floor.
        let r0 = residuals(ResidualKind::Log, 1e-3, &measured, &[Some(0.0), Some(0.5)]);
        assert!((r0[0] - (1e-3f64 / 2.0).ln()).abs() < 1e-12, "{r0:?}");
        let rr = residuals(ResidualKind::Relative, 1e-3, &measured, &[Some(3.0), Some(0.25)]);
        assert_eq!(rr, [0.5, -0.5]);
        assert_eq!(objective(&measured, &rr), 0.25);
        // Missing rates give NaN (Nelder–Mead ranks it worst).
        let rn = residuals(ResidualKind::Log, 1e-3, &measured, &[None, Some(0.5)]);
        assert!(rn[0].is_nan() && objective(&measured, &rn).is_nan());
    }

    #[test]
    fn the_best_is_the_smallest_completed_objective() {
        let e = |index, objective: Option<f64>, status| Evaluation {
            index,
            parameters: vec![0.0],
            simulated: vec![],
            objective,
            status,
        };
        let evals = [
            e(0, Some(0.5), EvaluationStatus::Completed),
            e(1, Some(0.2), EvaluationStatus::Completed),
            e(2, Some(0.2), EvaluationStatus::Completed),
            e(3, None, EvaluationStatus::Interrupted),
        ];
        assert_eq!(best_index(&evals), Some(1));
        assert_eq!(best_index(&evals[3..]), None);
        assert_eq!(eval_folder(7), "eval-007");
        assert_eq!(eval_folder(1234), "eval-1234");
    }
}
