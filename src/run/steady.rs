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
//! The noise of a cumulative erosion curve is not scatter about a line: every impact removes a
//! random number of whole particles, so the *increments* `Δyₖ = yₖ − yₖ₋₁` are the independent
//! samples and `y` is a random walk with drift. A least-squares fit to the cumulative points
//! treats their (strongly correlated) deviations as independent and reports intervals that are
//! several times too narrow. The rate, its interval and the linearity test are therefore
//! computed from the increments; only the breakpoint search uses the cumulative points.
//!
//! 1. **Breakpoint.** A piecewise-linear model with one breakpoint: an incubation line on
//!    points `0..b` and a steady line on `b..n`, the two fitted independently by ordinary least
//!    squares (a two-segment fit, not forced continuous). For every candidate
//!    `b = 0 ..= n − m_min` (`m_min = max(min_points, 4)`) the total residual sum of squares
//!    `SSE(b) = SSE_inc(0..b) + SSE_steady(b..n)` is computed (a segment of ≤ 2 points fits
//!    exactly); `b̂` is the smallest `b` whose `SSE(b)` is within round-off of the minimum.
//!    **Onset refinement:** a two-line fit places the break of a smooth (convex) transition too
//!    early, inside the bend. So if the trend test of step 3 fails on `b̂..n`, the start is
//!    moved later one impact at a time, by at most a quarter of the points after `b̂` (and
//!    never leaving fewer than `m_min`), and the first start that passes is used. A curve that
//!    keeps bending over the remaining three quarters stays not steady.
//! 2. **Rate and interval.** On the `m = n − b̂` points after the breakpoint there are
//!    `q = m − 1` increments `(Δxₖ, Δyₖ)`. The rate is the ratio estimator
//!    `Ê = ΣΔyₖ / ΣΔxₖ` (eroded over erodent mass across the steady part, as a mass-loss
//!    measurement reports it). With the variance of an increment proportional to its erodent
//!    mass, `Var Δyₖ = σ² Δxₖ`, the scatter `σ̂² = Σ (Δyₖ − Ê Δxₖ)² / Δxₖ / (q − 1)` gives
//!    `se = √(σ̂² / ΣΔxₖ)` and the half-width `ci95 = t(½ + ½γ, q − 1) · se` at the confidence
//!    level γ ([`SteadyParams::confidence`], 0.95 by default), with the
//!    Student t quantile from [`student_t_quantile`]. The interval is conditional on `b̂`, and
//!    it assumes independent impacts (a large removal event can follow a damaged impact; the
//!    t interval is approximate for such heavy-tailed increments).
//! 3. **Steady verdict.** `steady = true` only when all hold:
//!    * `m ≥ min_points` (and `m ≥ 4`),
//!    * the breakpoint is not pinned at its latest allowed position `b̂ = n − m_min` (when
//!      `n > m_min`): a curve that keeps bending upwards (erosion still accelerating) makes
//!      the two-segment fit prefer the shortest steady part it may take, impact after impact,
//!      while a trend test on that short tail can still miss the bend,
//!    * at least `min_eroded` kg eroded over the steady part, `y_{n−1} − y_b̂ ≥ min_eroded`
//!      (erosion is counted in whole particles: a slope over a handful of removals is noise),
//!    * the slope is positive and significantly so: `Ê − ci95 > 0`,
//!    * the rate does not drift: the per-impact rates `ρₖ = Δyₖ/Δxₖ`, regressed on the
//!      increments' mid-point erodent mass with weights `Δxₖ`, have no significant trend,
//!      `|c / se(c)| ≤ t(0.975, q − 2)` — a trend in the increments is curvature of the
//!      cumulative curve. The residual standard deviation in this test is floored at
//!      `1e-9 ×` the mean `|ρ|` so that noise-free lines (round-off residuals) pass.
//!
//!    The trend test is a 5 % test: a truly steady part is declared not steady about one time
//!    in twenty, and a slowly bending curve observed over a short, noisy tail cannot be told
//!    from a line — more impacts settle both.
//!
//! `rate`, `ci95` and `from_index` are reported whatever the verdict (the best two-segment
//! fit), so a run can show its current estimate; with fewer than 3 usable points they are 0,
//! 0 and `None`.

use statrs::distribution::ContinuousCDF;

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
    /// Confidence level of the reported interval `ci95` (and of the significance test of the
    /// rate), in (0, 1). Default 0.95; the trend test stays a 5 % test whatever this is.
    pub confidence: f64,
}

impl Default for SteadyParams {
    fn default() -> Self {
        SteadyParams { min_points: 6, min_eroded: 0.0, confidence: 0.95 }
    }
}

/// Result of [`detect_steady`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SteadyEstimate {
    /// `true` when the steady part passes every check of the module docs.
    pub steady: bool,
    /// Slope of cumulative eroded against cumulative erodent mass over the steady part (kg/kg).
    pub rate: f64,
    /// Half-width of the confidence interval of `rate` at [`SteadyParams::confidence`] (kg/kg).
    pub ci95: f64,
    /// Index of the first point of the steady part (the impact index when the curve starts at
    /// impact 0).
    pub from_index: Option<usize>,
    /// Number of points the slope was fitted to.
    pub n_points_used: usize,
}

/// Converts an erosion ratio from kg of target per kg of erodent to mg per g: ×1000
/// (1 kg/kg = 10⁶ mg / 10³ g). The one definition; `correlations` re-exports it.
pub fn kg_per_kg_to_mg_per_g(rate_kg_per_kg: f64) -> f64 {
    rate_kg_per_kg * 1000.0
}

/// Residual sum of squares of the least-squares line through `(x, y)` (0 for ≤ 2 points).
fn line_sse(x: &[f64], y: &[f64]) -> f64 {
    let m = x.len();
    if m <= 2 {
        return 0.0;
    }
    let (slope, xm, ym) = ols_slope(x, y);
    x.iter().zip(y).map(|(xi, yi)| (yi - ym - slope * (xi - xm)).powi(2)).sum()
}

/// Least-squares slope through `(x, y)` with the means `x̄, ȳ`: `(S_xy/S_xx, x̄, ȳ)`.
fn ols_slope(x: &[f64], y: &[f64]) -> (f64, f64, f64) {
    let mf = x.len() as f64;
    let xm = x.iter().sum::<f64>() / mf;
    let ym = y.iter().sum::<f64>() / mf;
    let (mut sxx, mut sxy) = (0.0, 0.0);
    for (xi, yi) in x.iter().zip(y) {
        sxx += (xi - xm) * (xi - xm);
        sxy += (xi - xm) * (yi - ym);
    }
    (if sxx > 0.0 { sxy / sxx } else { 0.0 }, xm, ym)
}

/// Ratio estimate of the slope from the increments of `(x, y)` and the half-width of its
/// interval at `confidence` (module docs, step 2): `(Ê, ci)`; `(0, 0)` with fewer than 2
/// increments or no erodent.
fn increment_rate(x: &[f64], y: &[f64], confidence: f64) -> (f64, f64) {
    let q = x.len().saturating_sub(1);
    let sum_dx = x.last().zip(x.first()).map(|(l, f)| l - f).unwrap_or(0.0);
    if q < 1 || sum_dx <= 0.0 {
        return (0.0, 0.0);
    }
    let rate = (y[q] - y[0]) / sum_dx;
    if q < 2 {
        return (rate, 0.0);
    }
    let mut chi = 0.0;
    for k in 1..=q {
        let dx = x[k] - x[k - 1];
        if dx > 0.0 {
            let r = (y[k] - y[k - 1]) - rate * dx;
            chi += r * r / dx;
        }
    }
    let sigma2 = chi / (q - 1) as f64;
    (rate, student_t_quantile(0.5 + 0.5 * confidence, (q - 1) as f64) * (sigma2 / sum_dx).sqrt())
}

/// t statistic of the trend `c` of the per-impact rates `ρₖ = Δyₖ/Δxₖ` regressed on the
/// increments' mid-points with weights `Δxₖ` (module docs, step 3), the residual standard
/// deviation floored at `1e-9 ×` the mean `|ρ|`. `None` if degenerate.
fn trend_t(x: &[f64], y: &[f64]) -> Option<f64> {
    let q = x.len().saturating_sub(1);
    if q < 3 {
        return None;
    }
    let (mut sw, mut swt, mut swr) = (0.0, 0.0, 0.0);
    for k in 1..=q {
        let w = x[k] - x[k - 1];
        if w <= 0.0 {
            return None;
        }
        sw += w;
        swt += w * 0.5 * (x[k] + x[k - 1]);
        swr += y[k] - y[k - 1];
    }
    let (tm, rm) = (swt / sw, swr / sw);
    let (mut stt, mut str_) = (0.0, 0.0);
    for k in 1..=q {
        let w = x[k] - x[k - 1];
        let t = 0.5 * (x[k] + x[k - 1]) - tm;
        stt += w * t * t;
        str_ += w * t * ((y[k] - y[k - 1]) / w - rm);
    }
    if stt <= 0.0 {
        return None;
    }
    let c = str_ / stt;
    let mut chi = 0.0;
    let mut mean_abs = 0.0;
    for k in 1..=q {
        let w = x[k] - x[k - 1];
        let t = 0.5 * (x[k] + x[k - 1]) - tm;
        let rho = (y[k] - y[k - 1]) / w;
        chi += w * (rho - rm - c * t).powi(2);
        mean_abs += w * rho.abs();
    }
    let floor = 1e-9 * mean_abs / sw;
    // Weighted residual variance per unit weight, over the mean weight: the variance of one ρ.
    let s2 = (chi / (q - 2) as f64).max(floor * floor * sw / q as f64);
    let var_c = s2 / stt;
    if var_c.is_nan() || var_c <= 0.0 {
        return Some(0.0);
    }
    Some(c / var_c.sqrt())
}

/// The early-stop rule: a steady verdict whose interval half-width is at most `relative_ci`
/// times the rate, `steady ∧ (relative_ci = 0 ∨ ci95 ≤ relative_ci · rate)` (any consistent
/// units for the rate and its interval).
pub fn stops_early(steady: bool, rate: f64, ci95: f64, relative_ci: f64) -> bool {
    steady && (relative_ci <= 0.0 || ci95 <= relative_ci * rate)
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
        let (rate, ci95) = increment_rate(x, y, params.confidence);
        return SteadyEstimate { steady: false, rate, ci95, from_index: Some(0), n_points_used: n };
    }
    let sse: Vec<f64> = (0..=n - m_min).map(|b| line_sse(&x[..b], &y[..b]) + line_sse(&x[b..], &y[b..])).collect();
    let sse_min = sse.iter().copied().fold(f64::INFINITY, f64::min);
    let ym = y.iter().sum::<f64>() / n as f64;
    let sst: f64 = y.iter().map(|v| (v - ym).powi(2)).sum();
    let tol = 1e-12 * sst + 4.0 * f64::EPSILON * sse_min;
    let b_fit = sse.iter().position(|s| *s <= sse_min + tol).unwrap_or(0);
    let straight_from = |b: usize| match trend_t(&x[b..], &y[b..]) {
        Some(t) => t.abs() <= student_t_quantile(0.975, (n - b - 3) as f64),
        None => false,
    };
    // Onset refinement: move a curved start later, by at most a quarter of the points after b̂.
    let b_last = (b_fit + (n - b_fit) / 4).min(n - m_min);
    let b = (b_fit..=b_last).find(|b| straight_from(*b)).unwrap_or(b_fit);
    let straight = straight_from(b);
    let m = n - b;
    let (rate, ci95) = increment_rate(&x[b..], &y[b..], params.confidence);
    let significant = rate > 0.0 && rate - ci95 > 0.0;
    let enough = y[n - 1] - y[b] >= params.min_eroded;
    let pinned = n > m_min && b_fit == n - m_min;
    SteadyEstimate {
        steady: m >= m_min && significant && straight && enough && !pinned,
        rate,
        ci95,
        from_index: Some(b),
        n_points_used: m,
    }
}

/// Quantile `t(p, ν)` of the Student t distribution (`P(T ≤ t) = p`), `0 < p < 1`, `ν > 0`:
/// statrs' inverse (`t = ±√(ν(1 − y)/y)` with `y = I⁻¹_{2 min(p, 1−p)}(ν/2, ½)`, the inverse
/// regularised incomplete beta function, AS 64 with Newton steps). Returns NaN for arguments
/// outside those ranges.
pub fn student_t_quantile(p: f64, dof: f64) -> f64 {
    match t_distribution(p, dof) {
        Some(t) => t.inverse_cdf(p),
        None => f64::NAN,
    }
}

/// Student t cumulative distribution `P(T ≤ t) = 1 − ½ I_{ν/(ν+t²)}(ν/2, ½)` for `t ≥ 0`
/// (statrs), symmetric for `t < 0`; NaN for `ν ≤ 0`.
pub fn student_t_cdf(t: f64, dof: f64) -> f64 {
    match t_distribution(0.5, dof) {
        Some(d) => d.cdf(t),
        None => f64::NAN,
    }
}

/// The standard Student t distribution with `dof` degrees of freedom, when `0 < p < 1` and
/// `dof > 0` (statrs asserts on probabilities outside [0, 1]).
fn t_distribution(p: f64, dof: f64) -> Option<statrs::distribution::StudentsT> {
    if !(p > 0.0 && p < 1.0 && dof > 0.0 && dof.is_finite()) {
        return None;
    }
    statrs::distribution::StudentsT::new(0.0, 1.0, dof).ok()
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
        // Closed form for two degrees of freedom: t = (2p − 1) √(2 / (4p(1 − p))).
        for p in [0.6_f64, 0.9, 0.975, 0.995] {
            let exact = (2.0 * p - 1.0) * (2.0 / (4.0 * p * (1.0 - p))).sqrt();
            let t = student_t_quantile(p, 2.0);
            assert!((t - exact).abs() < 1e-12 * exact, "t({p}, 2) = {t:e}, exact {exact:e}");
        }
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

    /// `n` impacts of `dm` erodent each; zero loss for `k` impacts, then `slope` kg/kg with
    /// independent per-impact scatter of standard deviation `sigma` (kg) — a random walk with
    /// drift, as whole-particle removal produces.
    fn kinked_curve(n: usize, k: usize, slope: f64, sigma: f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let dm = 4.2e-6;
        let x: Vec<f64> = (1..=n).map(|i| i as f64 * dm).collect();
        let mut y = vec![0.0; n];
        for i in k..n {
            y[i] = y[i - 1] + (slope * dm + sigma * gauss(&mut rng)).max(0.0);
        }
        (x, y)
    }

    #[test]
    fn slope_and_onset_of_a_kinked_curve_are_recovered_with_coverage() {
        let (n, k, slope) = (40usize, 12usize, 2.0e-3);
        let sigma = 0.3 * slope * 4.2e-6; // 30 % scatter of each impact's loss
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
            // se = 0.3 slope/√27 → ci95 ≈ 0.12 slope.
            assert!(e.ci95 > 0.05 * slope && e.ci95 < 0.2 * slope, "seed {seed}: ci95 {:.3e}", e.ci95);
        }
        assert!(covered >= 45, "95 % intervals cover the true slope in {covered}/{seeds} seeds, expected ≥ 45");
        assert!(steady >= 42, "steady in {steady}/{seeds} seeds, expected ≥ 42 (5 % trend test)");
        assert!(onset_ok >= 45, "onset within ±2 of impact {k} in {onset_ok}/{seeds} seeds");
    }

    #[test]
    fn the_interval_of_a_random_walk_is_wider_than_a_least_squares_fit_claims() {
        // The reason for the increment-based interval: on cumulative random-walk data the OLS
        // interval covers the true slope far less often than 95 %.
        let (n, k, slope) = (40usize, 10usize, 2.0e-3);
        let sigma = 1.0 * slope * 4.2e-6;
        let (mut ours, mut ols) = (0, 0);
        for seed in 0..200 {
            let (x, y) = kinked_curve(n, k, slope, sigma, 1000 + seed);
            let e = detect_steady(&x, &y, &SteadyParams::default());
            let b = e.from_index.unwrap();
            let (xs, ys) = (&x[b..], &y[b..]);
            let m = n - b;
            let (slope_ols, xm, _) = ols_slope(xs, ys);
            let sxx: f64 = xs.iter().map(|v| (v - xm).powi(2)).sum();
            let ci_ols = student_t_quantile(0.975, (m - 2) as f64) * (line_sse(xs, ys) / (m - 2) as f64 / sxx).sqrt();
            // The clamp at zero loss biases the mean increment up; compare with its true mean.
            let truth = mean_clamped_increment(slope * 4.2e-6, sigma) / 4.2e-6;
            ours += usize::from((e.rate - truth).abs() <= e.ci95);
            ols += usize::from((slope_ols - truth).abs() <= ci_ols);
        }
        assert!(ours >= 180, "increment interval covers in {ours}/200, expected ≈ 190");
        assert!(ols < 160, "the OLS interval covered in {ols}/200 — then the correction is not needed");
    }

    #[test]
    fn a_higher_confidence_level_widens_the_interval_by_the_t_quantile_ratio() {
        let (x, y) = kinked_curve(40, 12, 2.0e-3, 0.3 * 2.0e-3 * 4.2e-6, 7);
        let e95 = detect_steady(&x, &y, &SteadyParams::default());
        let e99 = detect_steady(&x, &y, &SteadyParams { confidence: 0.99, ..Default::default() });
        assert_eq!((e95.from_index, e95.rate.to_bits()), (e99.from_index, e99.rate.to_bits()));
        let q = (e95.n_points_used - 1) as f64;
        let want = student_t_quantile(0.995, q - 1.0) / student_t_quantile(0.975, q - 1.0);
        assert!((e99.ci95 / e95.ci95 - want).abs() < 1e-12, "{} vs {want}", e99.ci95 / e95.ci95);
    }

    /// E[max(μ + σZ, 0)] for standard normal Z: μΦ(μ/σ) + σφ(μ/σ).
    fn mean_clamped_increment(mu: f64, sigma: f64) -> f64 {
        let z = mu / sigma;
        let phi = (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt();
        // Φ(z) from the t distribution with many degrees of freedom (≈ normal to 1e-6).
        mu * student_t_cdf(z, 1e7) + sigma * phi
    }

    #[test]
    fn quadratic_incubation_then_line_is_steady_after_the_bend() {
        // Loss per impact growing linearly up to impact k (y ∝ x²), then constant, with 10 %
        // per-impact scatter.
        let (n, k) = (50usize, 15usize);
        let dm = 4.2e-6;
        let slope = 1.5e-3;
        let mut hits = 0;
        for seed in 0..20 {
            let mut rng = ChaCha8Rng::seed_from_u64(100 + seed);
            let x: Vec<f64> = (1..=n).map(|i| i as f64 * dm).collect();
            let mut y = vec![0.0; n];
            for i in 1..n {
                let mean = slope * dm * (i as f64 / k as f64).min(1.0);
                y[i] = y[i - 1] + mean * (1.0 + 0.1 * gauss(&mut rng));
            }
            let e = detect_steady(&x, &y, &SteadyParams::default());
            let b = e.from_index.unwrap();
            // The two-line fit breaks inside the bend, and a 5 % trend test over ~40 noisy
            // increments does not see the last third of the ramp: measured onsets 9–12 (loss
            // per impact there ≥ 60 % of the steady value), rates 1–6 % low. Asserted: the
            // onset lies in the upper half of the ramp and not beyond the bend's end + 5.
            assert!(b >= k / 2 && b <= k + 5, "seed {seed}: onset {b}, bend at impact {k}");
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
    fn an_accelerating_curve_whose_fit_takes_the_shortest_tail_is_not_yet_steady() {
        // The validation run's curve after 59 impacts (eroded mass per impact in finest-particle
        // masses, 4428 kg/m³ · (5.3 µm)³, rounded to 0.001): the best two-segment fit puts
        // the break at the latest position allowed (59 − 20), impact after impact, because the
        // loss per impact is still growing. A trend test over 20 heavy-tailed increments does
        // not see it, and the rate passes its significance test by 2 %.
        let particle = 4428.0 * 5.3e-6f64.powi(3);
        let per_impact: [f64; 59] = [
            0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
            0.0, 0.0, -0.005, 0.0, 0.0, 0.001, 0.0, 0.0, 0.0, 0.001, 0.213, 0.855, 0.347, 0.078, 0.0, 0.0, 1.119, 0.0,
            0.0, 0.0, -0.015, 1.906, 0.0, 0.0, 0.0, 7.522, 0.001, 0.017, 0.01, 0.14, 0.543, 0.021, 0.063, 5.591, 0.001,
            0.0, 8.083, 0.739,
        ];
        let x: Vec<f64> = (1..=59).map(|k| k as f64 * 1.623e-9).collect();
        let y: Vec<f64> = per_impact
            .iter()
            .scan(0.0, |acc, d| {
                *acc += d * particle;
                Some(*acc)
            })
            .collect();
        let params = SteadyParams { min_points: 20, min_eroded: 10.0 * particle, ..Default::default() };
        let e = detect_steady(&x, &y, &params);
        assert_eq!(e.from_index, Some(39), "{e:?}");
        assert!(e.rate - e.ci95 > 0.0, "the rate alone would pass: {e:?}");
        assert!(!e.steady, "a break pinned at the latest allowed impact is no steady state: {e:?}");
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
        let strict =
            detect_steady(&x, &y, &SteadyParams { min_points: 6, min_eroded: 10.0 * particle, ..Default::default() });
        assert!(!strict.steady, "{strict:?}");
        // One event among zeros is not significant with the increment interval either.
        let loose = detect_steady(&x, &y, &SteadyParams { min_points: 6, min_eroded: 0.0, ..Default::default() });
        assert!(!loose.steady, "{loose:?}");
        // Round-off-sized hand-overs at every impact are a perfect line: only the mass rule
        // stops them.
        let creep: Vec<f64> = (0..29).map(|k| k as f64 * 1e-16).collect();
        let loose = detect_steady(&x, &creep, &SteadyParams { min_points: 6, min_eroded: 0.0, ..Default::default() });
        let strict = detect_steady(
            &x,
            &creep,
            &SteadyParams { min_points: 6, min_eroded: 10.0 * particle, ..Default::default() },
        );
        assert!(!strict.steady, "{strict:?}");
        // The same rule does not hide real erosion: 2 particles per impact from impact 10 on.
        let y2: Vec<f64> = (0..29).map(|k| if k < 10 { 0.0 } else { (k - 9) as f64 * 2.0 * particle }).collect();
        let real =
            detect_steady(&x, &y2, &SteadyParams { min_points: 6, min_eroded: 10.0 * particle, ..Default::default() });
        assert!(real.steady, "{real:?}");
        assert!(loose.steady, "without the mass rule the creeping curve passes every other check: {loose:?}");
    }
}
