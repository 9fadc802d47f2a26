//! Coulomb friction at the contact point with an elastic stick regime (method.md §5.2).
//!
//! Each target particle in contact carries a tangential spring ξᵢ (m), the elastic tangential
//! displacement of its contact since it began (Cundall–Strack). Per step, with `v_t` the slip of
//! the particle relative to the sphere surface, `uᵢ − (v_s + ω_s × R_s n)`, minus its normal part:
//!
//! ```text
//! ξ ← ξ − n(n·ξ) + v_t Δt,        f_t = −k_t ξ,        if |f_t| > μ fₙ:  f_t ← μ fₙ f_t/|f_t|,  ξ ← −f_t/k_t
//! ```
//!
//! `k_t = r_t · dfₙ/dδ` with the Hertz tangent stiffness `dfₙ/dδ = (3/2) fₙ/δ` and Mindlin's
//! ratio `r_t = 2(1 − ν)/(2 − ν)` of a rigid sphere on an elastic half-space (ν of the target;
//! Johnson, Contact Mechanics, §7.2). In sliding the force is μfₙ whatever the step; in stick it
//! is the spring's, a function of the slip history and not of Δt or of the particle's mass
//! (the earlier explicit stick cap mᵢ|v_t|/Δt made it a Δt-dependent dashpot below ≈ 13 m/s of
//! slip). The spring is softer than the normal contact, k_t < dfₙ/dδ, whose period already
//! bounds the contact Δt ([`super::hertz`]).

use crate::math::Vec3;

/// Mindlin's ratio of tangential to normal contact stiffness of a rigid sphere on an elastic
/// half-space of Poisson's ratio `nu`, `2(1 − ν)/(2 − ν)` (–).
pub fn mindlin_stiffness_ratio(nu: f64) -> f64 {
    2.0 * (1.0 - nu) / (2.0 - nu)
}

/// Tangential force on the particle (N) and the updated spring (m).
///
/// `mu` Coulomb coefficient; `ratio` = k_t/(dfₙ/dδ); `fn_` normal force (N) at overlap `delta`
/// (m); `n` unit normal from the sphere centre to the particle; `slip` velocity of the particle
/// relative to the sphere surface (m/s); `dt` step (s); `spring` ξ at the previous step (zero for
/// a new contact), overwritten with ξ at this step.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn friction_force(
    mu: f64,
    ratio: f64,
    fn_: f64,
    delta: f64,
    n: &Vec3,
    slip: &Vec3,
    dt: f64,
    spring: &mut Vec3,
) -> Vec3 {
    if mu <= 0.0 || fn_ <= 0.0 || delta <= 0.0 {
        *spring = Vec3::zeros();
        return Vec3::zeros();
    }
    let vt = slip - n * n.dot(slip);
    let mut xi = *spring - n * n.dot(spring) + vt * dt;
    let kt = ratio * 1.5 * fn_ / delta;
    let mut f = -xi * kt;
    let limit = mu * fn_;
    let mag = f.norm();
    if mag > limit {
        f *= limit / mag;
        xi = -f / kt;
    }
    *spring = xi;
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sliding_friction_opposes_slip_at_mu_fn_independent_of_the_step() {
        let n = Vec3::z();
        let slip = Vec3::new(3.0, -4.0, 7.0);
        for dt in [1e-10, 2e-10, 1e-9] {
            // Stick first (the spring loads up over the first 9 steps at 1e-10 s), then sliding.
            let mut xi = Vec3::zeros();
            let mut f = Vec3::zeros();
            for _ in 0..20 {
                f = friction_force(0.5, 0.8, 2.0, 1e-8, &n, &slip, dt, &mut xi);
            }
            assert!(f.dot(&slip) < 0.0);
            assert!(f.z.abs() < 1e-15, "friction must be tangential");
            assert!((f.norm() - 1.0).abs() < 1e-12, "full sliding gives μ f_n, got {}", f.norm());
        }
    }

    #[test]
    fn sticking_friction_is_the_spring_force_of_the_slip_history_not_of_the_step() {
        // 1 nm of tangential slip in total, delivered in 10 or in 40 steps: the spring force
        // k_t ξ is the same, 0.8·1.5·f_n/δ·1 nm = 0.24 N < μ f_n = 1 N (stick).
        let n = Vec3::z();
        let (fn_, delta) = (2.0, 1e-8);
        let run = |steps: usize| {
            let dt = 1e-10 / steps as f64;
            let slip = Vec3::new(1e-9 / 1e-10, 0.0, 0.0);
            let mut xi = Vec3::zeros();
            let mut f = Vec3::zeros();
            for _ in 0..steps {
                f = friction_force(0.5, 0.8, fn_, delta, &n, &slip, dt, &mut xi);
            }
            f
        };
        let (a, b) = (run(10), run(40));
        let expected = 0.8 * 1.5 * fn_ / delta * 1e-9;
        assert!((a.x + expected).abs() < 1e-12 * expected, "10 steps: {a:?}, expected −{expected}");
        assert!((b.x + expected).abs() < 1e-12 * expected, "40 steps: {b:?}, expected −{expected}");
    }

    #[test]
    fn mindlin_ratio_of_ti64() {
        // ν = 0.31 (Table 2): 2·0.69/1.69 = 0.8166.
        assert!((mindlin_stiffness_ratio(0.31) - 0.816_568).abs() < 1e-6);
    }
}
