//! One normal elastic impact of a rigid sphere against Hertz theory, through the real impact
//! loop: the set-up (resolution and block in contact radii) and what it measured
//! (tests/verification_hertz.rs, tests/verification_hertz_convergence.rs).
use super::{run_impacts, ti64, ContactProbe};
use fvpm::material::ModelName;

/// One Hertz impact's numerical set-up: resolution and block, in units of the Hertz contact
/// radius `a` and of the finest spacing.
#[derive(Clone, Debug)]
pub struct HertzSetup {
    /// Finest spacings per contact radius, a/Δx₀.
    pub per_radius: f64,
    pub levels: u32,
    pub buffer_layers: u32,
    /// Finest-box depth and width in contact radii.
    pub fine_depth_radii: f64,
    pub fine_width_radii: f64,
    pub penalty: f64,
    pub fixed_layers: u32,
    /// Multi-rate stepping of the levels (`numerics.multirate`).
    pub multirate: bool,
}

impl Default for HertzSetup {
    fn default() -> Self {
        HertzSetup {
            per_radius: 4.0,
            levels: 3,
            buffer_layers: 6,
            fine_depth_radii: 1.5,
            fine_width_radii: 3.0,
            penalty: 100.0,
            fixed_layers: 1,
            multirate: false,
        }
    }
}

/// What one impact measured against Hertz.
#[derive(Debug)]
pub struct HertzResult {
    pub particles: usize,
    pub steps: usize,
    /// Block depth (to the bottom of its cells) in contact radii.
    pub depth_radii: f64,
    pub t_c: f64,
    pub tc_hertz: f64,
    pub f_peak: f64,
    pub f_hertz: f64,
    pub restitution: f64,
    /// Surface offset δ₀ (m): the mean over the loading between 20 % and 95 % of the peak force
    /// of δ_H(F) − δ, Hertz's approach at the measured force minus the measured approach
    /// (sphere travel since its first contact step).
    pub offset: f64,
    pub dx: f64,
}

impl HertzResult {
    /// δ₀ in finest spacings.
    pub fn offset_in_dx(&self) -> f64 {
        self.offset / self.dx
    }
    pub fn rel_t(&self) -> f64 {
        (self.t_c - self.tc_hertz) / self.tc_hertz
    }
    pub fn rel_f(&self) -> f64 {
        (self.f_peak - self.f_hertz) / self.f_hertz
    }
}

/// Mean of δ_H(F) − δ over the loading steps with 0.2 F_max < F < 0.95 F_max, from the contact
/// history (time, sphere z, force): δ is the sphere's travel since the first contact step and
/// δ_H(F) = (F/K)^{2/3} Hertz's approach at that force, `k_hertz` = K = (4/3) E* √R.
fn surface_offset(history: &[(f64, f64, f64)], k_hertz: f64) -> f64 {
    let Some(&(_, z0, _)) = history.first() else { return f64::NAN };
    let (peak_at, f_max) =
        history.iter().enumerate().fold((0, 0.0f64), |m, (k, h)| if h.2 > m.1 { (k, h.2) } else { m });
    let (sum, n) = history[..=peak_at]
        .iter()
        .filter(|h| h.2 > 0.2 * f_max && h.2 < 0.95 * f_max)
        .fold((0.0, 0usize), |(s, n), &(_, z, f)| (s + (f / k_hertz).powf(2.0 / 3.0) - (z0 - z), n + 1));
    if n == 0 {
        f64::NAN
    } else {
        sum / n as f64
    }
}

/// Hertz's figures for the impact of [`hertz_case`] (rigid sphere, E* = E/(1 − ν²)).
#[derive(Clone, Copy, Debug)]
pub struct HertzTheory {
    /// Sphere radius R (m).
    pub radius: f64,
    /// E* (Pa) and ν of the target.
    pub e_star: f64,
    pub poisson: f64,
    /// Contact radius at the peak (m), contact time (s), peak force (N), peak approach (m).
    pub a: f64,
    pub tc: f64,
    pub fmax: f64,
    pub dmax: f64,
}

impl HertzTheory {
    /// Contact radius a = (3FR/4E*)^{1/3} (m) and peak pressure p₀ = 3F/(2πa²) (Pa) at force F.
    pub fn contact_at(&self, force: f64) -> (f64, f64) {
        let a = (3.0 * force * self.radius / (4.0 * self.e_star)).cbrt();
        (a, 3.0 * force / (2.0 * std::f64::consts::PI * a * a))
    }
}

/// The case of one normal elastic impact (a 2 mm SiC sphere at 10 m/s on Ti-6Al-4V whose yield
/// is out of reach) at the set-up's resolution, and Hertz's figures for it.
pub fn hertz_case(s: &HertzSetup) -> (fvpm::case::ResolvedCase, HertzTheory) {
    let mat = ti64(ModelName::LinearHardening, "[linear-hardening]\na = 1.0e13\n");
    let (rs, rho_s, v0) = (1.0e-3, 3100.0, 10.0);
    let e_star = mat.elastic.youngs_modulus / (1.0 - mat.elastic.poisson_ratio.powi(2));
    let m = rho_s * 4.0 / 3.0 * std::f64::consts::PI * rs * rs * rs;
    let dmax = (15.0 * m * v0 * v0 / (16.0 * e_star * rs.sqrt())).powf(0.4);
    let a = (rs * dmax).sqrt();
    let tc = 2.87 * (m * m / (rs * e_star * e_star * v0)).powf(0.2);
    let fmax = 4.0 / 3.0 * e_star * rs.sqrt() * dmax.powf(1.5);
    let dx = a / s.per_radius;
    // The finest box holds a few contact radii, so it is narrower than the crater allowance the
    // case check asks of erosion runs (half a sphere diameter): it is set after parsing.
    let text = format!(
        "[target]\nmodel = \"linear-hardening\"\nfinest_spacing = {dx:e}\nlevels = {levels}\nfine_width = 1.0e-3\n\
         fine_depth = {fd:e}\nbuffer_layers = {buf}\nfixed_layers = {fixed}\n\
         [erodent]\ndiameter = {d:e}\ndensity = {rho_s:e}\nvelocity = {v0:e}\nangle_deg = 90.0\nfriction = 0.0\n\
         impacts = 1\nspot_diameter = 0.0\nstart_gap = {gap:e}\n\
         [numerics]\npenalty_factor = {pen:e}\nmax_impact_time = 2.0e-5\nrelaxation_time = 0.0\nmultirate = {mr}\n\
         [material.linear-hardening]\na = 1.0e13\n",
        levels = s.levels,
        buf = s.buffer_layers,
        fixed = s.fixed_layers,
        fd = s.fine_depth_radii * a,
        d = 2.0 * rs,
        gap = 0.02 * dmax,
        pen = s.penalty,
        mr = s.multirate,
    );
    let mut case = fvpm::case::parse_case_str(&text, "hertz.toml").expect("case");
    case.target.fine_width = s.fine_width_radii * a;
    let theory = HertzTheory { radius: rs, e_star, poisson: mat.elastic.poisson_ratio, a, tc, fmax, dmax };
    (case, theory)
}

pub fn hertz_impact(s: &HertzSetup, name: &str) -> HertzResult {
    let (case, th) = hertz_case(s);
    let (rs, e_star, tc, fmax, a) = (th.radius, th.e_star, th.tc, th.fmax, th.a);
    let dx = case.target.finest_spacing;
    let spec = fvpm::run::setup::target_spec(&case);
    let depth = spec.boxes().depth.last().copied().expect("levels");
    let mut probe = ContactProbe { history: Some(Vec::new()), ..Default::default() };
    let (recs, n) = run_impacts(case, name, &mut probe);
    let history = probe.history.take().unwrap_or_default();
    let offset = surface_offset(&history, 4.0 / 3.0 * e_star * rs.sqrt());
    let rec = &recs[0];
    let t_c = probe.t_off - probe.t_on.expect("contact happened");
    // The loop's own record of the impact agrees with the per-step history.
    assert!((rec.contact_time_s - t_c).abs() <= 2.0 * rec.contact_time_s / probe.steps as f64);
    assert!((rec.max_normal_force_n - probe.f_peak).abs() <= 1e-3 * probe.f_peak);
    let r = HertzResult {
        particles: n,
        steps: probe.steps,
        depth_radii: depth / a,
        t_c,
        tc_hertz: tc,
        f_peak: probe.f_peak,
        f_hertz: fmax,
        restitution: rec.restitution,
        offset,
        dx,
    };
    eprintln!(
        "hertz {s:?}: {} particles, depth {:.1} a, {} steps; t_c {:.4e} vs {:.4e} ({:+.4}); F_max {:.2} vs {:.2} N ({:+.4}); e = {:.4}; surface offset {:.3e} m = {:.4} Δx",
        r.particles, r.depth_radii, r.steps, r.t_c, r.tc_hertz, r.rel_t(), r.f_peak, r.f_hertz, r.rel_f(), r.restitution,
        r.offset, r.offset_in_dx()
    );
    r
}
