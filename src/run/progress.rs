//! Progress on stderr: a progress bar of the impacts on a terminal (the `indicatif` crate),
//! periodic log lines otherwise (a log file, a sweep's worker). Output only: nothing here
//! touches the run's state, so results do not depend on it.

use super::observer::RunObserver;
use super::{Simulation, StopReason};
use crate::error::FvpmError;
use crate::io::summary::ImpactRecord;
use crate::solver::StepInfo;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::fmt::Write as _;
use std::io::{IsTerminal, Write};
use std::time::Instant;

/// Progress reporter of a run.
pub struct Progress {
    verbosity: i8,
    total: usize,
    /// The bar, on a terminal (`None`: log lines).
    bar: Option<ProgressBar>,
    last: Instant,
    started: Instant,
    /// Impacts already done when this session started (a resumed run), and the time the
    /// first impact of this session finished: the ETA uses this session's impacts only.
    done_at_start: Option<usize>,
}

impl Progress {
    /// New reporter for `total` impacts (`verbosity < 0`: silent).
    pub fn new(verbosity: i8, total: usize) -> Self {
        let bar = (verbosity >= 0 && std::io::stderr().is_terminal()).then(|| {
            let bar = ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
            if let Ok(style) = ProgressStyle::with_template("{bar:30} impacts {pos}/{len} | {msg}") {
                bar.set_style(style);
            }
            bar
        });
        Progress { verbosity, total, bar, last: Instant::now(), started: Instant::now(), done_at_start: None }
    }

    /// Called after every step; prints at most every 0.5 s (terminal) or 10 s (log).
    pub fn tick(&mut self, done: usize, steps: u64, wall: f64, session_steps: u64) {
        if self.verbosity < 0 {
            return;
        }
        let every = if self.bar.is_some() { 0.5 } else { 10.0 };
        if self.last.elapsed().as_secs_f64() < every {
            return;
        }
        self.last = Instant::now();
        let rate = session_steps as f64 / wall.max(1e-9);
        let base = *self.done_at_start.get_or_insert(done);
        // ETA from the impacts finished in this session (none yet: unknown); an upper bound
        // when the run stops early once steady.
        let finished = done.saturating_sub(base);
        let eta = if finished == 0 {
            "–".to_string()
        } else {
            let per_impact = self.started.elapsed().as_secs_f64() / finished as f64;
            format!("{:.0} s", per_impact * (self.total.saturating_sub(done)) as f64)
        };
        match &self.bar {
            Some(bar) => {
                bar.set_position(done as u64);
                bar.set_message(format!("step {steps} | {rate:.0} steps/s | ETA {eta}"));
            }
            None => eprintln!("impact {}/{} | step {steps} | {rate:.0} steps/s | ETA {eta}", done + 1, self.total),
        }
    }

    /// Called when an impact finishes.
    pub fn impact_done(&mut self, rec: Option<&ImpactRecord>) {
        if self.verbosity < 0 {
            return;
        }
        if let Some(r) = rec {
            let mut line = format!(
                "impact {}/{} done: contact {:.1} ns, F_max {:.3} N, e = {:.3}, eroded {:.3e} kg",
                r.index + 1,
                self.total,
                r.contact_time_s * 1e9,
                r.max_normal_force_n,
                r.restitution,
                r.eroded_mass_kg
            );
            if let Some(d) = r.max_damage {
                let _ = write!(line, ", max damage {d:.3}");
            }
            match &self.bar {
                // Printed above the bar, which stays at the bottom.
                Some(bar) => {
                    bar.println(line);
                    bar.set_position((r.index + 1) as u64);
                }
                None => {
                    let _ = writeln!(std::io::stderr(), "{line}");
                }
            }
        }
    }

    /// Called at the end of the run: clears the bar (log lines need nothing).
    pub fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}

impl RunObserver for Progress {
    fn on_step(&mut self, sim: &Simulation, _info: &StepInfo) -> Result<(), FvpmError> {
        let s = &sim.session;
        self.tick(sim.state.impacts.len(), sim.state.world.steps, s.start.elapsed().as_secs_f64(), s.steps);
        Ok(())
    }

    fn on_impact_end(&mut self, sim: &Simulation) -> Result<(), FvpmError> {
        self.impact_done(sim.state.impacts.last());
        Ok(())
    }

    fn on_stop(&mut self, sim: &Simulation, why: StopReason) -> Result<(), FvpmError> {
        // The bar goes before anything else is printed (the result block, a failure's reason).
        self.finish();
        if why != StopReason::Completed {
            return Ok(());
        }
        if self.verbosity > 0 {
            let t = &sim.solver.times;
            eprintln!(
                "stage times (s): neighbours {:.3} geometry {:.3} kinematics {:.3} constitutive {:.3} fluxes {:.3} contact {:.3} integrate {:.3} removal {:.3} ale {:.3}; geometry evaluations {:.3} of particle-steps (dirty test visited {:.3}); {:.3e} particle-steps/s",
                t.neighbours, t.geometry, t.kinematics, t.constitutive, t.fluxes, t.contact, t.integrate, t.removal, t.ale,
                sim.solver.geometry_evaluation_ratio(), sim.solver.dirty_test_ratio(),
                sim.session.particle_steps / sim.session.start.elapsed().as_secs_f64()
            );
        }
        Ok(())
    }
}
