//! Regularised Coulomb friction at the contact point (method.md §5.2).
//!
//! `f_t = −μ f_n tanh(|v_t|/v_ε) v̂_t`, with `v_t` the slip of the particle relative to the
//! sphere surface, `uᵢ − (v_s + ω_s × R_s n)`, minus its normal part. The magnitude is also
//! capped at `mᵢ|v_t|/Δt` so one step can never reverse the slip (an explicit stick limit).

use crate::math::Vec3;

/// Tangential force on the particle (N). `n` is the unit normal from the sphere centre to the
/// particle, `slip` the relative velocity particle − sphere surface, `fn_` the normal force.
#[inline]
pub fn friction_force(mu: f64, v_eps: f64, fn_: f64, n: &Vec3, slip: &Vec3, mass: f64, dt: f64) -> Vec3 {
    if mu <= 0.0 || fn_ <= 0.0 {
        return Vec3::zeros();
    }
    let vt = slip - n * n.dot(slip);
    let s = vt.norm();
    if s <= 0.0 {
        return Vec3::zeros();
    }
    let coulomb = mu * fn_ * (s / v_eps).tanh();
    let cap = mass * s / dt;
    -vt * (coulomb.min(cap) / s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn friction_opposes_slip_and_never_exceeds_mu_fn() {
        let n = Vec3::z();
        let slip = Vec3::new(3.0, -4.0, 7.0);
        let f = friction_force(0.5, 0.01, 2.0, &n, &slip, 1.0, 1e-9);
        assert!(f.dot(&slip) < 0.0);
        assert!(f.z.abs() < 1e-15, "friction must be tangential");
        assert!(f.norm() <= 0.5 * 2.0 * (1.0 + 1e-15));
        assert!((f.norm() - 1.0).abs() < 1e-12, "full sliding gives μ f_n");
    }
}
