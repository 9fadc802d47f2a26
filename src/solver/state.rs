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
    /// Stress triaxiality `η = p/σ_vm` in the step the particle failed (–, pressure positive
    /// in compression, [`crate::material::damage::triaxiality`]): the state J-C's D3 acts on,
    /// `ε_f = D1 + D2 exp(D3 η)`. `None` in records from checkpoints written before the
    /// field existed, so that means over a resumed run's failures leave them out.
    #[serde(default)]
    pub triaxiality: Option<f64>,
    /// The failure strain of the failure step was the model's floor (J-C in strong tension,
    /// [`crate::material::JohnsonCookDamage::min_failure_strain`]), not its formula.
    #[serde(default)]
    pub at_strain_floor: bool,
    /// `true` when removed as part of a detached fragment rather than by damage.
    pub fragment: bool,
    /// Centre of the particle when it was removed (m; the target's top surface was `z = 0`).
    /// `None` in records from checkpoints written before the field existed, as the next two.
    #[serde(default)]
    pub position: Option<[f64; 3]>,
    /// Particle spacing Δx (m): which refinement level the particle belonged to.
    #[serde(default)]
    pub spacing: Option<f64>,
    /// Cauchy stress `σ = s − pI` in the removal step, `[xx, yy, zz, xy, yz, xz]` (Pa): the
    /// state behind [`Self::triaxiality`], whose `η = −tr σ / (3 σ_vm)` it reproduces.
    #[serde(default)]
    pub stress: Option<[f64; 6]>,
    /// Local damage `D = Σ Δε̄ᵖ/ε_f` in the removal step (–): ≥ 1 for a local removal, any value
    /// for a nonlocal one or a fragment. `None` in records written before the field existed, as
    /// the next two.
    #[serde(default)]
    pub damage: Option<f64>,
    /// Nonlocal damage `D̄` in the removal step (–, [`super::nonlocal_damage`]): ≥ 1 for a
    /// removal by the nonlocal rule; `None` under the local rule and for fragments.
    #[serde(default)]
    pub nonlocal_damage: Option<f64>,
    /// Material volume `V − V̂` in the removal step (m³): with `position` and `damage`, the
    /// contribution the removed particle keeps in its neighbours' nonlocal damage.
    #[serde(default)]
    pub volume: Option<f64>,
}

/// Everything that evolves: the target, the erodent and the books.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct World {
    /// Target particles. Not part of the serialised world: the checkpoint stores them as HDF5
    /// datasets beside the world's JSON (`io::checkpoint`).
    #[serde(skip)]
    pub particles: Particles,
    /// Accelerations aᵢ of the last force evaluation (m/s²); with multi-rate stepping, those
    /// of class 0 (the pairs with a finest-level partner, contact and body forces).
    pub acceleration: Vec<Vec3>,
    /// Multi-rate stepping ([`super::multirate`]): the accelerations of pair classes 1, 2, …
    /// at their last evaluation (m/s²), per particle; empty in single-rate runs.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub class_acceleration: Vec<Vec<Vec3>>,
    /// Multi-rate stepping: the support's reaction from pair classes 1, 2, … at their last
    /// evaluation (N); empty in single-rate runs.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub class_support_force: Vec<Vec3>,
    /// The erodents in flight, in launch order: at most one with sequential impacts, several
    /// when impacts overlap (`erodent.launch_interval`; erodent–erodent contact is neglected,
    /// as in the study).
    #[serde(default)]
    pub erodents: Vec<Erodent>,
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
}

/// One erodent in flight and the contact state it carries from step to step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Erodent {
    /// Index of its impact (0-based).
    pub impact: usize,
    /// The rigid sphere.
    pub sphere: RigidSphere,
    /// Contact force on the sphere of the last evaluation (N).
    pub force: Vec3,
    /// Contact torque on the sphere of the last evaluation (N m).
    pub torque: Vec3,
    /// Tangential friction springs ξ (m) of the particles in contact with this sphere, sorted
    /// by particle id ([`crate::contact::friction`]).
    #[serde(default)]
    pub friction_springs: Vec<(ParticleId, Vec3)>,
    /// Contact figures of the last evaluation (not checkpointed: each step sets them).
    #[serde(skip)]
    pub contact: ContactSummary,
}

impl Erodent {
    /// Erodent of impact `impact`, not yet in contact.
    pub fn new(impact: usize, sphere: RigidSphere) -> Self {
        Erodent {
            impact,
            sphere,
            force: Vec3::zeros(),
            torque: Vec3::zeros(),
            friction_springs: Vec::new(),
            contact: ContactSummary::default(),
        }
    }

    /// Half kick of the sphere with the last evaluation's contact force and torque:
    /// `v ← v + ½Δt (F/m + g)`, and `ω ← ω + ½Δt T/I` when it may spin.
    pub fn kick(&mut self, gravity: Vec3, rotation: bool, dt: f64) {
        let sp = &mut self.sphere;
        sp.velocity += (self.force / sp.mass + gravity) * (0.5 * dt);
        if rotation {
            sp.angular_velocity += self.torque / sp.inertia() * (0.5 * dt);
        }
    }
}

/// Contact figures of one erodent in one step (the per-sphere part of
/// [`super::StepInfo`], which holds their sums over the erodents).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactSummary {
    /// Particles in contact.
    pub contacts: u32,
    /// Largest penalty overlap δ (m).
    pub max_overlap: f64,
    /// Total contact force on the sphere (N).
    pub contact_force: Vec3,
    /// Friction part of the contact force on the sphere (N).
    pub friction_force: Vec3,
    /// Sum of the normal contact forces on the target particles (N).
    pub normal_force_on_target: Vec3,
    /// Σᵢ fₙ,ᵢ and Σᵢ |f_t,ᵢ| over the particles in contact (N).
    pub force_magnitudes: [f64; 2],
}

impl World {
    /// The oldest erodent's sphere in flight, if any (the only one with sequential impacts).
    pub fn sphere(&self) -> Option<&RigidSphere> {
        self.erodents.first().map(|e| &e.sphere)
    }
}
