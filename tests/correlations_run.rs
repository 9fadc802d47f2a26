//! Correlations for a finished run: `evaluate_run` on a synthetic `impacts.csv` written with
//! `write_impacts_csv`, and `fvpm correlations --run DIR` writing `DIR/correlations.csv`.

use fvpm::correlations::dong::indentation_width;
use fvpm::correlations::{
    evaluate_impact, evaluate_run, finnie, run_totals, sphere_mass, Constants, CORRELATIONS_FILE,
};
use fvpm::io::summary::{write_impacts_csv, ImpactRecord};
use std::path::PathBuf;
use std::process::ExitCode;

fn constants() -> Constants {
    match Constants::builtin() {
        Ok(c) => c,
        Err(e) => panic!("built-in constants: {e}"),
    }
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fvpm-correlations-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    if let Err(e) = std::fs::create_dir_all(&dir) {
        panic!("cannot create {}: {e}", dir.display());
    }
    dir
}

/// Impact `i` at speed `v` and angle `deg` from the surface, penetration `y`, removing `eroded` kg.
fn record(i: usize, v: f64, deg: f64, y: f64, eroded: f64, m: f64) -> ImpactRecord {
    let a = deg.to_radians();
    // Tangential part split over x and y to check that |v_t| = √(v_x² + v_y²) is used.
    let vt = v * a.cos();
    ImpactRecord {
        index: i,
        point_m: [0.0; 3],
        v_in_m_per_s: [0.6 * vt, 0.8 * vt, -v * a.sin()],
        v_out_m_per_s: [0.5 * vt, 0.0, 0.3 * v * a.sin()],
        contact_time_s: 1e-7,
        max_normal_force_n: 3.0,
        max_penetration_m: y,
        eroded_mass_kg: eroded,
        spin_out_rad_per_s: [0.0; 3],
        restitution: 0.4,
        failed_particles: 1,
        mean_plastic_work_density_at_failure_j_per_m3: None,
        mean_ultimate_stress_pa: Some(1.5e9),
        mean_failure_plastic_strain: None,
        cumulative_erodent_mass_kg: m * (i + 1) as f64,
        cumulative_eroded_mass_kg: eroded * (i + 1) as f64,
        max_penalty_overlap_m: 0.0,
        ..Default::default()
    }
}

const IMPACTS: [(f64, f64, f64); 3] = [(55.0, 30.0, 1.2e-6), (55.0, 90.0, 2.0e-6), (40.0, 15.0, 6.0e-7)];

fn write_run(dir: &std::path::Path, d: f64, rho: f64) -> Vec<ImpactRecord> {
    let m = sphere_mass(d, rho);
    let recs: Vec<ImpactRecord> =
        IMPACTS.iter().enumerate().map(|(i, &(v, deg, y))| record(i, v, deg, y, 1e-13, m)).collect();
    if let Err(e) = write_impacts_csv(dir, &recs) {
        panic!("write_impacts_csv: {e:?}");
    }
    recs
}

#[test]
fn evaluate_run_reproduces_angle_indentation_and_per_impact_predictions() {
    let dir = temp_dir("evaluate");
    let (d, rho) = (1.0e-4, 3100.0);
    let m = sphere_mass(d, rho);
    write_run(&dir, d, rho);
    let c = constants();
    let rows = match evaluate_run(&dir, &c, d, rho) {
        Ok(r) => r,
        Err(e) => panic!("evaluate_run: {e}"),
    };
    assert_eq!(rows.len(), IMPACTS.len(), "one row per impact");
    for (row, &(v, deg, y)) in rows.iter().zip(IMPACTS.iter()) {
        assert!((row.speed_m_per_s - v).abs() < 1e-12 * v, "speed {} vs {v}", row.speed_m_per_s);
        assert!((row.angle_deg - deg).abs() < 1e-9, "angle {} vs {deg}", row.angle_deg);
        let w = 2.0 * (2.0 * 0.5 * d * y - y * y).sqrt();
        assert!((row.indentation_width_m - w).abs() < 1e-15, "w {} vs 2√(2Ry − y²) = {w}", row.indentation_width_m);
        assert!((indentation_width(0.5 * d, y) - w).abs() < 1e-15);
        assert!((row.erodent_mass_kg - m).abs() < 1e-20);
        // Finnie by hand: m c ρ_t v² Z(α)/(ψ p).
        let f = &c.finnie;
        let hand = m * f.c * c.target.density * v * v * finnie::angle_function(deg.to_radians(), f.k)
            / (f.psi * f.flow_pressure);
        assert!(
            (row.predicted_kg.finnie - hand).abs() <= 1e-9 * hand.abs().max(1e-30),
            "Finnie {} vs {hand}",
            row.predicted_kg.finnie
        );
        // Every model: the impact's ratio times m, with the recorded indentation for Dong.
        let ind = fvpm::correlations::dong::Indentation::from_depth(0.5 * d, y);
        let (ratios, _) = evaluate_impact(v, deg.to_radians(), d, rho, Some(ind), &c);
        for ((name, got), (_, want)) in row.predicted_kg.named().iter().zip(ratios.scaled(m).named().iter()) {
            assert!((got - want).abs() <= 1e-9 * want.abs().max(1e-30), "{name}: {got:e} vs {want:e}");
        }
    }
    // Normal impact: no tangential velocity, so no Finnie, no semi-empirical and no Dong cutting.
    assert!(rows[1].predicted_kg.finnie.abs() < 1e-30 && rows[1].predicted_kg.dong_cutting.abs() < 1e-25);
    assert!(rows[1].predicted_kg.bitter_deformation > 0.0 && rows[1].predicted_kg.dong_deformation > 0.0);
    let t = run_totals(&rows);
    let sum: f64 = rows.iter().map(|r| r.predicted_kg.bitter()).sum();
    assert!((t.models_kg_per_kg.bitter() - sum / (3.0 * m)).abs() < 1e-12 * sum / m, "Bitter total");
    assert!((t.simulated_kg_per_kg - 1e-13 / m).abs() < 1e-12, "simulated {} vs {}", t.simulated_kg_per_kg, 1e-13 / m);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn evaluate_run_rejects_a_zero_velocity_impact_by_line() {
    let dir = temp_dir("zero-velocity");
    let m = sphere_mass(1e-4, 3100.0);
    let mut r = record(0, 55.0, 30.0, 1e-6, 0.0, m);
    r.v_in_m_per_s = [0.0; 3];
    if let Err(e) = write_impacts_csv(&dir, &[r]) {
        panic!("{e:?}");
    }
    match evaluate_run(&dir, &constants(), 1e-4, 3100.0) {
        Ok(rows) => panic!("accepted a zero velocity: {rows:?}"),
        Err(e) => {
            let s = e.to_string();
            assert!(s.contains("impacts.csv: line 2: v_in_m_per_s"), "{s}");
            assert_eq!(e.exit_code(), 2, "{s}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn cli_run_writes_correlations_csv_with_one_line_per_impact() {
    let dir = temp_dir("cli-run");
    let case = match fvpm::case::quickstart().and_then(|c| c.to_toml_string()) {
        Ok(t) => t,
        Err(e) => panic!("{e}"),
    };
    if let Err(e) = std::fs::write(dir.join("case.toml"), case) {
        panic!("{e}");
    }
    let qs = match fvpm::case::quickstart() {
        Ok(c) => c,
        Err(e) => panic!("{e}"),
    };
    write_run(&dir, qs.erodent.diameter, qs.erodent.density);
    let p = dir.to_string_lossy().into_owned();
    let code = fvpm::cli::main_with_args(["fvpm", "correlations", "--run", p.as_str()]);
    assert_eq!(code, ExitCode::SUCCESS, "fvpm correlations --run {p}");
    let text = match std::fs::read_to_string(dir.join(CORRELATIONS_FILE)) {
        Ok(t) => t,
        Err(e) => panic!("{CORRELATIONS_FILE} not written: {e}"),
    };
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1 + IMPACTS.len(), "header + one line per impact, got {lines:?}");
    assert!(lines[0].starts_with("index,speed_m_per_s,angle_deg"), "header {}", lines[0]);
    assert!(lines[0].contains("finnie_kg") && lines[0].contains("dong_deformation_kg"), "header {}", lines[0]);
    // No temporary file left behind by the atomic write.
    let leftovers: Vec<String> = match std::fs::read_dir(&dir) {
        Ok(it) => it.filter_map(Result::ok).map(|e| e.file_name().to_string_lossy().into_owned()).collect(),
        Err(e) => panic!("{e}"),
    };
    assert_eq!(leftovers.len(), 3, "expected case.toml, impacts.csv, correlations.csv; got {leftovers:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
