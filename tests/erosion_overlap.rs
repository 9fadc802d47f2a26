//! Overlapping impacts (`erodent.launch_interval`, issue 16): sphere k is launched at t = kτ
//! whether or not earlier spheres are still in flight, with no relaxation, as the reference
//! study did. Through the real impact loop on the tiny case: several spheres fly together, the
//! records come in impact order and partition the eroded mass, the run takes fewer steps than
//! the sequential one, and a run stopped with spheres in flight resumes bitwise.
use fvpm::case::ResolvedCase;
use fvpm::io::checkpoint::{read_checkpoint, read_checkpoint_geometry, write_checkpoint};
use fvpm::io::summary::{read_impacts_csv, read_summary, ImpactRecord};
use fvpm::run::{RunObserver, RunOutcome, Simulation};
use fvpm::solver::StepInfo;
use std::path::{Path, PathBuf};

const TINY4: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/tests/tiny-4impacts.toml");

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fvpm-overlap-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn tiny(launch_interval: f64) -> ResolvedCase {
    let mut c = fvpm::case::load_case(Path::new(TINY4)).expect("tiny case");
    c.erodent.launch_interval = launch_interval;
    c
}

/// Most erodents in flight at once, and the steps in which two or more touched the target.
#[derive(Default)]
struct InFlight {
    most: usize,
    together: usize,
}

impl RunObserver for InFlight {
    fn on_step(&mut self, sim: &Simulation, _info: &StepInfo) -> Result<(), fvpm::error::FvpmError> {
        let e = &sim.state.world.erodents;
        self.most = self.most.max(e.len());
        self.together += usize::from(e.iter().filter(|e| e.contact.contacts > 0).count() >= 2);
        Ok(())
    }
}

fn run(case: ResolvedCase, dir: &Path, obs: &mut dyn RunObserver) -> (Vec<ImpactRecord>, u64) {
    let mut sim = fvpm::run::prepare(case, "overlap", None, dir, false, -1).expect("prepare");
    assert_eq!(sim.run_with(obs).expect("run"), RunOutcome::Completed);
    (sim.state.impacts.clone(), sim.state.world.steps)
}

#[test]
fn overlapping_impacts_fly_together_keep_the_records_in_order_and_take_fewer_steps() {
    // 20 ns between launches: shorter than the tiny case's contact (≈ 35 ns).
    let mut probe = InFlight::default();
    let (rows, steps) = run(tiny(2.0e-8), &scratch("together"), &mut probe);
    let (seq_rows, seq_steps) = run(tiny(0.0), &scratch("sequential"), &mut InFlight::default());
    assert!(probe.most >= 2, "at most {} sphere in flight at once", probe.most);
    assert!(probe.together > 10, "two spheres touched the target together in {} steps only", probe.together);
    assert_eq!(rows.len(), 4);
    assert_eq!(seq_rows.len(), 4);
    let mut eroded = 0.0;
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r.index, k, "records out of impact order");
        assert_eq!(r.steps_relaxation, 0, "impact {k} relaxed");
        assert!(r.contact_time_s > 0.0 && r.max_normal_force_n > 0.0, "impact {k} made no contact");
        assert!(r.v_out_m_per_s[2] > 0.0, "impact {k} did not rebound: {:?}", r.v_out_m_per_s);
        eroded += r.eroded_mass_kg;
        assert!(
            (eroded - r.cumulative_eroded_mass_kg).abs() <= 1e-12 * r.cumulative_eroded_mass_kg.max(1e-30),
            "impact {k}: per-impact eroded masses do not add up to the cumulative one"
        );
    }
    // The first sphere meets a fresh target either way; its peak force is that of the
    // sequential run until the second sphere's waves arrive, so within 5 %.
    let (f, f0) = (rows[0].max_normal_force_n, seq_rows[0].max_normal_force_n);
    assert!((f / f0 - 1.0).abs() < 0.05, "first impact's peak force {f:e} N vs {f0:e} N sequential");
    assert!(
        (steps as f64) < 0.75 * seq_steps as f64,
        "overlapping run took {steps} steps, the sequential one {seq_steps}"
    );
}

/// With friction, so the checkpoint also carries the friction springs of the spheres in flight.
fn tiny_with_friction() -> ResolvedCase {
    let mut c = tiny(2.0e-8);
    c.erodent.friction = 0.5;
    c
}

/// The tiny overlapping run whole in `DIR-whole`, and in `DIR-part` stopped after `fraction` of
/// its steps: the folders and the stopped simulation.
fn whole_and_stopped(name: &str, fraction: f64) -> (PathBuf, PathBuf, Simulation) {
    let whole = scratch(&format!("{name}-whole"));
    let mut sim = fvpm::run::prepare(tiny_with_friction(), "overlap", None, &whole, false, -1).expect("prepare");
    assert_eq!(sim.run().expect("run"), RunOutcome::Completed);
    let steps = sim.state.world.steps;
    let part = scratch(&format!("{name}-part"));
    let mut sim = fvpm::run::prepare(tiny_with_friction(), "overlap", None, &part, false, -1).expect("prepare");
    sim.max_steps = Some((fraction * steps as f64) as u64);
    assert_eq!(sim.run().expect("run"), RunOutcome::Interrupted);
    (whole, part, sim)
}

#[test]
fn an_overlapping_run_stopped_with_spheres_in_flight_resumes_bitwise() {
    // Stop after about two thirds of the steps: past the first impact's end, others in flight.
    let (whole, part, sim) = whole_and_stopped("bitwise", 2.0 / 3.0);
    assert!(!sim.state.impacts.is_empty() && !sim.state.in_flight.is_empty(), "not stopped between impacts");
    // The checkpoint carries the geometry history, so the resume starts at the stop itself.
    let stopped_at = sim.state.world.steps;
    let geometry = read_checkpoint_geometry(&part.join("checkpoint.h5")).expect("checkpoint");
    assert!(geometry.is_some_and(|g| g.gamma_on.len() == g.index.len() && !g.index.is_empty()));
    let mut sim = fvpm::run::prepare(tiny_with_friction(), "overlap", None, &part, true, -1).expect("resume");
    assert_eq!(sim.state.world.steps, stopped_at, "resumed from another step than the stop");
    assert_eq!(sim.run().expect("resumed run"), RunOutcome::Completed);

    let (a, b) = (read_impacts_csv(&whole).expect("csv"), read_impacts_csv(&part).expect("csv"));
    assert_eq!(a.len(), 4);
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        let bits = |r: &ImpactRecord| {
            [r.restitution, r.max_normal_force_n, r.contact_time_s, r.cumulative_eroded_mass_kg, r.crater_depth_m]
                .map(f64::to_bits)
        };
        assert_eq!(bits(x), bits(y), "impact {k} differs after the resume");
    }
    let (s, t) = (read_summary(&whole).expect("summary"), read_summary(&part).expect("summary"));
    assert_eq!((s.steps, s.target_mass_kg.to_bits()), (t.steps, t.target_mass_kg.to_bits()));
}

/// A checkpoint without its geometry history (an older build's, or one stripped of the group)
/// still resumes: the geometry is evaluated afresh, the volume jumps go into the void volumes
/// (so no pressure jump), and the run completes with the same removals as the uninterrupted one
/// and results within the amortisation's tolerance of it.
#[test]
fn a_checkpoint_without_its_geometry_history_resumes_from_fresh_geometry() {
    let (whole, part, _) = whole_and_stopped("nohist", 0.5);
    let ck = part.join("checkpoint.h5");
    let (particles, json) = read_checkpoint(&ck).expect("checkpoint");
    write_checkpoint(&ck, &particles, &json, None).expect("stripped checkpoint");
    assert!(read_checkpoint_geometry(&ck).expect("checkpoint").is_none());
    let pressure_before = particles.pressure.clone();
    let mut sim = fvpm::run::prepare(tiny_with_friction(), "overlap", None, &part, true, -1).expect("resume");
    // Densities from m/(V − V̂) are those of the checkpoint (the jumps are in V̂).
    let p = &sim.state.world.particles;
    for i in 0..p.len() {
        let rho = p.mass[i] / (p.volume[i] - p.void_volume[i]);
        assert!((rho / p.density[i] - 1.0).abs() < 1e-12, "density of particle {i} jumped on resume");
    }
    assert_eq!(p.pressure, pressure_before);
    assert_eq!(sim.run().expect("resumed run"), RunOutcome::Completed);
    let (a, b) = (read_impacts_csv(&whole).expect("csv"), read_impacts_csv(&part).expect("csv"));
    assert_eq!(a.len(), b.len());
    // The fresh geometry differs from the carried one by Γ of neighbourhoods that deformed by
    // less than the tolerance (a fraction `tol` of the spacing), so the impacts may move by a
    // relative O(tol): 0.2 % in F at the default 0.005 on this coarse target.
    let tol = tiny_with_friction().numerics.geometry_tolerance;
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_eq!(x.cumulative_eroded_mass_kg, y.cumulative_eroded_mass_kg, "impact {k}: other removals");
        let rel = |u: f64, v: f64| (u - v).abs() / u.abs().max(1e-300);
        assert!(rel(x.restitution, y.restitution) < tol, "impact {k}: e {} against {}", y.restitution, x.restitution);
        assert!(
            rel(x.max_normal_force_n, y.max_normal_force_n) < tol,
            "impact {k}: F {} against {}",
            y.max_normal_force_n,
            x.max_normal_force_n
        );
    }
}
