//! Interaction vectors on lattices and on the multi-resolution target.
use fvpm::geometry::Geometry;
use fvpm::math::{Mat3, Vec3};
use fvpm::neighbours::{brute_force, kdtree, NeighbourSearch};
use fvpm::particles::lattice::TargetSpec;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn lattice(n: usize, dx: f64, jitter: f64, seed: u64) -> Vec<Vec3> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut x = Vec::new();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let mut p = Vec3::new(i as f64, j as f64, k as f64) * dx;
                if jitter > 0.0 {
                    p += Vec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5)
                        * (2.0 * jitter * dx);
                }
                x.push(p);
            }
        }
    }
    x
}

fn solve(x: &[Vec3], h: &[f64]) -> (Geometry, fvpm::neighbours::NeighbourCsr, Vec<f64>) {
    let mut ns = NeighbourSearch::new(0.0);
    ns.update(x, h);
    let nb = ns.exact().clone();
    let mut g = Geometry::default();
    g.compute(x, h, &vec![1.0; x.len()], &nb, None);
    let mut v = Vec::new();
    g.volumes_into(x, h, &nb, &mut v);
    (g, nb, v)
}

#[test]
fn moment_matrix_is_identity_on_regular_lattice() {
    let dx = 1.0e-5;
    for kappa in [1.05, 1.2] {
        let n = 9;
        let x = lattice(n, dx, 0.0, 0);
        let h = vec![kappa * dx; x.len()];
        let (g, nb, v) = solve(&x, &h);
        let c = (n / 2) * n * n + (n / 2) * n + n / 2;
        let m = g.moment_matrix(&x, &v, &nb, c);
        let err = (m - Mat3::identity()).abs().max();
        eprintln!("VERIFY name=geometry.moment_matrix_kappa_{kappa} measured={err:e} expected=0 tolerance=1e-12 unit=– cmp=lt test=moment_matrix_is_identity_on_regular_lattice");
        eprintln!("VERIFY name=geometry.lattice_volume_kappa_{kappa} measured={:e} expected={:e} tolerance=1e-12 unit=m³ cmp=rel_lt test=moment_matrix_is_identity_on_regular_lattice", v[c], dx * dx * dx);
        assert!(err < 1e-12, "kappa {kappa}: |M - I|_max = {err:e} > 1e-12");
        // An interior particle of a regular lattice has volume dx^3 (exact, by symmetry).
        assert!(
            (v[c] - dx * dx * dx).abs() < 1e-12 * dx * dx * dx,
            "kappa {kappa}: V = {:e}, dx^3 = {:e}",
            v[c],
            dx * dx * dx
        );
    }
}

#[test]
fn closure_holds_on_jittered_lattice() {
    let dx = 5.3e-6;
    let x = lattice(8, dx, 0.1, 3);
    let h = vec![1.05 * dx; x.len()];
    let (g, nb, _) = solve(&x, &h);
    let worst = (0..x.len()).map(|i| g.closure_residual(&nb, i)).fold(0.0, f64::max);
    eprintln!("VERIFY name=geometry.closure_jittered_lattice measured={worst:e} expected=0 tolerance=1e-12 unit=– cmp=le test=closure_holds_on_jittered_lattice");
    assert!(worst <= 1e-12, "max closure residual {worst:e} > 1e-12");
}

fn small_target() -> TargetSpec {
    TargetSpec {
        finest_spacing: 1.0e-5,
        levels: 3,
        kappa: 1.05,
        fine_width: 8.0e-5,
        fine_depth: 4.0e-5,
        buffer_layers: 2,
        fixed_layers: 1,
        damping_layers: 1,
    }
}

#[test]
fn default_three_level_target_has_closure_no_interior_holes_and_exact_volume_sum() {
    let spec = small_target();
    let p = spec.build();
    assert_eq!(p.len(), spec.count_per_level().iter().sum::<usize>());
    let (g, nb, v) = solve(&p.position, &p.support_radius);
    let worst = (0..p.len()).map(|i| g.closure_residual(&nb, i)).fold(0.0, f64::max);
    eprintln!("VERIFY name=geometry.target_closure measured={worst:e} expected=0 tolerance=1e-12 unit=– cmp=le test=default_three_level_target_has_closure_no_interior_holes_and_exact_volume_sum");
    assert!(worst <= 1e-12, "max closure residual {worst:e} > 1e-12 over {} particles", p.len());
    // Interior: the support does not reach the block faces.
    let b = spec.boxes();
    let (hw, d) = (*b.half_width.last().unwrap(), *b.depth.last().unwrap());
    let mut holes = 0;
    for i in 0..p.len() {
        let x = p.position[i];
        let h = p.support_radius[i];
        let interior = x.x.abs() + h < hw && x.y.abs() + h < hw && x.z + h < 0.0 && -x.z + h < d;
        let mag: f64 = nb.range(i).map(|s| g.beta(&nb, s).norm()).sum();
        if interior && g.boundary_vector[i].norm() > 1e-12 * mag {
            holes += 1;
        }
    }
    eprintln!("VERIFY name=geometry.target_interior_holes measured={holes} expected=0 tolerance=0 unit=particles cmp=le test=default_three_level_target_has_closure_no_interior_holes_and_exact_volume_sum");
    assert_eq!(holes, 0, "interior particles with a boundary vector (coverage holes)");
    let sum: f64 = v.iter().sum();
    let union = g.union_volume(&p.position, &p.support_radius);
    eprintln!("VERIFY name=geometry.target_volume_sum measured={sum:e} expected={union:e} tolerance=1e-11 unit=m³ cmp=rel_le test=default_three_level_target_has_closure_no_interior_holes_and_exact_volume_sum");
    assert!((sum - union).abs() <= 1e-11 * union, "sum V = {sum:e}, union volume {union:e}");
    // The union contains the block (every ball covers its cell) and lies inside the block
    // grown by the largest protrusion h − Δx/2 of a ball beyond its cell's face.
    let block = spec.block_volume();
    let grow = p.support_radius.iter().zip(&p.spacing).map(|(h, dx)| h - 0.5 * dx).fold(0.0, f64::max);
    let outer = (2.0 * (hw + grow)).powi(2) * (d + 2.0 * grow);
    assert!(union > block && union < outer, "union {union:e} outside ({block:e}, {outer:e})");
    // Volumes stay close to the cell volume dx^3 across level interfaces (w = 1 weighting).
    #[allow(clippy::needless_range_loop)]
    for i in 0..p.len() {
        let r = v[i] / p.spacing[i].powi(3);
        let x = p.position[i];
        let h = p.support_radius[i];
        let interior = x.x.abs() + h < hw && x.y.abs() + h < hw && x.z + h < 0.0 && -x.z + h < d;
        if interior {
            assert!(r > 0.5 && r < 1.6, "V/dx^3 = {r} at particle {i}, level {}", p.level[i]);
        }
    }
}

#[test]
fn neighbour_search_equals_brute_force_and_kdtree_on_lattices_and_interfaces() {
    let spec = small_target();
    let p = spec.build();
    let mut cases: Vec<(Vec<Vec3>, Vec<f64>)> = vec![(p.position.clone(), p.support_radius.clone())];
    let dx = 1.0;
    for (jit, seed) in [(0.0, 0), (0.2, 1), (0.45, 2)] {
        let x = lattice(7, dx, jit, seed);
        let h = vec![1.05 * dx; x.len()];
        cases.push((x, h));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for _ in 0..5 {
        let n = 300;
        let x: Vec<Vec3> = (0..n).map(|_| Vec3::new(rng.random(), rng.random(), rng.random()) * 5.0).collect();
        let h: Vec<f64> = (0..n).map(|_| 0.2 + 0.8 * rng.random::<f64>()).collect();
        cases.push((x, h));
    }
    for (c, (x, h)) in cases.iter().enumerate() {
        for skin in [0.0, 0.05 * h[0]] {
            let bf = brute_force::pairs_within(x, h, skin);
            let kd = kdtree::pairs_within(x, h, skin);
            let mut grid = fvpm::neighbours::cell_list::CellList::default();
            grid.build(x, h, skin);
            let mut out = Default::default();
            let mut counts = Vec::new();
            grid.pairs_within_into(x, h, skin, &mut counts, &mut out);
            assert_eq!(out, bf, "case {c}, skin {skin}: cell list differs from brute force");
            assert_eq!(kd, bf, "case {c}, skin {skin}: kd-tree differs from brute force");
            assert!(out.is_symmetric());
        }
    }
}

#[test]
fn skin_reuse_gives_the_same_exact_pairs_as_a_fresh_build() {
    let dx = 1.0;
    let x0 = lattice(7, dx, 0.1, 5);
    let h = vec![1.05 * dx; x0.len()];
    let mut ns = NeighbourSearch::new(0.2 * dx);
    ns.update(&x0, &h);
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let mut x = x0.clone();
    let mut filtered = 0;
    for _ in 0..20 {
        for p in x.iter_mut() {
            *p += Vec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5) * 0.02;
        }
        if ns.update(&x, &h) == fvpm::neighbours::RebuildKind::Filtered {
            filtered += 1;
        }
        assert_eq!(*ns.exact(), brute_force::pairs_within(&x, &h, 0.0));
    }
    assert!(filtered > 0 && ns.rebuilds > 1, "filtered {filtered}, rebuilds {}", ns.rebuilds);
}

#[test]
fn exact_list_follows_pairs_crossing_the_support_while_the_rest_stays_quiet() {
    // The exact list between rebuilds is decided from the rows of the particles that moved
    // more than half their smallest gap to the support criterion since the last filter; the
    // others cannot have flipped a pair. One particle walks in steps of 10⁻³ dx through the
    // pair thresholds of its neighbours while a few far particles jitter by 10⁻⁴ dx: after every
    // update the list equals brute force, and it is rewritten exactly when brute force changed.
    let dx = 1.0;
    let x0 = lattice(7, dx, 0.1, 9);
    let h = vec![1.05 * dx; x0.len()];
    let mut ns = NeighbourSearch::new(0.5 * dx);
    ns.update(&x0, &h);
    let mut x = x0.clone();
    let walker = x.len() / 2;
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    let (mut flips, mut previous) = (0, brute_force::pairs_within(&x, &h, 0.0));
    for step in 0..200 {
        x[walker] += Vec3::new(1.0, 0.6, 0.3).normalize() * 1e-3 * dx;
        for k in [0, 5, 17] {
            x[k] += Vec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, 0.0) * 1e-4 * dx;
        }
        let generation = ns.exact_generation();
        let kind = ns.update(&x, &h);
        let bf = brute_force::pairs_within(&x, &h, 0.0);
        assert_eq!(*ns.exact(), bf, "step {step}");
        if kind == fvpm::neighbours::RebuildKind::Filtered {
            assert_eq!(ns.exact_generation() != generation, bf != previous, "step {step}: rewritten iff changed");
        }
        flips += (bf != previous) as usize;
        previous = bf;
    }
    assert!(flips >= 2 && ns.rebuilds == 1, "flips {flips}, rebuilds {}", ns.rebuilds);
}

#[test]
fn gamma_agrees_with_monte_carlo_surface_quadrature() {
    // Γ_ij = −∫_{∂B_j ∩ B_i} w_i w_j /(σ⁻σ⁺) n_j dS by Monte Carlo on sphere j (w = 1).
    let dx = 1.0;
    let x = lattice(4, dx, 0.2, 8);
    let h: Vec<f64> = (0..x.len()).map(|i| (1.0 + 0.15 * ((i * 7) % 5) as f64) * dx).collect();
    let (g, nb, _) = solve(&x, &h);
    let j = 21;
    let nsamp = 400_000;
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut mc = vec![Vec3::zeros(); nb.range(j).len()];
    for _ in 0..nsamp {
        // Uniform direction.
        let z: f64 = 2.0 * rng.random::<f64>() - 1.0;
        let phi: f64 = 2.0 * std::f64::consts::PI * rng.random::<f64>();
        let r = (1.0 - z * z).sqrt();
        let n = Vec3::new(r * phi.cos(), r * phi.sin(), z);
        let p = x[j] + n * h[j];
        let mut sp = 0.0;
        for s in nb.range(j) {
            let k = nb.index[s] as usize;
            if (p - x[k]).norm() < h[k] {
                sp += 1.0;
            }
        }
        for (q, s) in nb.range(j).enumerate() {
            let k = nb.index[s] as usize;
            if (p - x[k]).norm() < h[k] {
                mc[q] -= n / ((sp + 1.0) * sp);
            }
        }
    }
    let area = 4.0 * std::f64::consts::PI * h[j] * h[j];
    let scale = area / nsamp as f64;
    let mut worst = 0.0f64;
    for (q, s) in nb.range(j).enumerate() {
        let exact = g.gamma_on[s];
        let est = mc[q] * scale;
        // MC standard error per component ≲ area·0.5/√N (integrand magnitude ≤ 1/2).
        let err = (exact - est).abs().max() / (area * 0.5 / (nsamp as f64).sqrt());
        worst = worst.max(err);
    }
    eprintln!("VERIFY name=geometry.gamma_vs_monte_carlo measured={worst:e} expected=0 tolerance=5 unit=std.errors cmp=lt test=gamma_agrees_with_monte_carlo_surface_quadrature");
    assert!(worst < 5.0, "arc-method Γ differs from Monte Carlo by {worst:.2} standard errors (> 5)");
}

#[test]
fn volume_rate_matches_finite_difference_of_exact_volumes() {
    let dx = 1.0;
    let x0 = lattice(6, dx, 0.15, 4);
    let h = vec![1.1 * dx; x0.len()];
    // Smooth random velocity field plus particle noise.
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let a = Mat3::from_fn(|_, _| rng.random::<f64>() - 0.5);
    let xdot: Vec<Vec3> = x0
        .iter()
        .map(|p| {
            a * p + Vec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5) * 0.3
        })
        .collect();
    let (g, nb, _) = solve(&x0, &h);
    let mut rate = Vec::new();
    g.volume_rate_into(&xdot, &nb, &mut rate);
    let eps: f64 = std::env::var("FD_EPS").ok().and_then(|v| v.parse().ok()).unwrap_or(1e-6);
    let shifted = |s: f64| -> Vec<f64> {
        let x: Vec<Vec3> = x0.iter().zip(&xdot).map(|(p, u)| p + u * s).collect();
        solve(&x, &h).2
    };
    let vp = shifted(eps);
    let vm = shifted(-eps);
    let mut worst = 0.0f64;
    for i in 0..x0.len() {
        let fd = (vp[i] - vm[i]) / (2.0 * eps);
        worst = worst.max((fd - rate[i]).abs() / dx.powi(3));
    }
    // Central difference: O(eps²) truncation plus round-off ~1e-16/eps.
    eprintln!("VERIFY name=geometry.volume_rate_vs_fd measured={worst:e} expected=0 tolerance=1e-7 unit=– cmp=lt test=volume_rate_matches_finite_difference_of_exact_volumes");
    assert!(worst < 1e-7, "max |dV/dt − FD| / dx³ = {worst:e}");
}
