//! Steady-state erosion detection on the cumulative erosion curve.
//!
//! Input: one point per impact, `x_k` = cumulative erodent mass and `y_k` = cumulative eroded
//! target mass after impact `k` (both kg). Erosion tests show an incubation part (little or no
//! mass loss while the surface hardens and damage accumulates), then a steady part where
//! `y` grows linearly with `x`; the erosion rate is that slope, `E = dy/dx` (kg/kg; ×1000 for
//! the contract's mg/g, [`kg_per_kg_to_mg_per_g`]).
//!
//! # Method
//!
//! 1. **Breakpoint.** A piecewise-linear model with one breakpoint: an incubation line on
//!    points `0..b` and a steady line on `b..n`, the two fitted independently by ordinary least
//!    squares (a two-segment fit, not forced continuous). For every candidate
//!    `b = 0 ..= n − m_min` (`m_min = max(min_points, 4)`) the total residual sum of squares
//!    `SSE(b) = SSE_inc(0..b) + SSE_steady(b..n)` is computed (a segment of ≤ 2 points fits
//!    exactly); `b̂` is the smallest `b` whose `SSE(b)` is within round-off of the minimum.
//!    **Onset refinement:** a two-line fit places the break of a smooth (convex) transition too
//!    early, inside the bend. So if the curvature test of step 3 fails on `b̂..n`, the start is
//!    moved later one impact at a time, by at most a quarter of the points after `b̂` (and
//!    never leaving fewer than `m_min`), and the first start that passes is used. A curve that
//!    keeps bending over the remaining three quarters stays not steady.
//! 2. **Rate and interval.** On the `m = n − b̂` points after the breakpoint, OLS gives the
//!    slope `Ê = S_xy / S_xx`, residual variance `s² = SSE/(m − 2)`, standard error
//!    `se = √(s²/S_xx)`, and the 95 % half-width `ci95 = t(0.975, m − 2) · se`, with the Student
//!    t quantile from [`student_t_quantile`]. The interval is conditional on `b̂`.
//! 3. **Steady verdict.** `steady = true` only when all hold:
//!    * `m ≥ min_points` (and `m ≥ 4`),
//!    * at least `min_eroded` kg eroded over the steady part, `y_{n−1} − y_b̂ ≥ min_eroded`
//!      (erosion is counted in whole particles: a slope over a handful of removals is noise),
//!    * the slope is positive and significantly so: `Ê − ci95 > 0`,
//!    * no curvature remains on the steady part: fitting `y = a + b u + c u²` (with `u` the
//!      centred, scaled `x`) to the same points, the quadratic coefficient is not significant,
//!      `|c / se(c)| ≤ t(0.975, m − 3)`. The residual standard deviation in this test is floored
//!      at `1e-9 ×` the segment's `y` range so that noise-free lines (round-off residuals) are
//!      not declared curved.
//!
//!    The curvature test is a 5 % test: a truly linear steady part is declared not steady about
//!    one time in twenty, and a slowly bending curve observed over a short, noisy tail cannot be
//!    told from a line — more impacts settle both.
//!
//! `rate`, `ci95` and `from_index` are reported whatever the verdict (the best two-segment
//! fit), so a run can show its current estimate; with fewer than 3 usable points they are 0,
//! 0 and `None`.

use crate::math::{Mat3, Vec3};

/// Settings of the steady-state detection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SteadyParams {
    /// Least number of impacts on the steady part before `steady` can be `true`
    /// (values below 4 act as 4, the quadratic test needs 4). Default 6.
    pub min_points: usize,
    /// Least mass eroded over the steady part, `y_{n−1} − y_b̂` (kg), before `steady` can be
    /// `true`. Erosion comes in whole particles, so a slope resting on a few removal events
    /// (or on round-off-sized mass hand-overs during incubation) is no rate; the run sets this
    /// to a number of finest-particle masses. Default 0.
    pub min_eroded: f64,
}

impl Default for SteadyParams {
    fn default() -> Self {
        SteadyParams { min_points: 6, min_eroded: 0.0 }
    }
}

/// Result of [`detect_steady`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SteadyEstimate {
    /// `true` when the steady part passes every check of the module docs.
    pub steady: bool,
    /// Slope of cumulative eroded against cumulative erodent mass over the steady part (kg/kg).
    pub rate: f64,
    /// Half-width of the 95 % confidence interval of `rate` (kg/kg).
    pub ci95: f64,
    /// Index of the first point of the steady part (the impact index when the curve starts at
    /// impact 0).
    pub from_index: Option<usize>,
    /// Number of points the slope was fitted to.
    pub n_points_used: usize,
}

/// Converts a rate in kg/kg to mg/g (× 1000).
pub fn kg_per_kg_to_mg_per_g(rate_kg_per_kg: f64) -> f64 {
    rate_kg_per_kg * 1000.0
}

/// Least-squares line through `(x, y)`: intercept at the mean, slope, SSE, S_xx.
#[derive(Clone, Copy, Debug)]
struct LineFit {
    slope: f64,
    sse: f64,
    sxx: f64,
}

fn fit_line(x: &[f64], y: &[f64]) -> LineFit {
    let m = x.len();
    if m < 2 {
        return LineFit { slope: 0.0, sse: 0.0, sxx: 0.0 };
    }
    let mf = m as f64;
    let xm = x.iter().sum::<f64>() / mf;
    let ym = y.iter().sum::<f64>() / mf;
    let (mut sxx, mut sxy) = (0.0, 0.0);
    for (xi, yi) in x.iter().zip(y) {
        sxx += (xi - xm) * (xi - xm);
        sxy += (xi - xm) * (yi - ym);
    }
    let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    let sse = if m <= 2 { 0.0 } else { x.iter().zip(y).map(|(xi, yi)| (yi - ym - slope * (xi - xm)).powi(2)).sum() };
    LineFit { slope, sse, sxx }
}

/// t statistic of the quadratic coefficient of `y = a + b u + c u²` on the points, with the
/// residual standard deviation floored at `1e-9 ×` the `y` range. `None` if degenerate.
fn curvature_t(x: &[f64], y: &[f64]) -> Option<f64> {
    let m = x.len();
    if m < 4 {
        return None;
    }
    let xm = x.iter().sum::<f64>() / m as f64;
    let (xmin, xmax) = x.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(*v), b.max(*v)));
    let half = 0.5 * (xmax - xmin);
    if half <= 0.0 {
        return None;
    }
    let mut ata = Mat3::zeros();
    let mut aty = Vec3::zeros();
    for (xi, yi) in x.iter().zip(y) {
        let u = (xi - xm) / half;
        let r = Vec3::new(1.0, u, u * u);
        ata += r * r.transpose();
        aty += r * *yi;
    }
    let inv = ata.try_inverse()?;
    let coef = inv * aty;
    let sse: f64 = x
        .iter()
        .zip(y)
        .map(|(xi, yi)| {
            let u = (xi - xm) / half;
            (yi - coef[0] - coef[1] * u - coef[2] * u * u).powi(2)
        })
        .sum();
    let (ymin, ymax) = y.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(*v), b.max(*v)));
    let floor = 1e-9 * (ymax - ymin);
    let s2 = (sse / (m - 3) as f64).max(floor * floor);
    let var_c = s2 * inv[(2, 2)];
    if var_c.is_nan() || var_c <= 0.0 {
        return Some(0.0);
    }
    Some(coef[2] / var_c.sqrt())
}

/// Detects the steady part of the cumulative erosion curve and its slope (module docs).
///
/// `cumulative_erodent_kg[k]` and `cumulative_eroded_kg[k]` are the totals after impact `k`.
/// Arrays of different lengths are cut to the shorter; non-finite values give `steady = false`.
pub fn detect_steady(
    cumulative_erodent_kg: &[f64],
    cumulative_eroded_kg: &[f64],
    params: &SteadyParams,
) -> SteadyEstimate {
    let n = cumulative_erodent_kg.len().min(cumulative_eroded_kg.len());
    let x = &cumulative_erodent_kg[..n];
    let y = &cumulative_eroded_kg[..n];
    let none = SteadyEstimate { steady: false, rate: 0.0, ci95: 0.0, from_index: None, n_points_used: 0 };
    if x.iter().chain(y).any(|v| !v.is_finite()) {
        return none;
    }
    let m_min = params.min_points.max(4);
    if n < 3 {
        return none;
    }
    if n < m_min {
        // Not enough points for a verdict; report the plain line fit.
        let f = fit_line(x, y);
        let ci = slope_ci95(&f, n);
        return SteadyEstimate { steady: false, rate: f.slope, ci95: ci, from_index: Some(0), n_points_used: n };
    }
    let sse: Vec<f64> =
        (0..=n - m_min).map(|b| fit_line(&x[..b], &y[..b]).sse + fit_line(&x[b..], &y[b..]).sse).collect();
    let sse_min = sse.iter().copied().fold(f64::INFINITY, f64::min);
    let ym = y.iter().sum::<f64>() / n as f64;
    let sst: f64 = y.iter().map(|v| (v - ym).powi(2)).sum();
    let tol = 1e-12 * sst + 4.0 * f64::EPSILON * sse_min;
    let b_fit = sse.iter().position(|s| *s <= sse_min + tol).unwrap_or(0);
    let straight_from = |b: usize| match curvature_t(&x[b..], &y[b..]) {
        Some(t) => t.abs() <= student_t_quantile(0.975, (n - b - 3) as f64),
        None => false,
    };
    // Onset refinement: move a curved start later, by at most a quarter of the points after b̂.
    let b_last = (b_fit + (n - b_fit) / 4).min(n - m_min);
    let b = (b_fit..=b_last).find(|b| straight_from(*b)).unwrap_or(b_fit);
    let straight = straight_from(b);
    let m = n - b;
    let f = fit_line(&x[b..], &y[b..]);
    let ci95 = slope_ci95(&f, m);
    let significant = f.slope > 0.0 && f.slope - ci95 > 0.0 && f.sxx > 0.0;
    let enough = y[n - 1] - y[b] >= params.min_eroded;
    SteadyEstimate {
        steady: m >= m_min && significant && straight && enough,
        rate: f.slope,
        ci95,
        from_index: Some(b),
        n_points_used: m,
    }
}

fn slope_ci95(f: &LineFit, m: usize) -> f64 {
    if m < 3 || f.sxx <= 0.0 {
        return 0.0;
    }
    let s2 = f.sse / (m - 2) as f64;
    student_t_quantile(0.975, (m - 2) as f64) * (s2 / f.sxx).sqrt()
}

/// ln Γ(z) for z > 0 (Lanczos, g = 7, 9 terms; relative error ≈ 1e-15).
fn ln_gamma(z: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if z < 0.5 {
        // Reflection: Γ(z) Γ(1 − z) = π / sin(π z).
        return (std::f64::consts::PI / (std::f64::consts::PI * z).sin()).ln() - ln_gamma(1.0 - z);
    }
    let z = z - 1.0;
    let mut a = C[0];
    let t = z + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (z + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (z + 0.5) * t.ln() - t + a.ln()
}

/// Continued fraction of the incomplete beta function (modified Lentz; Numerical Recipes
/// `betacf`), converged to 1e-15 or 300 terms.
fn beta_cf(a: f64, b: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..=300 {
        let m = m as f64;
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < 1e-15 {
            break;
        }
    }
    h
}

/// Regularised incomplete beta function `I_x(a, b)`, `0 ≤ x ≤ 1`, `a, b > 0`.
fn reg_inc_beta(a: f64, b: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    let front = ln_front.exp();
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_cf(a, b, x) / a
    } else {
        1.0 - front * beta_cf(b, a, 1.0 - x) / b
    }
}

/// Student t cumulative distribution `P(T ≤ t)` with `dof` degrees of freedom:
/// `1 − ½ I_{ν/(ν+t²)}(ν/2, ½)` for `t ≥ 0`, symmetric for `t < 0`.
pub fn student_t_cdf(t: f64, dof: f64) -> f64 {
    let tail = 0.5 * reg_inc_beta(0.5 * dof, 0.5, dof / (dof + t * t));
    if t >= 0.0 {
        1.0 - tail
    } else {
        tail
    }
}

/// Quantile `t(p, ν)` of the Student t distribution (`P(T ≤ t) = p`), `0 < p < 1`, `ν > 0`,
/// by bisection on [`student_t_cdf`] to a relative 1e-13 (well inside the 1e-4 needed by the
/// confidence intervals). Returns NaN for arguments outside those ranges.
pub fn student_t_quantile(p: f64, dof: f64) -> f64 {
    if !(p > 0.0 && p < 1.0 && dof > 0.0) {
        return f64::NAN;
    }
    if p < 0.5 {
        return -student_t_quantile(1.0 - p, dof);
    }
    if p == 0.5 {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    let mut grow = 0;
    while student_t_cdf(hi, dof) < p && grow < 200 {
        lo = hi;
        hi *= 2.0;
        grow += 1;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if student_t_cdf(mid, dof) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-13 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// Standard normal sample (Box–Muller) from a seeded stream.
    fn gauss(rng: &mut ChaCha8Rng) -> f64 {
        use rand::Rng;
        let u1: f64 = rng.random::<f64>().max(1e-300);
        let u2: f64 = rng.random();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    #[test]
    fn t_quantile_matches_tables() {
        // Tabulated two-sided 95 % and 99 % values.
        for (p, nu, want) in [
            (0.975, 1.0, 12.7062),
            (0.975, 2.0, 4.3027),
            (0.975, 5.0, 2.5706),
            (0.975, 10.0, 2.2281),
            (0.975, 30.0, 2.0423),
            (0.975, 1000.0, 1.9623),
            (0.995, 10.0, 3.1693),
            (0.95, 3.0, 2.3534),
        ] {
            let t = student_t_quantile(p, nu);
            assert!((t - want).abs() < 1e-4, "t({p}, {nu}) = {t:.6}, table {want}");
        }
        // Closed form for one degree of freedom (Cauchy): tan(π (p − ½)).
        let exact = (std::f64::consts::PI * 0.475).tan();
        assert!((student_t_quantile(0.975, 1.0) - exact).abs() < 1e-9 * exact);
        assert!((student_t_quantile(0.025, 7.0) + student_t_quantile(0.975, 7.0)).abs() < 1e-12);
        assert!(student_t_quantile(1.0, 3.0).is_nan());
    }

    #[test]
    fn t_cdf_inverts_the_quantile() {
        for nu in [1.0, 2.5, 4.0, 17.0, 120.0] {
            for p in [0.6, 0.9, 0.975, 0.999] {
                let t = student_t_quantile(p, nu);
                assert!((student_t_cdf(t, nu) - p).abs() < 1e-10, "nu {nu} p {p}");
            }
        }
    }

    /// `n` impacts of `dm` erodent each; zero loss for `k` impacts, then `slope` kg/kg plus noise.
    fn kinked_curve(n: usize, k: usize, slope: f64, sigma: f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let dm = 4.2e-6;
        let x: Vec<f64> = (1..=n).map(|i| i as f64 * dm).collect();
        let xk = x[k - 1];
        let y = x
            .iter()
            .enumerate()
            .map(|(i, xi)| if i < k { 0.0 } else { slope * (xi - xk) + sigma * gauss(&mut rng) })
            .collect();
        (x, y)
    }

    #[test]
    fn slope_and_onset_of_a_kinked_curve_are_recovered_with_coverage() {
        let (n, k, slope) = (40usize, 12usize, 2.0e-3);
        let sigma = 0.02 * slope * 4.2e-6 * 10.0; // 2 % of the eroded mass of ten impacts
        let seeds = 50;
        let (mut covered, mut steady, mut onset_ok) = (0, 0, 0);
        for seed in 0..seeds {
            let (x, y) = kinked_curve(n, k, slope, sigma, seed);
            let e = detect_steady(&x, &y, &SteadyParams::default());
            if (e.rate - slope).abs() <= e.ci95 {
                covered += 1;
            }
            if e.steady {
                steady += 1;
            }
            if e.from_index.is_some_and(|b| b.abs_diff(k) <= 2) {
                onset_ok += 1;
            }
            assert!(e.ci95 > 0.0 && e.ci95 < 0.1 * slope, "seed {seed}: ci95 {:.3e}", e.ci95);
        }
        assert!(covered >= 45, "95 % intervals cover the true slope in {covered}/{seeds} seeds, expected ≥ 45");
        assert!(steady >= 42, "steady in {steady}/{seeds} seeds, expected ≥ 42 (5 % curvature test)");
        assert!(onset_ok >= 45, "onset within ±2 of impact {k} in {onset_ok}/{seeds} seeds");
    }

    #[test]
    fn quadratic_incubation_then_line_is_steady_after_the_bend() {
        // y = a x² up to x_k, then the tangent line (slope 2 a x_k), with 1 % noise.
        let (n, k) = (50usize, 15usize);
        let dm = 4.2e-6;
        let xk = k as f64 * dm;
        let slope = 1.5e-3;
        let a = slope / (2.0 * xk);
        let mut hits = 0;
        for seed in 0..20 {
            let mut rng = ChaCha8Rng::seed_from_u64(100 + seed);
            let sigma = 0.01 * slope * dm * 10.0;
            let x: Vec<f64> = (1..=n).map(|i| i as f64 * dm).collect();
            let y: Vec<f64> = x
                .iter()
                .map(|xi| {
                    let base = if *xi <= xk { a * xi * xi } else { a * xk * xk + slope * (xi - xk) };
                    base + sigma * gauss(&mut rng)
                })
                .collect();
            let e = detect_steady(&x, &y, &SteadyParams::default());
            let b = e.from_index.unwrap();
            assert!(b + 5 >= k && b <= k + 3, "seed {seed}: onset {b}, bend at impact {k}");
            if e.steady && (e.rate - slope).abs() <= e.ci95 {
                hits += 1;
            }
        }
        assert!(hits >= 17, "steady with the true slope in {hits}/20 seeds");
    }

    #[test]
    fn curves_that_never_settle_are_not_steady() {
        let dm = 4.2e-6;
        let x: Vec<f64> = (1..=40).map(|i| i as f64 * dm).collect();
        let x_max = x[39];
        for (name, f) in [
            ("y ∝ x²", Box::new(|v: f64| 1e-3 * v * v / x_max) as Box<dyn Fn(f64) -> f64>),
            ("y ∝ √x", Box::new(|v: f64| 1e-3 * (v * x_max).sqrt())),
            ("y ∝ x³", Box::new(|v: f64| 1e-3 * v.powi(3) / (x_max * x_max))),
        ] {
            for (sigma_rel, seed) in [(0.0, 0u64), (1e-3, 1), (1e-3, 2)] {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                let y: Vec<f64> = x.iter().map(|v| f(*v) + sigma_rel * 1e-3 * x_max * gauss(&mut rng)).collect();
                let e = detect_steady(&x, &y, &SteadyParams::default());
                assert!(
                    !e.steady,
                    "{name}, noise {sigma_rel}: declared steady from {:?} rate {:.3e}",
                    e.from_index, e.rate
                );
            }
        }
    }

    #[test]
    fn noise_free_line_is_steady_from_the_start_with_zero_interval() {
        let x: Vec<f64> = (1..=10).map(|i| i as f64 * 1e-6).collect();
        let y: Vec<f64> = x.iter().map(|v| 3e-3 * v).collect();
        let e = detect_steady(&x, &y, &SteadyParams::default());
        assert!(e.steady, "{e:?}");
        assert_eq!(e.from_index, Some(0));
        assert_eq!(e.n_points_used, 10);
        assert!((e.rate - 3e-3).abs() < 1e-12, "rate {}", e.rate);
        assert!((kg_per_kg_to_mg_per_g(e.rate) - 3.0).abs() < 1e-9);
    }

    #[test]
    fn too_few_points_or_no_erosion_is_not_steady() {
        let x: Vec<f64> = (1..=5).map(|i| i as f64).collect();
        let y: Vec<f64> = x.iter().map(|v| 2.0 * v).collect();
        let e = detect_steady(&x, &y, &SteadyParams::default());
        assert!(!e.steady && e.n_points_used == 5, "{e:?}");
        assert!((e.rate - 2.0).abs() < 1e-12);
        let e = detect_steady(&x[..2], &y[..2], &SteadyParams::default());
        assert_eq!((e.steady, e.n_points_used, e.from_index), (false, 0, None));
        let e = detect_steady(&[], &[], &SteadyParams::default());
        assert!(!e.steady);
        let x: Vec<f64> = (1..=20).map(|i| i as f64).collect();
        let e = detect_steady(&x, &[0.0; 20], &SteadyParams::default());
        assert!(!e.steady, "no erosion at all: {e:?}");
        let mut y: Vec<f64> = x.iter().map(|v| 2.0 * v).collect();
        y[7] = f64::NAN;
        assert!(!detect_steady(&x, &y, &SteadyParams::default()).steady);
        // More points required than available after any breakpoint.
        let y: Vec<f64> = x.iter().map(|v| 2.0 * v).collect();
        assert!(!detect_steady(&x, &y, &SteadyParams { min_points: 25, ..Default::default() }).steady);
        assert!(detect_steady(&x, &y, &SteadyParams { min_points: 20, ..Default::default() }).steady);
    }

    #[test]
    fn a_few_round_off_sized_steps_during_incubation_are_not_steady() {
        // The long validation run's curve after 29 impacts: zero, then two hand-overs of a few
        // 1e-15 kg (a fraction of one particle's 6.6e-13 kg). A positive, "significant" slope
        // over 7 points, but no erosion.
        let m = 1.62e-9; // erodent mass per impact (kg)
        let x: Vec<f64> = (1..=29).map(|k| k as f64 * m).collect();
        let mut y = vec![0.0; 29];
        for (k, v) in y.iter_mut().enumerate() {
            if k >= 23 {
                *v = -2.994e-15;
            }
            if k >= 26 {
                *v = -2.435e-15;
            }
        }
        let particle = 4430.0 * 5.3e-6f64.powi(3);
        let loose = detect_steady(&x, &y, &SteadyParams { min_points: 6, min_eroded: 0.0 });
        let strict = detect_steady(&x, &y, &SteadyParams { min_points: 6, min_eroded: 10.0 * particle });
        assert!(!strict.steady, "{strict:?}");
        // The same rule does not hide real erosion: 2 particles per impact from impact 10 on.
        let y2: Vec<f64> = (0..29).map(|k| if k < 10 { 0.0 } else { (k - 9) as f64 * 2.0 * particle }).collect();
        let real = detect_steady(&x, &y2, &SteadyParams { min_points: 6, min_eroded: 10.0 * particle });
        assert!(real.steady, "{real:?}");
        assert!(loose.steady, "without the mass rule the curve passes every other check: {loose:?}");
    }
}
