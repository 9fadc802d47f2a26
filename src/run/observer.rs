//! What the impact loop tells the outside world: a no-op-by-default observer trait (rapier's
//! `EventHandler`, LAMMPS's fix hooks), through which everything a run writes goes — the field
//! frames, checkpoints and summaries ([`RunFiles`]) and the progress lines
//! ([`super::progress::Progress`]). The loop itself ([`super::Simulation::run_with`]) writes
//! nothing, so a test can drive the real loop with `&mut ()` (no files) or with a probe.
//!
//! Hooks are called at step boundaries with the whole simulation, read-only. An error returned
//! by a hook stops the run; `summary.json` still gets a `failed` status with the reason where
//! that is possible ([`RunObserver::on_failure`]).

use super::{Simulation, StopReason};
use crate::error::FvpmError;
use crate::io::checkpoint;
use crate::io::failures;
use crate::io::summary::{self, RunStatus};
use crate::io::vtkhdf::VtkHdfWriter;
use crate::solver::StepInfo;

/// Hooks of the impact loop; every method defaults to doing nothing.
pub trait RunObserver {
    /// The loop is about to start (or continue, on `--resume`).
    fn on_start(&mut self, _sim: &Simulation) -> Result<(), FvpmError> {
        Ok(())
    }
    /// After every completed step.
    fn on_step(&mut self, _sim: &Simulation, _info: &StepInfo) -> Result<(), FvpmError> {
        Ok(())
    }
    /// A field frame is due: every `numerics.output_interval` steps, or at the end of each impact
    /// when the interval is 0.
    fn on_frame_due(&mut self, _sim: &Simulation) -> Result<(), FvpmError> {
        Ok(())
    }
    /// An impact has finished: its record is the last of `sim.state.impacts`.
    fn on_impact_end(&mut self, _sim: &Simulation) -> Result<(), FvpmError> {
        Ok(())
    }
    /// The loop stops before the impact budget is used: a signal or the step limit
    /// ([`StopReason::Interrupted`]), or every impact done or a steady early stop
    /// ([`StopReason::Completed`]).
    fn on_stop(&mut self, _sim: &Simulation, _why: StopReason) -> Result<(), FvpmError> {
        Ok(())
    }
    /// The run failed with this reason: in the step (`in_step`: a step error or an energy gain;
    /// the world is the failed state) or elsewhere (an error of a hook, say).
    fn on_failure(&mut self, _sim: &Simulation, _reason: &str, _in_step: bool) -> Result<(), FvpmError> {
        Ok(())
    }
}

impl RunObserver for () {}

/// Both observers, the first one first.
impl<A: RunObserver, B: RunObserver> RunObserver for (A, B) {
    fn on_start(&mut self, sim: &Simulation) -> Result<(), FvpmError> {
        self.0.on_start(sim)?;
        self.1.on_start(sim)
    }
    fn on_step(&mut self, sim: &Simulation, info: &StepInfo) -> Result<(), FvpmError> {
        self.0.on_step(sim, info)?;
        self.1.on_step(sim, info)
    }
    fn on_frame_due(&mut self, sim: &Simulation) -> Result<(), FvpmError> {
        self.0.on_frame_due(sim)?;
        self.1.on_frame_due(sim)
    }
    fn on_impact_end(&mut self, sim: &Simulation) -> Result<(), FvpmError> {
        self.0.on_impact_end(sim)?;
        self.1.on_impact_end(sim)
    }
    fn on_stop(&mut self, sim: &Simulation, why: StopReason) -> Result<(), FvpmError> {
        self.0.on_stop(sim, why)?;
        self.1.on_stop(sim, why)
    }
    fn on_failure(&mut self, sim: &Simulation, reason: &str, in_step: bool) -> Result<(), FvpmError> {
        // Both hear of the failure even when the first cannot record it.
        let a = self.0.on_failure(sim, reason, in_step);
        let b = self.1.on_failure(sim, reason, in_step);
        a.and(b)
    }
}

/// The run folder's files: `fields.vtkhdf` (+ its XDMF sidecar) frames, `checkpoint.h5` after
/// every impact and at every stop, `summary.json` and `impacts.csv` after every impact and at
/// every stop. Nothing written is lost when a run is killed: each file is complete after each
/// write (atomic replace, or an append the reader's index covers).
#[derive(Default)]
pub struct RunFiles {
    fields: Option<VtkHdfWriter>,
}

impl RunFiles {
    fn fields(&mut self) -> Result<&mut VtkHdfWriter, FvpmError> {
        self.fields.as_mut().ok_or_else(|| FvpmError::Run("fields file written before the run started".into()))
    }

    /// Writes the checkpoint: the world's JSON (without its particles), the particle arrays and
    /// the solver's geometry history (Γ of earlier configurations, which the positions cannot
    /// reproduce), so `--resume` continues bitwise from any step boundary, inside an impact too.
    fn checkpoint(sim: &Simulation) -> Result<(), FvpmError> {
        let path = sim.out.checkpoint();
        let err = |e: serde_json::Error| FvpmError::Io { path: path.display().to_string(), reason: e.to_string() };
        // The checkpoint carries the wall time of every session so far, this one's included, so
        // that a resumed run's summary reports the whole run (it carried the earlier sessions'
        // total only, i.e. zero, and resumed runs reported their last session alone).
        let mut state = serde_json::to_value(&sim.state).map_err(err)?;
        state["wall_time_before"] =
            serde_json::Value::from(sim.state.wall_time_before + sim.session.start.elapsed().as_secs_f64());
        let json = serde_json::to_string(&state).map_err(err)?;
        checkpoint::write_checkpoint(&path, &sim.state.world.particles, &json, sim.solver.geometry_state())?;
        Ok(())
    }

    fn summary(sim: &Simulation, status: RunStatus, reason: Option<String>) -> Result<(), FvpmError> {
        let s = super::build_summary(sim, status, reason);
        summary::write_summary(&sim.out.dir, &s)?;
        summary::write_impacts_csv(&sim.out.dir, &s.impacts)?;
        failures::write_failures_csv(&sim.out.dir, &sim.state.world.failures, &s.impacts)?;
        Ok(())
    }
}

impl RunObserver for RunFiles {
    fn on_start(&mut self, sim: &Simulation) -> Result<(), FvpmError> {
        // The summary first: it is small, and once it exists a later failure (a full disk
        // included) can overwrite it with the reason (`summary::write_summary`).
        Self::summary(sim, RunStatus::Running, None)?;
        let path = sim.out.fields();
        let w = &sim.state.world;
        self.fields = Some(if path.exists() && w.steps > 0 {
            let mut f = VtkHdfWriter::open_append(&path)?;
            f.truncate_after_time(w.time)?;
            f
        } else {
            let mut f = VtkHdfWriter::create(&path)?;
            f.write_step(w.time, &w.particles)?;
            f
        });
        if !sim.out.checkpoint().exists() {
            // A stop before the first impact ends resumes from here.
            Self::checkpoint(sim)?;
        }
        Ok(())
    }

    fn on_frame_due(&mut self, sim: &Simulation) -> Result<(), FvpmError> {
        let w = &sim.state.world;
        self.fields()?.write_step(w.time, &w.particles)?;
        Ok(())
    }

    fn on_impact_end(&mut self, sim: &Simulation) -> Result<(), FvpmError> {
        Self::checkpoint(sim)?;
        Self::summary(sim, RunStatus::Running, None)
    }

    fn on_stop(&mut self, sim: &Simulation, why: StopReason) -> Result<(), FvpmError> {
        match why {
            StopReason::Interrupted => {
                Self::checkpoint(sim)?;
                Self::summary(sim, RunStatus::Running, None)
            }
            StopReason::Completed => {
                Self::checkpoint(sim)?;
                Self::summary(sim, RunStatus::Completed, None)
            }
        }
    }

    fn on_failure(&mut self, sim: &Simulation, reason: &str, in_step: bool) -> Result<(), FvpmError> {
        if in_step {
            // Best effort: the state that failed, for inspection.
            let _ = Self::checkpoint(sim);
        }
        Self::summary(sim, RunStatus::Failed, Some(reason.to_owned()))
    }
}
