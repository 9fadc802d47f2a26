//! Scalar radial return to the von Mises surface with rate-dependent flow stress.
//!
//! Solves (`method.md` §4.3; Simo & Hughes 1998, Box 3.2, with rate dependence through
//! ε̄̇ᵖ = Δε̄ᵖ/Δt)
//!
//! `g(Δ) = σ̄ᵗʳ − 3G Δ − σ_y(ε̄ᵖ + Δ, Δ/Δt) = 0`,  Δ ∈ [0, σ̄ᵗʳ/3G],
//!
//! by a bracketed, safeguarded Newton iteration (Numerical Recipes `rtsafe`): a Newton step
//! is taken when it stays strictly inside the current bracket and (after the first step)
//! shrinks at least as fast as bisection would; otherwise the bracket is bisected
//! ([`bisection_point`]: geometric while the bracket spans decades). With
//! the [`FlowStress`] contract (σ_y > 0, non-decreasing) g(0) > 0 on entry and
//! g(σ̄ᵗʳ/3G) = −σ_y < 0, so the root is always bracketed. The first Newton step starts at
//! Δ = 0 and is always accepted inside the bracket: for linear hardening g is linear and
//! that step is the exact root (one iteration).

use super::strength::FlowStress;
use super::ConstitutiveError;

/// Stopping rule of the return map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReturnMapTolerance {
    /// Iteration cap; exceeding it is `ConstitutiveError::ReturnMapDidNotConverge`.
    /// Default 50: arithmetic bisection alone reaches the default tolerance from the full
    /// bracket in ≈ 40 halvings (bracket σ̄ᵗʳ/3G wide, target |Δ − Δ*| ≲ 1e-12 σ̄ᵗʳ/3G); the
    /// safeguarded Newton needs ≤ 24 for Table 2 J-C/C-S over Δt 1e-10…1e-3 s and trial
    /// overshoots 1e-9…10 (unit test `rate_dependent_returns_converge_from_the_virgin_state`).
    pub max_iterations: u32,
    /// Converged when `|g(Δ)| ≤ relative_tolerance · σ̄ᵗʳ` (–). Default 1e-12: about 4500
    /// times the round-off of g (≈ 2 ulp of σ̄ᵗʳ), so it is attainable, and 1 mPa at 1 GPa.
    pub relative_tolerance: f64,
}

impl Default for ReturnMapTolerance {
    /// `max_iterations = 50`, `relative_tolerance = 1e-12` (justified on the fields).
    fn default() -> Self {
        ReturnMapTolerance { max_iterations: 50, relative_tolerance: 1e-12 }
    }
}

/// Converged plastic correction of one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReturnMapSolution {
    /// Δε̄ᵖ ≥ 0 (–).
    pub d_eqps: f64,
    /// σ_y(ε̄ᵖ + Δε̄ᵖ, Δε̄ᵖ/Δt) at the converged point (Pa).
    pub flow_stress: f64,
    /// Residual g at the converged point (Pa).
    pub residual: f64,
    /// Number of iterations (each one evaluation of g and one of its slope); 0 when
    /// g(0) ≤ tolerance already (then Δε̄ᵖ = 0).
    pub iterations: u32,
}

/// Radial-return plastic correction for a trial equivalent stress `trial_equivalent`
/// σ̄ᵗʳ = √(3/2)‖sᵗʳ‖ (Pa) known to exceed σ_y(`eqps`, 0); `shear_modulus` G (Pa); `dt`
/// Δt (s, > 0). Returns Δε̄ᵖ and σ_y at the converged state, or
/// `ReturnMapDidNotConverge` after `tolerance.max_iterations` iterations, or `NonFinite`
/// if g or its slope stops being a number. Never loops without bound.
pub fn radial_return<F: FlowStress + ?Sized>(
    flow: &F,
    trial_equivalent: f64,
    eqps: f64,
    shear_modulus: f64,
    dt: f64,
    tolerance: &ReturnMapTolerance,
) -> Result<ReturnMapSolution, ConstitutiveError> {
    let three_g = 3.0 * shear_modulus;
    let g = |d: f64| -> (f64, f64) {
        let sy = flow.flow_stress(eqps + d, d / dt);
        (trial_equivalent - three_g * d - sy, sy)
    };
    let tol = tolerance.relative_tolerance * trial_equivalent;

    let (mut lo, mut hi) = (0.0_f64, trial_equivalent / three_g);
    let mut x = 0.0_f64;
    let (mut gx, _) = g(0.0);
    if gx.is_nan() {
        return Err(ConstitutiveError::NonFinite { what: "return-map residual at Δε̄ᵖ = 0" });
    }
    let sy0 = trial_equivalent - gx;
    if gx <= tol {
        // Trial already on the surface within tolerance (roots closer to 0 than any
        // bracket search could resolve, e.g. C-S with (Δ/(RΔt))^{1/9} and g(0) ~ 1e-6 Pa).
        return Ok(ReturnMapSolution { d_eqps: 0.0, flow_stress: sy0, residual: gx, iterations: 0 });
    }
    let mut dx_old = f64::INFINITY;
    let mut dx = f64::INFINITY;
    for it in 1..=tolerance.max_iterations {
        let dg = -three_g - flow.flow_stress_slope(eqps, x, dt);
        let newton = x - gx / dg;
        let newton_ok =
            dg.is_finite() && dg < 0.0 && newton > lo && newton < hi && (2.0 * gx).abs() <= (dx_old * dg).abs();
        dx_old = dx;
        let x_new = if newton_ok { newton } else { bisection_point(lo, hi) };
        dx = x_new - x;
        let (g_new, sy) = g(x_new);
        if !g_new.is_finite() || !sy.is_finite() {
            return Err(ConstitutiveError::NonFinite { what: "return-map residual" });
        }
        if g_new.abs() <= tol {
            return Ok(ReturnMapSolution { d_eqps: x_new, flow_stress: sy, residual: g_new, iterations: it });
        }
        if g_new > 0.0 {
            lo = x_new;
        } else {
            hi = x_new;
        }
        x = x_new;
        gx = g_new;
    }
    Err(ConstitutiveError::ReturnMapDidNotConverge { residual: gx, iterations: tolerance.max_iterations })
}

/// Smallest lower end, relative to the upper one, of the geometric bisection (–).
/// 1e-300 reaches roots as small as the C-S rate term produces for a trial stress 1e-9 above
/// yield (Δ ≈ 1e-89 for Table 2 at Δt = 1e-10 s); below that g(0) is already within the
/// tolerance for the shipped models and the map returns Δ = 0.
pub const GEOMETRIC_BISECTION_FLOOR_REL: f64 = 1e-300;

/// Fallback point inside the bracket `(lo, hi)`: the geometric mean `√(lo' hi)` while the
/// bracket spans more than a factor 8 (lo' = max(lo, 1e-300 hi)), the arithmetic mean
/// otherwise. Roots of g can sit many decades below σ̄ᵗʳ/3G (power laws with small
/// exponents are steep at 0), where arithmetic halving would need hundreds of steps; the
/// geometric split halves the logarithmic width instead.
pub fn bisection_point(lo: f64, hi: f64) -> f64 {
    let l = lo.max(hi * GEOMETRIC_BISECTION_FLOOR_REL).max(f64::MIN_POSITIVE);
    if hi > 8.0 * l {
        l.sqrt() * hi.sqrt()
    } else {
        0.5 * (lo + hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::strength::{CowperSymonds, JohnsonCook, LinearHardening, StrainRateMeasure};

    const G: f64 = 120.0e9 / (2.0 * 1.31); // Table 2: E / (2(1 + ν))

    #[test]
    fn linear_hardening_converges_in_one_iteration() {
        let lh = LinearHardening { a: 1098e6, b: 1092e6 };
        for (trial, eqps) in [(1.2e9, 0.0), (5e9, 0.1), (1.0981e9, 0.0), (2e10, 0.5)] {
            let sol = radial_return(&lh, trial, eqps, G, 1e-9, &ReturnMapTolerance::default()).expect("converges");
            assert_eq!(sol.iterations, 1, "σ̄ᵗʳ = {trial}: iterations {} (expected 1)", sol.iterations);
            let want = (trial - 1098e6 - 1092e6 * eqps) / (3.0 * G + 1092e6);
            assert!((sol.d_eqps - want).abs() <= 1e-12 * want, "Δε̄ᵖ {} vs closed form {want}", sol.d_eqps);
        }
    }

    #[test]
    fn rate_dependent_returns_converge_from_the_virgin_state() {
        let jc = JohnsonCook { a: 1098e6, b: 1092e6, n: 0.93, c: 0.014, reference_rate: 1.0 };
        let cs = CowperSymonds { a: 1098e6, b: 1092e6, n: 0.93, p: 9.0, r: 120.0, rate: StrainRateMeasure::Plastic };
        let tol = ReturnMapTolerance::default();
        let mut worst = 0;
        for dt in [1e-10, 3e-10, 1e-9, 1e-7, 1e-3] {
            for over in [1.0 + 1e-9, 1.0 + 1e-6, 1.001, 1.1, 2.0, 10.0] {
                let trial = 1098e6 * over;
                for (name, flow) in [("J-C", &jc as &dyn FlowStress), ("C-S", &cs as &dyn FlowStress)] {
                    let sol = radial_return(flow, trial, 0.0, G, dt, &tol)
                        .unwrap_or_else(|e| panic!("{name} dt {dt} σ̄ᵗʳ {trial}: {e}"));
                    let sy = flow.flow_stress(sol.d_eqps, sol.d_eqps / dt);
                    let g = trial - 3.0 * G * sol.d_eqps - sy;
                    assert!(sol.d_eqps >= 0.0, "{name}: Δε̄ᵖ = {} < 0", sol.d_eqps);
                    assert!(g.abs() <= 1e-12 * trial, "{name} dt {dt}: |g| = {g} > 1e-12 σ̄ᵗʳ");
                    worst = worst.max(sol.iterations);
                }
            }
        }
        // Regression bound, not an accuracy tolerance: the measured maximum over this sweep
        // is 24 (J-C, trial 1e-6 above yield, root at the rate kink Δ = ε̇₀Δt) and 18 for C-S;
        // falling back to bisection alone would need ≈ 40+. 30 keeps the default cap of 50
        // with margin.
        assert!(worst <= 30, "worst iteration count {worst} > 30");
    }

    /// A flow stress that jumps over the trial stress at Δ = 1e-3: g changes sign
    /// (from ≈ 9.9e10 to ≈ −9e11 Pa) but has no root, so no iteration can converge.
    struct Jump;
    impl FlowStress for Jump {
        fn flow_stress(&self, eqps: f64, _rate: f64) -> f64 {
            if eqps < 1e-3 {
                1e9
            } else {
                1e12
            }
        }
        fn flow_stress_slope(&self, _eqps: f64, _d: f64, _dt: f64) -> f64 {
            0.0
        }
    }

    #[test]
    fn return_map_reports_nonconvergence_instead_of_looping() {
        let tol = ReturnMapTolerance::default();
        match radial_return(&Jump, 1e11, 0.0, G, 1e-9, &tol) {
            Err(ConstitutiveError::ReturnMapDidNotConverge { residual, iterations }) => {
                assert_eq!(iterations, tol.max_iterations);
                assert!(residual.abs() > 1e-12 * 1e11, "residual {residual} should be far from 0");
            }
            other => panic!("expected ReturnMapDidNotConverge, got {other:?}"),
        }
    }
}
