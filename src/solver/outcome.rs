//! What a step reports: its diagnostics, why it failed, and the wall time of each stage.

use crate::material::ConstitutiveError;
use crate::math::Vec3;
use crate::particles::ParticleId;
use serde::{Deserialize, Serialize};

/// Diagnostics of one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepInfo {
    /// Step size (s): with multi-rate stepping, the cycle's length.
    pub dt: f64,
    /// Fine substeps the step took: 1, or a multi-rate cycle's `2^{l_max}`
    /// ([`super::multirate`]); 0 in a `Default` value.
    pub substeps: u32,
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

/// Lap timer over the stages of a step: each [`StageTimer::lap`] adds the time since the last
/// one to a [`StageTimes`] field.
pub(crate) struct StageTimer(std::time::Instant);

impl StageTimer {
    pub(crate) fn start() -> Self {
        StageTimer(std::time::Instant::now())
    }

    /// Adds the time since the last lap to `acc` (s).
    pub(crate) fn lap(&mut self, acc: &mut f64) {
        let now = std::time::Instant::now();
        *acc += (now - self.0).as_secs_f64();
        self.0 = now;
    }
}
