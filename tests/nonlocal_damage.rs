//! Removal with a length (solver::nonlocal_damage): the bell-weighted, body-normalised average
//! of the damage, and the nonlocal removal rule in the solver.
mod common;
use common::*;
use fvpm::material::ModelName;
use fvpm::math::Vec3;
use fvpm::solver::nonlocal_damage::{bell_weight, BallGrid, Contributor, NonlocalScratch};
use fvpm::solver::{DamageRegularisation, SolverParams};

/// Contributors on a cubic lattice of spacing `dx` filling `[-w, w]² × [-depth, 0]` (the top
/// surface at z = 0, centres half a spacing inside), damage `d(z_bottom, z_top)` per cell.
fn half_space(dx: f64, w: f64, depth: f64, d: impl Fn(f64, f64) -> f64) -> Vec<Contributor> {
    let nx = (2.0 * w / dx).round() as i64;
    let nz = (depth / dx).round() as i64;
    let mut out = Vec::new();
    for k in 0..nz {
        let (zt, zb) = (-(k as f64) * dx, -((k + 1) as f64) * dx);
        for j in 0..nx {
            for i in 0..nx {
                let x = Vec3::new(-w + (i as f64 + 0.5) * dx, -w + (j as f64 + 0.5) * dx, 0.5 * (zt + zb));
                out.push(Contributor { x, volume: dx * dx * dx, damage: d(zb, zt) });
            }
        }
    }
    out
}

fn grid_of(length: f64, items: &[Contributor]) -> BallGrid {
    let mut lo = items[0].x;
    let mut hi = items[0].x;
    for c in items {
        lo = lo.inf(&c.x);
        hi = hi.sup(&c.x);
    }
    let mut g = BallGrid::default();
    g.reset(length, lo, hi);
    for c in items {
        g.add(*c);
    }
    g.finish();
    g
}

/// Deterministic pseudo-random numbers in [0, 1) (a 64-bit LCG; the test needs no crate).
fn lcg(state: &mut u64) -> f64 {
    *state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

#[test]
fn bell_weight_is_one_at_the_centre_and_vanishes_with_its_slope_at_the_length() {
    let l = 1.0e-5;
    assert_eq!(bell_weight(0.0, l), 1.0);
    assert_eq!(bell_weight(l * l, l), 0.0);
    assert_eq!(bell_weight(2.0 * l * l, l), 0.0);
    let r = 0.5 * l;
    assert!((bell_weight(r * r, l) - 0.5625).abs() < 1e-15, "(1 − 1/4)² = 0.5625");
}

#[test]
fn a_uniform_damage_field_averages_to_itself_inside_at_the_free_surface_and_at_a_corner() {
    let (dx, l) = (2.0e-6, 7.0e-6);
    let items = half_space(dx, 20.0e-6, 20.0e-6, |_, _| 0.7);
    let g = grid_of(l, &items);
    // Interior, on the free surface, at the block's top corner (a ball mostly outside the body).
    for q in
        [Vec3::new(0.0, 0.0, -10.0e-6), Vec3::new(0.3e-6, -0.2e-6, -1.0e-6), Vec3::new(-19.0e-6, -19.0e-6, -1.0e-6)]
    {
        let (d, hot) = g.average(&q).expect("the ball holds material");
        assert!((d - 0.7).abs() <= 1e-14, "D̄ at {q:?} = {d} against 0.7 (round-off)");
        assert!(!hot);
    }
    // No material in the ball: no average.
    assert!(g.average(&Vec3::new(0.0, 0.0, 20.0e-6)).is_none());
}

#[test]
fn the_average_never_exceeds_the_local_maximum_in_its_ball_and_flags_a_damage_of_one() {
    let (dx, l) = (2.0e-6, 6.0e-6);
    let mut seed = 12345u64;
    let mut items = half_space(dx, 12.0e-6, 12.0e-6, |_, _| 0.0);
    for c in items.iter_mut() {
        c.damage = 1.5 * lcg(&mut seed).powi(3);
        c.volume *= 0.5 + lcg(&mut seed);
    }
    let g = grid_of(l, &items);
    let mut checked = 0;
    for _ in 0..300 {
        let q =
            Vec3::new(24.0e-6 * (lcg(&mut seed) - 0.5), 24.0e-6 * (lcg(&mut seed) - 0.5), -12.0e-6 * lcg(&mut seed));
        let in_ball: Vec<f64> = items.iter().filter(|c| (c.x - q).norm() < l).map(|c| c.damage).collect();
        let Some((d, hot)) = g.average(&q) else { continue };
        let (lo, hi) = in_ball.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
        assert!(d <= hi * (1.0 + 1e-14) && d >= lo * (1.0 - 1e-14), "D̄ = {d} outside [{lo}, {hi}] at {q:?}");
        assert_eq!(hot, hi >= 1.0, "the D ≥ 1 flag at {q:?}");
        checked += 1;
    }
    assert!(checked > 250);
}

/// `∫ α D dV / ∫ α dV` over the half space z < 0 for `D = exp(z/λ)` at a point on the axis,
/// by a midpoint rule in cylindrical coordinates (n × n cells over the ball's section).
fn continuum_average(q_z: f64, l: f64, lambda: f64, n: usize) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    let h = 2.0 * l / n as f64;
    for a in 0..n {
        let z = q_z - l + (a as f64 + 0.5) * h;
        if z >= 0.0 {
            continue;
        }
        for b in 0..n / 2 {
            let rho = (b as f64 + 0.5) * h;
            let r2 = rho * rho + (z - q_z) * (z - q_z);
            let w = bell_weight(r2, l) * rho; // 2π and h² cancel in the ratio
            num += w * (z / lambda).exp();
            den += w;
        }
    }
    num / den
}

#[test]
fn a_hot_layer_thinner_than_the_length_averages_alike_at_spacings_of_a_half_a_third_and_a_quarter_of_it() {
    // Damage decaying with depth as exp(z/λ), λ = ℓ/4: the plastic layer of an impact, thinner
    // than ℓ and, at Δx = ℓ/2, than a particle. Each particle carries its cell's mean of the field
    // (a finite-volume particle's value), so what is tested is the average, not how a particle
    // samples the field. The lattice sum is a one-point rule of α·D per particle: at Δx = ℓ/2 the
    // half ball under a surface point holds about 17 particles, and the product of the weight and
    // a field that changes sevenfold across one particle is integrated to 8–13 %; the error falls
    // at second order. Measured worst over the three query depths: 13.2, 6.2 and 3.6 % at
    // ℓ/2, ℓ/3, ℓ/4; the bounds below are those figures rounded up (15, 7, 4 %), and the spread
    // between ℓ/3 and ℓ/4 must stay within 4 %. Hence the docs' advice Δx ≤ ℓ/3.
    let l = 12.0e-6;
    let lambda = l / 4.0;
    let mean = |zb: f64, zt: f64| lambda * ((zt / lambda).exp() - (zb / lambda).exp()) / (zt - zb);
    for qz in [0.0, -0.25 * l, -0.5 * l] {
        let exact = continuum_average(qz, l, lambda, 2000);
        let mut values = Vec::new();
        for (m, bound) in [(2.0, 0.15), (3.0, 0.07), (4.0, 0.04)] {
            let dx = l / m;
            let items = half_space(dx, 2.0 * l, 2.0 * l, mean);
            let g = grid_of(l, &items);
            // On the axis, which the lattice is symmetric about.
            let (d, _) = g.average(&Vec3::new(0.0, 0.0, qz)).unwrap();
            let rel = (d - exact).abs() / exact;
            println!("hot layer λ = ℓ/4, Δx = ℓ/{m}, depth {:.2} ℓ: D̄ = {d:.5} against the continuum {exact:.5} ({:.2} %, bound {:.0} %)", qz.abs() / l, 100.0 * rel, 100.0 * bound);
            assert!(
                rel <= bound,
                "Δx = ℓ/{m}, z = {qz:e}: D̄ = {d:.5} against the continuum {exact:.5} ({:.2} %)",
                100.0 * rel
            );
            values.push(d);
        }
        let spread = (values[1] - values[2]).abs() / values[2];
        assert!(spread <= 0.04, "z = {qz:e}: D̄ at ℓ/3 and ℓ/4 = {values:?} differ by {:.2} %", 100.0 * spread);
    }
}

fn nonlocal_params(length: f64) -> SolverParams {
    SolverParams {
        gravity: Vec3::zeros(),
        damage_regularisation: DamageRegularisation::Nonlocal { length },
        ..SolverParams::exact_geometry()
    }
}

/// The top-surface particle nearest `(x, y)` of a block of spacing `dx` and top row `z`.
fn nearest(w: &fvpm::solver::World, at: Vec3) -> usize {
    (0..w.particles.len())
        .min_by(|&a, &b| (w.particles.position[a] - at).norm().total_cmp(&(w.particles.position[b] - at).norm()))
        .unwrap()
}

#[test]
fn under_the_nonlocal_rule_a_lone_particle_past_one_stays_and_a_damaged_patch_goes_without_healing_its_neighbours() {
    let mat = ti64(ModelName::JohnsonCook, "");
    let c = contact_for(&mat, 1.0, 0.0);
    let dx = 5.0e-6;
    let l = 2.0 * dx;
    let p = block_on_fixed_base(10, 10, 6, dx);
    let (mut w, mut s) = setup(p, mat, nonlocal_params(l), c);
    let top = w.particles.position.iter().map(|x| x.z).fold(f64::MIN, f64::max);
    let lone = nearest(&w, Vec3::new(4.5 * dx, 4.5 * dx, top));
    let centre = w.particles.position[lone];
    // One particle far past 1 among undamaged ones: its average is far below 1, it stays.
    w.particles.plastic[lone].damage = 3.0;
    let dt = s.stable_dt(&w);
    let info = s.step(&mut w, dt).expect("step");
    assert_eq!(info.removed, 0, "a lone particle at D = 3 is not removed by the nonlocal rule");
    // A patch of the top two layers within 1.5 Δx of the centre at D = 1.6: the patch's centre
    // averages above 1 and goes, with its local and nonlocal damage in the failure record.
    let patch: Vec<usize> = (0..w.particles.len())
        .filter(|&i| {
            let x = w.particles.position[i];
            (x - centre).xy().norm() < 1.5 * dx && x.z > top - 1.5 * dx
        })
        .collect();
    for &i in &patch {
        w.particles.plastic[i].damage = 1.6;
    }
    let mut before = NonlocalScratch::default();
    assert!(before.evaluate(l, &w.particles, &w.failures), "the patch's centre averages ≥ 1");
    let ids_before: Vec<u64> = w.particles.id.clone();
    let dbar_before = before.nonlocal.clone();
    let n0 = w.particles.len();
    let dt = s.stable_dt(&w);
    let info = s.step(&mut w, dt).expect("step");
    assert!(info.removed >= 1, "the patch's centre is removed");
    assert_eq!(w.particles.len(), n0 - info.removed as usize);
    for f in &w.failures {
        let (d, dbar) = (f.damage.unwrap(), f.nonlocal_damage.expect("a nonlocal removal records D̄"));
        assert!(dbar >= 1.0 && d >= dbar - 1e-12, "record D = {d}, D̄ = {dbar}");
        let v = f.volume.expect("the removed material volume");
        assert!(v > 0.5 * dx.powi(3) && v < 1.5 * dx.powi(3), "material volume {v:e}");
    }
    // No healing: every survivor's average is what it was before the removal (nothing moved),
    // to round-off; the removed particles still count.
    let mut after = NonlocalScratch::default();
    after.evaluate(l, &w.particles, &w.failures);
    let mut compared = 0;
    for (k, id) in w.particles.id.iter().enumerate() {
        let j = ids_before.iter().position(|x| x == id).unwrap();
        let (b, a) = (dbar_before[j], after.nonlocal[k]);
        if b.is_finite() && a.is_finite() {
            assert!((a - b).abs() <= 1e-6 * b.max(1e-3), "particle {id}: D̄ {b} before, {a} after the removal");
            compared += 1;
        } else {
            assert_eq!(
                b.is_finite(),
                a.is_finite(),
                "particle {id}: evaluated before ({b}) but not after ({a}), or the reverse"
            );
        }
    }
    assert!(compared >= 8, "the removal's neighbours were compared ({compared})");
}

#[test]
fn the_local_rule_removes_the_lone_particle_the_nonlocal_rule_keeps() {
    let mat = ti64(ModelName::JohnsonCook, "");
    let c = contact_for(&mat, 1.0, 0.0);
    let dx = 5.0e-6;
    let p = block_on_fixed_base(6, 6, 4, dx);
    let local = SolverParams { gravity: Vec3::zeros(), ..SolverParams::exact_geometry() };
    let (mut w, mut s) = setup(p, mat, local, c);
    let top = w.particles.position.iter().map(|x| x.z).fold(f64::MIN, f64::max);
    let i = nearest(&w, Vec3::new(2.5 * dx, 2.5 * dx, top));
    w.particles.plastic[i].damage = 3.0;
    let dt = s.stable_dt(&w);
    assert_eq!(s.step(&mut w, dt).expect("step").removed, 1);
    let f = &w.failures[0];
    assert_eq!(f.damage, Some(3.0));
    assert_eq!(f.nonlocal_damage, None, "the local rule records no D̄");
}
