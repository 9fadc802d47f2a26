//! The impact loop: spheres hit the target one after another until the requested number of
//! impacts (or an early stop once erosion is steady).
//!
//! Each impact: place the sphere on its flight line clear of all material (seeded impact
//! point), step until contact is over and the sphere moves away on a path that meets no more
//! material (or `numerics.max_impact_time`), then a damped relaxation phase removes residual
//! vibration while keeping residual stress, plastic strain and damage: it ends once the
//! target's kinetic energy has stayed below `numerics.relaxation_energy_fraction` of the
//! erodent's incoming energy for [`impacts::quiet_window`], at the latest after
//! `numerics.relaxation_time`. With overlapping impacts (`erodent.launch_interval` τ > 0, as the
//! reference study did) sphere k is launched at `t = kτ` whether or not earlier spheres are
//! still in flight, there is no relaxation, and an impact ends once its sphere has left and every
//! earlier impact has ended. After every impact `summary.json` and `impacts.csv` are
//! rewritten and `checkpoint.h5` is written atomically; a stop request (the caller's flag
//! [`Simulation::stop`], which `cli` connects to SIGINT/SIGTERM) stops at the next step boundary
//! with a checkpoint, so `--resume` continues bitwise where the run stopped.
//!
//! The loop ([`Simulation::run_with`]) computes only: what it reports goes through a
//! [`RunObserver`] ([`observer`]): [`RunFiles`] writes the run folder, [`progress::Progress`]
//! the progress lines, and a test can pass `&mut ()` or a probe of its own. The relaxation's
//! damping is the state of the impact ([`Phase::damping`]), passed to each step.

pub mod calibrate;
pub mod crater;
pub mod impacts;
pub mod nelder_mead;
pub mod observer;
pub mod progress;
pub mod setup;
pub mod steady;
pub mod sweep_runner;

use crate::case::ResolvedCase;
use crate::contact::impact::ImpactRecorder;
use crate::contact::RigidSphere;
use crate::error::FvpmError;
use crate::io::summary::{ImpactRecord, RunStatus, Summary};
use crate::math::Vec3;
use crate::solver::{Erodent, Solver, World};
pub use observer::{RunFiles, RunObserver};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Phase of the impact in progress.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Phase {
    /// The sphere is in flight or in contact.
    Impact,
    /// Damped relaxation after the sphere has left: until the target is quiet (kinetic energy
    /// below `numerics.relaxation_energy_fraction` of the erodent's incoming energy for
    /// [`impacts::quiet_window`]) or at the latest until the given time (s).
    Relax {
        /// Latest end of the relaxation phase (s): `numerics.relaxation_time` after the sphere left.
        until: f64,
        /// Time since which the target has been quiet without a break (s), if it is.
        #[serde(default)]
        quiet_since: Option<f64>,
    },
    /// Overlapping impacts: the sphere has left; the impact ends once every earlier one has.
    Left,
}

impl Phase {
    /// Mass-proportional damping rate of the phase (1/s): `relax` while relaxing, else 0.
    pub fn damping(&self, relax: f64) -> f64 {
        match self {
            Phase::Impact | Phase::Left => 0.0,
            Phase::Relax { .. } => relax,
        }
    }

    /// Multiple of the solver's stable step the phase takes: `relax_factor`
    /// (`numerics.relaxation_step_factor`) while relaxing, else 1.
    pub fn step_factor(&self, relax_factor: f64) -> f64 {
        match self {
            Phase::Impact | Phase::Left => 1.0,
            Phase::Relax { .. } => relax_factor,
        }
    }
}

/// Progress of the current impact (part of the checkpoint).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImpactProgress {
    /// Impact index (0-based).
    pub index: usize,
    /// Phase.
    pub phase: Phase,
    /// Time the impact started (s).
    pub t_start: f64,
    /// Recorder of contact figures.
    pub recorder: ImpactRecorder,
    /// Consecutive steps without contact after contact began.
    pub free_steps: u32,
    /// Sphere velocity and spin when it left (m/s, rad/s).
    pub v_out: Vec3,
    /// Spin when it left (rad/s).
    pub spin_out: Vec3,
    /// The sphere was taken away at `numerics.max_impact_time` rather than having left.
    #[serde(default)]
    pub timed_out: bool,
    /// Steps of the approach (before the first contact), of the contact (until the sphere has
    /// left) and of the relaxation; with overlapping impacts a step counts in every impact in
    /// flight.
    #[serde(default)]
    pub steps: [u64; 3],
}

/// Everything of a run besides the particle arrays: the checkpoint's JSON part.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunState {
    /// Format tag.
    pub format: String,
    /// World without its particles.
    pub world: World,
    /// Finished impacts.
    pub impacts: Vec<ImpactRecord>,
    /// Impacts in progress, in index order: at most one with sequential impacts, several when
    /// they overlap (`erodent.launch_interval`).
    #[serde(default)]
    pub in_flight: Vec<ImpactProgress>,
    /// Steps since the last field frame.
    pub steps_since_frame: u64,
    /// Wall time of earlier sessions of this run (s).
    pub wall_time_before: f64,
}

const STATE_FORMAT: &str = "fvpm-run-state-2";
/// The format before overlapping impacts (one sphere, one impact in progress), read by
/// [`migrate_state`].
const STATE_FORMAT_1: &str = "fvpm-run-state-1";

/// Output folder files.
pub struct OutputFiles {
    /// Folder.
    pub dir: PathBuf,
}

impl OutputFiles {
    /// `checkpoint.h5`.
    pub fn checkpoint(&self) -> PathBuf {
        self.dir.join("checkpoint.h5")
    }
    /// `fields.vtkhdf`.
    pub fn fields(&self) -> PathBuf {
        self.dir.join("fields.vtkhdf")
    }
}

/// A prepared run: solver, world, impact plan and output.
pub struct Simulation {
    /// Resolved case.
    pub case: ResolvedCase,
    /// Case label for the summary.
    pub case_label: String,
    /// Solver.
    pub solver: Solver,
    /// Run state.
    pub state: RunState,
    /// Impact points on the surface plane (m), one per impact.
    pub points: Vec<Vec3>,
    /// Output files.
    pub out: OutputFiles,
    /// Relaxation damping rate (1/s).
    pub relax_damping: f64,
    /// Threads in use.
    pub threads: usize,
    /// The loop stops at the next step boundary once this is set: the caller's flag, which
    /// `cli` connects to SIGINT/SIGTERM for the duration of the command.
    pub stop: Arc<AtomicBool>,
    /// Progress verbosity (−1 quiet).
    pub verbosity: i8,
    /// Stop after this many steps in this session (tests of interruption), if set.
    pub max_steps: Option<u64>,
    /// The failure being returned was already reported to the observers.
    pub failure_reported: bool,
    /// This session's wall clock and work (for the summary's timings and the progress line).
    pub session: Session,
    /// Top-surface height map of the initial lattice (the crater reference, [`crater`]); rebuilt
    /// from the case on `--resume`, so it is not checkpointed.
    pub initial_surface: crater::HeightMap,
}

/// Wall clock and work of this session of a run (a `--resume` starts a new one).
#[derive(Clone, Copy, Debug)]
pub struct Session {
    /// When the session started.
    pub start: Instant,
    /// Steps taken in this session.
    pub steps: u64,
    /// Particle-steps taken in this session.
    pub particle_steps: f64,
}

impl Session {
    /// A session starting now.
    pub fn started() -> Self {
        Session { start: Instant::now(), steps: 0, particle_steps: 0.0 }
    }
}

/// Why the loop stopped without failing ([`RunObserver::on_stop`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// A stop request (signal) or the step limit; the run continues with `--resume`.
    Interrupted,
    /// Every impact done, or the steady early stop.
    Completed,
}

/// How a call to [`Simulation::run`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunOutcome {
    /// All impacts done (or steady early stop).
    Completed,
    /// Stopped by a signal or the step limit, with a checkpoint.
    Interrupted,
}

impl Simulation {
    /// Runs (or continues) the impact loop, writing the run folder's files ([`RunFiles`]) and
    /// progress on stderr ([`progress::Progress`], by `verbosity`).
    ///
    /// Every way out leaves a `summary.json`: an error that the loop did not already report
    /// (an output file that cannot be written, say) is written as a `failed` summary with its
    /// reason before it is returned.
    pub fn run(&mut self) -> Result<RunOutcome, FvpmError> {
        let progress = progress::Progress::new(self.verbosity, self.case.erodent.impacts as usize);
        self.run_with(&mut (RunFiles::default(), progress))
    }

    /// The impact loop with the given observers only (`&mut ()`: no files, no progress): the
    /// loop computes; everything it reports goes through `obs` ([`observer`]).
    pub fn run_with(&mut self, obs: &mut dyn RunObserver) -> Result<RunOutcome, FvpmError> {
        self.session = Session::started();
        self.failure_reported = false;
        let result = self.impact_loop(obs);
        if let Err(e) = &result {
            if !self.failure_reported {
                // Best effort: the error being returned is the one to report.
                let _ = obs.on_failure(self, &e.to_string(), false);
            }
        }
        result
    }

    /// Reports a failure of the step itself (the state is the failed one) and returns it.
    fn fail(&mut self, obs: &mut dyn RunObserver, reason: String) -> Result<RunOutcome, FvpmError> {
        self.failure_reported = true;
        obs.on_failure(self, &reason, true)?;
        Err(FvpmError::Run(reason))
    }

    fn impact_loop(&mut self, obs: &mut dyn RunObserver) -> Result<RunOutcome, FvpmError> {
        obs.on_start(self)?;
        loop {
            if !self.launch_due() {
                break;
            }
            if self.stop.load(Ordering::Relaxed) || self.max_steps.is_some_and(|m| self.session.steps >= m) {
                obs.on_stop(self, StopReason::Interrupted)?;
                return Ok(RunOutcome::Interrupted);
            }
            let n = self.state.world.particles.len() as f64;
            let (damping, factor) = self.state.in_flight.first().map_or((0.0, 1.0), |c| {
                (
                    c.phase.damping(self.relax_damping),
                    c.phase.step_factor(self.case.numerics.effective_relaxation_step_factor()),
                )
            });
            let info = match self.solver.advance_scaled(&mut self.state.world, damping, factor) {
                Ok(i) => i,
                Err(e) => return self.fail(obs, e.to_string()),
            };
            if let Some(reason) = self.energy_gain() {
                return self.fail(obs, reason);
            }
            // A multi-rate cycle counts its fine substeps (the steps of the finest level).
            let substeps = info.substeps.max(1);
            self.session.steps += u64::from(substeps);
            self.session.particle_steps += n * f64::from(substeps);
            self.state.steps_since_frame += u64::from(substeps);
            let interval = self.case.numerics.output_interval;
            if interval > 0 && self.state.steps_since_frame >= interval {
                obs.on_frame_due(self)?;
                self.state.steps_since_frame = 0;
            }
            let finished = self.advance_phase(info.dt, substeps);
            obs.on_step(self, &info)?;
            if finished {
                if interval == 0 {
                    obs.on_frame_due(self)?;
                    self.state.steps_since_frame = 0;
                }
                obs.on_impact_end(self)?;
            }
        }
        obs.on_stop(self, StopReason::Completed)?;
        Ok(RunOutcome::Completed)
    }

    /// Launches the sphere that is due, if any; returns `false` once the run is over. Sequential
    /// impacts: the next one is due when none is in progress. Overlapping impacts
    /// (`erodent.launch_interval` τ > 0): sphere k is due at `t = kτ`. No sphere is launched
    /// beyond `erodent.impacts` or once erosion is steady (`steady.early_stop`); the run is
    /// over when, besides, no impact is in progress.
    fn launch_due(&mut self) -> bool {
        let launched = self.state.impacts.len() + self.state.in_flight.len();
        let tau = self.case.erodent.launch_interval;
        let idle = self.state.in_flight.is_empty();
        let due = if tau > 0.0 { self.state.world.time >= launched as f64 * tau } else { idle };
        if !due && !idle {
            return true;
        }
        let more = launched < self.case.erodent.impacts as usize && !self.steady_stop();
        if due && more {
            self.begin_impact(launched);
            return true;
        }
        more || !idle
    }

    /// [`impacts::energy_gain`] of each sphere in flight.
    fn energy_gain(&self) -> Option<String> {
        let w = &self.state.world;
        let g = self.solver.params.gravity.norm();
        w.erodents.iter().find_map(|e| {
            let cur = self.state.in_flight.iter().find(|c| c.index == e.impact)?;
            impacts::energy_gain(&e.sphere, &cur.recorder, g, cur.index, w.time)
        })
    }

    /// Whether the early stop applies now: steady, and with `steady.early_stop_relative_ci` an
    /// interval at most that fraction of the rate ([`steady::stops_early`]).
    fn steady_stop(&self) -> bool {
        if !self.case.steady.early_stop || self.state.impacts.len() < self.case.steady.min_impacts as usize {
            return false;
        }
        let est = self.steady_estimate();
        steady::stops_early(est.steady, est.rate, est.ci95, self.case.steady.early_stop_relative_ci)
    }

    fn steady_estimate(&self) -> steady::SteadyEstimate {
        let x: Vec<f64> = self.state.impacts.iter().map(|r| r.cumulative_erodent_mass_kg).collect();
        let y: Vec<f64> = self.state.impacts.iter().map(|r| r.cumulative_eroded_mass_kg).collect();
        // The steady part holds `min_impacts` impacts and `min_eroded_particles` finest particles.
        let particle = self.solver.material.density0 * self.case.target.finest_spacing.powi(3);
        let params = steady::SteadyParams {
            min_points: self.case.steady.min_impacts as usize,
            min_eroded: f64::from(self.case.steady.min_eroded_particles) * particle,
            confidence: self.case.steady.confidence,
        };
        steady::detect_steady(&x, &y, &params)
    }

    /// Places sphere `k` on its incoming trajectory, one start gap before its first contact.
    fn begin_impact(&mut self, k: usize) {
        let e = &self.case.erodent;
        let w = &mut self.state.world;
        let point = self.points[k];
        let alpha = e.angle_deg.to_radians();
        let dir = Vec3::new(alpha.cos(), 0.0, -alpha.sin());
        let r = 0.5 * e.diameter;
        let surface = impacts::surface_height(&w.particles, &point, r);
        let mut sphere = RigidSphere::new(Vec3::zeros(), e.diameter, e.density);
        let touch = Vec3::new(point.x, point.y, surface + r);
        // Start clear of everything on the way in (crater lips can stand above `surface`).
        let clear = impacts::clear_distance(&w.particles, &touch, &dir, r);
        sphere.position = touch - dir * (clear + e.start_gap / alpha.sin());
        sphere.velocity = dir * e.velocity;
        let recorder = ImpactRecorder::new(sphere.velocity, surface);
        w.erodents.push(Erodent::new(k, sphere));
        self.state.in_flight.push(ImpactProgress {
            index: k,
            phase: Phase::Impact,
            t_start: w.time,
            recorder,
            free_steps: 0,
            v_out: Vec3::zeros(),
            spin_out: Vec3::zeros(),
            timed_out: false,
            steps: [0; 3],
        });
    }

    /// Updates the phases of the impacts in progress after a step and ends the oldest one once
    /// it is over; returns `true` when an impact ended (at most one per step: a later impact
    /// that is over waits for the next step).
    fn advance_phase(&mut self, dt: f64, substeps: u32) -> bool {
        let overlap = self.case.erodent.launch_interval > 0.0;
        let mut oldest_over = false;
        for k in 0..self.state.in_flight.len() {
            let over = self.advance_impact(k, overlap, dt, substeps);
            oldest_over |= k == 0 && over;
        }
        if oldest_over {
            self.end_oldest_impact();
        }
        oldest_over
    }

    /// Updates the phase of the `k`-th impact in progress after a step of `dt`; returns whether
    /// it is over.
    fn advance_impact(&mut self, k: usize, overlap: bool, dt: f64, substeps: u32) -> bool {
        let substeps = u64::from(substeps);
        let numerics = &self.case.numerics;
        let w = &mut self.state.world;
        let cur = &mut self.state.in_flight[k];
        match cur.phase {
            Phase::Impact => {
                let Some(e) = w.erodents.iter().position(|e| e.impact == cur.index) else { return false };
                let (sp, c) = (&w.erodents[e].sphere, w.erodents[e].contact);
                if cur.recorder.contact_start.is_none() && c.contacts == 0 {
                    cur.steps[0] += substeps;
                } else {
                    cur.steps[1] += substeps;
                }
                let z_low = sp.position.z - sp.radius;
                if c.contacts > 0 {
                    cur.recorder.note_first_contact(&sp.position, sp.radius, &c.normal_force_on_target);
                }
                cur.recorder.record(
                    w.time,
                    dt,
                    &c.contact_force,
                    &c.friction_force,
                    z_low,
                    c.max_overlap,
                    c.contacts > 0,
                );
                if cur.recorder.contact_start.is_some() && c.contacts == 0 {
                    cur.free_steps += substeps as u32;
                } else {
                    cur.free_steps = 0;
                }
                let left = cur.free_steps >= impacts::FREE_STEPS_TO_LEAVE
                    && sp.velocity.z > 0.0
                    && impacts::path_is_clear(&w.particles, &sp.position, &sp.velocity, sp.radius);
                let timed_out = w.time - cur.t_start > numerics.max_impact_time;
                if !(left || timed_out) {
                    return false;
                }
                cur.timed_out = !left;
                cur.v_out = sp.velocity;
                cur.spin_out = sp.angular_velocity;
                w.erodents.remove(e);
                if overlap {
                    cur.phase = Phase::Left;
                    return true;
                }
                cur.phase = Phase::Relax { until: w.time + numerics.relaxation_time, quiet_since: None };
                false
            }
            Phase::Left => true,
            Phase::Relax { until, quiet_since } => {
                cur.steps[2] += substeps;
                let fraction = numerics.relaxation_energy_fraction;
                let mut settled = false;
                if fraction > 0.0 {
                    let e_in = 0.5 * self.case.erodent_mass() * self.case.erodent.velocity.powi(2);
                    let quiet = Solver::kinetic_energy(w) <= fraction * e_in;
                    let since = if quiet { Some(quiet_since.unwrap_or(w.time)) } else { None };
                    settled = since.is_some_and(|t0| w.time - t0 >= impacts::quiet_window(self.relax_damping));
                    cur.phase = Phase::Relax { until, quiet_since: since };
                }
                w.time >= until || settled
            }
        }
    }

    /// Ends the oldest impact in progress: its record, with the crater as it is now.
    fn end_oldest_impact(&mut self) {
        let cur = self.state.in_flight.remove(0);
        let w = &self.state.world;
        let mut rec = impacts::impact_record(&self.case, &cur, &self.points[cur.index], w, &self.state.impacts);
        let s0 = &self.initial_surface;
        let now = s0.same_grid(&w.particles);
        let g = crater::crater_geometry(s0, &now);
        (rec.crater_depth_m, rec.lip_height_m, rec.crater_volume_m3) = (g.depth_m, g.lip_height_m, g.volume_m3);
        self.state.impacts.push(rec);
    }
}

/// The mean of `v` in iteration order (`None` when empty): the per-failure means of an impact
/// record and of the summary.
pub(crate) fn mean(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    (n > 0).then(|| s / n as f64)
}

/// Summary of the run so far.
pub fn build_summary(sim: &Simulation, status: RunStatus, reason: Option<String>) -> Summary {
    let (wall, particle_steps) = (sim.session.start.elapsed().as_secs_f64(), sim.session.particle_steps);
    let w = &sim.state.world;
    let est = sim.steady_estimate();
    let damage_failures = || w.failures.iter().filter(|f| !f.fragment);
    let total_wall = sim.state.wall_time_before + wall;
    Summary {
        status,
        failure_reason: reason,
        case: sim.case_label.clone(),
        material: sim.solver.material.name.clone(),
        model: sim.case.model_name().to_owned(),
        n_particles: w.particles.len(),
        n_impacts: sim.state.impacts.len(),
        initial_target_mass_kg: w.initial_mass,
        target_mass_kg: w.particles.total_mass(),
        erodent_mass_kg: sim.state.impacts.last().map(|r| r.cumulative_erodent_mass_kg).unwrap_or(0.0),
        eroded_mass_kg: w.eroded_mass,
        lost_domain_mass_kg: w.lost_domain_mass,
        erosion_rate_mg_per_g: finite(steady::kg_per_kg_to_mg_per_g(est.rate)),
        erosion_rate_ci95_mg_per_g: finite(steady::kg_per_kg_to_mg_per_g(est.ci95)),
        steady: est.steady,
        steady_from_impact: if est.steady { est.from_index } else { None },
        mean_plastic_work_density_at_failure_j_per_m3: mean(damage_failures().map(|f| f.plastic_work_density)),
        mean_ultimate_stress_pa: mean(damage_failures().map(|f| f.ultimate_stress)),
        mean_failure_plastic_strain: mean(damage_failures().map(|f| f.failure_strain)),
        mean_stress_at_failure_pa: mean(damage_failures().map(|f| f.stress_at_failure)),
        mean_triaxiality_at_failure: mean(damage_failures().filter_map(|f| f.triaxiality)),
        timed_out_impacts: sim.state.impacts.iter().filter(|r| r.timed_out).count(),
        failures_at_strain_floor: damage_failures().filter(|f| f.at_strain_floor).count(),
        crater_depth_m: sim.state.impacts.last().map_or(0.0, |r| r.crater_depth_m),
        lip_height_m: sim.state.impacts.last().map_or(0.0, |r| r.lip_height_m),
        crater_volume_m3: sim.state.impacts.last().map_or(0.0, |r| r.crater_volume_m3),
        steps: w.steps,
        wall_time_s: total_wall,
        particle_steps_per_s: if wall > 0.0 { particle_steps / wall } else { 0.0 },
        threads: sim.threads,
        ale_diffusion_j: w.energy.ale_diffusion,
        impacts: sim.state.impacts.clone(),
    }
}

fn finite(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        0.0
    }
}

pub use setup::prepare;

/// The checkpoint's JSON part for a fresh world.
pub fn fresh_state(world: World) -> RunState {
    RunState {
        format: STATE_FORMAT.into(),
        world,
        impacts: vec![],
        in_flight: vec![],
        steps_since_frame: 0,
        wall_time_before: 0.0,
    }
}

/// Checks a state read from a checkpoint.
pub fn check_state_format(s: &RunState) -> bool {
    s.format == STATE_FORMAT
}

/// Rewrites the JSON of a checkpoint of format 1 (one sphere: `world.sphere`,
/// `world.sphere_force`, `world.sphere_torque`, `world.friction_springs`; one impact:
/// `current`) into the current format (`world.erodents`, `in_flight`), so that runs begun
/// before overlapping impacts continue bitwise. Other formats are left as they are.
pub fn migrate_state(v: &mut serde_json::Value) {
    use serde_json::Value;
    if v.get("format").and_then(Value::as_str) != Some(STATE_FORMAT_1) {
        return;
    }
    let current = v.get_mut("current").map(Value::take).unwrap_or(Value::Null);
    if let Some(w) = v.get_mut("world").and_then(Value::as_object_mut) {
        let sphere = w.remove("sphere").unwrap_or(Value::Null);
        let force = w.remove("sphere_force").unwrap_or(Value::Null);
        let torque = w.remove("sphere_torque").unwrap_or(Value::Null);
        let springs = w.remove("friction_springs").unwrap_or_else(|| Value::Array(vec![]));
        let index = current.get("index").cloned().unwrap_or(Value::Null);
        let erodents = if sphere.is_null() {
            vec![]
        } else {
            vec![serde_json::json!({
                "impact": index, "sphere": sphere, "force": force, "torque": torque, "friction_springs": springs,
            })]
        };
        w.insert("erodents".into(), Value::Array(erodents));
    }
    if let Some(o) = v.as_object_mut() {
        o.remove("current");
        let in_flight = if current.is_null() { vec![] } else { vec![current] };
        o.insert("in_flight".into(), Value::Array(in_flight));
        o.insert("format".into(), Value::String(STATE_FORMAT.into()));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A state of the current format with one sphere in flight, and the same state written as
    /// format 1 did (the sphere's fields in the world, the impact in `current`).
    fn one_sphere_in_flight() -> (RunState, serde_json::Value) {
        let mut world = World::default();
        let mut sphere = RigidSphere::new(Vec3::new(1e-6, -2e-6, 5e-5), 1e-4, 3100.0);
        sphere.velocity = Vec3::new(38.9, 0.0, -38.9);
        let mut e = Erodent::new(7, sphere);
        (e.force, e.torque) = (Vec3::new(0.1, 0.0, 2.0), Vec3::new(0.0, 1e-6, 0.0));
        e.friction_springs = vec![(12, Vec3::new(1e-9, 0.0, 0.0))];
        world.erodents.push(e);
        let mut state = fresh_state(world);
        state.in_flight.push(ImpactProgress {
            index: 7,
            phase: Phase::Impact,
            t_start: 1e-6,
            recorder: ImpactRecorder::new(Vec3::new(38.9, 0.0, -38.9), 2e-6),
            free_steps: 3,
            v_out: Vec3::zeros(),
            spin_out: Vec3::zeros(),
            timed_out: false,
            steps: [4, 5, 0],
        });
        let mut old = serde_json::to_value(&state).expect("json");
        let w = old["world"].as_object_mut().expect("world");
        let e = w.remove("erodents").expect("erodents")[0].clone();
        w.insert("sphere".into(), e["sphere"].clone());
        w.insert("sphere_force".into(), e["force"].clone());
        w.insert("sphere_torque".into(), e["torque"].clone());
        w.insert("friction_springs".into(), e["friction_springs"].clone());
        let current = old["in_flight"][0].clone();
        let o = old.as_object_mut().expect("state");
        o.remove("in_flight");
        o.insert("current".into(), current);
        o.insert("format".into(), STATE_FORMAT_1.into());
        (state, old)
    }

    #[test]
    fn a_format_1_state_with_a_sphere_in_flight_migrates_to_the_same_state() {
        let (state, mut old) = one_sphere_in_flight();
        migrate_state(&mut old);
        let back: RunState = serde_json::from_value(old).expect("migrated state");
        assert!(check_state_format(&back));
        assert_eq!(back.world.erodents, state.world.erodents);
        assert_eq!(back.in_flight, state.in_flight);
        // Between impacts (no sphere, no impact) format 1 becomes an empty flight.
        let mut between = serde_json::to_value(fresh_state(World::default())).expect("json");
        let o = between.as_object_mut().expect("state");
        o.remove("in_flight");
        o.insert("current".into(), serde_json::Value::Null);
        o.insert("format".into(), STATE_FORMAT_1.into());
        let w = o.get_mut("world").and_then(serde_json::Value::as_object_mut).expect("world");
        w.remove("erodents");
        w.insert("sphere".into(), serde_json::Value::Null);
        migrate_state(&mut between);
        let back: RunState = serde_json::from_value(between).expect("migrated state");
        assert!(back.world.erodents.is_empty() && back.in_flight.is_empty());
    }
}
