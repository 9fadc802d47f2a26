//! Per-impact record: contact time, peak force, penetration, velocities in and out.

use crate::math::Vec3;
use serde::{Deserialize, Serialize};

/// Accumulates what one impact did while it runs.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ImpactRecorder {
    /// Sphere velocity at the start of the impact (m/s).
    pub v_in: Vec3,
    /// Time of the first step with a contact force (s), if any.
    pub contact_start: Option<f64>,
    /// Time of the last step with a contact force (s).
    pub contact_end: f64,
    /// Largest normal (−z) component of the total contact force on the sphere (N).
    pub max_normal_force: f64,
    /// Largest depth of the sphere's lowest point below the initial surface (m).
    pub max_penetration: f64,
    /// Largest single-particle penalty overlap δ (m), to compare with the penetration.
    pub max_penalty_overlap: f64,
    /// Normal impulse ∫F_n dt delivered to the sphere (N s).
    pub normal_impulse: f64,
    /// Tangential impulse ∫|F_t| dt delivered to the sphere (N s).
    pub tangential_impulse: f64,
    /// Sum of tangential force vectors × dt (N s): the net tangential impulse vector.
    pub tangential_impulse_vec: Vec3,
    /// Height of the initial free surface above the impact point (m).
    pub surface_z: f64,
    /// First contact point (m): sphere centre + R n̂ at the first contact step, n̂ the
    /// normal-force-weighted contact normal (zeros before contact).
    #[serde(default)]
    pub first_contact_point: Vec3,
    /// Local impact angle from the surface at the first contact, `asin(v̂_in · n̂)` (degrees).
    #[serde(default)]
    pub local_angle_deg: f64,
}

impl ImpactRecorder {
    /// Starts a record for a sphere entering with `v_in`, the surface at height `surface_z`.
    pub fn new(v_in: Vec3, surface_z: f64) -> Self {
        ImpactRecorder { v_in, surface_z, ..Default::default() }
    }

    /// Adds one step: total force on the sphere `f`, its normal/friction parts, the sphere's
    /// lowest point `z_low`, the largest overlap, the step `dt` and time `t` (end of step).
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &mut self,
        t: f64,
        dt: f64,
        force_on_sphere: &Vec3,
        friction_on_sphere: &Vec3,
        z_low: f64,
        overlap: f64,
        in_contact: bool,
    ) {
        if in_contact {
            if self.contact_start.is_none() {
                self.contact_start = Some(t - dt);
            }
            self.contact_end = t;
        }
        let fn_ = force_on_sphere.z; // the target pushes the sphere up (+z)
        self.max_normal_force = self.max_normal_force.max(fn_);
        self.normal_impulse += (force_on_sphere.z - friction_on_sphere.z) * dt;
        let ft = friction_on_sphere - Vec3::z() * friction_on_sphere.z;
        self.tangential_impulse += ft.norm() * dt;
        self.tangential_impulse_vec += friction_on_sphere * dt;
        self.max_penetration = self.max_penetration.max(self.surface_z - z_low);
        self.max_penalty_overlap = self.max_penalty_overlap.max(overlap);
    }

    /// Notes the first contact: sphere centre `centre`, radius `radius`, and the sum of the
    /// normal forces on the target particles `normal_force_on_target` (its direction is the
    /// force-weighted contact normal, pointing into the target). Only the first call counts.
    pub fn note_first_contact(&mut self, centre: &Vec3, radius: f64, normal_force_on_target: &Vec3) {
        if self.contact_start.is_some() || normal_force_on_target.norm() == 0.0 {
            return;
        }
        let n = normal_force_on_target.normalize();
        self.first_contact_point = centre + n * radius;
        let v = self.v_in.norm();
        if v > 0.0 {
            self.local_angle_deg = (self.v_in.dot(&n) / v).clamp(-1.0, 1.0).asin().to_degrees();
        }
    }

    /// Contact duration (s), 0 when the sphere never touched.
    pub fn contact_time(&self) -> f64 {
        self.contact_start.map(|s| self.contact_end - s).unwrap_or(0.0)
    }
}
