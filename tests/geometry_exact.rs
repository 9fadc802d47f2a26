//! Exact interaction vectors, closure and volumes of spherical top-hat kernels.
use fvpm::geometry::Geometry;
use fvpm::math::Vec3;
use fvpm::neighbours::{brute_force, NeighbourCsr};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

fn geometry_of(x: &[Vec3], h: &[f64]) -> (Geometry, NeighbourCsr) {
    let nb = brute_force::pairs_within(x, h, 0.0);
    let w = vec![1.0; x.len()];
    let mut g = Geometry::default();
    g.compute(x, h, &w, &nb, None);
    (g, nb)
}

#[test]
fn two_equal_spheres_give_beta_pi_rho_squared() {
    let (h, d) = (1.3, 1.1);
    let x = vec![Vec3::new(0.2, -0.1, 0.3), Vec3::new(0.2 + d * 0.6, -0.1 + d * 0.8, 0.3)];
    let (g, nb) = geometry_of(&x, &[h, h]);
    let rho2 = h * h - 0.25 * d * d;
    let expect = (x[1] - x[0]) / d * (PI * rho2);
    let b = g.beta(&nb, 0);
    let rel = (b - expect).norm() / expect.norm();
    eprintln!("VERIFY name=geometry.two_sphere_beta measured={rel:e} expected=0 tolerance=1e-14 unit=– cmp=lt test=two_equal_spheres_give_beta_pi_rho_squared");
    assert!(rel < 1e-14, "beta_12 = {b:?}, expected pi rho^2 e12 = {expect:?}, rel err {rel:e} > 1e-14");
}

#[test]
fn isolated_sphere_volume_is_ball_volume() {
    let (g, nb) = geometry_of(&[Vec3::zeros()], &[2.0]);
    let mut v = Vec::new();
    g.volumes_into(&[Vec3::zeros()], &[2.0], &nb, &mut v);
    let expect = 4.0 / 3.0 * PI * 8.0;
    eprintln!("VERIFY name=geometry.ball_volume measured={:e} expected={expect:e} tolerance=1e-13 unit=L³ cmp=rel_lt test=isolated_sphere_volume_is_ball_volume", v[0]);
    assert!((v[0] - expect).abs() < 1e-13 * expect, "V = {}, expected {expect}", v[0]);
}

#[test]
fn two_spheres_volumes_sum_to_union_volume() {
    // Union of two unequal balls: |B1| + |B2| − lens volume.
    let (r1, r2, d) = (1.0f64, 0.7f64, 1.2f64);
    let x = vec![Vec3::zeros(), Vec3::new(0.3, 0.4, 0.75f64.sqrt()) * d];
    let dd = (x[1] - x[0]).norm();
    assert!((dd - d).abs() < 1e-12);
    let (g, nb) = geometry_of(&x, &[r1, r2]);
    let mut v = Vec::new();
    g.volumes_into(&x, &[r1, r2], &nb, &mut v);
    let lens = PI
        * (r1 + r2 - d).powi(2)
        * (d * d + 2.0 * d * r2 - 3.0 * r2 * r2 + 2.0 * d * r1 + 6.0 * r1 * r2 - 3.0 * r1 * r1)
        / (12.0 * d);
    let union = 4.0 / 3.0 * PI * (r1.powi(3) + r2.powi(3)) - lens;
    let sum = v[0] + v[1];
    eprintln!("VERIFY name=geometry.two_sphere_volume_sum measured={sum:e} expected={union:e} tolerance=1e-13 unit=L³ cmp=rel_lt test=two_spheres_volumes_sum_to_union_volume");
    assert!((sum - union).abs() < 1e-13 * union, "sum V = {sum}, union = {union}");
    let uv = g.union_volume(&x, &[r1, r2]);
    assert!((uv - union).abs() < 1e-13 * union, "free-surface union volume = {uv}, expected {union}");
    // With w = 1 the lens is shared equally: V_i = |B_i| − lens/2.
    let v1 = 4.0 / 3.0 * PI * r1.powi(3) - 0.5 * lens;
    assert!((v[0] - v1).abs() < 1e-13 * v1, "V_1 = {}, expected {v1}", v[0]);
}

fn random_cloud(n: usize, seed: u64) -> (Vec<Vec3>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let x: Vec<Vec3> =
        (0..n).map(|_| Vec3::new(rng.random::<f64>(), rng.random::<f64>(), rng.random::<f64>()) * 3.0).collect();
    let h: Vec<f64> = (0..n).map(|_| 0.5 + 0.5 * rng.random::<f64>()).collect();
    (x, h)
}

#[test]
fn closure_holds_to_round_off_on_random_cloud_with_unequal_radii() {
    let (x, h) = random_cloud(150, 7);
    let (g, nb) = geometry_of(&x, &h);
    let worst = (0..x.len()).map(|i| g.closure_residual(&nb, i)).fold(0.0, f64::max);
    eprintln!("VERIFY name=geometry.closure_random_cloud measured={worst:e} expected=0 tolerance=1e-12 unit=– cmp=le test=closure_holds_to_round_off_on_random_cloud_with_unequal_radii");
    assert!(worst <= 1e-12, "max closure residual {worst:e} > 1e-12");
}

#[test]
fn volumes_sum_to_union_volume_on_random_cloud() {
    let (x, h) = random_cloud(150, 11);
    let (g, nb) = geometry_of(&x, &h);
    let mut v = Vec::new();
    g.volumes_into(&x, &h, &nb, &mut v);
    let sum: f64 = v.iter().sum();
    let uv = g.union_volume(&x, &h);
    eprintln!("VERIFY name=geometry.volume_sum_random_cloud measured={sum:e} expected={uv:e} tolerance=1e-11 unit=L³ cmp=rel_lt test=volumes_sum_to_union_volume_on_random_cloud");
    assert!((sum - uv).abs() < 1e-11 * uv, "sum V = {sum}, union (free surface) = {uv}");
    assert!(v.iter().all(|&vi| vi > 0.0));
}
