//! `fvpm run`: a case (or the built-in quickstart) through the impact loop, ending with a short
//! result block on stdout ([`result_block`]).
#![deny(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use crate::error::FvpmError;
use crate::io::summary::{read_summary, Summary};
use crate::run::RunOutcome;

/// Runs `fvpm run`: exit 2 on bad input, 1 on a failed run, 0 when done or interrupted cleanly.
/// A completed run prints its [`result_block`] on stdout (unless `--quiet`).
pub fn run_command(args: &super::RunArgs, verbosity: i8) -> Result<(), FvpmError> {
    let setup = args.setup()?;
    let threads = setup.case.numerics.threads;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| FvpmError::Run(format!("cannot start {threads} threads: {e}")))?;
    pool.install(|| {
        let mut sim = crate::run::prepare(
            setup.case.clone(),
            &setup.case_label,
            args.case.as_deref(),
            &setup.out_dir,
            setup.resume,
            verbosity,
        )?;
        // SIGINT/SIGTERM stop the loop at the next step boundary with a checkpoint, for as
        // long as this command runs.
        let handlers: Vec<_> = [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM]
            .into_iter()
            .filter_map(|s| signal_hook::flag::register(s, std::sync::Arc::clone(&sim.stop)).ok())
            .collect();
        let outcome = sim.run();
        for id in handlers {
            signal_hook::low_level::unregister(id);
        }
        match outcome? {
            RunOutcome::Completed => {
                if verbosity >= 0 {
                    if let Ok(summary) = read_summary(&sim.out.dir) {
                        print!("{}", result_block(&summary, &sim.out.dir, sim.case.erodent.impacts as usize));
                    }
                }
                Ok(())
            }
            RunOutcome::Interrupted => {
                if verbosity >= 0 {
                    eprintln!(
                        "interrupted: checkpoint written to {}; continue with --resume",
                        sim.out.checkpoint().display()
                    );
                }
                Ok(())
            }
        }
    })
}

/// What a finished run found, in a few lines: the erosion rate with its interval and whether
/// it is steady (a rate that is not steady is labelled as such, never shown as one), impacts,
/// removed and eroded mass, wall time, the output folder and the commands to look at it.
/// `budget` is the case's number of impacts.
pub fn result_block(s: &Summary, dir: &Path, budget: usize) -> String {
    let d = dir.display();
    let rate = if s.steady {
        format!(
            "{:.4} ± {:.2} mg/g (95 %), steady from impact {}",
            s.erosion_rate_mg_per_g,
            s.erosion_rate_ci95_mg_per_g,
            s.steady_from_impact.map_or(0, |i| i + 1)
        )
    } else if s.eroded_mass_kg > 0.0 {
        format!(
            "not steady after {} impacts (mean so far {:.4} mg/g: not a steady rate; run more impacts)",
            s.n_impacts,
            1e3 * s.eroded_mass_kg / s.erodent_mass_kg.max(f64::MIN_POSITIVE)
        )
    } else {
        format!("none yet: nothing eroded in {} impacts (incubation; run more impacts)", s.n_impacts)
    };
    let removed: usize = s.impacts.iter().map(|i| i.failed_particles).sum();
    let stopped = if s.n_impacts < budget { format!(" of {budget} (stopped when steady)") } else { String::new() };
    format!(
        "\nresult\n  erosion rate  {rate}\n  impacts       {}{stopped}, erodent mass {:.4e} kg\n  \
         eroded mass   {:.4e} kg = {removed} removed particles ({:.4} % of the initial target, {:.4e} kg)\n  \
         crater        depth {:.2} µm, lip {:.2} µm, net volume {:.3e} m³ below the original surface\n  \
         wall time     {:.1} s, {} steps, {:.3e} particle-steps/s on {} thread{}\n  \
         output        {d}/ (summary.json, impacts.csv, failures.csv, fields.vtkhdf + fields.xdmf, checkpoint.h5)\n  \
         next          scripts/report {d}   (figures into {d}/report/; makes the Python environment)\n                \
         open {d}/fields.vtkhdf in ParaView ≥ 5.12, {d}/fields.xdmf in 5.9–5.11\n",
        s.n_impacts,
        s.erodent_mass_kg,
        s.eroded_mass_kg,
        // A share of the target, in %: mg/g is kept for the rate, per gram of erodent.
        1e2 * s.eroded_mass_kg / s.initial_target_mass_kg.max(f64::MIN_POSITIVE),
        s.initial_target_mass_kg,
        1e6 * s.crater_depth_m,
        1e6 * s.lip_height_m,
        s.crater_volume_m3,
        s.wall_time_s,
        s.steps,
        s.particle_steps_per_s,
        s.threads,
        if s.threads == 1 { "" } else { "s" },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::summary::RunStatus;

    fn summary(steady: bool, eroded: f64) -> Summary {
        let mut s = Summary::failed_before_start("c.toml", "johnson-cook", "");
        s.status = RunStatus::Completed;
        (s.n_impacts, s.erodent_mass_kg, s.eroded_mass_kg, s.initial_target_mass_kg) = (40, 6.5e-8, eroded, 1e-6);
        (s.steady, s.steady_from_impact, s.erosion_rate_mg_per_g, s.erosion_rate_ci95_mg_per_g) =
            (steady, steady.then_some(11), 1.25, 0.5);
        (s.threads, s.steps) = (2, 1000);
        s
    }

    #[test]
    fn the_result_block_shows_a_rate_with_its_interval_only_when_the_curve_is_steady() {
        let dir = Path::new("out/run");
        let b = result_block(&summary(true, 1e-10), dir, 200);
        assert!(b.contains("1.2500 ± 0.50 mg/g (95 %), steady from impact 12"), "{b}");
        assert!(b.contains("40 of 200 (stopped when steady)") && b.contains("out/run/ (summary.json"), "{b}");
        // 1e-10 kg of a 1e-6 kg target.
        assert!(b.contains("(0.0100 % of the initial target, 1.0000e-6 kg)"), "{b}");
        let b = result_block(&summary(false, 1e-10), dir, 40);
        assert!(b.contains("not steady after 40 impacts") && !b.contains('±'), "{b}");
        // 1e-10 kg over 6.5e-8 kg of erodent: 1.538 mg/g so far.
        assert!(b.contains("mean so far 1.5385 mg/g"), "{b}");
        let b = result_block(&summary(false, 0.0), dir, 40);
        assert!(b.contains("nothing eroded in 40 impacts"), "{b}");
    }
}
