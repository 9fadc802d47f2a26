//! `fvpm correlations`: analytical erosion models (Finnie, Bitter, the Bitter/Finnie
//! semi-empirical form after Arabnejad et al., Dong et al.) for given impact conditions, or for
//! each recorded impact of a finished run (`--run DIR`, which also writes `DIR/correlations.csv`).
//! The models live in [`crate::correlations`].
#![deny(clippy::unwrap_used, clippy::expect_used)]

use super::CorrelationsArgs;
use crate::correlations::{
    self, evaluate_conditions, evaluate_run, kg_per_kg_to_mg_per_g, run_totals, write_correlations_csv, Constants,
    ModelErosion, CORRELATIONS_FILE, DEFAULT_CONSTANTS_LABEL,
};
use crate::error::{FvpmError, InputError};
use std::path::Path;

/// Runs `fvpm correlations`: checks the arguments, loads the constants (`--constants FILE` or
/// the built-in file) and prints a table of model, erosion in mg/g on stdout. With `--run DIR`
/// it evaluates `DIR/impacts.csv` with the erodent of `DIR/case.toml`, writes
/// `DIR/correlations.csv` atomically, and shows the run's own erosion side by side.
pub(crate) fn correlations_command(args: &CorrelationsArgs) -> Result<(), FvpmError> {
    let checks = [
        ("--velocity", args.velocity, "must be > 0", args.velocity.is_some_and(|v| v.is_finite() && v > 0.0)),
        ("--angle-deg", args.angle_deg, "must be in (0, 90]", args.angle_deg.is_some_and(|a| a > 0.0 && a <= 90.0)),
        ("--diameter", args.diameter, "must be > 0", args.diameter.is_some_and(|d| d.is_finite() && d > 0.0)),
        ("--density", args.density, "must be > 0", args.density.is_some_and(|d| d.is_finite() && d > 0.0)),
    ];
    for (flag, value, rule, ok) in checks {
        if let (Some(v), false) = (value, ok) {
            return Err(InputError::new("command line", flag, format!("{rule}, got {v}")).into());
        }
    }
    let (constants, label) = match &args.constants {
        Some(path) => (correlations::load_constants(path)?, path.display().to_string()),
        None => (Constants::builtin()?, DEFAULT_CONSTANTS_LABEL.to_owned()),
    };
    let text = match &args.run {
        Some(dir) => run_report(dir, constants, &label)?,
        None => {
            let (Some(v), Some(a)) = (args.velocity, args.angle_deg) else {
                return Err(InputError::new(
                    "command line",
                    "--velocity",
                    "--velocity and --angle-deg are required without --run",
                )
                .into());
            };
            let d = args.diameter.unwrap_or(constants.erodent.diameter);
            let rho = args.density.unwrap_or(constants.erodent.density);
            conditions_report(v, a, d, rho, &constants, &label)?
        }
    };
    print!("{text}");
    Ok(())
}

/// A number for the tables: 4 decimals in [10⁻³, 10⁴), else 3-digit scientific.
fn num(v: f64) -> String {
    if v == 0.0 {
        "0".to_owned()
    } else if (1e-3..1e4).contains(&v.abs()) {
        format!("{v:.4}")
    } else {
        format!("{v:.3e}")
    }
}

/// Table lines "model  value" (mg/g) of the totals and their parts.
fn model_lines(e: &ModelErosion) -> String {
    let mut s = format!("{:<30} {:>14}\n", "model", "erosion (mg/g)");
    for (name, v) in e.named() {
        let is_part = name.ends_with("_cutting") || name.ends_with("_deformation");
        let shown = if is_part { format!("  {name}") } else { name.to_owned() };
        s.push_str(&format!("{:<30} {:>14}\n", shown, num(kg_per_kg_to_mg_per_g(v))));
    }
    s
}

/// The report for given conditions.
fn conditions_report(v: f64, a: f64, d: f64, rho: f64, c: &Constants, label: &str) -> Result<String, FvpmError> {
    let ev = evaluate_conditions(v, a, d, rho, c)?;
    let mut s = format!(
        "conditions: v = {v} m/s, angle = {a} deg from the surface, d = {d} m, rho = {rho} kg/m3 (m = {:.4e} kg)\n",
        ev.erodent_mass_kg
    );
    s.push_str(&format!("constants: {label}\n"));
    s.push_str(&format!(
        "angles and indentation: finnie transition arctan(k/6) = {:.2} deg; bitter K = {:.4} m/s, alpha0 = {}; semi-empirical theta_c = {:.2} deg; \
         dong indentation y = {:.4e} m, w = {:.4e} m\n",
        ev.finnie_transition_angle_deg,
        ev.bitter_threshold_velocity_m_per_s,
        ev.bitter_critical_angle_deg.map_or("none (v <= K)".to_owned(), |x| format!("{x:.2} deg")),
        ev.semi_empirical_critical_angle_deg,
        ev.indentation.depth_m,
        ev.indentation.width_m,
    ));
    s.push_str(&model_lines(&ev.erosion_kg_per_kg));
    Ok(s)
}

/// The report for a finished run; writes `dir/correlations.csv`.
fn run_report(dir: &Path, mut c: Constants, label: &str) -> Result<String, FvpmError> {
    let case = crate::case::load_case(&dir.join("case.toml"))?;
    let e = &case.erodent;
    c.erodent.diameter = e.diameter;
    c.erodent.density = e.density;
    c.erodent.rigid = e.rigid;
    c.erodent.youngs_modulus = e.youngs_modulus;
    c.erodent.poisson_ratio = e.poisson_ratio;
    let rows = evaluate_run(dir, &c, e.diameter, e.density)?;
    write_correlations_csv(dir, &rows)?;
    let totals = run_totals(&rows);
    let steady = match crate::io::summary::read_summary(dir) {
        Ok(sum) => {
            let from = sum.steady_from_impact.map_or("not steady".to_owned(), |k| format!("steady from impact {k}"));
            format!("{} ({from})", num(sum.erosion_rate_mg_per_g))
        }
        Err(err) => format!("n/a ({})", err.reason),
    };
    let mut s = format!(
        "run: {} ({} impacts, erodent d = {} m, rho = {} kg/m3, {:.4e} kg in total)\nconstants: {label}\n",
        dir.display(),
        totals.impacts,
        e.diameter,
        e.density,
        totals.erodent_mass_kg
    );
    s.push_str(&format!("{:<30} {:>14}\n", "simulation, steady rate", steady));
    s.push_str(&format!(
        "{:<30} {:>14}\n",
        "simulation, all impacts",
        num(kg_per_kg_to_mg_per_g(totals.simulated_kg_per_kg))
    ));
    s.push_str(&model_lines(&totals.models_kg_per_kg));
    s.push_str(&format!("per-impact table: {}\n", dir.join(CORRELATIONS_FILE).display()));
    Ok(s)
}
