//! Hertz-based penalty normal law per target particle (method.md §5.1–5.2).
//!
//! `f_n = k_p · (4/3) E* √R* δ^{3/2}`, with the overlap `δ = R_s + r_c − |x_s − xᵢ|` and
//! `R* = R_s r_c /(R_s + r_c)`. The contact radius of a particle is its support radius,
//! `r_c = hᵢ`: the FVPM body is the union of the supports (Ω of method.md §1.1), so the sphere
//! touches the same surface that defines the particle volumes and masses.

/// Effective modulus, `1/E* = (1 − ν₁²)/E₁ + (1 − ν₂²)/E₂`; a rigid body has `1/E₂ = 0` (Pa).
pub fn effective_modulus(e_target: f64, nu_target: f64, erodent: Option<(f64, f64)>) -> f64 {
    let mut inv = (1.0 - nu_target * nu_target) / e_target;
    if let Some((e, nu)) = erodent {
        inv += (1.0 - nu * nu) / e;
    }
    1.0 / inv
}

/// Effective radius `R* = R_s r_c /(R_s + r_c)` (m).
#[inline]
pub fn effective_radius(r_sphere: f64, r_contact: f64) -> f64 {
    r_sphere * r_contact / (r_sphere + r_contact)
}

/// Normal force `f_n = k (4/3) E* √R* δ^{3/2}` for overlap `δ ≥ 0` (N), `k` the penalty factor.
#[inline]
pub fn normal_force(k: f64, e_star: f64, r_star: f64, delta: f64) -> f64 {
    if delta <= 0.0 {
        0.0
    } else {
        k * 4.0 / 3.0 * e_star * r_star.sqrt() * delta * delta.sqrt()
    }
}

/// Contact stiffness `df_n/dδ = 2 k E* √(R* δ)` (N/m).
#[inline]
pub fn stiffness(k: f64, e_star: f64, r_star: f64, delta: f64) -> f64 {
    if delta <= 0.0 {
        0.0
    } else {
        2.0 * k * e_star * (r_star * delta).sqrt()
    }
}

/// Stable explicit step of a mass `m` on a spring of stiffness `k_n`, `Δt = 2/ω = 2√(m/k_n)`
/// (leapfrog limit; the caller applies its safety factor), s.
#[inline]
pub fn stable_dt(mass: f64, k_n: f64) -> f64 {
    if k_n <= 0.0 {
        f64::INFINITY
    } else {
        2.0 * (mass / k_n).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The law alone on a 1-DOF rigid sphere against a rigid half-space, integrated by
    /// leapfrog: contact time `t_c = 2.94 δ_max/v` (Johnson) and `δ_max` from energy balance.
    #[test]
    fn hertz_law_one_dof_contact_time_matches_closed_form() {
        let e_star: f64 = 132.758e9; // rigid sphere on Ti-6Al-4V (values.txt)
        let r: f64 = 50e-6;
        let m: f64 = 1.623156e-9;
        let v0: f64 = 1.0;
        let dmax = (15.0 * m * v0 * v0 / (16.0 * e_star * r.sqrt())).powf(0.4);
        let tc = 2.87 * (m * m / (r * e_star * e_star * v0)).powf(0.2);
        let dt = tc / 20000.0;
        let (mut x, mut v, mut t, mut seen_max) = (0.0f64, v0, 0.0, 0.0f64);
        let mut a = 0.0;
        loop {
            v += 0.5 * dt * a;
            x += dt * v;
            a = -normal_force(1.0, e_star, r, x) / m;
            v += 0.5 * dt * a;
            t += dt;
            seen_max = seen_max.max(x);
            if x < 0.0 {
                break;
            }
        }
        let rel_t = (t - tc).abs() / tc;
        let rel_d = (seen_max - dmax).abs() / dmax;
        assert!(rel_t < 5e-3, "contact time {t:e} vs 2.87(m²/(R E*² v))^(1/5) = {tc:e}, rel {rel_t:e}");
        assert!(rel_d < 1e-4, "max indentation {seen_max:e} vs {dmax:e}");
        assert!((v + v0).abs() < 1e-4 * v0, "restitution of an elastic law must be 1, v_out = {v}");
        // values.txt: v = 1 m/s, dmax = 76.5446 nm, tc = 225.04 ns.
        assert!((dmax - 76.5446e-9).abs() < 1e-4 * dmax);
    }
}
