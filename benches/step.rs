//! Full solver step on targets of ≈5×10³, 2.5×10⁴ and 10⁵ particles during an impact
//! (criterion), with the particles in lattice order and along the Morton curve (the order
//! `fvpm run` uses, `particles::ordering`).
//!
//! `cargo bench --bench step`; `RAYON_NUM_THREADS=1` for per-core figures; `FVPM_BENCH_SIZES`
//! (e.g. `5e3,1e5`) picks sizes. Each sample advances 20 steps of a 100 µm SiC sphere hitting
//! a Johnson–Cook Ti-6Al-4V target at 55 m/s, 45°, with the geometry amortisation's tolerance
//! pinned at 0.002 (the default until the thirteenth session; today's is 0.005) so that the
//! figures of BENCHMARKS.md compare across sessions; stage times come from `Solver::times`
//! (printed once per case).
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use fvpm::contact::{hertz, ContactParams, RigidSphere};
use fvpm::material::{library, ModelName};
use fvpm::math::Vec3;
use fvpm::particles::lattice::TargetSpec;
use fvpm::solver::{Solver, SolverParams, World};

fn setup(dx: f64, width: f64, depth: f64, morton: bool) -> (World, Solver) {
    let text = library::embedded_material("ti-6al-4v").expect("material");
    let mat = library::load_material_str(text, "ti-6al-4v.toml", ModelName::JohnsonCook, &toml::Table::new())
        .expect("material");
    let spec = TargetSpec {
        finest_spacing: dx,
        levels: 2,
        kappa: 1.05,
        fine_width: width,
        fine_depth: depth,
        buffer_layers: 4,
        fixed_layers: 1,
        damping_layers: 2,
    };
    let contact = ContactParams {
        penalty_factor: 100.0,
        effective_modulus: hertz::effective_modulus(mat.elastic.youngs_modulus, mat.elastic.poisson_ratio, None),
        friction: 0.5,
        tangential_stiffness_ratio: fvpm::contact::friction::mindlin_stiffness_ratio(mat.elastic.poisson_ratio),
        rotation: false,
    };
    let params = SolverParams { geometry_tolerance: 0.002, ..Default::default() };
    let mut world = World { particles: spec.build(), ..Default::default() };
    if morton {
        fvpm::particles::ordering::sort_along_curve(&mut world.particles, &mut Vec::new());
    }
    let mut solver = Solver::new(params, mat, contact, &mut world);
    let top = world
        .particles
        .position
        .iter()
        .zip(&world.particles.support_radius)
        .map(|(x, h)| x.z + h)
        .fold(f64::MIN, f64::max);
    let a = 45f64.to_radians();
    let mut s = RigidSphere::new(Vec3::new(0.0, 0.0, top + 50e-6 - 0.5e-6), 100e-6, 3100.0);
    s.velocity = Vec3::new(a.cos(), 0.0, -a.sin()) * 55.0;
    world.erodents = vec![fvpm::solver::Erodent::new(0, s)];
    // Into the contact phase before measuring.
    for _ in 0..100 {
        let dt = solver.stable_dt(&world);
        solver.step(&mut world, dt).expect("step");
    }
    (world, solver)
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("step");
    group.sample_size(10);
    let sizes = std::env::var("FVPM_BENCH_SIZES").unwrap_or_else(|_| "5e3,2.5e4,1e5".into());
    for (label, dx, width, depth) in
        [("5e3", 6.0e-6, 1.2e-4, 4.8e-5), ("2.5e4", 4.5e-6, 1.5e-4, 5.4e-5), ("1e5", 3.0e-6, 1.8e-4, 6.0e-5)]
    {
        if !sizes.split(',').any(|s| s == label) {
            continue;
        }
        for (order, morton) in [("lattice", false), ("morton", true)] {
            let (mut w, mut s) = setup(dx, width, depth, morton);
            let n = w.particles.len();
            group.throughput(Throughput::Elements(20 * n as u64));
            s.times = Default::default();
            let id = BenchmarkId::new(format!("impact_20_steps_{order}"), format!("{label}_{n}"));
            group.bench_with_input(id, &(), |b, _| {
                b.iter(|| {
                    for _ in 0..20 {
                        let dt = s.stable_dt(&w);
                        s.step(&mut w, dt).expect("step");
                    }
                })
            });
            eprintln!("{label} {order}: {n} particles, stage times {:?}", s.times);
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
