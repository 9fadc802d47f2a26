//! Error of the amortised geometry (re-evaluation only where a neighbourhood deformed more
//! than `tol · Δx`) against exact every-step geometry: closure residual and volume drift.
mod common;
use common::*;
use fvpm::geometry::Geometry;
use fvpm::material::ModelName;
use fvpm::math::{Mat3, Vec3};
use fvpm::solver::SolverParams;

#[test]
fn amortised_geometry_error_stays_below_its_tolerance() {
    let tol = 0.002;
    let mat = ti64(ModelName::JohnsonCook, "");
    let c = contact_for(&mat, 1.0, 0.0);
    let dx = 5.0e-6;
    let mut p = block(8, 8, 8, dx);
    // A strong smooth deformation (plastic at the centre) plus a shear wave.
    for i in 0..p.len() {
        let x = p.position[i] / (8.0 * dx);
        p.velocity[i] = Vec3::new((3.0 * x.y).sin(), (2.0 * x.z).cos() - 0.5, -(2.5 * x.x).sin()) * 30.0;
    }
    let params = SolverParams { gravity: Vec3::zeros(), geometry_tolerance: tol, ..Default::default() };
    let (mut w, mut s) = setup(p, mat, params, c);
    for _ in 0..300 {
        let dt = s.stable_dt(&w);
        s.step(&mut w, dt).expect("step");
    }
    let ratio = s.geometry_evaluation_ratio();
    // Exact geometry of the final configuration.
    let pt = &w.particles;
    let nb = s.neighbours.exact().clone();
    let mut g = Geometry::default();
    g.compute(&pt.position, &pt.support_radius, &vec![1.0; pt.len()], &nb, None);
    let mut v_exact = Vec::new();
    g.volumes_into(&pt.position, &pt.support_radius, &nb, &mut v_exact);
    let vol_err = (0..pt.len()).map(|i| ((pt.volume[i] - v_exact[i]) / v_exact[i]).abs()).fold(0.0, f64::max);
    let closure = (0..pt.len()).map(|i| s.geometry.closure_residual(&nb, i)).fold(0.0, f64::max);
    let maxdisp = pt.position.iter().zip(&pt.velocity).map(|(_, v)| v.norm()).fold(0.0, f64::max) * w.time / dx;
    eprintln!("amortised geometry: tol {tol}, evaluations {ratio:.3}, travel {maxdisp:.2} dx");
    eprintln!("VERIFY name=amortised_geometry.volume_error measured={vol_err:e} expected=0 tolerance={tol} unit=– cmp=abs_lt test=amortised_geometry_error_stays_below_its_tolerance");
    eprintln!("VERIFY name=amortised_geometry.closure_residual measured={closure:e} expected=0 tolerance={tol} unit=– cmp=abs_lt test=amortised_geometry_error_stays_below_its_tolerance");
    assert!(maxdisp > 0.05, "the test must deform the block: max travel {maxdisp} dx");
    assert!(ratio < 0.9, "amortisation did not skip work: {ratio}");
    assert!(vol_err < tol, "volume drift {vol_err:e} ≥ tolerance {tol}");
    assert!(closure < tol, "closure residual of the amortised Γ {closure:e} ≥ tolerance {tol}");
}

/// The amortised refresh evaluates Γ, βᵇ and Aᵇ without the scalar twins
/// (`Geometry::compute_vectors`); those three must be bitwise what a full evaluation gives, on
/// a jittered block whose faces, edges and corners have free-surface arcs.
#[test]
fn vector_only_evaluation_gives_the_full_evaluations_gamma_and_free_surface_bitwise() {
    let dx = 5.0e-6;
    let mut p = block(6, 6, 6, dx);
    for i in 0..p.len() {
        let s = i as f64;
        p.position[i] += Vec3::new((1.7 * s).sin(), (2.3 * s).cos(), (0.9 * s).sin()) * (0.05 * dx);
    }
    let mut ns = fvpm::neighbours::NeighbourSearch::new(0.0);
    ns.update(&p.position, &p.support_radius);
    let nb = ns.exact();
    let w = vec![1.0; p.len()];
    let mut full = Geometry::default();
    full.compute(&p.position, &p.support_radius, &w, nb, None);
    let all: Vec<u32> = (0..p.len() as u32).collect();
    let mut vectors = Geometry::default();
    vectors.compute_vectors(&p.position, &p.support_radius, &w, nb, &all);
    let bits = |v: &[Vec3]| v.iter().flat_map(|x| [x.x.to_bits(), x.y.to_bits(), x.z.to_bits()]).collect::<Vec<_>>();
    assert_eq!(bits(&vectors.gamma_on), bits(&full.gamma_on), "Γ");
    assert_eq!(bits(&vectors.gamma_in), bits(&full.gamma_in), "Γ in row order");
    assert_eq!(bits(&vectors.boundary_vector), bits(&full.boundary_vector), "βᵇ");
    let area_bits = |g: &Geometry| g.boundary_area.iter().map(|a| a.to_bits()).collect::<Vec<_>>();
    assert_eq!(area_bits(&vectors), area_bits(&full), "Aᵇ");
    assert_eq!(vectors.arcs, full.arcs);
    // The test must see free-surface arcs and interior particles alike.
    let surface = full.boundary_area.iter().filter(|&&a| a > 0.0).count();
    assert!(surface > 0 && surface < p.len(), "{surface} of {} particles on the free surface", p.len());
}

/// The kinematics pass advances the amortised volumes by `Δt dVᵢ/dt` in the same loop over a
/// row's Γ (`kinematics::velocity_gradient_into` with `Some(Δt)`); volumes, gradients and
/// corrections must be bitwise those of the separate rate pass, update and gradient pass.
#[test]
fn fused_volume_update_in_the_kinematics_is_the_separate_rate_pass_bitwise() {
    let mat = ti64(ModelName::JohnsonCook, "");
    let c = contact_for(&mat, 1.0, 0.0);
    let dx = 5.0e-6;
    let mut p = block(6, 6, 6, dx);
    for i in 0..p.len() {
        let x = p.position[i] / (6.0 * dx);
        p.velocity[i] = Vec3::new((3.0 * x.y).sin(), (2.0 * x.z).cos() - 0.5, -(2.5 * x.x).sin()) * 30.0;
    }
    let params = SolverParams { gravity: Vec3::zeros(), geometry_tolerance: 0.002, ..Default::default() };
    let (mut w, mut s) = setup(p, mat, params, c);
    for _ in 0..20 {
        let dt = s.stable_dt(&w);
        s.step(&mut w, dt).expect("step");
    }
    let (pt, nb, g) = (&w.particles, s.neighbours.exact(), &s.geometry);
    let n = pt.len();
    let dt = s.stable_dt(&w);
    let mut rate = Vec::new();
    g.volume_rate_into(&pt.velocity, nb, &mut rate);
    let mut v_sep: Vec<f64> = (0..n).map(|i| pt.volume[i] + dt * rate[i]).collect();
    let (mut l_sep, mut m_sep) = (vec![Mat3::zeros(); n], vec![Mat3::zeros(); n]);
    let kin = fvpm::solver::kinematics::velocity_gradient_into;
    kin(g, nb, &pt.position, &pt.velocity, &mut v_sep, None, 0.05, &mut l_sep, &mut m_sep);
    let mut v_fused = pt.volume.clone();
    let (mut l_f, mut m_f) = (vec![Mat3::zeros(); n], vec![Mat3::zeros(); n]);
    kin(g, nb, &pt.position, &pt.velocity, &mut v_fused, Some(dt), 0.05, &mut l_f, &mut m_f);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let mbits =
        |v: &[Mat3]| v.iter().flat_map(|m| m.iter().map(|x| x.to_bits()).collect::<Vec<_>>()).collect::<Vec<_>>();
    assert!(rate.iter().any(|r| *r != 0.0), "the block must change volume");
    assert_eq!(bits(&v_fused), bits(&v_sep), "volumes");
    assert_eq!(mbits(&l_f), mbits(&l_sep), "velocity gradients");
    assert_eq!(mbits(&m_f), mbits(&m_sep), "corrections");
}
