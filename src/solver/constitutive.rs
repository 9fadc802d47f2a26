//! Constitutive stage of a step: density from the geometric volume, then the material's pure
//! point update (EOS pressure `p = a²(ρ − ρ₀)`, Jaumann-rate radial return, damage) per
//! particle, in parallel (architecture.md: material code is pure and knows no particles).

use super::multirate::MAX_CLASSES;
use crate::material::{Constitutive, ConstitutiveError, Material, PointInput};
use crate::math::{Mat3, SymTensor3};
use crate::particles::{Particles, PlasticState};
use rayon::prelude::*;

/// Updates `ρᵢ = mᵢ/(Vᵢ − V̂ᵢ)`, `pᵢ`, `sᵢ` and the plastic state from the corrected velocity
/// gradients `grad` (strain rate `D = sym L̃`, spin `W = skew L̃`); `plastic_inc[i]` receives
/// the plastic work `Vᵢ Δwᵖ` (J). Returns the total plastic work of the step, summed in a fixed
/// order, or the first particle (lowest index) whose update failed.
pub(super) fn update_stresses(
    material: &Material,
    dt: f64,
    grad: &[Mat3],
    p: &mut Particles,
    errors: &mut Vec<Option<ConstitutiveError>>,
    plastic_inc: &mut Vec<f64>,
) -> Result<f64, (usize, ConstitutiveError)> {
    let n = p.len();
    update_rows(material, n, &[dt; MAX_CLASSES], grad, p, errors, plastic_inc)
}

/// [`update_stresses`] for the first `rows` particles, particle i over the step of its level,
/// `dt_of_level[lᵢ]` (`2ˡ Δt` in a multi-rate substep, [`super::multirate`]); the others keep
/// their state and book no plastic work.
pub(super) fn update_rows(
    material: &Material,
    rows: usize,
    dt_of_level: &[f64; MAX_CLASSES],
    grad: &[Mat3],
    p: &mut Particles,
    errors: &mut Vec<Option<ConstitutiveError>>,
    plastic_inc: &mut Vec<f64>,
) -> Result<f64, (usize, ConstitutiveError)> {
    let n = p.len();
    errors.resize(n, None);
    plastic_inc.resize(n, 0.0);
    let Particles { mass, volume, void_volume, density, pressure, stress_dev, plastic, level, .. } = p;
    density
        .par_iter_mut()
        .zip(pressure.par_iter_mut())
        .zip(stress_dev.par_iter_mut())
        .zip(plastic.par_iter_mut())
        .zip(errors.par_iter_mut())
        .zip(plastic_inc.par_iter_mut())
        .enumerate()
        .for_each(|(i, (((((rho, pr), sd), pl), err), winc))| {
            if i >= rows {
                *err = None;
                *winc = 0.0;
                return;
            }
            let dt = dt_of_level[level[i] as usize];
            *rho = mass[i] / (volume[i] - void_volume[i]);
            let l = grad[i];
            let input =
                PointInput { dt, density: *rho, strain_rate: SymTensor3::sym_of(&l), spin: (l - l.transpose()) * 0.5 };
            match material.update(&input, sd, pl) {
                Ok(up) => {
                    *pr = up.pressure;
                    *sd = up.stress_dev;
                    advance_plastic_state(pl, &up, dt);
                    *winc = up.d_plastic_work * volume[i];
                    *err = None;
                }
                Err(e) => {
                    *err = Some(e);
                    *winc = 0.0;
                }
            }
        });
    if let Some((i, e)) = errors.iter().enumerate().find_map(|(i, e)| e.clone().map(|e| (i, e))) {
        return Err((i, e));
    }
    Ok(crate::par::chunked_sum(n, |i| plastic_inc[i]))
}

/// Accumulates a point update into the particle's history: εᵖ, its rate, damage D, plastic
/// work density wᵖ and the peak von Mises stress.
#[inline]
fn advance_plastic_state(pl: &mut PlasticState, up: &crate::material::PointUpdate, dt: f64) {
    pl.eqps += up.d_eqps;
    pl.eqps_rate = up.d_eqps / dt;
    pl.damage += up.d_damage;
    pl.plastic_work += up.d_plastic_work;
    let vm = up.stress_dev.von_mises();
    if vm > pl.peak_von_mises {
        pl.peak_von_mises = vm;
    }
}
