//! Range and consistency checks of a resolved case → [`InputError`] `{ file, key, reason }`.
//!
//! The first violated rule is reported, in the order of the file (target, erodent, numerics,
//! steady). Reasons follow the contract's style: `must be > 0, got -55`.
#![deny(clippy::unwrap_used, clippy::expect_used)]

use super::{fmt_num, ResolvedCase, MODEL_NAMES};
use crate::error::InputError;
use crate::material::ModelName;

/// Smallest accepted support radius factor κ = h/Δx. Spheres of radius h centred on a cubic
/// lattice of spacing Δx cover space only if h ≥ √3/2·Δx ≈ 0.866·Δx (half the cube diagonal);
/// 0.87 rounds that up so that cube centres are covered with a non-zero overlap.
pub const KAPPA_MIN: f64 = 0.87;

/// Largest accepted support radius factor κ = h/Δx (beyond 2 the stencil grows to hundreds of
/// neighbours for no gain in a first-order method).
pub const KAPPA_MAX: f64 = 2.0;

/// Largest accepted number of refinement levels (level 5 has a spacing 32·Δx₀).
pub const MAX_LEVELS: u32 = 6;

/// Crater allowance of the reach check, in erodent diameters: `fine_width` must be at least
/// `spot_diameter + CRATER_ALLOWANCE_DIAMETERS·diameter`. A sphere of diameter d pressed to a
/// depth δ leaves a contact circle of diameter 2·√(d·δ); for the deep indents of repeated impacts
/// (δ ≈ d/16) that is d/2, so the finest box holds every impact point plus a crater radius on each
/// side.
pub const CRATER_ALLOWANCE_DIAMETERS: f64 = 0.5;

/// Crater depth allowance of the reach check, in erodent diameters (δ ≈ d/16, the deep indent of
/// [`CRATER_ALLOWANCE_DIAMETERS`]): a sphere arriving at angle α reaches the floor of a pit that
/// deep `δ/tan α` downstream of where its flight line crosses the original surface, so the reach
/// grows by that drift at low angles (23 µm for a 100 µm sphere at 15°, 0 at 90°).
pub const CRATER_DEPTH_ALLOWANCE_DIAMETERS: f64 = 1.0 / 16.0;

/// Smallest finest-box depth, in finest spacings (the plastic zone below an indent must lie in
/// the finest level).
const MIN_FINE_DEPTH_LAYERS: f64 = 4.0;

/// Relative slack of the geometric checks, so that values written exactly at a limit
/// (`fine_depth = 4e-5` with `finest_spacing = 1e-5`) are not rejected by round-off.
const GEOMETRY_SLACK: f64 = 1e-9;

/// Checks every range and consistency rule of a resolved case; `file` is the file named in the
/// error.
///
/// Rules: positive finite lengths, densities, moduli and speed; κ in [[`KAPPA_MIN`],
/// [`KAPPA_MAX`]]; `levels` in 1..=[`MAX_LEVELS`]; angle in (0, 90]°; μ ≥ 0; ν in (0, 0.5);
/// impacts ≥ 1; cfl in (0, 1]; penalty factor ≥ 1; the finest box larger than the erodent's reach
/// (see [`CRATER_ALLOWANCE_DIAMETERS`]) and at least 4 spacings deep; fixed plus damping layers
/// fewer than the layers of the coarsest level below the finer box; model one of
/// [`MODEL_NAMES`]; material a plain file stem.
pub fn validate(case: &ResolvedCase, file: &str) -> Result<(), InputError> {
    let err = |key: &str, reason: String| Err(InputError::new(file, key, reason));
    let t = &case.target;
    let e = &case.erodent;
    let n = &case.numerics;
    let s = &case.steady;

    // [target]
    if !is_plain_stem(&t.material) {
        return err(
            "target.material",
            format!(
                "must be a file stem in materials/ (letters, digits, '-', '_', '.'; no path), got {:?}",
                t.material
            ),
        );
    }
    if ModelName::parse(&t.model).is_none() {
        return err("target.model", format!("unknown model {:?}, expected one of {}", t.model, MODEL_NAMES.join(", ")));
    }
    positive(file, "target.finest_spacing", t.finest_spacing)?;
    if t.levels < 1 || t.levels > MAX_LEVELS {
        return err("target.levels", format!("must be in 1..={MAX_LEVELS}, got {}", t.levels));
    }
    positive(file, "target.kappa", t.kappa)?;
    if !(KAPPA_MIN..=KAPPA_MAX).contains(&t.kappa) {
        return err(
            "target.kappa",
            format!(
                "must be in [{KAPPA_MIN}, {KAPPA_MAX}] (supports cover space only for kappa >= sqrt(3)/2), got {}",
                fmt_num(t.kappa)
            ),
        );
    }
    positive(file, "target.fine_width", t.fine_width)?;
    positive(file, "target.fine_depth", t.fine_depth)?;
    if t.buffer_layers < 1 {
        return err("target.buffer_layers", format!("must be >= 1, got {}", t.buffer_layers));
    }
    if t.fixed_layers < 1 {
        return err("target.fixed_layers", format!("must be >= 1 (the block must be held), got {}", t.fixed_layers));
    }
    non_negative(file, "target.damping_rate", t.damping_rate)?;

    // [erodent]
    positive(file, "erodent.diameter", e.diameter)?;
    positive(file, "erodent.density", e.density)?;
    positive(file, "erodent.youngs_modulus", e.youngs_modulus)?;
    if !(e.poisson_ratio > 0.0 && e.poisson_ratio < 0.5) {
        return err("erodent.poisson_ratio", format!("must be in (0, 0.5), got {}", fmt_num(e.poisson_ratio)));
    }
    positive(file, "erodent.velocity", e.velocity)?;
    if !(e.angle_deg > 0.0 && e.angle_deg <= 90.0) {
        return err("erodent.angle_deg", format!("must be in (0, 90], got {}", fmt_num(e.angle_deg)));
    }
    non_negative(file, "erodent.friction", e.friction)?;
    if e.impacts < 1 {
        return err("erodent.impacts", format!("must be >= 1, got {}", e.impacts));
    }
    non_negative(file, "erodent.spot_diameter", e.spot_diameter)?;
    non_negative(file, "erodent.start_gap", e.start_gap)?;
    non_negative(file, "erodent.launch_interval", e.launch_interval)?;

    // The finest box must hold every impact point plus a crater (target and erodent together),
    // and at low angles the downstream drift of the contact into a pit.
    let alpha = e.angle_deg.to_radians();
    let drift = if e.angle_deg < 90.0 { CRATER_DEPTH_ALLOWANCE_DIAMETERS * e.diameter / alpha.tan() } else { 0.0 };
    let reach = e.spot_diameter + CRATER_ALLOWANCE_DIAMETERS * e.diameter + drift;
    if t.fine_width < reach * (1.0 - GEOMETRY_SLACK) {
        return err(
            "target.fine_width",
            format!(
                "smaller than the erodent's reach (spot_diameter + {CRATER_ALLOWANCE_DIAMETERS} x diameter + \
                 downstream drift diameter/16/tan(angle) = {} m), got {} m",
                fmt_num(reach),
                fmt_num(t.fine_width)
            ),
        );
    }
    let min_depth = MIN_FINE_DEPTH_LAYERS * t.finest_spacing;
    if t.fine_depth < min_depth * (1.0 - GEOMETRY_SLACK) {
        return err(
            "target.fine_depth",
            format!(
                "smaller than the erodent's reach ({MIN_FINE_DEPTH_LAYERS} x finest_spacing = {} m), got {} m",
                fmt_num(min_depth),
                fmt_num(t.fine_depth)
            ),
        );
    }
    // Fixed and absorbing layers are layers of the coarsest level; they must leave free layers.
    let available = if t.levels > 1 {
        u64::from(t.buffer_layers)
    } else {
        (t.fine_depth / t.finest_spacing * (1.0 + GEOMETRY_SLACK)).floor() as u64
    };
    let used = u64::from(t.fixed_layers) + u64::from(t.damping_layers);
    if used >= available {
        return err(
            "target.damping_layers",
            format!(
                "fixed_layers + damping_layers = {used} must be fewer than the {available} layers of the coarsest level \
                 below the finer box ({})",
                if t.levels > 1 { "target.buffer_layers" } else { "fine_depth / finest_spacing" }
            ),
        );
    }

    // [numerics]
    if !(n.cfl > 0.0 && n.cfl <= 1.0) {
        return err("numerics.cfl", format!("must be in (0, 1], got {}", fmt_num(n.cfl)));
    }
    if !(n.penalty_factor.is_finite() && n.penalty_factor >= 1.0) {
        return err("numerics.penalty_factor", format!("must be >= 1, got {}", fmt_num(n.penalty_factor)));
    }
    if !(n.contact_cfl > 0.0 && n.contact_cfl <= 1.0) {
        return err("numerics.contact_cfl", format!("must be in (0, 1], got {}", fmt_num(n.contact_cfl)));
    }
    positive(file, "numerics.max_impact_time", n.max_impact_time)?;
    non_negative(file, "numerics.relaxation_time", n.relaxation_time)?;
    non_negative(file, "numerics.relaxation_damping", n.relaxation_damping)?;
    if !(n.relaxation_energy_fraction >= 0.0 && n.relaxation_energy_fraction < 1.0) {
        return err(
            "numerics.relaxation_energy_fraction",
            format!("must be in [0, 1), got {}", fmt_num(n.relaxation_energy_fraction)),
        );
    }
    if !(n.relaxation_step_factor.is_finite() && n.relaxation_step_factor >= 1.0) {
        return err(
            "numerics.relaxation_step_factor",
            format!("must be >= 1, got {}", fmt_num(n.relaxation_step_factor)),
        );
    }
    if !(n.geometry_tolerance >= 0.0 && n.geometry_tolerance < 1.0) {
        return err("numerics.geometry_tolerance", format!("must be in [0, 1), got {}", fmt_num(n.geometry_tolerance)));
    }
    if !(n.ale_shift >= 0.0 && n.ale_shift <= 0.5) {
        return err("numerics.ale_shift", format!("must be in [0, 0.5], got {}", fmt_num(n.ale_shift)));
    }
    positive(file, "numerics.ale_distortion", n.ale_distortion)?;
    if n.multirate && n.ale_shift > 0.0 {
        return err(
            "numerics.multirate",
            "cannot be combined with numerics.ale_shift > 0 (the ALE remap is single-rate)".into(),
        );
    }
    non_negative(file, "numerics.stress_reconstruction", n.stress_reconstruction)?;
    if !(n.riemann_dissipation >= 0.0 && n.riemann_dissipation <= 1.0) {
        return err(
            "numerics.riemann_dissipation",
            format!("must be in [0, 1], got {}", fmt_num(n.riemann_dissipation)),
        );
    }

    // [damage]
    let l = case.damage.length;
    if case.damage.regularisation == super::Regularisation::Nonlocal && !(l.is_finite() && l > 0.0) {
        return err("damage.length", format!("must be > 0 with regularisation = \"nonlocal\", got {}", fmt_num(l)));
    }
    non_negative(file, "damage.length", l)?;

    // [steady]
    if s.min_impacts < 2 {
        return err("steady.min_impacts", format!("must be >= 2 (a slope needs two points), got {}", s.min_impacts));
    }
    if !(s.confidence > 0.0 && s.confidence < 1.0) {
        return err("steady.confidence", format!("must be in (0, 1), got {}", fmt_num(s.confidence)));
    }
    if !(s.early_stop_relative_ci >= 0.0 && s.early_stop_relative_ci < 1.0) {
        return err(
            "steady.early_stop_relative_ci",
            format!(
                "must be in [0, 1) (a steady rate's interval is always narrower than the rate), got {}",
                fmt_num(s.early_stop_relative_ci)
            ),
        );
    }
    Ok(())
}

/// `value` must be finite and > 0.
fn positive(file: &str, key: &str, value: f64) -> Result<(), InputError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(InputError::new(file, key, format!("must be > 0, got {}", fmt_num(value))))
    }
}

/// `value` must be finite and ≥ 0.
fn non_negative(file: &str, key: &str, value: f64) -> Result<(), InputError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(InputError::new(file, key, format!("must be >= 0, got {}", fmt_num(value))))
    }
}

/// A plain file stem: non-empty ASCII letters, digits, `-`, `_`, `.`, not starting with `.`.
fn is_plain_stem(stem: &str) -> bool {
    !stem.is_empty()
        && !stem.starts_with('.')
        && stem.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key_of(mutate: impl FnOnce(&mut ResolvedCase)) -> Option<String> {
        let mut c = ResolvedCase::default();
        mutate(&mut c);
        validate(&c, "t.toml").err().map(|e| e.key)
    }

    #[test]
    fn defaults_are_valid() {
        assert_eq!(validate(&ResolvedCase::default(), "t.toml"), Ok(()));
    }

    #[test]
    fn each_rule_names_its_key() {
        let k = |s: &str| Some(s.to_owned());
        assert_eq!(key_of(|c| c.erodent.velocity = 0.0), k("erodent.velocity"));
        assert_eq!(key_of(|c| c.erodent.velocity = f64::INFINITY), k("erodent.velocity"));
        assert_eq!(key_of(|c| c.erodent.angle_deg = f64::NAN), k("erodent.angle_deg"));
        assert_eq!(key_of(|c| c.erodent.angle_deg = 90.0), None);
        assert_eq!(key_of(|c| c.numerics.multirate = true), None);
        let multirate_with_ale = |c: &mut ResolvedCase| {
            c.numerics.multirate = true;
            c.numerics.ale_shift = 0.01;
        };
        assert_eq!(key_of(multirate_with_ale), k("numerics.multirate"));
        assert_eq!(key_of(|c| c.erodent.angle_deg = 90.5), k("erodent.angle_deg"));
        assert_eq!(key_of(|c| c.erodent.poisson_ratio = 0.5), k("erodent.poisson_ratio"));
        assert_eq!(key_of(|c| c.erodent.friction = 0.0), None);
        assert_eq!(key_of(|c| c.erodent.friction = -0.1), k("erodent.friction"));
        assert_eq!(key_of(|c| c.target.kappa = 0.86), k("target.kappa"));
        assert_eq!(key_of(|c| c.target.kappa = 2.01), k("target.kappa"));
        assert_eq!(key_of(|c| c.target.levels = 7), k("target.levels"));
        assert_eq!(key_of(|c| c.target.levels = 6), None);
        assert_eq!(key_of(|c| c.target.material = "../etc/x".into()), k("target.material"));
        assert_eq!(key_of(|c| c.target.material = "".into()), k("target.material"));
        assert_eq!(key_of(|c| c.target.model = "Johnson-Cook".into()), k("target.model"));
        assert_eq!(key_of(|c| c.numerics.cfl = 1.0), None);
        assert_eq!(key_of(|c| c.numerics.penalty_factor = 0.99), k("numerics.penalty_factor"));
        assert_eq!(key_of(|c| c.steady.confidence = 1.0), k("steady.confidence"));
        assert_eq!(key_of(|c| c.steady.min_impacts = 1), k("steady.min_impacts"));
        assert_eq!(key_of(|c| c.steady.early_stop_relative_ci = 1.0), k("steady.early_stop_relative_ci"));
        assert_eq!(key_of(|c| c.steady.early_stop_relative_ci = -0.1), k("steady.early_stop_relative_ci"));
        assert_eq!(key_of(|c| c.steady.early_stop_relative_ci = f64::NAN), k("steady.early_stop_relative_ci"));
        assert_eq!(key_of(|c| c.target.fixed_layers = 0), k("target.fixed_layers"));
    }

    #[test]
    fn finest_box_must_exceed_the_erodent_reach() {
        // Default reach at 45°: 4e-5 + 0.5 * 1e-4 + 1e-4/16/tan 45° = 9.625e-5 m.
        assert_eq!(key_of(|c| c.target.fine_width = 9.625e-5), None);
        assert_eq!(key_of(|c| c.target.fine_width = 9.6e-5), Some("target.fine_width".to_owned()));
        // At 90° no drift: 9e-5 m; at 5° the drift is 71 µm and the default 120 µm box is too small.
        assert_eq!(
            key_of(|c| {
                c.erodent.angle_deg = 90.0;
                c.target.fine_width = 9.0e-5
            }),
            None
        );
        assert_eq!(key_of(|c| c.erodent.angle_deg = 5.0), Some("target.fine_width".to_owned()));
        assert_eq!(key_of(|c| c.erodent.angle_deg = 15.0), None, "the study's lowest angle fits the default box");
        assert_eq!(key_of(|c| c.erodent.diameter = 2.0e-4), Some("target.fine_width".to_owned()));
        assert_eq!(
            key_of(|c| {
                c.target.finest_spacing = 1.0e-5;
                c.target.fine_depth = 4.0e-5;
            }),
            None
        );
        assert_eq!(key_of(|c| c.target.fine_depth = 2.0e-5), Some("target.fine_depth".to_owned()));
    }

    #[test]
    fn fixed_and_damping_layers_leave_free_layers() {
        assert_eq!(key_of(|c| c.target.damping_layers = 5), Some("target.damping_layers".to_owned()));
        assert_eq!(key_of(|c| c.target.damping_layers = 4), None);
        // One level: the layers come out of the finest box (5e-5 / 5.3e-6 -> 9 layers).
        assert_eq!(key_of(|c| c.target.levels = 1), None);
        assert_eq!(
            key_of(|c| {
                c.target.levels = 1;
                c.target.damping_layers = 8;
            }),
            Some("target.damping_layers".to_owned())
        );
    }
}
