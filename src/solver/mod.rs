//! Lagrangian FVPM solid solver: one explicit kick–drift–kick step (architecture.md B4).
//!
//! Per step, with `a = f/m` from the previous step:
//! 1. half kick `u ← u + ½Δt a` (particles and sphere); fixed particles keep `u = 0`;
//! 2. drift `x ← x + Δt u` (the only place positions change, with removal);
//! 3. neighbours (skin-based rebuild), exact geometry Γ, β, βᵇ and volumes `Vᵢ`; `ρᵢ = mᵢ/Vᵢ`;
//! 4. corrected velocity gradient `L̃ᵢ`, then the pure constitutive update per particle;
//! 5. internal forces (central traction + acoustic Riemann dissipation), contact, damping;
//! 6. half kick with the new accelerations;
//! 7. removal of particles with damage ≥ 1 (mass kept exactly, see [`removal`]).
//!
//! Mass is constant per particle (Lagrangian limit of method.md §3.1: all mass fluxes vanish),
//! so the total mass is exact; the pair forces are antisymmetric bitwise, so the internal
//! forces sum to round-off; the contact forces on the sphere are the negated sum of those on
//! the particles, summed in index order.

pub mod ale;
pub mod fluxes;
pub mod kinematics;
pub mod removal;
pub mod time_step;

use crate::contact::{friction, hertz, ContactParams, RigidSphere};
use crate::geometry::Geometry;
use crate::material::{Constitutive, ConstitutiveError, Material, PointInput};
use crate::math::{Mat3, SymTensor3, Vec3};
use crate::neighbours::NeighbourSearch;
use crate::par::SyncSlice;
use crate::particles::{ParticleId, Particles};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Numerical parameters of the solver, with documented defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct SolverParams {
    /// Acoustic CFL number C in `Δt = C min Δxᵢ/(c_L + |uᵢ|)`. Default 0.3.
    pub cfl: f64,
    /// Safety factor on the contact limit `2√(mᵢ/kᵢ)`. Default 0.6 (the case default).
    pub contact_cfl: f64,
    /// Verlet skin as a fraction of the finest spacing. Default 0.3.
    pub skin_fraction: f64,
    /// Limited linear reconstruction of the velocity jump in the Riemann term. Default true.
    pub reconstruct: bool,
    /// Clip κ of the curvature correction of the central traction (the mean of the limited
    /// linear reconstructions of the stresses at the pair midpoints, [`fluxes`]):
    /// `|cᵢⱼ| ≤ κ|qⱼ − qᵢ|`; 0 = central traction only. Default 1.
    pub curvature_clip: f64,
    /// Smallest det Mᵢ for which the gradient correction is applied. Default 0.05.
    pub min_moment_det: f64,
    /// Gravity g (m/s²). Default (0, 0, −9.81).
    pub gravity: Vec3,
    /// Peak rate of the absorbing outer layers, `f = −c(x) m u` (1/s). Default 0 (set by the run).
    pub boundary_damping: f64,
    /// Mass-proportional damping everywhere (1/s), used in the relaxation phase. Default 0.
    pub global_damping: f64,
    /// Geometry amortisation: a sphere's interaction vectors are re-evaluated only when some
    /// neighbour has moved relative to it by more than `geometry_tolerance · Δxᵢ` since its last
    /// evaluation; volumes then follow the exact `dVᵢ/dt` of the current Γ (a discrete GCL).
    /// 0 = exact geometry every step (the reference). Default 0.
    pub geometry_tolerance: f64,
    /// Component mask on the particle velocities (1 = free, 0 = held at zero): (0,1,1)-type
    /// masks give plane or uniaxial-strain kinematics for verification. Default (1, 1, 1).
    pub velocity_constraint: Vec3,
    /// ALE particle shifting where the neighbourhood has distorted since the solver was built
    /// ([`ale`]). Default off (`shift = 0`; threshold 0.02 Δx).
    pub ale: ale::AleParams,
    /// Two particles are connected (for the detection of detached fragments, [`removal`]) when
    /// their interface area |βᵢⱼ| is at least this fraction of the face area min(Δxᵢ, Δxⱼ)².
    /// Default 0.07: on a cubic lattice at κ = 1.05 the face, edge and corner pairs have
    /// |βᵢⱼ| ≥ 0.087 Δx² and the (2,0,0) pairs, whose supports overlap by a 0.1Δx sliver,
    /// 0.030–0.057 Δx², so a particle held only by such slivers is detached.
    pub connection_area_fraction: f64,
}

impl Default for SolverParams {
    fn default() -> Self {
        SolverParams {
            cfl: 0.3,
            contact_cfl: 0.6,
            skin_fraction: 0.3,
            reconstruct: true,
            curvature_clip: 1.0,
            min_moment_det: 0.05,
            gravity: Vec3::new(0.0, 0.0, -9.81),
            boundary_damping: 0.0,
            global_damping: 0.0,
            geometry_tolerance: 0.0,
            velocity_constraint: Vec3::new(1.0, 1.0, 1.0),
            ale: ale::AleParams { shift: 0.0, distortion: 0.02 },
            connection_area_fraction: 0.07,
        }
    }
}

/// Energy book of the target (J), accumulated over the run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnergyBook {
    /// Plastic work Σ Vᵢ Δwᵖ.
    pub plastic_work: f64,
    /// Work removed by the Riemann dissipation.
    pub flux_dissipation: f64,
    /// Work removed by the curvature correction of the traction (sign-indefinite: it is not
    /// the adjoint of the kinematics; small and oscillating, see [`fluxes`]).
    #[serde(default)]
    pub flux_reconstruction: f64,
    /// Work removed by boundary and global damping.
    pub damping: f64,
    /// Work of the contact forces on the target.
    pub contact_work: f64,
    /// Work of gravity on the target.
    pub gravity_work: f64,
    /// Kinetic + elastic energy of removed particles, `½mu² + (V − V̂)(s:s/4G + p²/2K)`.
    pub removed: f64,
    /// Kinetic + deviatoric elastic energy removed by the upwind remap of ALE shifting.
    #[serde(default)]
    pub ale_diffusion: f64,
}

/// Statistics of one removed particle (the study's per-failure figures).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FailureRecord {
    /// Particle id.
    pub id: ParticleId,
    /// Mass booked as eroded (kg).
    pub eroded_mass: f64,
    /// Plastic work density at failure (J/m³).
    pub plastic_work_density: f64,
    /// Peak von Mises stress over the particle's history (Pa).
    pub ultimate_stress: f64,
    /// Von Mises stress in the step the particle failed (Pa).
    #[serde(default)]
    pub stress_at_failure: f64,
    /// Equivalent plastic strain at failure (–).
    pub failure_strain: f64,
    /// The failure strain of the failure step was the model's floor (J-C in strong tension,
    /// [`crate::material::JohnsonCookDamage::min_failure_strain`]), not its formula.
    #[serde(default)]
    pub at_strain_floor: bool,
    /// `true` when removed as part of a detached fragment rather than by damage.
    pub fragment: bool,
}

/// Everything that evolves: the target, the erodent and the books.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct World {
    /// Target particles.
    pub particles: Particles,
    /// Accelerations aᵢ of the last force evaluation (m/s²).
    pub acceleration: Vec<Vec3>,
    /// The erodent in flight, if any.
    pub sphere: Option<RigidSphere>,
    /// Force on the sphere of the last evaluation (N).
    pub sphere_force: Vec3,
    /// Torque on the sphere of the last evaluation (N m).
    pub sphere_torque: Vec3,
    /// Physical time (s).
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// Mass of the target at the start (kg).
    pub initial_mass: f64,
    /// Mass removed so far (kg): the sum of the removed particles' masses
    /// ([`removal`]); `initial_mass = Σ mᵢ + eroded_mass` to round-off.
    pub eroded_mass: f64,
    /// Diagnostic: ρ times the domain volume the removals uncovered (kg), the earlier erosion
    /// book ([`removal`]); not the eroded mass.
    #[serde(default)]
    pub lost_domain_mass: f64,
    /// Momentum given to the fixed support so far, ∫ f_support dt (N s), accumulated with the
    /// same half-kicks as the particles so the balance closes to round-off.
    pub support_impulse: Vec3,
    /// Force the fixed particles received at the last evaluation (N).
    pub support_force: Vec3,
    /// Energy book.
    pub energy: EnergyBook,
    /// Removed particles, in removal order.
    pub failures: Vec<FailureRecord>,
    /// Tangential friction springs ξ (m) of the particles in contact with the sphere, sorted by
    /// particle id ([`crate::contact::friction`]).
    #[serde(default)]
    pub friction_springs: Vec<(ParticleId, Vec3)>,
}

/// Diagnostics of one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepInfo {
    /// Step size (s).
    pub dt: f64,
    /// Particles in contact.
    pub contacts: u32,
    /// Largest penalty overlap δ (m).
    pub max_overlap: f64,
    /// Total contact force on the sphere (N).
    pub contact_force: Vec3,
    /// Friction part of the contact force on the sphere (N).
    pub friction_force: Vec3,
    /// Sum of the normal contact forces on the target particles (N): its direction is the
    /// force-weighted contact normal, pointing from the sphere into the target.
    pub normal_force_on_target: Vec3,
    /// Σᵢ fₙ,ᵢ and Σᵢ |f_t,ᵢ| over the particles in contact (N): Coulomb bounds every term,
    /// |f_t,ᵢ| ≤ μ fₙ,ᵢ, so also the sums.
    pub contact_force_magnitudes: [f64; 2],
    /// Particles removed at the end of the step.
    pub removed: u32,
    /// Whether the neighbour candidates were rebuilt.
    pub rebuilt: bool,
    /// Particles shifted by the ALE correction in this step.
    pub shifted: u32,
}

/// Why a step failed; the run stops at the step boundary and reports it.
#[derive(Clone, Debug, thiserror::Error)]
pub enum StepError {
    /// A field became NaN or infinite.
    #[error("non-finite {field} at particle {id} (t = {time:e} s)")]
    NonFinite {
        /// Particle id.
        id: ParticleId,
        /// Field name.
        field: &'static str,
        /// Time (s).
        time: f64,
    },
    /// The constitutive update failed.
    #[error("constitutive update failed at particle {id} (t = {time:e} s): {error}")]
    Constitutive {
        /// Particle id.
        id: ParticleId,
        /// The material's error.
        error: ConstitutiveError,
        /// Time (s).
        time: f64,
    },
    /// A particle left the allowed domain (blow-up).
    #[error("particle {id} left the domain at t = {time:e} s (|x| = {distance:e} m)")]
    LeftDomain {
        /// Particle id.
        id: ParticleId,
        /// Distance from the origin (m).
        distance: f64,
        /// Time (s).
        time: f64,
    },
    /// A particle's volume became non-positive (tangled geometry).
    #[error("non-positive volume {volume:e} at particle {id} (t = {time:e} s)")]
    Volume {
        /// Particle id.
        id: ParticleId,
        /// Volume (m³).
        volume: f64,
        /// Time (s).
        time: f64,
    },
}

/// Wall time per stage of the step (s), accumulated (rapier `Counters`, LAMMPS `timer`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StageTimes {
    /// Half kicks and drift.
    pub integrate: f64,
    /// Neighbour search (skin check, rebuilds, exact filtering).
    pub neighbours: f64,
    /// Interaction vectors and volumes.
    pub geometry: f64,
    /// Velocity gradient and moment matrix.
    pub kinematics: f64,
    /// Constitutive update.
    pub constitutive: f64,
    /// Pair forces and gather, damping.
    pub fluxes: f64,
    /// Contact search and forces.
    pub contact: f64,
    /// State checks and removal.
    pub removal: f64,
    /// ALE upwind remap.
    #[serde(default)]
    pub ale: f64,
}

/// Scratch buffers; capacity is kept across steps so the step does not allocate.
#[derive(Debug, Default)]
pub struct Workspace {
    grad: Vec<Mat3>,
    minv: Vec<Mat3>,
    s_corr: Vec<Mat3>,
    stress_grad: Vec<fluxes::StressGradient>,
    force: Vec<Vec3>,
    pair_force: Vec<Vec3>,
    pair_power: Vec<[f64; 2]>,
    contact_list: Vec<u32>,
    contact_force: Vec<(u32, Vec3, Vec3)>,
    springs: Vec<(ParticleId, Vec3)>,
    errors: Vec<Option<ConstitutiveError>>,
    plastic_inc: Vec<f64>,
    shift: Vec<Vec3>,
    xdot: Vec<Vec3>,
    remap: ale::RemapScratch,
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

/// State of the geometry amortisation (see [`SolverParams::geometry_tolerance`]).
#[derive(Debug, Default)]
struct Amortisation {
    /// Relative position xₖ − xⱼ per slot at sphere j's last evaluation.
    rel_ref: Vec<Vec3>,
    prev: crate::neighbours::NeighbourCsr,
    /// [`crate::neighbours::NeighbourSearch::exact_generation`] of `prev`.
    prev_generation: u64,
    prev_gamma: Vec<Vec3>,
    prev_scalar: Vec<f64>,
    prev_rel: Vec<Vec3>,
    mask: Vec<bool>,
    /// The spheres to re-evaluate this step (ascending), from `mask`.
    list: Vec<u32>,
    rate: Vec<f64>,
    valid: bool,
    /// Sphere evaluations so far and particle-steps so far (the amortisation ratio).
    evaluated: u64,
    offered: u64,
}

impl Solver {
    /// Builds a solver and initialises the target: exact volumes, `mᵢ = ρ₀Vᵢ`, `ρᵢ = ρ₀`
    /// (a world with `initial_mass > 0` is a resumed one and keeps its masses).
    pub fn new(params: SolverParams, material: Material, contact: ContactParams, world: &mut World) -> Self {
        let n = world.particles.len();
        world.particles.void_volume.resize(n, 0.0);
        let p = &world.particles;
        let dx_min = p.spacing.iter().cloned().fold(f64::INFINITY, f64::min);
        let extent = p.position.iter().map(|x| x.norm()).fold(0.0, f64::max);
        let c_long = material.longitudinal_wave_speed();
        let c_shear = material.shear_wave_speed();
        let mut s = Solver {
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
        };
        s.refresh_geometry(world);
        if s.params.ale.shift > 0.0 {
            let p = &world.particles;
            ale::centroid_offsets_into(&s.geometry, s.neighbours.exact(), &p.position, &mut s.ale_ref);
        }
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

    /// Neighbours, exact geometry and exact volumes for the current positions (every sphere).
    pub fn refresh_geometry(&mut self, world: &mut World) -> bool {
        self.refresh(world, None, false)
    }

    /// Fraction of sphere evaluations actually done (1 without amortisation).
    pub fn geometry_evaluation_ratio(&self) -> f64 {
        if self.amort.offered == 0 {
            1.0
        } else {
            self.amort.evaluated as f64 / self.amort.offered as f64
        }
    }

    /// Sphere evaluations done and offered so far (the amortisation counters).
    pub fn geometry_evaluation_counts(&self) -> (u64, u64) {
        (self.amort.evaluated, self.amort.offered)
    }

    /// Restores the amortisation counters (a solver rebuilt mid-run keeps the run's totals).
    pub fn set_geometry_evaluation_counts(&mut self, evaluated: u64, offered: u64) {
        self.amort.evaluated = evaluated;
        self.amort.offered = offered;
    }

    /// Geometry update of a step of size `dt` (amortised when `geometry_tolerance > 0`).
    /// `shifted`: the particles moved with `uᵢ + δuᵢ` (ALE), whose sum is in the workspace.
    fn refresh(&mut self, world: &mut World, step_dt: Option<f64>, shifted: bool) -> bool {
        let p = &mut world.particles;
        let n = p.len();
        if self.weights.len() != n {
            self.weights.resize(n, 1.0);
            self.neighbours.invalidate();
            self.amort.valid = false;
        }
        let t_nb = std::time::Instant::now();
        let kind = self.neighbours.update(&p.position, &p.support_radius);
        self.times.neighbours += t_nb.elapsed().as_secs_f64();
        let nb = self.neighbours.exact();
        let tol = self.params.geometry_tolerance;
        let am = &mut self.amort;
        am.offered += n as u64;
        let amortised = tol > 0.0 && am.valid && step_dt.is_some();
        if !amortised {
            self.geometry.compute(&p.position, &p.support_radius, &self.weights, nb, None);
            self.geometry.volumes_into(&p.position, &p.support_radius, nb, &mut p.volume);
            am.evaluated += n as u64;
            if tol > 0.0 {
                am.rel_ref.resize(nb.index.len(), Vec3::zeros());
                for j in 0..n {
                    for s in nb.range(j) {
                        am.rel_ref[s] = p.position[nb.index[s] as usize] - p.position[j];
                    }
                }
                am.prev.clone_from(nb);
                am.prev_generation = self.neighbours.exact_generation();
                am.valid = true;
            }
            return kind == crate::neighbours::RebuildKind::Rebuilt;
        }
        let x = &p.position;
        am.mask.resize(n, false);
        let generation = self.neighbours.exact_generation();
        let same = am.prev_generation == generation || (am.prev.ptr == nb.ptr && am.prev.index == nb.index);
        if !same {
            // Carry the values of rows whose neighbour set is unchanged into the new slots.
            std::mem::swap(&mut am.prev_gamma, &mut self.geometry.gamma_on);
            std::mem::swap(&mut am.prev_scalar, &mut self.geometry.scalar_on);
            std::mem::swap(&mut am.prev_rel, &mut am.rel_ref);
            self.geometry.gamma_on.resize(nb.index.len(), Vec3::zeros());
            self.geometry.scalar_on.resize(nb.index.len(), 0.0);
            am.rel_ref.resize(nb.index.len(), Vec3::zeros());
            {
                let g = SyncSlice::new(&mut self.geometry.gamma_on);
                let sc = SyncSlice::new(&mut self.geometry.scalar_on);
                let rr = SyncSlice::new(&mut am.rel_ref);
                let (prev, pg, ps, pr) = (&am.prev, &am.prev_gamma, &am.prev_scalar, &am.prev_rel);
                am.mask.par_iter_mut().enumerate().with_min_len(64).for_each(|(j, m)| {
                    let new = nb.range(j);
                    let old = prev.range(j);
                    *m = nb.index[new.clone()] != prev.index[old.clone()];
                    if !*m {
                        // SAFETY: row j owns its slots `new` in the three arrays.
                        let (gs, ss, rs) = unsafe {
                            (
                                g.slice_mut(new.start, new.end),
                                sc.slice_mut(new.start, new.end),
                                rr.slice_mut(new.start, new.end),
                            )
                        };
                        gs.copy_from_slice(&pg[old.clone()]);
                        ss.copy_from_slice(&ps[old.clone()]);
                        rs.copy_from_slice(&pr[old]);
                    }
                });
            }
            am.prev.clone_from(nb);
        } else {
            am.mask.iter_mut().for_each(|m| *m = false);
        }
        am.prev_generation = generation;
        {
            let rel = &am.rel_ref;
            let spacing = &p.spacing;
            am.mask.par_iter_mut().enumerate().for_each(|(j, m)| {
                if *m {
                    return;
                }
                let lim = tol * spacing[j];
                *m = nb.range(j).any(|s| (x[nb.index[s] as usize] - x[j] - rel[s]).norm() > lim);
            });
        }
        if am.list.capacity() < n {
            am.list.reserve(n - am.list.len());
        }
        am.list.clear();
        am.list.extend((0..n as u32).filter(|&j| am.mask[j as usize]));
        self.geometry.compute(x, &p.support_radius, &self.weights, nb, Some(&am.list));
        if !same {
            // The carried rows moved to new slots: their mirror copies must follow.
            self.geometry.sync_gamma_in(nb, None);
        }
        am.evaluated += am.list.len() as u64;
        {
            let rr = SyncSlice::new(&mut am.rel_ref);
            am.list.par_iter().for_each(|&j| {
                let (j, r) = (j as usize, nb.range(j as usize));
                // SAFETY: row j owns its slots.
                let rs = unsafe { rr.slice_mut(r.start, r.end) };
                for (k, s) in r.enumerate() {
                    rs[k] = x[nb.index[s] as usize] - x[j];
                }
            });
        }
        // Volumes follow the exact rate of the current interaction vectors.
        let dt = step_dt.unwrap_or(0.0);
        if shifted {
            self.ws.xdot.resize(n, Vec3::zeros());
            let (u, du) = (&p.velocity, &self.ws.shift);
            self.ws.xdot.par_iter_mut().enumerate().for_each(|(i, xd)| *xd = u[i] + du[i]);
            self.geometry.volume_rate_into(&self.ws.xdot, nb, &mut am.rate);
        } else {
            self.geometry.volume_rate_into(&p.velocity, nb, &mut am.rate);
        }
        p.volume.par_iter_mut().zip(am.rate.par_iter()).for_each(|(v, r)| *v += dt * r);
        kind == crate::neighbours::RebuildKind::Rebuilt
    }

    /// Stable time step for the current state (s): acoustic CFL and contact limits.
    pub fn stable_dt(&self, world: &World) -> f64 {
        time_step::stable_dt(self, world)
    }

    /// Advances the world by one step of size `dt` (from [`Solver::stable_dt`] or smaller).
    pub fn step(&mut self, world: &mut World, dt: f64) -> Result<StepInfo, StepError> {
        let mut info = StepInfo { dt, ..Default::default() };
        let mut clock = std::time::Instant::now();
        let mut lap = |acc: &mut f64| {
            let now = std::time::Instant::now();
            *acc += (now - clock).as_secs_f64();
            clock = now;
        };
        // 1–2. Half kick, ALE shift velocities (from the last step's geometry), drift.
        let shifting = self.shift_velocities(world, dt);
        info.shifted = shifting as u32;
        {
            let p = &mut world.particles;
            let acc = &world.acceleration;
            let shift = &self.ws.shift;
            p.velocity
                .par_iter_mut()
                .zip(p.position.par_iter_mut())
                .zip(acc.par_iter())
                .zip(p.fixed.par_iter())
                .enumerate()
                .for_each(|(i, (((v, x), a), &fixed))| {
                    if fixed {
                        *v = Vec3::zeros();
                    } else {
                        *v += a * (0.5 * dt);
                        *x += *v * dt;
                        if shifting > 0 {
                            *x += shift[i] * dt;
                        }
                    }
                });
            world.support_impulse += world.support_force * (0.5 * dt);
            if let Some(sp) = world.sphere.as_mut() {
                let g = self.params.gravity;
                sp.velocity += (world.sphere_force / sp.mass + g) * (0.5 * dt);
                if self.contact.rotation {
                    sp.angular_velocity += world.sphere_torque / sp.inertia() * (0.5 * dt);
                }
                sp.position += sp.velocity * dt;
            }
        }
        lap(&mut self.times.integrate);
        // 3. Geometry at x_{n+1}.
        let nb_before = self.times.neighbours;
        info.rebuilt = self.refresh(world, Some(dt), shifting > 0);
        lap(&mut self.times.geometry);
        self.times.geometry -= self.times.neighbours - nb_before;
        if shifting > 0 {
            let g = self.material.shear_modulus();
            let nb = self.neighbours.exact();
            world.energy.ale_diffusion +=
                ale::remap_upwind(&mut world.particles, &self.geometry, nb, &self.ws.shift, dt, g, &mut self.ws.remap);
            lap(&mut self.times.ale);
        }
        let time = world.time + dt;
        // 4. Kinematics and constitutive update.
        let p = &mut world.particles;
        let n = p.len();
        self.ws.grad.resize(n, Mat3::zeros());
        self.ws.minv.resize(n, Mat3::identity());
        {
            let nb = self.neighbours.exact();
            kinematics::velocity_gradient_into(
                &self.geometry,
                nb,
                &p.position,
                &p.velocity,
                &p.volume,
                self.params.min_moment_det,
                &mut self.ws.grad,
                &mut self.ws.minv,
            );
        }
        lap(&mut self.times.kinematics);
        self.ws.errors.resize(n, None);
        self.ws.plastic_inc.resize(n, 0.0);
        {
            let mat = &self.material;
            let grad = &self.ws.grad;
            let Particles { mass, volume, void_volume, density, pressure, stress_dev, plastic, .. } = p;
            density
                .par_iter_mut()
                .zip(pressure.par_iter_mut())
                .zip(stress_dev.par_iter_mut())
                .zip(plastic.par_iter_mut())
                .zip(self.ws.errors.par_iter_mut())
                .zip(self.ws.plastic_inc.par_iter_mut())
                .enumerate()
                .for_each(|(i, (((((rho, pr), sd), pl), err), winc))| {
                    *rho = mass[i] / (volume[i] - void_volume[i]);
                    let l = grad[i];
                    let input = PointInput {
                        dt,
                        density: *rho,
                        strain_rate: SymTensor3::sym_of(&l),
                        spin: (l - l.transpose()) * 0.5,
                    };
                    match mat.update(&input, sd, pl) {
                        Ok(up) => {
                            *pr = up.pressure;
                            *sd = up.stress_dev;
                            pl.eqps += up.d_eqps;
                            pl.eqps_rate = up.d_eqps / dt;
                            pl.damage += up.d_damage;
                            pl.plastic_work += up.d_plastic_work;
                            let vm = up.stress_dev.von_mises();
                            if vm > pl.peak_von_mises {
                                pl.peak_von_mises = vm;
                            }
                            *winc = up.d_plastic_work * volume[i];
                            *err = None;
                        }
                        Err(e) => {
                            *err = Some(e);
                            *winc = 0.0;
                        }
                    }
                });
        }
        if let Some((i, e)) = self.ws.errors.iter().enumerate().find_map(|(i, e)| e.clone().map(|e| (i, e))) {
            return Err(StepError::Constitutive { id: p.id[i], error: e, time });
        }
        world.energy.plastic_work += crate::par::chunked_sum(n, |i| self.ws.plastic_inc[i]);
        lap(&mut self.times.constitutive);
        // 5. Forces.
        {
            let nb = self.neighbours.exact();
            let kap = self.params.curvature_clip;
            if kap > 0.0 {
                fluxes::stress_gradients_into(
                    &self.geometry,
                    nb,
                    &p.pressure,
                    &p.stress_dev,
                    &p.volume,
                    &self.ws.minv,
                    &mut self.ws.stress_grad,
                );
            }
            let inp = fluxes::FluxInput {
                x: &p.position,
                u: &p.velocity,
                rho: &p.density,
                p: &p.pressure,
                s: &p.stress_dev,
                l: &self.ws.grad,
                minv: &self.ws.minv,
                c_long: self.c_long,
                c_shear: self.c_shear,
                reconstruct: self.params.reconstruct,
                stress_grad: if kap > 0.0 { Some(&self.ws.stress_grad) } else { None },
                curvature_clip: kap,
            };
            fluxes::pair_forces_into(
                &inp,
                &self.geometry,
                nb,
                &mut self.ws.s_corr,
                &mut self.ws.pair_force,
                &mut self.ws.pair_power,
            );
            self.ws.force.resize(n, Vec3::zeros());
            fluxes::gather_forces_into(nb, &self.ws.pair_force, &mut self.ws.force);
        }
        let pw = &self.ws.pair_power;
        world.energy.flux_dissipation -= dt * crate::par::chunked_sum(pw.len(), |s| pw[s][0]);
        world.energy.flux_reconstruction -= dt * crate::par::chunked_sum(pw.len(), |s| pw[s][1]);
        // Damping and gravity (per particle), velocities at the half step.
        let g = self.params.gravity;
        let (cb, cg) = (self.params.boundary_damping, self.params.global_damping);
        {
            let force = &mut self.ws.force;
            force.par_iter_mut().enumerate().for_each(|(i, f)| {
                let c = cb * p.damping[i] + cg;
                *f += g * p.mass[i] - p.velocity[i] * (c * p.mass[i]);
            });
        }
        world.energy.damping +=
            dt * crate::par::chunked_sum(n, |i| (cb * p.damping[i] + cg) * p.mass[i] * p.velocity[i].norm_squared());
        world.energy.gravity_work += dt * crate::par::chunked_sum(n, |i| p.mass[i] * g.dot(&p.velocity[i]));
        lap(&mut self.times.fluxes);
        // Contact.
        world.sphere_force = Vec3::zeros();
        world.sphere_torque = Vec3::zeros();
        if let Some(sp) = world.sphere.as_ref() {
            let h_max = p.support_radius.iter().cloned().fold(0.0, f64::max);
            self.neighbours.query_ball_into(&p.position, &sp.position, sp.radius + h_max, &mut self.ws.contact_list);
            self.ws.contact_force.clear();
            self.ws.springs.clear();
            let cp = self.contact;
            let old_springs = &world.friction_springs;
            for &iu in &self.ws.contact_list {
                let i = iu as usize;
                let rc = p.support_radius[i];
                let d = p.position[i] - sp.position;
                let dist = d.norm();
                let delta = sp.radius + rc - dist;
                if delta <= 0.0 || dist == 0.0 {
                    continue;
                }
                let nrm = d / dist;
                let rstar = hertz::effective_radius(sp.radius, rc);
                let fnm = hertz::normal_force(cp.penalty_factor, cp.effective_modulus, rstar, delta);
                let vc = sp.velocity + sp.angular_velocity.cross(&(nrm * sp.radius));
                let slip = p.velocity[i] - vc;
                let id = p.id[i];
                let mut spring = match old_springs.binary_search_by_key(&id, |s| s.0) {
                    Ok(k) => old_springs[k].1,
                    Err(_) => Vec3::zeros(),
                };
                let ft = friction::friction_force(
                    cp.friction,
                    cp.tangential_stiffness_ratio,
                    fnm,
                    delta,
                    &nrm,
                    &slip,
                    dt,
                    &mut spring,
                );
                if cp.friction > 0.0 {
                    self.ws.springs.push((id, spring));
                }
                self.ws.contact_force.push((iu, nrm * fnm, ft));
                info.max_overlap = info.max_overlap.max(delta);
            }
            // Fixed order: ascending particle index.
            for &(iu, fnv, ft) in &self.ws.contact_force {
                let i = iu as usize;
                let f = fnv + ft;
                self.ws.force[i] += f;
                let lever = (p.position[i] - sp.position).normalize() * sp.radius;
                world.sphere_force -= f;
                world.sphere_torque -= lever.cross(&f);
                info.friction_force -= ft;
                info.normal_force_on_target += fnv;
                info.contact_force_magnitudes[0] += fnv.norm();
                info.contact_force_magnitudes[1] += ft.norm();
                world.energy.contact_work += f.dot(&p.velocity[i]) * dt;
            }
            // Springs of the particles in contact now, sorted by id for the next step's lookup
            // (copied, not swapped: each buffer then only grows when the contact count does).
            self.ws.springs.sort_unstable_by_key(|s| s.0);
            world.friction_springs.clear();
            world.friction_springs.extend_from_slice(&self.ws.springs);
            info.contacts = self.ws.contact_force.len() as u32;
            info.contact_force = world.sphere_force;
        }
        lap(&mut self.times.contact);
        // 6. Second half kick; the support takes what the fixed particles would have received.
        {
            let acc = &mut world.acceleration;
            acc.resize(n, Vec3::zeros());
            let force = &self.ws.force;
            let mask = self.params.velocity_constraint;
            acc.par_iter_mut().zip(p.velocity.par_iter_mut()).enumerate().for_each(|(i, (a, v))| {
                if p.fixed[i] {
                    *a = Vec3::zeros();
                    *v = Vec3::zeros();
                } else {
                    *a = (force[i] / p.mass[i]).component_mul(&mask);
                    *v += *a * (0.5 * dt);
                }
            });
            let reaction = crate::par::chunked_sum_vec3(n, |i| if p.fixed[i] { force[i] } else { Vec3::zeros() });
            world.support_force = reaction;
            world.support_impulse += reaction * (0.5 * dt);
        }
        if let Some(sp) = world.sphere.as_mut() {
            sp.velocity += (world.sphere_force / sp.mass + g) * (0.5 * dt);
            if self.contact.rotation {
                sp.angular_velocity += world.sphere_torque / sp.inertia() * (0.5 * dt);
            }
        }
        world.time = time;
        world.steps += 1;
        lap(&mut self.times.integrate);
        self.check_state(world)?;
        // 7. Removal.
        info.removed = removal::remove_failed(self, world)? as u32;
        lap(&mut self.times.removal);
        Ok(info)
    }

    /// Keeps the ALE reference offsets of the particles with `keep[i]` (after a removal).
    pub(crate) fn retain_ale_reference(&mut self, keep: &[bool]) {
        if self.ale_ref.len() == keep.len() {
            let mut k = 0;
            for (i, &kp) in keep.iter().enumerate() {
                if kp {
                    self.ale_ref[k] = self.ale_ref[i];
                    k += 1;
                }
            }
            self.ale_ref.truncate(k);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::{library, ModelName};

    #[test]
    fn the_dissipation_book_sums_each_pair_once_whatever_the_lower_slots_held() {
        // pair_power is written only in the upper slot of each pair; the lower slots must be
        // zeroed, or a neighbour list rewritten under them leaves stale powers in the book.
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
        let mut s =
            Solver::new(SolverParams { gravity: Vec3::zeros(), ..Default::default() }, mat, contact, &mut world);
        // Garbage where the previous step's lists would have left values.
        s.ws.pair_power = vec![[1e30, -1e30]; 100_000];
        let dt = s.stable_dt(&world);
        let before = world.energy;
        s.step(&mut world, dt).expect("step");
        let nb = s.neighbours.exact();
        let pw = &s.ws.pair_power;
        let mut upper = [0.0f64; 2];
        for i in 0..nb.n() {
            for sl in nb.range(i) {
                if (nb.index[sl] as usize) < i {
                    assert_eq!(pw[sl], [0.0, 0.0], "lower slot {sl} of particle {i} keeps a stale power");
                } else {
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
