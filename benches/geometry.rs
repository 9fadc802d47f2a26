//! Neighbour search and exact interaction vectors per particle (criterion).
//!
//! `cargo bench --bench geometry`; RAYON_NUM_THREADS=1 for per-core figures.
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use fvpm::geometry::Geometry;
use fvpm::math::Vec3;
use fvpm::neighbours::NeighbourSearch;

fn lattice(n: usize, dx: f64) -> Vec<Vec3> {
    let mut x = Vec::with_capacity(n * n * n);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                // Tiny deterministic jitter breaks the lattice's exact coincidences, as in a run.
                let e = 1e-3 * ((i * 7 + j * 13 + k * 29) % 17) as f64 / 17.0;
                x.push(Vec3::new(i as f64 + e, j as f64 - e, k as f64 + 0.5 * e) * dx);
            }
        }
    }
    x
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("geometry");
    group.sample_size(10);
    for &n in &[22usize, 46] {
        for &kappa in &[1.05f64, 1.2] {
            let x = lattice(n, 1.0);
            let h = vec![kappa; x.len()];
            let w = vec![1.0; x.len()];
            let np = x.len();
            group.throughput(Throughput::Elements(np as u64));
            let label = format!("n{np}_kappa{kappa}");
            group.bench_with_input(BenchmarkId::new("neighbours_build", &label), &(), |b, _| {
                b.iter(|| {
                    let mut ns = NeighbourSearch::new(0.1);
                    ns.update(&x, &h);
                    ns.exact().index.len()
                })
            });
            let mut ns = NeighbourSearch::new(0.1);
            ns.update(&x, &h);
            let nb = ns.exact().clone();
            let mut g = Geometry::default();
            group.bench_with_input(BenchmarkId::new("interaction_vectors", &label), &(), |b, _| {
                b.iter(|| {
                    g.compute(&x, &h, &w, &nb, None);
                    g.boundary_area[0]
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
