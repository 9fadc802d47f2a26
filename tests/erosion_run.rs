//! A 20-impact coarse Johnson–Cook run (low-ductility damage set, cases/tests/erosion-20.toml)
//! through the real binary: non-zero erosion, the exact mass book, and summary.json consistent
//! with impacts.csv (the highest damage per impact among them).
use std::process::Command;

#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn twenty_coarse_impacts_erode_with_exact_mass_book_and_consistent_outputs() {
    let dir = std::env::temp_dir().join(format!("fvpm-erosion20-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let case = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/tests/erosion-20.toml");
    let st =
        Command::new(env!("CARGO_BIN_EXE_fvpm")).args(["-q", "run", case, "--out"]).arg(&dir).status().expect("run");
    assert!(st.success(), "run failed: {st}");
    let s = fvpm::io::summary::read_summary(&dir).expect("summary");
    let rows = fvpm::io::summary::read_impacts_csv(&dir).expect("impacts.csv");
    assert_eq!(s.n_impacts, 20);
    assert_eq!(rows.len(), 20);
    assert!(s.eroded_mass_kg > 0.0, "no erosion in 20 impacts");
    assert!(s.mean_failure_plastic_strain.is_some() && s.mean_plastic_work_density_at_failure_j_per_m3.is_some());
    // Mass book: remaining + eroded = initial, to round-off.
    let book = s.target_mass_kg + s.eroded_mass_kg;
    let rel = (book - s.initial_target_mass_kg).abs() / s.initial_target_mass_kg;
    assert!(rel < 1e-12, "remaining + eroded differs from the initial mass by {rel:e}");
    // summary.json and impacts.csv tell the same story.
    let sum: f64 = rows.iter().map(|r| r.eroded_mass_kg).sum();
    assert!(
        (sum - s.eroded_mass_kg).abs() <= 1e-9 * s.eroded_mass_kg,
        "Σ per-impact eroded {sum:e} vs {:e}",
        s.eroded_mass_kg
    );
    let last = rows.last().expect("rows");
    assert_eq!(last.cumulative_eroded_mass_kg.to_bits(), s.eroded_mass_kg.to_bits());
    assert_eq!(last.cumulative_erodent_mass_kg.to_bits(), s.erodent_mass_kg.to_bits());
    let m = 3100.0 * std::f64::consts::PI * 1.0e-4f64.powi(3) / 6.0;
    assert!((s.erodent_mass_kg - 20.0 * m).abs() < 1e-12 * s.erodent_mass_kg);
    for (k, (a, b)) in rows.iter().zip(&s.impacts).enumerate() {
        assert_eq!(a, b, "impact {k}: impacts.csv and summary.json differ");
    }
    // Every impact records the incubation's progress: the highest damage left in the target,
    // above zero once plastic strain has accumulated and below 1, where a particle is removed.
    for r in &rows {
        let d = r.max_damage.unwrap_or_else(|| panic!("impact {}: no max_damage", r.index));
        assert!(d > 0.0 && d < 1.0, "impact {}: highest damage {d}", r.index);
    }
    // Eroded mass is the removed particles' mass: whole particles of the two levels' masses
    // ρ₀(Δx)³ and ρ₀(2Δx)³ (to the density change of their last step); the lost-domain
    // diagnostic is a fraction of it.
    let removed: usize = rows.iter().map(|r| r.failed_particles).sum();
    let m_fine = 4428.0 * 1.0e-5f64.powi(3);
    assert!(
        s.eroded_mass_kg >= 0.9 * removed as f64 * m_fine && s.eroded_mass_kg <= 1.1 * 8.0 * removed as f64 * m_fine,
        "eroded {:e} kg for {removed} particles of {m_fine:e} kg",
        s.eroded_mass_kg
    );
    // failures.csv: one row per removed particle, booked to the impact that counted it, with
    // the removed masses summing to the eroded mass and σ reproducing the recorded η.
    let text = std::fs::read_to_string(dir.join("failures.csv")).expect("failures.csv");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(fvpm::io::failures::FAILURES_COLUMNS.join(",").as_str()));
    let table: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(table.len(), removed);
    for r in &rows {
        let booked = table.iter().filter(|f| f[0] == r.index.to_string()).count();
        assert_eq!(booked, r.failed_particles, "impact {}", r.index);
    }
    let num = |f: &[&str], c: usize| f[c].parse::<f64>().unwrap_or_else(|e| panic!("column {c} {:?}: {e}", f[c]));
    let booked_mass: f64 = table.iter().map(|f| num(f, 7)).sum();
    assert!((booked_mass - s.eroded_mass_kg).abs() <= 1e-9 * s.eroded_mass_kg, "Σ failures.csv mass {booked_mass:e}");
    for f in table.iter().filter(|f| f[2] == "false") {
        let sigma = fvpm::math::SymTensor3([num(f, 14), num(f, 15), num(f, 16), num(f, 17), num(f, 18), num(f, 19)]);
        let eta = -sigma.trace() / 3.0 / sigma.dev().von_mises();
        assert!((eta - num(f, 12)).abs() < 1e-9, "particle {}: η from σ {eta}, recorded {}", f[1], f[12]);
        // A removed particle was in the target: below its top surface, z = 0, give or take a lip.
        assert!(num(f, 5) < num(f, 6), "particle {} at z = {} m", f[1], f[5]);
    }
    assert!(
        s.lost_domain_mass_kg < s.eroded_mass_kg,
        "lost-domain {:e} vs eroded {:e}",
        s.lost_domain_mass_kg,
        s.eroded_mass_kg
    );
    // Where each impact first touched and at what local angle: 45° on the flat first impact, and
    // every first contact inside the impact spot plus a crater radius, at a local angle in (0, 90].
    let first = &rows[0];
    assert!((first.local_angle_deg - 45.0).abs() < 5.0, "local angle of the first impact {}", first.local_angle_deg);
    for r in &rows {
        let [x, y, _] = r.contact_point_m;
        let [px, py, _] = r.point_m;
        let off = ((x - px).powi(2) + (y - py).powi(2)).sqrt();
        assert!(off < 50e-6, "impact {}: first contact {off:e} m from its aim point", r.index);
        assert!(
            r.local_angle_deg > 0.0 && r.local_angle_deg <= 90.0,
            "impact {}: local angle {}",
            r.index,
            r.local_angle_deg
        );
        assert!(r.steps_approach + r.steps_contact + r.steps_relaxation > 0);
    }
    let steps: u64 = rows.iter().map(|r| r.steps_approach + r.steps_contact + r.steps_relaxation).sum();
    assert_eq!(steps, s.steps, "the steps by phase add up to the run's steps");
    let _ = std::fs::remove_dir_all(&dir);
}
