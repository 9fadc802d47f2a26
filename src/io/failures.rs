//! `failures.csv`: one row per removed particle, the state it was removed in.
//!
//! `summary.json` and `impacts.csv` give the means over an impact's failures (the study's
//! per-failure figures); this file gives each failure: the impact, where the particle was
//! (`z = 0` is the target's original top surface, so `−z/Δx` is its depth in spacings), its
//! refinement level's spacing, the figures of [`FailureRecord`] and the Cauchy stress
//! `σ = s − pI` of the removal step, its local damage `D`, its nonlocal damage `D̄` (removal by the
//! nonlocal rule, [`crate::solver::nonlocal_damage`]; empty under the local rule) and its material
//! volume `V − V̂`, from which `η = p/σ_vm = −tr σ / (3 σ_vm)` can be checked
//! and the traction `σ·n` on any plane evaluated. Rewritten whole with the summary, from the
//! records the checkpoint carries; records from checkpoints older than the position and stress
//! fields leave those cells empty.

use super::atomic::write_atomic;
use super::summary::{format_f64, ImpactRecord};
use super::IoError;
use crate::solver::FailureRecord;
use std::path::Path;

/// The file name inside a run's output folder.
pub const FAILURES_FILE: &str = "failures.csv";

/// Column names of `failures.csv`, in order.
pub const FAILURES_COLUMNS: [&str; 23] = [
    "impact",
    "particle_id",
    "fragment",
    "x_m",
    "y_m",
    "z_m",
    "spacing_m",
    "eroded_mass_kg",
    "plastic_work_density_J_per_m3",
    "ultimate_stress_Pa",
    "stress_at_failure_Pa",
    "failure_plastic_strain",
    "triaxiality",
    "at_strain_floor",
    "sigma_xx_Pa",
    "sigma_yy_Pa",
    "sigma_zz_Pa",
    "sigma_xy_Pa",
    "sigma_yz_Pa",
    "sigma_xz_Pa",
    "damage",
    "nonlocal_damage",
    "material_volume_m3",
];

/// The impact each failure belongs to: impact `k` owns the `failed_particles` records that
/// follow those of the impacts before it (as [`ImpactRecord::failed_particles`] counts them);
/// records after the last recorded impact belong to the one in progress, numbered next.
fn impact_of_each(n_failures: usize, impacts: &[ImpactRecord]) -> Vec<usize> {
    let mut out = Vec::with_capacity(n_failures);
    for r in impacts {
        out.extend(std::iter::repeat_n(r.index, r.failed_particles));
    }
    out.truncate(n_failures);
    let next = impacts.last().map_or(0, |r| r.index + 1);
    out.resize(n_failures, next);
    out
}

/// The full text of `failures.csv` (header + one line per failure, `\n` endings).
pub fn failures_csv_text(failures: &[FailureRecord], impacts: &[ImpactRecord]) -> String {
    let mut s = FAILURES_COLUMNS.join(",");
    s.push('\n');
    let opt = |v: Option<f64>| v.map(format_f64).unwrap_or_default();
    for (f, k) in failures.iter().zip(impact_of_each(failures.len(), impacts)) {
        let mut row = vec![k.to_string(), f.id.to_string(), f.fragment.to_string()];
        for c in 0..3 {
            row.push(opt(f.position.map(|x| x[c])));
        }
        row.push(opt(f.spacing));
        for v in [f.eroded_mass, f.plastic_work_density, f.ultimate_stress, f.stress_at_failure, f.failure_strain] {
            row.push(format_f64(v));
        }
        row.push(opt(f.triaxiality));
        row.push(f.at_strain_floor.to_string());
        for c in 0..6 {
            row.push(opt(f.stress.map(|t| t[c])));
        }
        for v in [f.damage, f.nonlocal_damage, f.volume] {
            row.push(opt(v));
        }
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s
}

/// Writes `dir/failures.csv` atomically.
pub fn write_failures_csv(dir: &Path, failures: &[FailureRecord], impacts: &[ImpactRecord]) -> Result<(), IoError> {
    write_atomic(&dir.join(FAILURES_FILE), failures_csv_text(failures, impacts).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(id: u64, stress: Option<[f64; 6]>) -> FailureRecord {
        FailureRecord {
            id,
            eroded_mass: 1e-13,
            plastic_work_density: 7e8,
            ultimate_stress: 2e9,
            stress_at_failure: 1.5e9,
            failure_strain: 0.4,
            triaxiality: stress.map(|_| -0.5),
            at_strain_floor: false,
            fragment: false,
            position: stress.map(|_| [1e-6, -2e-6, -2.65e-6]),
            spacing: stress.map(|_| 5.3e-6),
            stress,
            damage: stress.map(|_| 1.02),
            nonlocal_damage: None,
            volume: stress.map(|_| 1.4e-16),
        }
    }

    #[test]
    fn each_failure_is_booked_to_the_impact_that_counted_it() {
        let imp = |index, failed_particles| ImpactRecord { index, failed_particles, ..ImpactRecord::default() };
        // Impacts 0..3 removed 2, 0 and 1 particles; two more fell in impact 3, still running.
        let got = impact_of_each(5, &[imp(0, 2), imp(1, 0), imp(2, 1)]);
        assert_eq!(got, [0, 0, 2, 3, 3]);
        assert_eq!(impact_of_each(2, &[]), [0, 0]);
    }

    #[test]
    fn the_table_has_one_row_per_failure_and_empty_cells_for_old_records() {
        let s = [1.0e9, 2.0e8, -3.0e8, 4.0e7, 5.0e7, -6.0e7];
        let text = failures_csv_text(&[record(7, Some(s)), record(9, None)], &[]);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3);
        assert!(lines.iter().all(|l| l.split(',').count() == FAILURES_COLUMNS.len()));
        let new: Vec<&str> = lines[1].split(',').collect();
        assert_eq!(new[1], "7");
        assert_eq!(new[16].parse::<f64>().ok(), Some(-3.0e8));
        let old: Vec<&str> = lines[2].split(',').collect();
        assert_eq!((old[3], old[12], old[19], old[20]), ("", "", "", ""));
        // The local rule's record: its damage and volume, no nonlocal damage.
        assert_eq!(
            (new[20].parse::<f64>().ok(), new[21], new[22].parse::<f64>().ok()),
            (Some(1.02), "", Some(1.4e-16))
        );
    }
}
