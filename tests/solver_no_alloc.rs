//! The time step does not allocate: a counting global allocator watches steps of an impact (a
//! sphere in contact, plastic flow, amortised geometry, neighbour rebuilds) once the scratch
//! buffers have reached their working size.
mod common;
use common::*;
use fvpm::contact::RigidSphere;
use fvpm::material::ModelName;
use fvpm::math::Vec3;
use fvpm::solver::SolverParams;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// Counts heap allocations (alloc, alloc_zeroed, realloc) made on rayon worker threads while
/// `COUNTING` is set (the stepping thread is a pool worker; the test harness's threads are not).
struct Counting;

static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);
/// `FVPM_ALLOC_BACKTRACE=1` prints a backtrace of every counted allocation (to find it).
static DEBUG: AtomicBool = AtomicBool::new(false);

/// Counts one allocation of `layout` when counting is on and this is a rayon worker thread.
fn count(layout: &Layout) {
    if COUNTING.load(Ordering::Relaxed) && rayon::current_thread_index().is_some() {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // The backtrace allocates: counting is off while it is taken.
        if DEBUG.load(Ordering::Relaxed) && COUNTING.swap(false, Ordering::SeqCst) {
            eprintln!("ALLOC {} bytes\n{}", layout.size(), std::backtrace::Backtrace::force_capture());
            COUNTING.store(true, Ordering::SeqCst);
        }
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count(&layout);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count(&layout);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count(&layout);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The counter is global: the tests of this file take turns (libtest runs them on parallel
/// threads, whose allocations would otherwise be counted by the other test).
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Allocations made by `steps` steps after `warm` warm-up steps of a sphere pressing into a
/// block, and the number of neighbour rebuilds among the counted steps.
fn allocations_during_impact(tolerance: f64, warm: usize, steps: usize) -> (u64, usize) {
    let mat = ti64(ModelName::JohnsonCook, "");
    let dx = 5.0e-6;
    let (nx, nz) = (12, 6);
    let p = block_on_fixed_base(nx, nx, nz, dx);
    // A thin skin (0.05 Δx) so that the counted window contains neighbour rebuilds.
    // CFL 0.3 so that the 120 steps stay inside the contact (at the default 0.45 it ends sooner).
    let params = SolverParams { geometry_tolerance: tolerance, skin_fraction: 0.05, cfl: 0.3, ..Default::default() };
    let (mut w, mut s) = setup(p, mat.clone(), params, contact_for(&mat, 100.0, 0.5));
    // A 40 µm sphere just touching the top face at its centre, 50 m/s oblique: contact,
    // friction and yield from the first steps, and enough motion to trigger rebuilds.
    let top = (nz - 1) as f64 * dx + 1.05 * dx;
    let r = 20.0e-6;
    let c = 0.5 * (nx - 1) as f64 * dx;
    let mut sp = RigidSphere::new(Vec3::new(c, c, top + r - 0.01 * dx), 2.0 * r, 3100.0);
    sp.velocity = Vec3::new(40.0, 0.0, -60.0);
    w.erodents = vec![fvpm::solver::Erodent::new(0, sp)];
    for _ in 0..warm {
        let dt = s.stable_dt(&w);
        s.step(&mut w, dt).expect("warm-up step");
    }
    let mut rebuilds = 0;
    DEBUG.store(std::env::var_os("FVPM_ALLOC_BACKTRACE").is_some(), Ordering::SeqCst);
    ALLOCATIONS.store(0, Ordering::SeqCst);
    for _ in 0..steps {
        let dt = s.stable_dt(&w);
        COUNTING.store(true, Ordering::SeqCst);
        let info = s.step(&mut w, dt);
        COUNTING.store(false, Ordering::SeqCst);
        let info = info.expect("step");
        assert!(info.contacts > 0, "the sphere must stay in contact during the counted steps");
        assert_eq!(info.removed, 0, "no removal in the counted window (removal may allocate)");
        rebuilds += info.rebuilt as usize;
    }
    (ALLOCATIONS.load(Ordering::SeqCst), rebuilds)
}

#[test]
fn time_step_does_not_allocate_with_exact_or_amortised_geometry() {
    let _turn = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    // Steps run inside the pool as in `fvpm run` (jobs injected from outside a rayon pool go
    // through its global injector, which allocates a block per 63 jobs: rayon's, not ours).
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().expect("pool");
    for tol in [0.0, 0.002] {
        let (allocs, rebuilds) = pool.install(|| allocations_during_impact(tol, 20, 100));
        eprintln!("geometry_tolerance {tol}: {allocs} allocations in 100 steps ({rebuilds} neighbour rebuilds)");
        assert!(rebuilds > 0, "the counted window must include a neighbour rebuild");
        assert_eq!(allocs, 0, "geometry_tolerance {tol}: the step allocated {allocs} times in 100 steps");
    }
}

/// Allocations made by `cycles` multi-rate cycles (after `warm`) of a sphere pressing into a
/// two-level target, and the number of cycles with a neighbour rebuild.
fn allocations_during_multirate_impact(warm: usize, cycles: usize) -> (u64, usize) {
    let mat = ti64(ModelName::JohnsonCook, "");
    let dx = 5.0e-6;
    let spec = fvpm::particles::lattice::TargetSpec {
        finest_spacing: dx,
        levels: 2,
        kappa: 1.05,
        fine_width: 6.0e-5,
        fine_depth: 3.0e-5,
        buffer_layers: 2,
        fixed_layers: 1,
        damping_layers: 0,
    };
    let p = spec.build();
    let params = SolverParams { skin_fraction: 0.05, cfl: 0.3, multirate: true, ..Default::default() };
    let (mut w, mut s) = setup(p, mat.clone(), params, contact_for(&mat, 100.0, 0.5));
    // The lattice's top particles sit at z = −Δx/2; their supports reach 1.05 Δx above.
    let top = -0.5 * dx + 1.05 * dx;
    let r = 20.0e-6;
    let mut sp = RigidSphere::new(Vec3::new(0.0, 0.0, top + r - 0.01 * dx), 2.0 * r, 3100.0);
    sp.velocity = Vec3::new(40.0, 0.0, -60.0);
    w.erodents = vec![fvpm::solver::Erodent::new(0, sp)];
    for _ in 0..warm {
        s.advance(&mut w).expect("warm-up cycle");
    }
    let mut rebuilds = 0;
    DEBUG.store(std::env::var_os("FVPM_ALLOC_BACKTRACE").is_some(), Ordering::SeqCst);
    ALLOCATIONS.store(0, Ordering::SeqCst);
    for _ in 0..cycles {
        COUNTING.store(true, Ordering::SeqCst);
        let info = s.advance(&mut w);
        COUNTING.store(false, Ordering::SeqCst);
        let info = info.expect("cycle");
        assert_eq!(info.substeps, 2, "a two-level target cycles over two substeps");
        assert!(info.contacts > 0, "the sphere must stay in contact during the counted cycles");
        assert_eq!(info.removed, 0, "no removal in the counted window (removal may allocate)");
        rebuilds += info.rebuilt as usize;
    }
    (ALLOCATIONS.load(Ordering::SeqCst), rebuilds)
}

#[test]
fn multirate_cycles_do_not_allocate() {
    let _turn = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().expect("pool");
    let (allocs, rebuilds) = pool.install(|| allocations_during_multirate_impact(20, 40));
    eprintln!("multirate: {allocs} allocations in 40 cycles ({rebuilds} with a neighbour rebuild)");
    assert!(rebuilds > 0, "the counted window must include a neighbour rebuild");
    assert_eq!(allocs, 0, "the multi-rate cycle allocated {allocs} times in 40 cycles");
}
