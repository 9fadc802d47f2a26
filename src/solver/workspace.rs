//! Scratch buffers of the step, kept across steps so the step does not allocate.

use super::ale::RemapScratch;
use super::fluxes::FluxScratch;
use super::nonlocal_damage::NonlocalScratch;
use crate::material::ConstitutiveError;
use crate::math::{Mat3, Vec3};
use crate::particles::ParticleId;

/// Scratch buffers of [`super::Solver::step`], one group per stage; capacity is kept across
/// steps so the step does not allocate.
#[derive(Debug, Default)]
pub struct Workspace {
    /// Kinematics: corrected velocity gradients L̃ᵢ.
    pub(super) grad: Vec<Mat3>,
    /// Kinematics: gradient corrections Mᵢ⁻¹.
    pub(super) minv: Vec<Mat3>,
    /// Fluxes: stress gradients, per-slot pair forces and powers.
    pub(super) flux: FluxScratch,
    /// Internal + body + contact force per particle (N); with multi-rate stepping, class 0's.
    pub(super) force: Vec<Vec3>,
    /// Multi-rate stepping: the positions at the start of the current step of classes 1, 2, …,
    /// and the mean velocities over a class step (scratch).
    pub(super) window_start: Vec<Vec<Vec3>>,
    pub(super) mean_velocity: Vec<Vec3>,
    /// Multi-rate stepping: the internal force of each pair class per particle (N).
    pub(super) class_force: Vec<[Vec3; super::multirate::MAX_CLASSES]>,
    /// Contact: candidate particles, forces of the particles in contact, their new springs.
    pub(super) contact: ContactScratch,
    /// Constitutive update: per-particle error and plastic work increment.
    pub(super) errors: Vec<Option<ConstitutiveError>>,
    pub(super) plastic_inc: Vec<f64>,
    /// ALE: shift velocities δuᵢ, the moving velocities uᵢ + δuᵢ, the remap's scratch.
    pub(super) shift: Vec<Vec3>,
    pub(super) xdot: Vec<Vec3>,
    pub(super) remap: RemapScratch,
    /// Removal by the nonlocal rule: the grid and the averages `D̄ᵢ`.
    pub(super) nonlocal: NonlocalScratch,
}

/// Scratch of the contact stage ([`super::contact`]).
#[derive(Debug, Default)]
pub struct ContactScratch {
    /// Particles whose support may reach the sphere.
    pub(super) candidates: Vec<u32>,
    /// (particle, normal force, friction force) of the particles in contact (N).
    pub(super) forces: Vec<(u32, Vec3, Vec3)>,
    /// Friction springs of the particles in contact this step.
    pub(super) springs: Vec<(ParticleId, Vec3)>,
}
