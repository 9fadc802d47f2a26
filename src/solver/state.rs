//! What evolves and is checkpointed: the world (target particles, erodent, books) and its
//! energy and failure records.

use crate::contact::RigidSphere;
use crate::math::Vec3;
use crate::particles::{ParticleId, Particles};
use serde::{Deserialize, Serialize};

/// Energy book of the target (J), accumulated over the run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnergyBook {
    /// Plastic work Σ Vᵢ Δwᵖ.
    pub plastic_work: f64,
    /// Work removed by the Riemann dissipation.
    pub flux_dissipation: f64,
    /// Work removed by the curvature correction of the traction (sign-indefinite: it is not
    /// the adjoint of the kinematics; small and oscillating, see [`super::fluxes`]).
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
    /// Target particles. Not part of the serialised world: the checkpoint stores them as HDF5
    /// datasets beside the world's JSON (`io::checkpoint`).
    #[serde(skip)]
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
    /// ([`super::removal`]); `initial_mass = Σ mᵢ + eroded_mass` to round-off.
    pub eroded_mass: f64,
    /// Diagnostic: ρ times the domain volume the removals uncovered (kg), the earlier erosion
    /// book ([`super::removal`]); not the eroded mass.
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
