//! Rigid (or elastic) spherical erodents and their contact with the target (method.md §5).
//!
//! The sphere translates, `m_s v̇_s = −Σᵢ fᵢ + m_s g` (the reference study's equation of motion),
//! and with [`ContactParams::rotation`] also spins, `I_s ω̇_s = −Σᵢ (x_c,i − x_s) × fᵢ`,
//! `I_s = ⅖ m_s R_s²`. Each target particle within reach feels a Hertz-based penalty
//! ([`hertz`]) plus regularised Coulomb friction ([`friction`]); the sphere gets the opposite
//! forces summed in ascending particle order, so momentum balances exactly and results do not
//! depend on the thread count. [`impact`] records what each impact did.

pub mod friction;
pub mod hertz;
pub mod impact;

use crate::math::Vec3;
use serde::{Deserialize, Serialize};

/// State of one spherical erodent (SI units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RigidSphere {
    /// Centre x_s (m).
    pub position: Vec3,
    /// Velocity v_s (m/s).
    pub velocity: Vec3,
    /// Angular velocity ω_s (rad/s).
    pub angular_velocity: Vec3,
    /// Radius R_s (m).
    pub radius: f64,
    /// Mass m_s = ρ_s (4/3)π R_s³ (kg).
    pub mass: f64,
}

impl RigidSphere {
    /// A sphere of diameter `d` (m) and density `rho` (kg/m³) at rest at `position`.
    pub fn new(position: Vec3, diameter: f64, rho: f64) -> Self {
        let r = 0.5 * diameter;
        RigidSphere {
            position,
            velocity: Vec3::zeros(),
            angular_velocity: Vec3::zeros(),
            radius: r,
            mass: rho * 4.0 / 3.0 * std::f64::consts::PI * r * r * r,
        }
    }

    /// Moment of inertia of a solid sphere, `I = ⅖ m R²` (kg m²).
    pub fn inertia(&self) -> f64 {
        0.4 * self.mass * self.radius * self.radius
    }
}

/// Contact parameters, resolved from the case and the two materials.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactParams {
    /// Penalty factor k_p ≥ 1 on the Hertz stiffness (–).
    pub penalty_factor: f64,
    /// Effective modulus E* with 1/E* = (1 − ν_t²)/E_t + (1 − ν_s²)/E_s (Pa).
    pub effective_modulus: f64,
    /// Coulomb coefficient μ (–).
    pub friction: f64,
    /// Ratio k_t/(dfₙ/dδ) of the tangential spring of the stick regime to the Hertz tangent
    /// stiffness (–): Mindlin's `2(1 − ν)/(2 − ν)` of the target ([`friction`]).
    pub tangential_stiffness_ratio: f64,
    /// `true`: the sphere is a rigid body that also spins (`I_s ω̇_s = −Σ (x_c − x_s) × f`);
    /// `false`: it only translates, as in the reference study's equation of motion
    /// `m dC/dt = mg + f_c` (ω_s stays 0).
    pub rotation: bool,
}
