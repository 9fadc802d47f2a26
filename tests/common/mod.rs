//! Builders shared by the integration tests.
#![allow(dead_code)]
pub mod hertz;

use fvpm::contact::ContactParams;
use fvpm::material::{library, Material, ModelName};
use fvpm::math::Vec3;
use fvpm::particles::Particles;
use fvpm::solver::{Solver, SolverParams, World};

/// Ti-6Al-4V (Table 2) with the given model, optionally with overrides as TOML text.
pub fn ti64(model: ModelName, overrides: &str) -> Material {
    let text = library::embedded_material("ti-6al-4v").expect("embedded material");
    let table: toml::Table = toml::from_str(overrides).expect("overrides");
    library::load_material_str(text, "ti-6al-4v.toml", model, &table).expect("material")
}

/// A cubic lattice block nx × ny × nz with spacing dx, κ = 1.05, no fixed particles.
pub fn block(nx: usize, ny: usize, nz: usize, dx: f64) -> Particles {
    let mut p = Particles::default();
    let mut id = 0;
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                p.push(id, 0, Vec3::new(i as f64, j as f64, k as f64) * dx, dx, 1.05 * dx);
                id += 1;
            }
        }
    }
    p
}

/// [`block`] standing on a fixed bottom layer (`z = 0`).
pub fn block_on_fixed_base(nx: usize, ny: usize, nz: usize, dx: f64) -> Particles {
    let mut p = block(nx, ny, nz, dx);
    for i in 0..p.len() {
        p.fixed[i] = p.position[i].z < 0.5 * dx;
    }
    p
}

/// Contact parameters for a rigid sphere on the material.
pub fn contact_for(mat: &Material, penalty: f64, mu: f64) -> ContactParams {
    ContactParams {
        penalty_factor: penalty,
        effective_modulus: fvpm::contact::hertz::effective_modulus(
            mat.elastic.youngs_modulus,
            mat.elastic.poisson_ratio,
            None,
        ),
        friction: mu,
        tangential_stiffness_ratio: fvpm::contact::friction::mindlin_stiffness_ratio(mat.elastic.poisson_ratio),
        rotation: false,
    }
}

/// World and solver for a particle set.
pub fn setup(p: Particles, mat: Material, params: SolverParams, contact: ContactParams) -> (World, Solver) {
    let mut world = World { particles: p, ..Default::default() };
    let solver = Solver::new(params, mat, contact, &mut world);
    (world, solver)
}

/// Per-step contact history of the real impact loop, recorded through its observer hook:
/// first and last contact times (s), peak normal force on the sphere (N), steps.
#[derive(Debug, Default)]
pub struct ContactProbe {
    pub t_on: Option<f64>,
    pub t_off: f64,
    pub f_peak: f64,
    pub steps: usize,
    /// When set, every step's (time s, sphere centre z m, normal force N) while in contact.
    pub history: Option<Vec<(f64, f64, f64)>>,
}

impl fvpm::run::RunObserver for ContactProbe {
    fn on_step(
        &mut self,
        sim: &fvpm::run::Simulation,
        info: &fvpm::solver::StepInfo,
    ) -> Result<(), fvpm::error::FvpmError> {
        self.steps += 1;
        if info.contacts > 0 {
            let t = sim.state.world.time;
            self.t_on.get_or_insert(t - info.dt);
            self.t_off = t;
            self.f_peak = self.f_peak.max(info.contact_force.norm());
            if let (Some(h), Some(sp)) = (self.history.as_mut(), sim.state.world.sphere()) {
                h.push((t, sp.position.z, info.contact_force.norm()));
            }
        }
        Ok(())
    }
}

/// Runs the case's impacts through the real impact loop (`Simulation::run_with`) with the
/// probe as its only observer (no output files besides the resolved `case.toml`), in a fresh
/// scratch folder named `name`; returns the impact records and the particle count.
pub fn run_impacts(
    case: fvpm::case::ResolvedCase,
    name: &str,
    probe: &mut dyn fvpm::run::RunObserver,
) -> (Vec<fvpm::io::summary::ImpactRecord>, usize) {
    let dir = std::env::temp_dir().join(format!("fvpm-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut sim = fvpm::run::prepare(case, name, None, &dir, false, -1).expect("prepare");
    let n = sim.state.world.particles.len();
    let outcome = sim.run_with(probe).expect("run");
    assert_eq!(outcome, fvpm::run::RunOutcome::Completed);
    let _ = std::fs::remove_dir_all(&dir);
    (sim.state.impacts.clone(), n)
}
