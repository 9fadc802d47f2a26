//! Hertz contact inside the body (Johnson, *Contact Mechanics*, §3.4; method.md §6.4): the stress
//! field of a normal elastic impact at its peak force against the closed form of the quasi-static
//! contact with the same force.
//!
//! With `a = (3FR/4E*)^{1/3}` and `p₀ = 3F/(2πa²)` from the measured peak force F, on the axis
//! `σ_z/p₀ = −(1 + z²/a²)⁻¹` and `σ_r/p₀ = −(1 + ν)[1 − (z/a) arctan(a/z)] + ½(1 + z²/a²)⁻¹`; on
//! the surface the radial stress at `r = a` is the tensile maximum `(1 − 2ν)p₀/3`, and outside
//! the contact the surface carries no normal traction. The impact is the one of
//! tests/verification_hertz.rs (2 mm SiC sphere at 10 m/s, Ti-6Al-4V with its yield out of
//! reach; the peak force is within 3 % of Hertz's there) at five finest spacings per contact
//! radius. Particles are compared at their reference (initial) centres, the coordinates of the
//! linear theory. A particle's stress is its own value, located at its centre: the top layer's
//! centres lie Δx/2 = 0.1 a below the surface.
mod common;
use common::hertz::{hertz_case, HertzSetup};
use common::run_impacts;
use fvpm::math::Vec3;
use std::collections::HashMap;

/// The finest particles' reference centres, and their Cauchy stresses at the step of the
/// largest contact force.
#[derive(Default)]
struct PeakStress {
    reference: HashMap<u64, Vec3>,
    spacing: f64,
    f_peak: f64,
    /// (reference centre, σ as [xx, yy, zz, xy, yz, xz] Pa) of the finest particles at the peak.
    at_peak: Vec<(Vec3, [f64; 6])>,
}

impl fvpm::run::RunObserver for PeakStress {
    fn on_start(&mut self, sim: &fvpm::run::Simulation) -> Result<(), fvpm::error::FvpmError> {
        let p = &sim.state.world.particles;
        self.spacing = p.spacing.iter().copied().fold(f64::INFINITY, f64::min);
        for i in 0..p.len() {
            if p.spacing[i] <= self.spacing * (1.0 + 1e-9) {
                self.reference.insert(p.id[i], p.position[i]);
            }
        }
        Ok(())
    }

    fn on_step(
        &mut self,
        sim: &fvpm::run::Simulation,
        info: &fvpm::solver::StepInfo,
    ) -> Result<(), fvpm::error::FvpmError> {
        let f = info.contact_force.norm();
        if info.contacts == 0 || f <= self.f_peak {
            return Ok(());
        }
        self.f_peak = f;
        self.at_peak.clear();
        let p = &sim.state.world.particles;
        for i in 0..p.len() {
            if let Some(x0) = self.reference.get(&p.id[i]) {
                self.at_peak.push((*x0, p.stress_dev[i].with_pressure(p.pressure[i]).0));
            }
        }
        Ok(())
    }
}

/// Johnson's σ_z/p₀ and σ_r/p₀ on the axis at depth z (contact radius a, Poisson ratio ν).
fn axis_closed_form(z: f64, a: f64, nu: f64) -> (f64, f64) {
    let q = 1.0 / (1.0 + z * z / (a * a));
    (-q, -(1.0 + nu) * (1.0 - (z / a) * (a / z).atan()) + 0.5 * q)
}

/// Radial stress `e_r·σ·e_r` of a Voigt stress at horizontal direction (x, y).
fn radial(s: &[f64; 6], x: f64, y: f64) -> f64 {
    let r = x.hypot(y);
    let (c, sn) = (x / r, y / r);
    s[0] * c * c + s[1] * sn * sn + 2.0 * s[3] * c * sn
}

struct Measured {
    dx: f64,
    a: f64,
    p0: f64,
    /// (depth z/a, σ_z/p₀ measured, closed form, σ_r/p₀ measured, closed form) per layer on the axis.
    axis: Vec<(f64, f64, f64, f64, f64)>,
    /// Mean σ_r/p₀ of the top layer at r = a ± Δx/2, and the closed form (1 − 2ν)/3.
    edge_radial: (f64, f64),
    /// Largest |σ_z|/p₀ of the top layer between r = 1.3a and 2a (free surface).
    free_normal: f64,
}

fn measure(per_radius: f64, levels: u32, name: &str) -> (Measured, f64, f64) {
    let setup = HertzSetup { per_radius, levels, ..HertzSetup::default() };
    let (case, th) = hertz_case(&setup);
    let mut probe = PeakStress::default();
    run_impacts(case, name, &mut probe);
    let (a, p0) = th.contact_at(probe.f_peak);
    let dx = probe.spacing;
    let nu = th.poisson;
    // The lattice columns nearest the axis (the sphere lands on x = y = 0).
    let r_min = probe.at_peak.iter().map(|(x, _)| x.x.hypot(x.y)).fold(f64::INFINITY, f64::min);
    let mut layers: Vec<(f64, Vec<[f64; 6]>, Vec<f64>)> = Vec::new();
    for (x, s) in &probe.at_peak {
        let r = x.x.hypot(x.y);
        if r > r_min + 0.01 * dx {
            continue;
        }
        let z = -x.z;
        let sr = if r > 0.0 { radial(s, x.x, x.y) } else { s[0] };
        match layers.iter_mut().find(|(d, _, _)| (d - z).abs() < 0.01 * dx) {
            Some(l) => {
                l.1.push(*s);
                l.2.push(sr);
            }
            None => layers.push((z, vec![*s], vec![sr])),
        }
    }
    layers.sort_by(|l, m| l.0.total_cmp(&m.0));
    let axis: Vec<_> = layers
        .iter()
        .filter(|l| l.0 < 1.5 * a)
        .map(|(z, s, sr)| {
            let n = s.len() as f64;
            let szz = s.iter().map(|v| v[2]).sum::<f64>() / n / p0;
            let srr = sr.iter().sum::<f64>() / n / p0;
            let (cz, cr) = axis_closed_form(*z, a, nu);
            (z / a, szz, cz, srr, cr)
        })
        .collect();
    let top: Vec<&(Vec3, [f64; 6])> = probe.at_peak.iter().filter(|(x, _)| -x.z < dx).collect();
    let edge: Vec<f64> = top
        .iter()
        .filter(|(x, _)| (x.x.hypot(x.y) - a).abs() <= 0.5 * dx)
        .map(|(x, s)| radial(s, x.x, x.y) / p0)
        .collect();
    let edge_radial = (edge.iter().sum::<f64>() / edge.len() as f64, (1.0 - 2.0 * nu) / 3.0);
    let free_normal = top
        .iter()
        .filter(|(x, _)| {
            let r = x.x.hypot(x.y);
            r > 1.3 * a && r < 2.0 * a
        })
        .map(|(_, s)| s[2].abs() / p0)
        .fold(0.0, f64::max);
    let m = Measured { dx, a, p0, axis, edge_radial, free_normal };
    eprintln!(
        "hertz subsurface a/Δx = {per_radius}, {levels} levels: Δx = {:.3e} m, F = {:.2} N (Hertz {:.2}), a = {:.4e} m ({:.2} Δx), p0 = {:.4e} Pa",
        m.dx,
        probe.f_peak,
        th.fmax,
        m.a,
        m.a / m.dx,
        m.p0
    );
    for (z, szz, cz, srr, cr) in &m.axis {
        eprintln!("  z/a = {z:.3}: σz/p0 {szz:+.4} (Johnson {cz:+.4}), σr/p0 {srr:+.4} (Johnson {cr:+.4})");
    }
    eprintln!(
        "  top layer at r = a: σr/p0 {:+.4} (surface value (1−2ν)/3 = {:+.4}, {} particles); free surface 1.3–2 a: max |σz|/p0 {:.4}",
        m.edge_radial.0,
        m.edge_radial.1,
        edge.len(),
        m.free_normal
    );
    (m, probe.f_peak, th.fmax)
}

/// The measured figures of the test below (a/Δx = 5, five levels, peak force −1.2 % from
/// Hertz's), measured 2026-12-25 at 27dceec, with a/Δx = 3 and 4 (four levels) beside them:
///
/// | a/Δx | top layer z/a | σ_z/p₀ there (Johnson) | σ_r/p₀ there (Johnson) | top layer σ_r/p₀ at r = a (surface (1 − 2ν)/3) | worst |Δσ_z|/p₀ below it |
/// | --- | --- | --- | --- | --- | --- |
/// | 3 | 0.167 | −0.668 (−0.973) | −0.320 (−0.516) | −0.112 (+0.127) | 0.051 |
/// | 4 | 0.125 | −0.670 (−0.985) | −0.342 (−0.581) | −0.087 (+0.127) | 0.046 |
/// | 5 | 0.100 | −0.687 (−0.990) | −0.357 (−0.622) | −0.059 (+0.127) | 0.047 |
///
/// Below the top layer the field is Johnson's to ≤ 0.05 p₀ at every resolution. The top layer
/// carries two thirds of the pressure under the contact and a compressive instead of the tensile
/// radial stress at its edge, and that error does not fall with Δx: the contact acts as forces at
/// the top particles' centres and their upper faces carry no traction (issue "An erosion rate
/// that belongs to the material", item 2). The top layer is therefore reported here, not
/// asserted.
#[test]
#[cfg_attr(
    not(feature = "slow-tests"),
    ignore = "second tier: scripts/test runs it (cargo test --features slow-tests)"
)]
fn hertz_stresses_below_the_top_layer_follow_johnsons_closed_form() {
    let (m, f_peak, f_hertz) = measure(5.0, 5, "hertz-subsurface");
    let rel_f = (f_peak - f_hertz) / f_hertz;
    eprintln!("VERIFY name=hertz_subsurface.peak_force measured={f_peak:e} expected={f_hertz:e} tolerance=0.03 unit=N cmp=rel_lt test=hertz_stresses_below_the_top_layer_follow_johnsons_closed_form");
    assert!(
        rel_f.abs() < 0.03,
        "peak force {f_peak:.2} N against Hertz {f_hertz:.2} N ({rel_f:+.4}); the closed form needs the half-space's"
    );
    assert!(m.axis.len() >= 6, "layers on the axis within 1.5 a: {}", m.axis.len());
    let (z0, szz0, cz0, srr0, cr0) = m.axis[0];
    eprintln!("VERIFY name=hertz_subsurface.top_layer_sigma_z measured={szz0:e} expected={cz0:e} tolerance=0 unit=p0 cmp=info test=hertz_stresses_below_the_top_layer_follow_johnsons_closed_form");
    eprintln!("VERIFY name=hertz_subsurface.top_layer_sigma_r measured={srr0:e} expected={cr0:e} tolerance=0 unit=p0 cmp=info test=hertz_stresses_below_the_top_layer_follow_johnsons_closed_form");
    eprintln!(
        "VERIFY name=hertz_subsurface.edge_radial measured={:e} expected={:e} tolerance=0 unit=p0 cmp=info test=hertz_stresses_below_the_top_layer_follow_johnsons_closed_form",
        m.edge_radial.0, m.edge_radial.1
    );
    assert!(z0 < 0.11, "the top layer's centre at z = {z0:.3} a");
    // Below the top layer: Johnson's σ_z to 0.06 p₀ and σ_r to 0.03 p₀ (measured ≤ 0.047 and
    // ≤ 0.014 p₀; the second layer's σ_z, 0.3 a deep, is the largest difference).
    let worst_z = m.axis[1..].iter().map(|l| (l.1 - l.2).abs()).fold(0.0, f64::max);
    let worst_r = m.axis[1..].iter().map(|l| (l.3 - l.4).abs()).fold(0.0, f64::max);
    eprintln!("VERIFY name=hertz_subsurface.axis_sigma_z measured={worst_z:e} expected=0 tolerance=0.06 unit=p0 cmp=abs_lt test=hertz_stresses_below_the_top_layer_follow_johnsons_closed_form");
    eprintln!("VERIFY name=hertz_subsurface.axis_sigma_r measured={worst_r:e} expected=0 tolerance=0.03 unit=p0 cmp=abs_lt test=hertz_stresses_below_the_top_layer_follow_johnsons_closed_form");
    assert!(
        worst_z < 0.06,
        "σ_z on the axis below the top layer differs from Johnson's by {worst_z:.4} p0 (tolerance 0.06)"
    );
    assert!(
        worst_r < 0.03,
        "σ_r on the axis below the top layer differs from Johnson's by {worst_r:.4} p0 (tolerance 0.03)"
    );
    // Outside the contact the top layer carries almost no normal stress (measured 0.011 p₀).
    eprintln!("VERIFY name=hertz_subsurface.free_surface_sigma_z measured={:e} expected=0 tolerance=0.03 unit=p0 cmp=abs_lt test=hertz_stresses_below_the_top_layer_follow_johnsons_closed_form", m.free_normal);
    assert!(m.free_normal < 0.03, "top layer |σ_z| between 1.3 a and 2 a: {:.4} p0 (tolerance 0.03)", m.free_normal);
}
