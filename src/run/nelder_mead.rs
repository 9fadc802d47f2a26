//! Nelder–Mead simplex minimisation in a box, the optimiser of `fvpm calibrate`.
//!
//! # Why Nelder–Mead
//!
//! The objective of a calibration is a weighted sum of squared residuals between measured
//! erosion rates and simulated ones, and every value costs one sweep of full simulations. It has
//! no derivatives, and it is not smooth: the eroded mass moves in steps of whole particles, so a
//! small change of a damage constant can change the rate by a jump or not at all. Nelder–Mead
//! (Nelder & Mead, Comput. J. 7 (1965) 308) needs only function values, compares them only by
//! order (so jumps and plateaus do not derail it the way finite-difference gradients are
//! derailed), and with 2–3 parameters (D2, D3, optionally μ) it typically converges within a few
//! tens of evaluations. It is also deterministic: the same values give the same points, which
//! is what makes a calibration resumable from its evaluation folders.
//!
//! # Algorithm
//!
//! Steps and tolerances are measured in units of each parameter's range `wᵢ = hiᵢ − loᵢ`, so one
//! tolerance and one initial step apply to every parameter whatever its unit (the simplex moves
//! are affine, so this is Nelder–Mead in the scaled coordinates `(x − lo)/w`, while the points
//! themselves, the start included, are used exactly as computed in `x`). The initial simplex is
//! the start `u₀` and `u₀ + s·wᵢ·eᵢ` for each axis `i` (`s` = [`NelderMeadOptions::initial_step`];
//! the step goes the other way where it would leave the box). Each iteration orders the vertices
//! `f(u₁) ≤ … ≤ f(u_{n+1})` (ties keep the older vertex first), takes the centroid `c` of the best
//! `n`, and tries, with the standard coefficients of Lagarias et al., SIAM J. Optim. 9 (1998) 112
//! (α = 1, γ = 2, ρ = ½, σ = ½):
//!
//! * reflection `u_r = c + α(c − u_{n+1})`, accepted when `f₁ ≤ f_r < f_n`;
//! * expansion `u_e = c + γ(u_r − c)` when `f_r < f₁` (the better of `u_e`, `u_r` is kept);
//! * outside contraction `u_c = c + ρ(u_r − c)` when `f_n ≤ f_r < f_{n+1}`, kept if `f_c ≤ f_r`;
//! * inside contraction `u_cc = c + ρ(u_{n+1} − c)` when `f_r ≥ f_{n+1}`, kept if
//!   `f_cc < f_{n+1}`;
//! * otherwise a shrink towards the best vertex, `uᵢ ← u₁ + σ(uᵢ − u₁)`.
//!
//! Bounds are kept by clamping every trial point into the box (projection); a minimum on a
//! bound is then reached on that face. A value that is not finite (NaN, ∞) ranks as +∞, i.e.
//! worse than any finite value.
//!
//! # Stopping
//!
//! Converged when both the simplex size `maxᵢ maxⱼ |uᵢⱼ − u₁ⱼ|/wⱼ ≤`
//! [`NelderMeadOptions::x_tolerance`]
//! and the value spread `maxᵢ |f(uᵢ) − f(u₁)| ≤` [`NelderMeadOptions::f_tolerance`] (the two
//! tests of SciPy's `xatol`/`fatol`); otherwise it stops when
//! [`NelderMeadOptions::max_evaluations`] values have been computed. The budget only decides when
//! to stop, never which point comes next, so a run with a larger budget repeats the points of a
//! smaller one and then goes on.
//!
//! # Why not a crate's Nelder–Mead
//!
//! `argmin`'s `NelderMead` (the well-kept general one) was weighed and not adopted: it has no
//! bounds (D2, D3 and μ must stay in their physical ranges, here by projection), it stops on
//! the standard deviation of the vertex values only (no simplex-size test, which a step-valued
//! objective needs: its values can tie while the simplex is still wide), its budget counts
//! iterations rather than the evaluations that cost a sweep each, and an objective error or a
//! non-finite value is not ranked but ends the run. Each would need a wrapper as long as this
//! file, and the calibration's resume relies on the exact sequence of points documented above.
#![deny(clippy::unwrap_used, clippy::expect_used)]

use std::cmp::Ordering;

/// Reflection coefficient α.
const ALPHA: f64 = 1.0;
/// Expansion coefficient γ.
const GAMMA: f64 = 2.0;
/// Contraction coefficient ρ.
const RHO: f64 = 0.5;
/// Shrink coefficient σ.
const SIGMA: f64 = 0.5;

/// Settings of [`minimize`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NelderMeadOptions {
    /// Size of the initial simplex, as a fraction of each parameter's range (0 < s ≤ 1).
    pub initial_step: f64,
    /// Simplex size below which it may stop, as a fraction of each parameter's range.
    pub x_tolerance: f64,
    /// Spread of the simplex's values below which it may stop (units of the objective).
    pub f_tolerance: f64,
    /// Most objective evaluations (≥ 1).
    pub max_evaluations: usize,
}

impl Default for NelderMeadOptions {
    fn default() -> Self {
        NelderMeadOptions { initial_step: 0.1, x_tolerance: 1e-3, f_tolerance: 1e-4, max_evaluations: 200 }
    }
}

/// Why [`minimize`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Termination {
    /// Both tolerances are met.
    Converged,
    /// The evaluation budget is spent.
    MaxEvaluations,
}

/// The result of [`minimize`].
#[derive(Debug, Clone, PartialEq)]
pub struct NelderMeadResult {
    /// The best point evaluated (in the caller's coordinates).
    pub best: Vec<f64>,
    /// Its objective value.
    pub best_value: f64,
    /// Number of objective evaluations.
    pub evaluations: usize,
    /// Number of completed iterations (reflection steps).
    pub iterations: usize,
    /// Why it stopped.
    pub termination: Termination,
}

/// Why the inputs of [`minimize`] are unusable.
#[derive(Debug, Clone, PartialEq)]
pub enum NelderMeadError<E> {
    /// The objective returned an error; minimisation stopped there.
    Objective(E),
    /// Bounds, start or options are not usable (the reason).
    Setup(String),
}

/// Minimises `f` over the box `lower ≤ x ≤ upper` from `start` (see the module docs).
///
/// `f` is called with points inside the box only; an `Err` from it stops the search at once
/// and is returned as [`NelderMeadError::Objective`]. Setup errors: mismatched lengths, an empty
/// parameter list, a non-finite or empty box (`lower < upper` is needed), a start outside the
/// box, or options out of range.
pub fn minimize<E, F>(
    mut f: F,
    start: &[f64],
    lower: &[f64],
    upper: &[f64],
    opts: &NelderMeadOptions,
) -> Result<NelderMeadResult, NelderMeadError<E>>
where
    F: FnMut(&[f64]) -> Result<f64, E>,
{
    let n = start.len();
    check_setup(start, lower, upper, opts).map_err(NelderMeadError::Setup)?;
    let width: Vec<f64> = lower.iter().zip(upper).map(|(lo, hi)| hi - lo).collect();
    let clamp = |u: Vec<f64>| -> Vec<f64> { u.iter().enumerate().map(|(i, &v)| v.clamp(lower[i], upper[i])).collect() };

    let mut search = Search { evaluations: 0, budget: opts.max_evaluations, best: None };
    let mut eval = |u: &[f64], s: &mut Search| -> Result<Option<f64>, E> {
        if s.evaluations >= s.budget {
            return Ok(None);
        }
        s.evaluations += 1;
        let v = rank_value(f(u)?);
        if s.best.as_ref().is_none_or(|(_, b)| v < *b) {
            s.best = Some((u.to_vec(), v));
        }
        Ok(Some(v))
    };

    // Initial simplex.
    let u0 = start.to_vec();
    let mut simplex: Vec<Vertex> = Vec::with_capacity(n + 1);
    let mut iterations = 0;
    let done = |s: &Search, iterations: usize, termination| finish(s, iterations, termination);
    match eval(&u0, &mut search).map_err(NelderMeadError::Objective)? {
        Some(v) => simplex.push(Vertex { u: u0.clone(), f: v, age: 0 }),
        None => return done(&search, iterations, Termination::MaxEvaluations),
    }
    for i in 0..n {
        let mut u = u0.clone();
        let step = opts.initial_step * width[i];
        u[i] = if u0[i] + step <= upper[i] { u0[i] + step } else { u0[i] - step };
        let u = clamp(u);
        match eval(&u, &mut search).map_err(NelderMeadError::Objective)? {
            Some(v) => simplex.push(Vertex { u, f: v, age: i + 1 }),
            None => return done(&search, iterations, Termination::MaxEvaluations),
        }
    }
    let mut age = n + 1;

    loop {
        simplex.sort_by(order);
        if converged(&simplex, &width, opts) {
            return done(&search, iterations, Termination::Converged);
        }
        let worst = simplex[n].clone();
        let centroid: Vec<f64> = (0..n).map(|j| simplex[..n].iter().map(|v| v.u[j]).sum::<f64>() / n as f64).collect();
        let towards = |a: &[f64], t: f64| -> Vec<f64> {
            // c + t (a − c), clamped into the box.
            clamp(centroid.iter().zip(a).map(|(&c, &aj)| c + t * (aj - c)).collect())
        };
        macro_rules! value {
            ($u:expr) => {
                match eval(&$u, &mut search).map_err(NelderMeadError::Objective)? {
                    Some(v) => v,
                    None => return done(&search, iterations, Termination::MaxEvaluations),
                }
            };
        }
        let mut replace = |simplex: &mut Vec<Vertex>, u: Vec<f64>, f: f64| {
            simplex[n] = Vertex { u, f, age };
            age += 1;
        };

        let ur = towards(&worst.u, -ALPHA);
        let fr = value!(ur);
        let (f1, fnn) = (simplex[0].f, simplex[n - 1].f);
        if fr < f1 {
            let ue = towards(&ur, GAMMA);
            let fe = value!(ue);
            if fe < fr {
                replace(&mut simplex, ue, fe);
            } else {
                replace(&mut simplex, ur, fr);
            }
        } else if fr < fnn {
            replace(&mut simplex, ur, fr);
        } else {
            let (uc, keep) = if fr < worst.f {
                let uc = towards(&ur, RHO);
                let fc = value!(uc);
                (uc, (fc <= fr).then_some(fc))
            } else {
                let uc = towards(&worst.u, RHO);
                let fc = value!(uc);
                (uc, (fc < worst.f).then_some(fc))
            };
            match keep {
                Some(fc) => replace(&mut simplex, uc, fc),
                None => {
                    // Shrink towards the best vertex; each moved vertex is evaluated again.
                    let best = simplex[0].u.clone();
                    for vertex in simplex.iter_mut().skip(1) {
                        let u = clamp(best.iter().zip(&vertex.u).map(|(&b, &v)| b + SIGMA * (v - b)).collect());
                        let fv = value!(u);
                        *vertex = Vertex { u, f: fv, age };
                        age += 1;
                    }
                }
            }
        }
        iterations += 1;
    }
}

/// A vertex of the simplex: its point, its value, and when it was made (ties in
/// value keep the older vertex first, so the order never depends on the sort algorithm).
#[derive(Debug, Clone)]
struct Vertex {
    u: Vec<f64>,
    f: f64,
    age: usize,
}

/// Bookkeeping of the evaluations.
struct Search {
    evaluations: usize,
    budget: usize,
    best: Option<(Vec<f64>, f64)>,
}

fn order(a: &Vertex, b: &Vertex) -> Ordering {
    a.f.total_cmp(&b.f).then(a.age.cmp(&b.age))
}

/// Non-finite values rank as +∞.
fn rank_value(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        f64::INFINITY
    }
}

fn converged(simplex: &[Vertex], width: &[f64], opts: &NelderMeadOptions) -> bool {
    let best = &simplex[0];
    let size = simplex[1..]
        .iter()
        .map(|v| v.u.iter().zip(&best.u).zip(width).map(|((a, b), w)| (a - b).abs() / w).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    let spread = simplex[1..].iter().map(|v| (v.f - best.f).abs()).fold(0.0, f64::max);
    // A spread of NaN (∞ − ∞) is not converged.
    size <= opts.x_tolerance && spread <= opts.f_tolerance
}

fn finish<E>(s: &Search, iterations: usize, termination: Termination) -> Result<NelderMeadResult, NelderMeadError<E>> {
    match &s.best {
        Some((x, v)) => Ok(NelderMeadResult {
            best: x.clone(),
            best_value: *v,
            evaluations: s.evaluations,
            iterations,
            termination,
        }),
        None => Err(NelderMeadError::Setup("no evaluation was allowed (max_evaluations = 0)".to_owned())),
    }
}

fn check_setup(start: &[f64], lower: &[f64], upper: &[f64], opts: &NelderMeadOptions) -> Result<(), String> {
    let n = start.len();
    if n == 0 {
        return Err("no parameters".to_owned());
    }
    if lower.len() != n || upper.len() != n {
        return Err(format!("{n} start values but {} lower and {} upper bounds", lower.len(), upper.len()));
    }
    for i in 0..n {
        let (lo, hi, x) = (lower[i], upper[i], start[i]);
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(format!("parameter {i}: bounds [{lo}, {hi}] are not a finite range with lower < upper"));
        }
        if !(lo..=hi).contains(&x) {
            return Err(format!("parameter {i}: start {x} is outside [{lo}, {hi}]"));
        }
    }
    if !(opts.initial_step > 0.0 && opts.initial_step <= 1.0) {
        return Err(format!("initial_step must be in (0, 1], got {}", opts.initial_step));
    }
    if !(opts.x_tolerance >= 0.0 && opts.f_tolerance >= 0.0) {
        return Err("tolerances must be ≥ 0".to_owned());
    }
    if opts.max_evaluations == 0 {
        return Err("max_evaluations must be ≥ 1".to_owned());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::convert::Infallible;

    fn run(
        f: impl Fn(&[f64]) -> f64,
        start: &[f64],
        lo: &[f64],
        hi: &[f64],
        opts: &NelderMeadOptions,
    ) -> (NelderMeadResult, Vec<Vec<f64>>) {
        let mut points = Vec::new();
        let r = minimize(
            |x: &[f64]| -> Result<f64, Infallible> {
                points.push(x.to_vec());
                Ok(f(x))
            },
            start,
            lo,
            hi,
            opts,
        )
        .unwrap_or_else(|e| panic!("{e:?}"));
        (r, points)
    }

    fn tight(max_evaluations: usize) -> NelderMeadOptions {
        NelderMeadOptions { initial_step: 0.1, x_tolerance: 1e-8, f_tolerance: 1e-14, max_evaluations }
    }

    #[test]
    fn finds_the_minimum_of_an_anisotropic_quadratic() {
        // f = (x − 0.3)² + 10 (y + 1.2)² + 0.5 (x − 0.3)(y + 1.2), minimum 2 at (0.3, −1.2).
        let f = |x: &[f64]| {
            let (a, b) = (x[0] - 0.3, x[1] + 1.2);
            a * a + 10.0 * b * b + 0.5 * a * b + 2.0
        };
        let (r, points) = run(f, &[1.5, 0.5], &[-2.0, -2.0], &[2.0, 2.0], &tight(500));
        assert_eq!(r.termination, Termination::Converged, "{r:?}");
        assert!((r.best[0] - 0.3).abs() < 1e-6 && (r.best[1] + 1.2).abs() < 1e-6, "{r:?}");
        assert!((r.best_value - 2.0).abs() < 1e-12, "{r:?}");
        assert_eq!(points.len(), r.evaluations);
        assert!(r.evaluations < 300, "{r:?}");
    }

    #[test]
    fn finds_the_rosenbrock_valley_minimum() {
        // f = 100 (y − x²)² + (1 − x)², minimum 0 at (1, 1); the classic start (−1.2, 1).
        let f = |x: &[f64]| 100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2);
        let (r, _) = run(f, &[-1.2, 1.0], &[-2.0, -2.0], &[2.0, 2.0], &tight(2000));
        assert_eq!(r.termination, Termination::Converged, "{r:?}");
        assert!((r.best[0] - 1.0).abs() < 1e-4 && (r.best[1] - 1.0).abs() < 1e-4, "{r:?}");
        assert!(r.best_value < 1e-8, "{r:?}");
    }

    #[test]
    fn a_minimum_outside_the_box_is_found_on_its_faces_and_no_point_leaves_the_box() {
        // Unconstrained minimum at (3, −0.5, 0.2); the box is [0, 1]×[0, 2]×[−1, 1], so the
        // constrained minimum is (1, 0, 0.2).
        let f = |x: &[f64]| (x[0] - 3.0).powi(2) + (x[1] + 0.5).powi(2) + (x[2] - 0.2).powi(2);
        let (lo, hi) = ([0.0, 0.0, -1.0], [1.0, 2.0, 1.0]);
        let (r, points) = run(f, &[0.5, 1.0, 0.9], &lo, &hi, &tight(2000));
        assert_eq!(r.termination, Termination::Converged, "{r:?}");
        for p in &points {
            for i in 0..3 {
                assert!(p[i] >= lo[i] && p[i] <= hi[i], "point {p:?} leaves the box");
            }
        }
        assert!((r.best[0] - 1.0).abs() < 1e-6 && r.best[1].abs() < 1e-6, "{r:?}");
        assert!((r.best[2] - 0.2).abs() < 1e-4, "{r:?}");
        // A start on the upper bound steps inwards.
        let (_, points) = run(f, &[1.0, 2.0, 1.0], &lo, &hi, &tight(4));
        assert_eq!(points[1], [0.9, 2.0, 1.0]);
        assert_eq!(points[2], [1.0, 1.8, 1.0]);
        assert_eq!(points[3], [1.0, 2.0, 0.8]);
        // The start is evaluated exactly as given.
        let (_, points) = run(f, &[0.27, 0.48, 0.1], &lo, &hi, &tight(1));
        assert_eq!(points, [[0.27, 0.48, 0.1]]);
    }

    #[test]
    fn the_search_is_deterministic_and_the_budget_only_stops_it() {
        let f = |x: &[f64]| (x[0] - 0.7).powi(2) + (x[1] - 0.1).abs() + 0.01 * (7.0 * x[0]).sin();
        let opts = NelderMeadOptions { max_evaluations: 60, ..NelderMeadOptions::default() };
        let (a, pa) = run(f, &[0.2, 0.8], &[0.0, 0.0], &[1.0, 1.0], &opts);
        let (b, pb) = run(f, &[0.2, 0.8], &[0.0, 0.0], &[1.0, 1.0], &opts);
        assert_eq!(a, b);
        assert_eq!(pa, pb, "same points in the same order");
        // A smaller budget visits a prefix of the same points and stops there.
        let (c, pc) = run(f, &[0.2, 0.8], &[0.0, 0.0], &[1.0, 1.0], &NelderMeadOptions { max_evaluations: 17, ..opts });
        assert_eq!(c.termination, Termination::MaxEvaluations);
        assert_eq!(c.evaluations, 17);
        assert_eq!(pc[..], pa[..17]);
        let best_of_prefix = pc.iter().map(|p| f(p)).fold(f64::INFINITY, f64::min);
        assert_eq!(c.best_value, best_of_prefix);
        // One evaluation: the start.
        let (d, pd) = run(f, &[0.2, 0.8], &[0.0, 0.0], &[1.0, 1.0], &NelderMeadOptions { max_evaluations: 1, ..opts });
        assert_eq!((d.evaluations, d.best.clone()), (1, vec![0.2, 0.8]));
        assert_eq!(pd.len(), 1);
    }

    #[test]
    fn one_parameter_and_a_step_objective_converge() {
        // A staircase (the eroded mass moves by whole particles): f = ⌊20 |x − 0.37|⌋.
        let f = |x: &[f64]| (20.0 * (x[0] - 0.37).abs()).floor();
        let opts = NelderMeadOptions { initial_step: 0.25, x_tolerance: 1e-3, f_tolerance: 0.0, max_evaluations: 200 };
        let (r, _) = run(f, &[0.9], &[0.0], &[1.0], &opts);
        assert_eq!(r.termination, Termination::Converged, "{r:?}");
        assert_eq!(r.best_value, 0.0, "{r:?}");
        assert!((r.best[0] - 0.37).abs() < 0.05, "{r:?}");
    }

    #[test]
    fn non_finite_values_rank_worst_and_errors_stop_the_search() {
        // NaN above x = 0.5: the search stays below and finds the minimum at 0.4.
        let f = |x: &[f64]| if x[0] > 0.5 { f64::NAN } else { (x[0] - 0.4).powi(2) };
        let (r, _) = run(f, &[0.1], &[0.0], &[1.0], &tight(300));
        assert!((r.best[0] - 0.4).abs() < 1e-6, "{r:?}");
        let mut calls = 0;
        let e = minimize(
            |_x: &[f64]| {
                calls += 1;
                if calls == 3 {
                    Err("stop")
                } else {
                    Ok(1.0)
                }
            },
            &[0.5, 0.5],
            &[0.0, 0.0],
            &[1.0, 1.0],
            &NelderMeadOptions::default(),
        );
        assert_eq!(e, Err(NelderMeadError::Objective("stop")));
        assert_eq!(calls, 3);
    }

    #[test]
    fn bad_setups_are_rejected() {
        let ok = NelderMeadOptions::default();
        let f = |_: &[f64]| -> Result<f64, Infallible> { Ok(0.0) };
        for (start, lo, hi, opts) in [
            (vec![], vec![], vec![], ok),
            (vec![0.5], vec![0.0, 0.0], vec![1.0], ok),
            (vec![0.5], vec![1.0], vec![0.0], ok),
            (vec![0.5], vec![0.0], vec![f64::INFINITY], ok),
            (vec![1.5], vec![0.0], vec![1.0], ok),
            (vec![0.5], vec![0.0], vec![1.0], NelderMeadOptions { initial_step: 0.0, ..ok }),
            (vec![0.5], vec![0.0], vec![1.0], NelderMeadOptions { max_evaluations: 0, ..ok }),
            (vec![0.5], vec![0.0], vec![1.0], NelderMeadOptions { x_tolerance: f64::NAN, ..ok }),
        ] {
            assert!(
                matches!(minimize(f, &start, &lo, &hi, &opts), Err(NelderMeadError::Setup(_))),
                "{start:?} {lo:?} {hi:?}"
            );
        }
    }
}
