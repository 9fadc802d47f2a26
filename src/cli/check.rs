//! `fvpm check CASE.toml`: validate a case and print the resolved case on stdout.
//!
//! The report is the resolved case as TOML (every default written out) followed by a summary
//! block of `#` comment lines, so the whole output is itself a valid case file.
#![deny(clippy::unwrap_used, clippy::expect_used)]

use super::CheckArgs;
use crate::case::{self, ResolvedCase};
use crate::error::FvpmError;

/// Runs `fvpm check`: loads and validates the case and prints the report on stdout.
/// `writeln!` into the report buffer (formatting into a `String` cannot fail).
macro_rules! outln {
    ($out:expr, $($arg:tt)*) => {{
        use std::fmt::Write as _;
        let _ = writeln!($out, $($arg)*);
    }};
}

/// Writes the report to stdout; a closed pipe (`fvpm check … | head`) is not an error.
fn emit(text: &str) -> Result<(), FvpmError> {
    use std::io::Write as _;
    let mut stdout = std::io::stdout().lock();
    match stdout.write_all(text.as_bytes()).and_then(|_| stdout.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(FvpmError::Io { path: "stdout".into(), reason: e.to_string() }),
    }
}

pub(crate) fn check_command(args: &CheckArgs) -> Result<(), FvpmError> {
    let resolved = case::load_case(&args.case)?;
    let label = args.case.display().to_string();
    // The material (with the case's overrides) must load: its errors are input errors too.
    let mat = crate::run::setup::load_material(&resolved, Some(&args.case), &label)?;
    crate::run::setup::check_target_size(&resolved, &label, crate::run::setup::memory_limit())?;
    let spec = crate::run::setup::target_spec(&resolved);
    let mut out = String::new();
    if args.geometry {
        let r = crate::diagnostics::geometry_report(&spec);
        if args.json {
            let j = serde_json::to_string(&r).map_err(|e| FvpmError::Run(e.to_string()))?;
            outln!(out, "{j}");
        } else {
            outln!(out, "particles {}", r.particles);
            outln!(out, "pairs {}", r.pairs);
            outln!(
                out,
                "max closure residual {:e} (|sum_j beta_ij + beta_b_i| / sum_j |beta_ij|)",
                r.max_closure_residual
            );
            outln!(out, "interior particles with a boundary vector (coverage holes) {}", r.interior_holes);
            outln!(
                out,
                "sum V_i {:e} m3, target (union of supports) {:e} m3, relative difference {:e}; block of cells {:e} m3",
                r.volume_sum_m3,
                r.target_volume_m3,
                (r.volume_sum_m3 - r.target_volume_m3) / r.target_volume_m3,
                r.block_volume_m3
            );
            outln!(
                out,
                "geometry {:.1} us per particle ({:.0} arcs per sphere, {} threads)",
                r.geometry_us_per_particle,
                r.mean_arcs,
                rayon::current_num_threads()
            );
        }
        return emit(&out);
    }
    out.push_str(&report(&resolved, &label)?);
    for line in material_lines(&resolved, &mat, &spec) {
        outln!(out, "# {line}");
    }
    emit(&out)
}

/// Report lines that need the material and the lattice: exact particle counts, Δt and the
/// expected steps per impact.
fn material_lines(
    case: &ResolvedCase,
    mat: &crate::material::Material,
    spec: &crate::particles::lattice::TargetSpec,
) -> Vec<String> {
    let counts = spec.count_per_level();
    let total: usize = counts.iter().sum();
    let c_l = mat.longitudinal_wave_speed();
    let e = crate::run::setup::expected_steps_per_impact(case, mat);
    let mut lines = vec![
        format!("particles per level (exact) {counts:?}, total {total}"),
        format!("c_L = {c_l:.1} m/s; acoustic time step {:.3e} s (cfl {})", e.dt, case.numerics.cfl),
        format!(
            "expected steps per impact ≤ {:.0} (approach + Hertz contact {:.3e} s + relaxation of at most \
             relaxation_time; it ends earlier once the target is quiet, relaxation_energy_fraction)",
            e.steps, e.contact_time
        ),
    ];
    if let Some(w) = e.warning() {
        lines.push(format!("warning: {w}"));
    }
    lines
}

/// The full `check` report: resolved TOML, then the summary lines as `# ` comments.
pub(crate) fn report(resolved: &ResolvedCase, label: &str) -> Result<String, FvpmError> {
    let mut out = format!("# resolved case {label}\n");
    out.push_str(&resolved.to_toml_string()?);
    out.push_str("\n# ---- summary ----\n");
    for line in report_lines(resolved) {
        out.push_str("# ");
        out.push_str(&line);
        out.push('\n');
    }
    Ok(out)
}

/// Summary lines of `fvpm check` computed from the case alone (no material, no lattice):
/// per-level spacing, support radius, box size and an estimate of the particle count
/// (new box volume / Δx³), the erodent's mass, kinetic energy and velocity components, and the
/// time-step formula. Exact particle counts, Δt (needs the material's longitudinal wave speed
/// c_L) and steps per impact come from the lattice and material modules.
pub fn report_lines(case: &ResolvedCase) -> Vec<String> {
    let t = &case.target;
    let e = &case.erodent;
    let n = &case.numerics;
    let mut lines = vec![format!("model {} of material {} (materials/{}.toml)", t.model, t.material, t.material)];

    // Nested boxes: level l (spacing 2^l dx0) adds buffer_layers layers on the sides and below.
    let (mut width, mut depth) = (t.fine_width, t.fine_depth);
    let mut inner_volume = 0.0;
    let mut total = 0.0;
    for level in 0..t.levels {
        let dx = t.finest_spacing * f64::from(2u32.pow(level));
        if level > 0 {
            let pad = f64::from(t.buffer_layers) * dx;
            width += 2.0 * pad;
            depth += pad;
        }
        let volume = width * width * depth;
        let estimate = ((volume - inner_volume) / dx.powi(3)).round();
        total += estimate;
        lines.push(format!(
            "level {level}: spacing {dx:.3e} m, support radius {:.3e} m, box {width:.3e} x {width:.3e} x {depth:.3e} m, \
             ~{estimate:.0} particles (estimate from box volume)",
            t.kappa * dx
        ));
        inner_volume = volume;
    }
    lines.push(format!("particles: ~{total:.0} (estimate; the lattice gives the exact count)"));

    let mass = case.erodent_mass();
    let angle = e.angle_deg.to_radians();
    lines.push(format!(
        "erodent: mass {mass:.4e} kg, kinetic energy {:.4e} J, normal velocity {:.3} m/s, tangential velocity {:.3} m/s, {}",
        0.5 * mass * e.velocity * e.velocity,
        e.velocity * angle.sin(),
        e.velocity * angle.cos(),
        if e.rigid { "rigid" } else { "elastic" }
    ));
    lines.push(format!(
        "impacts: {} (seed {}), points uniform in a {:.3e} m disc; each impact at most {:.3e} s plus {:.3e} s relaxation",
        e.impacts, e.seed, e.spot_diameter, n.max_impact_time, n.relaxation_time
    ));
    lines.push(format!(
        "time step: dt = cfl dx0 / (c_L + v) = {} x {:.3e} m / (c_L + {} m/s); c_L comes from the material file",
        n.cfl, t.finest_spacing, e.velocity
    ));
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_is_a_valid_case_file_equal_to_the_case() {
        let c = case::quickstart().unwrap_or_else(|e| panic!("{e}"));
        let text = report(&c, "quickstart").unwrap_or_else(|e| panic!("{e}"));
        let back = case::parse_case_str(&text, "report").unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(back, c);
        assert!(text.contains("# level 1: spacing 2.000e-5 m"), "{text}");
    }

    #[test]
    fn quickstart_particle_estimate_is_exact_for_whole_layers() {
        // Level 0: 12 x 12 x 4 = 576 particles at 10 µm.
        let c = case::quickstart().unwrap_or_else(|e| panic!("{e}"));
        let lines = report_lines(&c);
        assert!(lines[1].contains("~576 particles"), "{}", lines[1]);
        // Level 1 box 3.6e-4 x 3.6e-4 x 1.6e-4 m minus the level-0 box, over (2e-5)^3.
        let expected = ((3.6e-4f64 * 3.6e-4 * 1.6e-4 - 1.2e-4 * 1.2e-4 * 4.0e-5) / 8.0e-15).round();
        assert!(lines[2].contains(&format!("~{expected:.0} particles")), "{} vs {expected}", lines[2]);
        assert!(total_of(&lines) < 15_000.0, "quickstart too large: {lines:?}");
    }

    fn total_of(lines: &[String]) -> f64 {
        lines
            .iter()
            .find_map(|l| l.strip_prefix("particles: ~"))
            .and_then(|r| r.split_whitespace().next())
            .and_then(|n| n.parse().ok())
            .unwrap_or(f64::INFINITY)
    }

    #[test]
    fn erodent_mass_of_a_100_micron_sic_sphere() {
        // The study quotes about 1.62e-9 kg for 100 µm SiC (ρ ≈ 3100 kg/m³).
        let m = ResolvedCase::default().erodent_mass();
        assert!((m - 1.623e-9).abs() < 0.005e-9, "mass {m:.4e} kg, expected ~1.623e-9 kg");
    }
}
