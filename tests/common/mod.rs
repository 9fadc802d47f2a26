//! Builders shared by the integration tests.
#![allow(dead_code)]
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
