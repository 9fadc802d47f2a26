//! Lagrangian FVPM solid solver: one explicit kick–drift–kick step (architecture.md B4), in
//! named stages, each a function in the file named for it:
//!
//! 1. `integrator::kick_and_drift`: half kick `u ← u + ½Δt a` (particles and sphere), drift
//!    `x ← x + Δt u` (the only place positions change, with removal); fixed particles keep `u = 0`;
//! 2. `geometry_refresh::refresh`: neighbours (skin-based rebuild), Γ, β, βᵇ and volumes `Vᵢ`
//!    (exact or amortised); [`ale`] remap when particles shift;
//! 3. [`kinematics::velocity_gradient_into`]: corrected velocity gradient `L̃ᵢ` (and, in the
//!    same pass over the rows' Γ, the amortised volumes' `Vᵢ ← Vᵢ + Δt dVᵢ/dt`);
//! 4. `constitutive::update_stresses`: `ρᵢ = mᵢ/(Vᵢ − V̂ᵢ)` and the pure material update;
//! 5. [`fluxes::internal_forces_into`] (central traction + curvature correction + acoustic
//!    Riemann dissipation), `integrator::body_forces` (damping, gravity),
//!    `contact_forces::apply_contact_forces` (Hertz penalty, friction);
//! 6. `integrator::closing_kick` with the new accelerations; state checks;
//! 7. [`removal::remove_failed`]: particles with damage ≥ 1 (or, with the nonlocal rule,
//!    averaged damage D̄ ≥ 1, [`nonlocal_damage`]) and detached fragments.
//!
//! With `SolverParams::multirate` a multi-level target steps level l at `2ˡ Δt`: one
//! [`Solver::advance`] is then a cycle of substeps, each these stages on the rows and pairs
//! that are due ([`multirate`]).
//!
//! Mass is constant per particle (Lagrangian limit of method.md §3.1: all mass fluxes vanish),
//! so the total mass is exact; the pair forces are antisymmetric bitwise, so the internal
//! forces sum to round-off; the contact forces on the sphere are the negated sum of those on
//! the particles, summed in index order. The state ([`World`]) is separate from the solver
//! (parameters, material, neighbour search, geometry, scratch), which `--resume` rebuilds.

pub mod ale;
mod constitutive;
mod contact_forces;
mod dirty_watch;
pub mod fluxes;
mod geometry_refresh;
mod integrator;
pub mod kinematics;
pub mod multirate;
pub mod nonlocal_damage;
mod outcome;
mod pair_lanes;
mod params;
pub mod removal;
mod state;
mod stress_gradients;
pub mod time_step;
mod workspace;

pub use outcome::{StageTimes, StepError, StepInfo};
pub use params::{
    DamageRegularisation, SolverParams, DEFAULT_ALE, DEFAULT_CFL, DEFAULT_CONTACT_CFL, DEFAULT_CURVATURE_CLIP,
    DEFAULT_GEOMETRY_TOLERANCE,
};
pub use state::{ContactSummary, EnergyBook, Erodent, FailureRecord, World};
pub use workspace::Workspace;

use crate::contact::ContactParams;
use crate::geometry::Geometry;
use crate::material::Material;
use crate::math::{Mat3, Vec3};
use crate::neighbours::NeighbourSearch;
use crate::particles::Particles;
use geometry_refresh::Amortisation;
use outcome::StageTimer;
use rayon::prelude::*;

/// The geometry history of an amortised run at a step boundary, as a checkpoint stores it
/// ([`Solver::geometry_state`], [`Solver::resume`]): Γ of each sphere was evaluated at that
/// sphere's own last evaluation, which the positions alone cannot reproduce. Slots follow the
/// exact neighbour CSR (`ptr`, `index`), rebuilt from the positions on resume and compared.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GeometryState {
    /// CSR row offsets of the exact neighbour lists (n + 1).
    pub ptr: Vec<u32>,
    /// Neighbour index per slot (rows ascending).
    pub index: Vec<u32>,
    /// `Γ_{n o}` per slot, m² ([`Geometry::gamma_on`]).
    pub gamma_on: Vec<Vec3>,
    /// `xₖ − xⱼ` per slot at sphere j's last evaluation, m (the amortisation's reference).
    pub rel_ref: Vec<Vec3>,
    /// Free-surface vector βᵇᵢ per particle, m².
    pub boundary_vector: Vec<Vec3>,
    /// Free-surface area Aᵇᵢ per particle, m².
    pub boundary_area: Vec<f64>,
    /// Arcs per particle at its last evaluation (diagnostic).
    pub arcs: Vec<u32>,
    /// ALE reference offsets per particle, m (empty when shifting is off).
    pub ale_ref: Vec<Vec3>,
    /// Multi-rate stepping ([`multirate`]): the velocity gradients L̃ᵢ (1/s), corrections Mᵢ⁻¹
    /// and stress gradients (Pa/m) of the last evaluation of each row, which the substeps
    /// that do not update a row reuse; empty in single-rate runs (they recompute every row).
    pub held_gradient: Vec<Mat3>,
    /// See [`GeometryState::held_gradient`].
    pub held_moment_inverse: Vec<Mat3>,
    /// See [`GeometryState::held_gradient`] (empty also without the curvature correction).
    pub held_stress_gradient: Vec<fluxes::StressGradient>,
}

impl GeometryState {
    /// The same history, borrowed (what [`crate::io::checkpoint::write_checkpoint`] takes).
    pub fn as_ref(&self) -> GeometryStateRef<'_> {
        GeometryStateRef {
            ptr: &self.ptr,
            index: &self.index,
            gamma_on: &self.gamma_on,
            rel_ref: &self.rel_ref,
            boundary_vector: &self.boundary_vector,
            boundary_area: &self.boundary_area,
            arcs: &self.arcs,
            ale_ref: &self.ale_ref,
            held_gradient: &self.held_gradient,
            held_moment_inverse: &self.held_moment_inverse,
            held_stress_gradient: &self.held_stress_gradient,
        }
    }
}

/// [`GeometryState`] borrowed from a running solver (for writing a checkpoint).
#[derive(Clone, Copy, Debug)]
pub struct GeometryStateRef<'a> {
    /// See [`GeometryState::ptr`].
    pub ptr: &'a [u32],
    /// See [`GeometryState::index`].
    pub index: &'a [u32],
    /// See [`GeometryState::gamma_on`].
    pub gamma_on: &'a [Vec3],
    /// See [`GeometryState::rel_ref`].
    pub rel_ref: &'a [Vec3],
    /// See [`GeometryState::boundary_vector`].
    pub boundary_vector: &'a [Vec3],
    /// See [`GeometryState::boundary_area`].
    pub boundary_area: &'a [f64],
    /// See [`GeometryState::arcs`].
    pub arcs: &'a [u32],
    /// See [`GeometryState::ale_ref`].
    pub ale_ref: &'a [Vec3],
    /// See [`GeometryState::held_gradient`].
    pub held_gradient: &'a [Mat3],
    /// See [`GeometryState::held_moment_inverse`].
    pub held_moment_inverse: &'a [Mat3],
    /// See [`GeometryState::held_stress_gradient`].
    pub held_stress_gradient: &'a [fluxes::StressGradient],
}

/// The solver: material, parameters, neighbour search, geometry and scratch.
#[derive(Debug)]
pub struct Solver {
    /// Numerical parameters.
    pub params: SolverParams,
    /// Target material.
    pub material: Material,
    /// Contact parameters (used when a sphere is present).
    pub contact: ContactParams,
    /// Neighbour search.
    pub neighbours: NeighbourSearch,
    /// Geometry of the current configuration.
    pub geometry: Geometry,
    /// Kernel weights (1 for every particle).
    pub weights: Vec<f64>,
    /// Half-width of the allowed domain (m): a particle beyond it stops the run.
    pub domain_radius: f64,
    ws: Workspace,
    amort: Amortisation,
    /// Neighbour-centroid offsets `cᵢ⁰` of the configuration the solver was built on (ALE
    /// reference; empty when shifting is off).
    ale_ref: Vec<Vec3>,
    /// Accumulated stage times.
    pub times: StageTimes,
    c_long: f64,
    c_shear: f64,
}

impl Solver {
    /// Builds a solver and initialises the target: exact volumes, `mᵢ = ρ₀Vᵢ`, `ρᵢ = ρ₀`
    /// (a world with `initial_mass > 0` is a resumed one and keeps its masses).
    pub fn new(params: SolverParams, material: Material, contact: ContactParams, world: &mut World) -> Self {
        let mut s = Self::bare(params, material, contact, world);
        s.refresh_geometry(world);
        s.init_ale_reference(world);
        if world.initial_mass > 0.0 {
            return s; // resumed world: masses, densities and accelerations come from the checkpoint
        }
        let rho0 = s.material.density0;
        let p = &mut world.particles;
        for i in 0..p.len() {
            p.mass[i] = rho0 * p.volume[i];
            p.void_volume[i] = 0.0;
            p.density[i] = rho0;
        }
        world.initial_mass = p.total_mass();
        world.acceleration = vec![Vec3::zeros(); p.len()];
        s
    }

    /// A solver for a world resumed from a checkpoint. With the geometry history the checkpoint
    /// carried ([`Solver::geometry_state`]) the solver continues exactly where the run stopped:
    /// the neighbour lists are rebuilt from the positions (they depend on nothing else) and must
    /// equal the stored ones, and Γ, the evaluation references and the free-surface sums are
    /// taken over, with the checkpoint's volumes. Without it (a checkpoint of an exact-geometry
    /// run, of an older build, or one whose lists do not match) the geometry is evaluated
    /// exactly at the current positions and the volume jumps go into the void volumes, so
    /// densities and pressures carry over unchanged; the run then continues from fresher
    /// geometry than the uninterrupted one would have. Returns whether the history was used.
    pub fn resume(
        params: SolverParams,
        material: Material,
        contact: ContactParams,
        world: &mut World,
        state: Option<GeometryState>,
    ) -> (Self, bool) {
        if let Some(st) = state.filter(|_| params.geometry_tolerance > 0.0 && world.initial_mass > 0.0) {
            let mut s = Self::bare(params.clone(), material.clone(), contact, world);
            if s.take_geometry_state(world, st) {
                return (s, true);
            }
        }
        let volumes = world.particles.volume.clone();
        let s = Self::new(params, material, contact, world);
        removal::fold_volume_jumps(&mut world.particles, &volumes);
        (s, false)
    }

    /// The geometry history a checkpoint needs for [`Solver::resume`] to continue bitwise:
    /// `None` when the geometry is exact every step (nothing to carry) or not built yet.
    pub fn geometry_state(&self) -> Option<GeometryStateRef<'_>> {
        let nb = self.neighbours.exact();
        let valid = self.params.geometry_tolerance > 0.0
            && self.amort.valid
            && self.amort.rel_ref.len() == nb.index.len()
            && self.geometry.gamma_on.len() == nb.index.len();
        let n = nb.n();
        let ws = &self.ws;
        let held = self.params.multirate && ws.grad.len() == n && ws.minv.len() == n;
        let sg = &ws.flux.stress_grad;
        valid.then_some(GeometryStateRef {
            ptr: &nb.ptr,
            index: &nb.index,
            gamma_on: &self.geometry.gamma_on,
            rel_ref: &self.amort.rel_ref,
            boundary_vector: &self.geometry.boundary_vector,
            boundary_area: &self.geometry.boundary_area,
            arcs: &self.geometry.arcs,
            ale_ref: &self.ale_ref,
            held_gradient: if held { &ws.grad } else { &[] },
            held_moment_inverse: if held { &ws.minv } else { &[] },
            held_stress_gradient: if held && sg.len() == n { sg } else { &[] },
        })
    }

    /// Installs a stored geometry history if it fits the world (module docs of [`Solver::resume`]).
    fn take_geometry_state(&mut self, world: &mut World, st: GeometryState) -> bool {
        let p = &world.particles;
        let n = p.len();
        let _ = self.neighbours.update(&p.position, &p.support_radius);
        let nb = self.neighbours.exact();
        let m = nb.index.len();
        let ale_ok = if self.params.ale.shift > 0.0 { st.ale_ref.len() == n } else { st.ale_ref.is_empty() };
        let fits = nb.ptr == st.ptr
            && nb.index == st.index
            && st.gamma_on.len() == m
            && st.rel_ref.len() == m
            && st.boundary_vector.len() == n
            && st.boundary_area.len() == n
            && st.arcs.len() == n
            && [st.held_gradient.len(), st.held_moment_inverse.len(), st.held_stress_gradient.len()]
                .iter()
                .all(|&l| l == 0 || l == n)
            && ale_ok;
        if !fits {
            return false;
        }
        let g = &mut self.geometry;
        g.gamma_on = st.gamma_on;
        g.boundary_vector = st.boundary_vector;
        g.boundary_area = st.boundary_area;
        g.arcs = st.arcs;
        // The scalar twins are not kept between full evaluations (`Geometry::compute_vectors`);
        // every reader evaluates the spheres it reads first.
        g.scalar_on = vec![0.0; m];
        g.self_scalar = vec![0.0; n];
        g.sync_gamma_in(nb, None);
        self.amort.rel_ref = st.rel_ref;
        self.amort.prev.clone_from(nb);
        self.amort.prev_generation = self.neighbours.exact_generation();
        self.amort.valid = true;
        self.amort.watch.invalidate();
        self.ale_ref = st.ale_ref;
        if st.held_gradient.len() == n && st.held_moment_inverse.len() == n {
            self.ws.grad = st.held_gradient;
            self.ws.minv = st.held_moment_inverse;
            if st.held_stress_gradient.len() == n {
                self.ws.flux.stress_grad = st.held_stress_gradient;
            }
        }
        true
    }

    /// The solver's parts without any geometry (neighbours and Γ still to build).
    fn bare(params: SolverParams, material: Material, contact: ContactParams, world: &mut World) -> Self {
        let n = world.particles.len();
        world.particles.void_volume.resize(n, 0.0);
        let p = &world.particles;
        let dx_min = p.spacing.iter().cloned().fold(f64::INFINITY, f64::min);
        let extent = p.position.iter().map(|x| x.norm()).fold(0.0, f64::max);
        let c_long = material.longitudinal_wave_speed();
        let c_shear = material.shear_wave_speed();
        Solver {
            neighbours: NeighbourSearch::new(params.skin_fraction * dx_min),
            params,
            material,
            contact,
            geometry: Geometry::default(),
            weights: vec![1.0; world.particles.len()],
            domain_radius: 10.0 * extent.max(1e-9),
            ws: Workspace::default(),
            amort: Amortisation::default(),
            ale_ref: Vec::new(),
            times: StageTimes::default(),
            c_long,
            c_shear,
        }
    }

    /// The ALE reference offsets of the current geometry (nothing when shifting is off).
    fn init_ale_reference(&mut self, world: &World) {
        if self.params.ale.shift > 0.0 {
            let p = &world.particles;
            ale::centroid_offsets_into(&self.geometry, self.neighbours.exact(), &p.position, &mut self.ale_ref);
        }
    }

    /// Neighbours, exact geometry and exact volumes for the current positions (every sphere);
    /// returns whether the neighbour candidates were rebuilt.
    pub fn refresh_geometry(&mut self, world: &mut World) -> bool {
        self.refresh(world, None, false).rebuilt
    }

    /// Neighbours and geometry after a removal (`keep` by old index, the particles already
    /// compacted), re-evaluating only the spheres the removal touched
    /// ([`geometry_refresh::refresh_after_removal`]); `false` when there is no amortised state to
    /// carry (exact geometry, or none built yet), and nothing was done.
    pub(crate) fn refresh_after_removal(&mut self, world: &mut World, keep: &[bool]) -> bool {
        geometry_refresh::refresh_after_removal(
            &mut self.neighbours,
            &mut self.geometry,
            &mut self.amort,
            &self.weights,
            &mut world.particles,
            keep,
            self.params.geometry_tolerance,
            &mut self.times.neighbours,
        )
    }

    /// Fraction of sphere evaluations actually done (1 without amortisation).
    pub fn geometry_evaluation_ratio(&self) -> f64 {
        if self.amort.offered == 0 {
            1.0
        } else {
            self.amort.evaluated as f64 / self.amort.offered as f64
        }
    }

    /// Fraction of the spheres the amortised dirty test visited slot by slot
    /// (`solver::dirty_watch`; 1 when every sphere was tested at every step).
    pub fn dirty_test_ratio(&self) -> f64 {
        let w = &self.amort.watch;
        if w.offered == 0 {
            1.0
        } else {
            w.tested as f64 / w.offered as f64
        }
    }

    /// Sphere evaluations done and offered so far (the amortisation counters).
    pub fn geometry_evaluation_counts(&self) -> (u64, u64) {
        (self.amort.evaluated, self.amort.offered)
    }

    /// Geometry update of a step of size `dt` (amortised when `geometry_tolerance > 0`).
    /// `shifted`: the particles moved with `uᵢ + δuᵢ` (ALE), δuᵢ in the workspace. The caller
    /// with a `step_dt` finishes the volumes when `volumes_pending` ([`geometry_refresh::refresh`]).
    fn refresh(&mut self, world: &mut World, step_dt: Option<f64>, shifted: bool) -> geometry_refresh::Refreshed {
        geometry_refresh::refresh(
            &mut self.neighbours,
            &mut self.geometry,
            &mut self.amort,
            &mut self.weights,
            &mut world.particles,
            self.params.geometry_tolerance,
            step_dt,
            shifted.then_some(&self.ws.shift[..]),
            &mut self.ws.xdot,
            &mut self.times.neighbours,
        )
    }

    /// Stable time step for the current state (s): acoustic CFL and contact limits
    /// ([`time_step::stable_dt`]).
    pub fn stable_dt(&self, world: &World) -> f64 {
        time_step::stable_dt(&self.params, &self.contact, self.c_long, world)
    }

    /// One step of the stable size [`Solver::stable_dt`]; the step taken is `StepInfo::dt`.
    pub fn advance(&mut self, world: &mut World) -> Result<StepInfo, StepError> {
        self.advance_damped(world, 0.0)
    }

    /// [`Solver::advance`] with mass-proportional damping `−c mᵢ uᵢ` everywhere (1/s): the
    /// relaxation between impacts, whose rate is the impact loop's state, not the solver's.
    pub fn advance_damped(&mut self, world: &mut World, global_damping: f64) -> Result<StepInfo, StepError> {
        self.advance_scaled(world, global_damping, 1.0)
    }

    /// [`Solver::advance_damped`] with a step of `factor` × [`Solver::stable_dt`]: the
    /// relaxation's longer step (`numerics.relaxation_step_factor`, the caller keeps
    /// `factor · cfl ≤ 1`). A factor of 1 is exactly [`Solver::advance_damped`].
    pub fn advance_scaled(
        &mut self,
        world: &mut World,
        global_damping: f64,
        factor: f64,
    ) -> Result<StepInfo, StepError> {
        if self.params.multirate {
            if let Some(top) = multirate::top_class(&world.particles) {
                return self.advance_cycle(world, global_damping, factor, top);
            }
        }
        // dt · 1 is dt exactly, so factor 1 is bitwise the unscaled step.
        let dt = self.stable_dt(world) * factor;
        self.step_damped(world, dt, global_damping)
    }

    /// Advances the world by one step of size `dt` (from [`Solver::stable_dt`] or smaller): the
    /// stages of the module docs, each under its [`StageTimes`] timer.
    pub fn step(&mut self, world: &mut World, dt: f64) -> Result<StepInfo, StepError> {
        self.step_damped(world, dt, 0.0)
    }

    /// [`Solver::step`] with mass-proportional damping `−c mᵢ uᵢ` everywhere, `c` in 1/s.
    pub fn step_damped(&mut self, world: &mut World, dt: f64, global_damping: f64) -> Result<StepInfo, StepError> {
        let mut info = StepInfo { dt, substeps: 1, ..Default::default() };
        let opts = self.flux_options();
        let mut timer = StageTimer::start();
        let (gravity, rotation) = (self.params.gravity, self.contact.rotation);
        // 1. Half kick, ALE shift velocities (from the last step's geometry), drift.
        let shifting = self.shift_velocities(world, dt);
        info.shifted = shifting as u32;
        integrator::kick_and_drift(world, (shifting > 0).then_some(&self.ws.shift[..]), gravity, rotation, dt);
        timer.lap(&mut self.times.integrate);
        // 2. Geometry at x_{n+1} (the neighbour search times itself). Without a shift the
        // amortised volume update is left to the kinematics pass, which reads the same Γ.
        let nb_before = self.times.neighbours;
        let refreshed = self.refresh(world, Some(dt), shifting > 0);
        info.rebuilt = refreshed.rebuilt;
        timer.lap(&mut self.times.geometry);
        self.times.geometry -= self.times.neighbours - nb_before;
        if shifting > 0 {
            let g = self.material.shear_modulus();
            let nb = self.neighbours.exact();
            world.energy.ale_diffusion +=
                ale::remap_upwind(&mut world.particles, &self.geometry, nb, &self.ws.shift, dt, g, &mut self.ws.remap);
            timer.lap(&mut self.times.ale);
        }
        let time = world.time + dt;
        // 3. Kinematics.
        let p = &mut world.particles;
        let n = p.len();
        self.ws.grad.resize(n, crate::math::Mat3::zeros());
        self.ws.minv.resize(n, crate::math::Mat3::identity());
        let nb = self.neighbours.exact();
        let min_det = self.params.min_moment_det;
        kinematics::velocity_gradient_into(
            &self.geometry,
            nb,
            &p.position,
            &p.velocity,
            &mut p.volume,
            refreshed.volumes_pending.then_some(dt),
            min_det,
            &mut self.ws.grad,
            &mut self.ws.minv,
        );
        timer.lap(&mut self.times.kinematics);
        // 4. Constitutive update.
        let ws = &mut self.ws;
        match constitutive::update_stresses(&self.material, dt, &ws.grad, p, &mut ws.errors, &mut ws.plastic_inc) {
            Ok(work) => world.energy.plastic_work += work,
            Err((i, error)) => return Err(StepError::Constitutive { id: p.id[i], error, time }),
        }
        timer.lap(&mut self.times.constitutive);
        // 5. Forces: internal, body, contact.
        let power =
            fluxes::internal_forces_into(&self.geometry, nb, p, &ws.grad, &ws.minv, opts, &mut ws.flux, &mut ws.force);
        world.energy.flux_dissipation -= dt * power[0];
        world.energy.flux_reconstruction -= dt * power[1];
        self.body_and_contact_forces(world, dt, global_damping, &mut info, &mut timer);
        // 6. Second half kick; the support takes what the fixed particles would have received.
        integrator::closing_kick(world, &self.ws.force, self.params.velocity_constraint, gravity, rotation, dt);
        world.time = time;
        world.steps += 1;
        timer.lap(&mut self.times.integrate);
        self.check_state(world)?;
        // 7. Removal.
        info.removed = removal::remove_failed(self, world)? as u32;
        timer.lap(&mut self.times.removal);
        Ok(info)
    }

    /// The flux stage's options: the wave speeds and the parameters' reconstruction settings.
    fn flux_options(&self) -> fluxes::FluxOptions {
        fluxes::FluxOptions {
            c_long: self.c_long * self.params.riemann_dissipation,
            c_shear: self.c_shear * self.params.riemann_dissipation,
            reconstruct: self.params.reconstruct,
            curvature_clip: self.params.curvature_clip,
        }
    }

    /// The body forces (gravity, damping) and the contact forces of a step, added to the
    /// workspace's force after the internal ones (timed as fluxes and contact).
    fn body_and_contact_forces(
        &mut self,
        world: &mut World,
        dt: f64,
        global_damping: f64,
        info: &mut StepInfo,
        timer: &mut StageTimer,
    ) {
        let (cb, cg) = (self.params.boundary_damping, global_damping);
        let ws = &mut self.ws;
        integrator::body_forces(&world.particles, self.params.gravity, cb, cg, dt, &mut ws.force, &mut world.energy);
        timer.lap(&mut self.times.fluxes);
        contact_forces::apply_contact_forces(
            &self.neighbours,
            &self.contact,
            world,
            dt,
            &mut ws.contact,
            &mut ws.force,
            info,
        );
        timer.lap(&mut self.times.contact);
    }

    /// Keeps the per-particle values a multi-rate substep reuses for the rows it does not
    /// update (velocity gradients, corrections, stress gradients) of the particles with
    /// `keep[i]` (after a removal); a single-rate step recomputes them all.
    pub(crate) fn retain_held_rows(&mut self, keep: &[bool]) {
        let ws = &mut self.ws;
        if ws.grad.len() == keep.len() {
            crate::particles::retain_field(&mut ws.grad, keep);
        }
        if ws.minv.len() == keep.len() {
            crate::particles::retain_field(&mut ws.minv, keep);
        }
        if ws.flux.stress_grad.len() == keep.len() {
            crate::particles::retain_field(&mut ws.flux.stress_grad, keep);
        }
        for x0 in ws.window_start.iter_mut().filter(|x0| x0.len() == keep.len()) {
            crate::particles::retain_field(x0, keep);
        }
    }

    /// Keeps the ALE reference offsets of the particles with `keep[i]` (after a removal).
    pub(crate) fn retain_ale_reference(&mut self, keep: &[bool]) {
        if self.ale_ref.len() == keep.len() {
            crate::particles::retain_field(&mut self.ale_ref, keep);
        }
    }

    /// ALE shift velocities δuᵢ into the workspace from the current geometry (zero when
    /// shifting is off); returns the number of shifted particles. Fixed particles and their
    /// neighbours do not shift, so no material is exchanged with the prescribed support.
    fn shift_velocities(&mut self, world: &World, dt: f64) -> usize {
        let p = &world.particles;
        let n = p.len();
        self.ws.shift.resize(n, Vec3::zeros());
        if self.params.ale.shift <= 0.0 || self.ale_ref.len() != n {
            return 0;
        }
        let nb = self.neighbours.exact();
        ale::shift_velocities_into(
            &self.params.ale,
            &self.geometry,
            nb,
            &p.position,
            &p.spacing,
            &p.fixed,
            &self.ale_ref,
            dt,
            &mut self.ws.shift,
        )
    }

    /// Non-finite values, lost particles and non-positive volumes stop the run.
    fn check_state(&self, world: &World) -> Result<(), StepError> {
        let p = &world.particles;
        let time = world.time;
        let r = self.domain_radius;
        let bad = (0..p.len()).into_par_iter().find_first(|&i| {
            !(p.position[i].iter().all(|v| v.is_finite())
                && p.velocity[i].iter().all(|v| v.is_finite())
                && p.pressure[i].is_finite()
                && p.stress_dev[i].is_finite()
                && p.volume[i] > 0.0
                && p.position[i].norm() < r)
        });
        if let Some(i) = bad {
            let id = p.id[i];
            if !p.position[i].iter().all(|v| v.is_finite()) {
                return Err(StepError::NonFinite { id, field: "position", time });
            }
            if !p.velocity[i].iter().all(|v| v.is_finite()) {
                return Err(StepError::NonFinite { id, field: "velocity", time });
            }
            if !p.pressure[i].is_finite() {
                return Err(StepError::NonFinite { id, field: "pressure", time });
            }
            if !p.stress_dev[i].is_finite() {
                return Err(StepError::NonFinite { id, field: "stress", time });
            }
            if p.volume[i] <= 0.0 || !p.volume[i].is_finite() {
                return Err(StepError::Volume { id, volume: p.volume[i], time });
            }
            return Err(StepError::LeftDomain { id, distance: p.position[i].norm(), time });
        }
        Ok(())
    }

    /// Longitudinal wave speed of the target (m/s).
    pub fn c_long(&self) -> f64 {
        self.c_long
    }

    /// Kinetic energy of the target Σ ½ mᵢ|uᵢ|² (J), fixed order.
    pub fn kinetic_energy(world: &World) -> f64 {
        let p = &world.particles;
        crate::par::chunked_sum(p.len(), |i| 0.5 * p.mass[i] * p.velocity[i].norm_squared())
    }

    /// Elastic energy Σ (Vᵢ − V̂ᵢ)(s:s/4G + p²/2K) over the material volumes (J), fixed order.
    pub fn elastic_energy(&self, world: &World) -> f64 {
        let p = &world.particles;
        crate::par::chunked_sum(p.len(), |i| self.particle_elastic_energy(p, i))
    }

    /// Elastic energy of particle `i`, `(Vᵢ − V̂ᵢ)(sᵢ:sᵢ/4G + pᵢ²/2K)` (J).
    #[inline]
    pub fn particle_elastic_energy(&self, p: &Particles, i: usize) -> f64 {
        let (g, k) = (self.material.shear_modulus(), self.material.bulk_modulus());
        p.material_volume(i)
            * (p.stress_dev[i].double_dot(&p.stress_dev[i]) / (4.0 * g) + p.pressure[i].powi(2) / (2.0 * k))
    }
}

/// Whether the CPU runs the AVX2 lanes of the row passes (kinematics, stress gradients, pass
/// A), each of which gives its scalar loop's bits.
fn lanes_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        return true;
    }
    false
}

/// The three components of `v` in lanes 0–2 (lane 3 zero), without reading past them: the
/// load of the AVX2 row passes (kinematics, stress gradients).
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx2")]
fn load3(v: &crate::math::Vec3) -> std::arch::x86_64::__m256d {
    use std::arch::x86_64::*;
    // SAFETY: the mask reads lanes 0–2 only, the three f64 of `v`.
    unsafe { _mm256_maskload_pd(v.as_ptr(), _mm256_setr_epi64x(-1, -1, -1, 0)) }
}

/// Random graphs and fields for the tests of the lanes against their scalar loops.
#[cfg(test)]
mod test_graphs {
    use crate::geometry::Geometry;
    use crate::math::Vec3;
    use crate::neighbours::NeighbourCsr;
    use rand::Rng;

    /// A value in (−scale, scale), exact zero and −0 one time in eight each.
    pub(super) fn signed_value(rng: &mut impl Rng, scale: f64) -> f64 {
        match rng.random_range(0..8) {
            0 => 0.0,
            1 => -0.0,
            _ => rng.random_range(-1.0..1.0) * scale,
        }
    }

    /// A vector of three [`signed_value`]s.
    pub(super) fn signed_vec3(rng: &mut impl Rng, scale: f64) -> Vec3 {
        Vec3::new(signed_value(rng, scale), signed_value(rng, scale), signed_value(rng, scale))
    }

    /// The sorted symmetric graph of `n` particles with the pairs where `pair(i, j)` holds
    /// (symmetric in i and j), and Γ of [`signed_vec3`]s of `scale` with each slot's `Γᵢⱼ`
    /// equal to its mirror's `Γⱼᵢ`.
    pub(super) fn graph_with_gamma(
        rng: &mut impl Rng,
        n: usize,
        pair: impl Fn(usize, usize) -> bool,
        scale: f64,
    ) -> (NeighbourCsr, Geometry) {
        let mut nb = NeighbourCsr { ptr: vec![0], ..Default::default() };
        for i in 0..n {
            nb.index.extend((0..n).filter(|&j| j != i && pair(i, j)).map(|j| j as u32));
            nb.ptr.push(nb.index.len() as u32);
        }
        nb.compute_mirror();
        let mut geom = Geometry::default();
        geom.gamma_on = (0..nb.index.len()).map(|_| signed_vec3(rng, scale)).collect();
        geom.gamma_in = (0..nb.index.len()).map(|k| geom.gamma_on[nb.mirror[k] as usize]).collect();
        (nb, geom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::{library, ModelName};

    #[test]
    fn the_dissipation_book_sums_each_pair_once_whatever_the_lower_slots_held() {
        // pair_power is written only in the upper slot of each pair; the lower slots keep
        // whatever a neighbour list rewritten under them left there, and the book must not
        // read them.
        let text = library::embedded_material("ti-6al-4v").expect("material");
        let mat = library::load_material_str(text, "ti-6al-4v.toml", ModelName::JohnsonCook, &toml::Table::new())
            .expect("material");
        let dx = 5e-6;
        let mut p = Particles::default();
        let mut id = 0;
        for k in 0..4 {
            for j in 0..4 {
                for i in 0..4 {
                    p.push(id, 0, Vec3::new(i as f64, j as f64, k as f64) * dx, dx, 1.05 * dx);
                    p.velocity[id as usize] = Vec3::new(((i * 7 + j * 3 + k) % 5) as f64 - 2.0, 0.5, -0.25);
                    id += 1;
                }
            }
        }
        let mut world = World { particles: p, ..Default::default() };
        let contact = ContactParams {
            penalty_factor: 1.0,
            effective_modulus: 1e11,
            friction: 0.0,
            tangential_stiffness_ratio: 0.8,
            rotation: false,
        };
        let mut s = Solver::new(
            SolverParams { gravity: Vec3::zeros(), ..SolverParams::exact_geometry() },
            mat,
            contact,
            &mut world,
        );
        // Garbage where the previous step's lists would have left values.
        s.ws.flux.pair_power = vec![[1e30, -1e30]; 100_000];
        let dt = s.stable_dt(&world);
        let before = world.energy;
        s.step(&mut world, dt).expect("step");
        let nb = s.neighbours.exact();
        let pw = &s.ws.flux.pair_power;
        let mut upper = [0.0f64; 2];
        for i in 0..nb.n() {
            for sl in nb.range(i) {
                if (nb.index[sl] as usize) > i {
                    upper[0] += pw[sl][0];
                    upper[1] += pw[sl][1];
                }
            }
        }
        let booked = world.energy.flux_dissipation - before.flux_dissipation;
        assert!(booked.is_finite() && booked.abs() < 1e-3, "dissipation booked {booked:e} J");
        assert!(
            (booked + dt * upper[0]).abs() <= 1e-12 * (dt * upper[0]).abs().max(1e-30),
            "{booked:e} vs {:e}",
            -dt * upper[0]
        );
    }
}
