//! Constitutive models of the target: linear EOS, hypo-elastic Jaumann update, radial
//! return with the study's three strength models, and damage.
//!
//! Two levels (`architecture.md` B3.2): [`Constitutive`] is what the solver calls, one
//! material point and one step, no side effects; [`FlowStress`] and [`DamageModel`] are what
//! a new model implements. The update itself is written once, in [`Material::update`].
//!
//! Source of the models and the Ti-6Al-4V data: Leguizamón, Jahanbakhsh, Maertens, Vessaz,
//! Alimirzazadeh, Avellan, "Impact erosion prediction using the finite volume particle
//! method with improved constitutive models", IOP Conf. Ser. Earth Environ. Sci. 49 (2016)
//! 122010, Tables 1–2 (`method.md` §0, §4).
//!
//! Sign conventions: pressure p positive in compression, total Cauchy stress σ = s − p I;
//! triaxiality η = p/σ_vm (the study's). Units SI throughout.

pub mod damage;
pub mod elastic;
pub mod eos;
pub mod library;
pub mod return_map;
pub mod strength;
pub mod table;

pub use damage::{Damage, DamageModel, JohnsonCookDamage, TriaxialityConvention};
pub use elastic::Elastic;
pub use library::{embedded_material, load_material, load_material_str};
pub use return_map::ReturnMapTolerance;
pub use strength::{CowperSymonds, FlowStress, JohnsonCook, LinearHardening, StrainRateMeasure, Strength};

use crate::math::{Mat3, SymTensor3};
use crate::particles::PlasticState;

/// Kinematics of one material point over one step (inputs only).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointInput {
    /// Time step Δt (s), finite and > 0.
    pub dt: f64,
    /// Density ρ at t + Δt (kg/m³), from continuity.
    pub density: f64,
    /// Rate of deformation D = sym(L) (1/s).
    pub strain_rate: SymTensor3,
    /// Spin W = skew(L) = ½(L − Lᵀ) (1/s), for the Jaumann rotation of s.
    pub spin: Mat3,
}

/// Result of one material-point update; the caller writes it back into the particles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointUpdate {
    /// Pressure p = a²(ρ − ρ₀) at t + Δt (Pa), positive in compression.
    pub pressure: f64,
    /// Deviatoric Cauchy stress s at t + Δt (Pa).
    pub stress_dev: SymTensor3,
    /// Equivalent plastic strain increment Δε̄ᵖ ≥ 0 (–).
    pub d_eqps: f64,
    /// Damage increment ΔD = Δε̄ᵖ/ε_f(η, Δε̄ᵖ/Δt) ≥ 0 (–).
    pub d_damage: f64,
    /// Flow stress σ_y at the end of the step (Pa): σ_y(ε̄ᵖ + Δε̄ᵖ, Δε̄ᵖ/Δt) after a plastic
    /// step, σ_y(ε̄ᵖ, 0) after an elastic one.
    pub flow_stress: f64,
    /// Plastic work density increment Δwᵖ = σ_y,end Δε̄ᵖ (J/m³), with σ_y at the converged
    /// state: for the backward-Euler radial return this equals s_{n+1} : Δεᵖ exactly
    /// (Δεᵖ = (3/2) Δε̄ᵖ s_{n+1}/σ_y). Always ≥ 0.
    pub d_plastic_work: f64,
    /// Triaxiality η = p/σ_vm at t + Δt (–, pressure positive in compression), guarded by
    /// [`damage::triaxiality`].
    pub triaxiality: f64,
    /// Return-map iterations, saturating at 255: 0 for an elastic step (or a trial within
    /// the return-map tolerance of the surface, then Δε̄ᵖ = 0 and s is scaled onto it).
    pub return_map_iterations: u8,
}

/// Why a material-point update failed.
#[derive(Debug, Clone, thiserror::Error)]
pub enum ConstitutiveError {
    /// The radial return hit its iteration cap.
    #[error("radial return did not converge in {iterations} iterations (residual {residual} Pa)")]
    ReturnMapDidNotConverge {
        /// Last residual g(Δε̄ᵖ) (Pa).
        residual: f64,
        /// Iterations performed.
        iterations: u32,
    },
    /// An input or a computed quantity is not a finite number (or Δt ≤ 0).
    #[error("non-finite {what}")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
    },
}

/// What the solver calls for one material point and one step.
pub trait Constitutive: Send + Sync + core::fmt::Debug {
    /// Advances one material point by one step; `stress_dev` and `state` are at t.
    fn update(
        &self,
        input: &PointInput,
        stress_dev: &SymTensor3,
        state: &PlasticState,
    ) -> Result<PointUpdate, ConstitutiveError>;
    /// Longitudinal wave speed for the CFL limit, `c_L = √((K + 4G/3)/ρ)` (m/s), ρ in kg/m³.
    fn wave_speed(&self, density: f64) -> f64;
    /// `"johnson-cook"`, `"cowper-symonds"` or `"linear-hardening"`.
    fn model_name(&self) -> &'static str;
}

/// The strength model a case selects (`target.model`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelName {
    /// `"linear-hardening"`.
    LinearHardening,
    /// `"cowper-symonds"`.
    CowperSymonds,
    /// `"johnson-cook"`.
    JohnsonCook,
}

impl ModelName {
    /// Every model, in the study's order.
    pub const ALL: [ModelName; 3] = [ModelName::LinearHardening, ModelName::CowperSymonds, ModelName::JohnsonCook];

    /// Kebab-case name, as in case and material files (also the material-file table name). The
    /// one place the names are spelled: case validation, the material schema and the model
    /// tables' serde names are checked against it (`material::library` tests).
    pub const fn as_str(&self) -> &'static str {
        match self {
            ModelName::LinearHardening => "linear-hardening",
            ModelName::CowperSymonds => "cowper-symonds",
            ModelName::JohnsonCook => "johnson-cook",
        }
    }

    /// The model called `name` (kebab-case), if any.
    pub fn parse(name: &str) -> Option<ModelName> {
        ModelName::ALL.into_iter().find(|m| m.as_str() == name)
    }

    /// The model's table in a material file: schema, checks and builder, defined in the
    /// model's own file.
    pub fn table(self) -> &'static table::ModelTable {
        match self {
            ModelName::LinearHardening => &strength::linear_hardening::TABLE,
            ModelName::CowperSymonds => &strength::cowper_symonds::TABLE,
            ModelName::JohnsonCook => &strength::johnson_cook::TABLE,
        }
    }
}

impl core::fmt::Display for ModelName {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One target material with its chosen strength and damage model.
#[derive(Clone, Debug)]
pub struct Material {
    /// Display name (e.g. `"Ti-6Al-4V"`).
    pub name: String,
    /// Reference density ρ₀ (kg/m³).
    pub density0: f64,
    /// Elastic constants.
    pub elastic: Elastic,
    /// Flow-stress model.
    pub strength: Strength,
    /// Failure-strain model.
    pub damage: Damage,
    /// Stopping rule of the return map.
    pub tolerance: ReturnMapTolerance,
}

impl Material {
    /// Shear modulus `G = E/(2(1 + ν))` (Pa).
    #[inline]
    pub fn shear_modulus(&self) -> f64 {
        self.elastic.shear_modulus()
    }

    /// Bulk modulus `K = E/(3(1 − 2ν))` (Pa).
    #[inline]
    pub fn bulk_modulus(&self) -> f64 {
        self.elastic.bulk_modulus()
    }

    /// Bulk sound speed of the EOS, `a = √(K/ρ₀) = √(E/(3ρ₀(1 − 2ν)))` (m/s); 4876 m/s for
    /// Table 2.
    #[inline]
    pub fn bulk_sound_speed(&self) -> f64 {
        (self.bulk_modulus() / self.density0).sqrt()
    }

    /// Longitudinal (uniaxial-strain) wave speed at ρ₀, `c_L = √((K + 4G/3)/ρ₀)` (m/s).
    #[inline]
    pub fn longitudinal_wave_speed(&self) -> f64 {
        (self.elastic.p_wave_modulus() / self.density0).sqrt()
    }

    /// Shear wave speed at ρ₀, `c_S = √(G/ρ₀)` (m/s).
    #[inline]
    pub fn shear_wave_speed(&self) -> f64 {
        (self.shear_modulus() / self.density0).sqrt()
    }

    /// Pressure of the study's EOS, `p = a²(ρ − ρ₀)` with a² = K/ρ₀ (Pa), ρ in kg/m³.
    #[inline]
    pub fn pressure(&self, density: f64) -> f64 {
        eos::linear_pressure(density, self.density0, self.bulk_modulus() / self.density0)
    }

    /// Jaumann trial stress `sᵗʳ = s + Δt(W s − s W) + 2G Δt dev(D)` (Pa).
    #[inline]
    pub fn trial_stress(&self, input: &PointInput, stress_dev: &SymTensor3) -> SymTensor3 {
        let s_rot = jaumann_rotation(stress_dev, &input.spin, input.dt);
        s_rot.add(&input.strain_rate.dev().scale(2.0 * self.shear_modulus() * input.dt))
    }
}

impl Material {
    /// Steps 1–5 of [`Constitutive::update`] with the flow stress `flow` (the material's own
    /// strength, or Cowper–Symonds at the step's total strain rate).
    fn update_with<F: FlowStress + ?Sized>(
        &self,
        flow: &F,
        input: &PointInput,
        stress_dev: &SymTensor3,
        state: &PlasticState,
    ) -> Result<PointUpdate, ConstitutiveError> {
        let g = self.shear_modulus();
        let pressure = self.pressure(input.density);
        let s_trial = self.trial_stress(input, stress_dev);
        let trial_eq = (1.5f64).sqrt() * s_trial.norm();
        let sy0 = flow.flow_stress(state.eqps, 0.0);
        Ok(if trial_eq <= sy0 {
            PointUpdate {
                pressure,
                stress_dev: s_trial,
                d_eqps: 0.0,
                d_damage: 0.0,
                flow_stress: sy0,
                d_plastic_work: 0.0,
                triaxiality: damage::triaxiality(pressure, s_trial.von_mises(), g),
                return_map_iterations: 0,
            }
        } else {
            let sol = return_map::radial_return(flow, trial_eq, state.eqps, g, input.dt, &self.tolerance)?;
            let s_new = s_trial.scale(sol.flow_stress / trial_eq);
            let eta = damage::triaxiality(pressure, s_new.von_mises(), g);
            let eps_f = self.damage.failure_strain(eta, sol.d_eqps / input.dt);
            PointUpdate {
                pressure,
                stress_dev: s_new,
                d_eqps: sol.d_eqps,
                d_damage: sol.d_eqps / eps_f,
                flow_stress: sol.flow_stress,
                d_plastic_work: sol.flow_stress * sol.d_eqps,
                triaxiality: eta,
                return_map_iterations: u8::try_from(sol.iterations).unwrap_or(u8::MAX),
            }
        })
    }
}

/// Jaumann co-rotation of `s` over one step, `s + Δt (W s − s W)` (Pa), the objective part
/// of `ṡ = 2G dev D + W s − s W` (`method.md` §4.2), forward Euler. For skew W, `W s − s W`
/// is symmetric; `sym_of` only removes round-off.
#[inline]
pub fn jaumann_rotation(s: &SymTensor3, w: &Mat3, dt: f64) -> SymTensor3 {
    let m = s.to_matrix();
    let c = w * m - m * w;
    s.add(&SymTensor3::sym_of(&c).scale(dt))
}

fn check_inputs(input: &PointInput, stress_dev: &SymTensor3, state: &PlasticState) -> Result<(), ConstitutiveError> {
    if !(input.dt.is_finite() && input.dt > 0.0) {
        return Err(ConstitutiveError::NonFinite { what: "time step (must be finite and > 0)" });
    }
    if !input.density.is_finite() {
        return Err(ConstitutiveError::NonFinite { what: "density" });
    }
    if !input.strain_rate.is_finite() {
        return Err(ConstitutiveError::NonFinite { what: "strain rate" });
    }
    if !input.spin.iter().all(|v| v.is_finite()) {
        return Err(ConstitutiveError::NonFinite { what: "spin" });
    }
    if !stress_dev.is_finite() {
        return Err(ConstitutiveError::NonFinite { what: "deviatoric stress" });
    }
    if !state.eqps.is_finite() {
        return Err(ConstitutiveError::NonFinite { what: "equivalent plastic strain" });
    }
    Ok(())
}

impl Constitutive for Material {
    /// One step, in order (`architecture.md` B3.2):
    /// 1. p = a²(ρ − ρ₀);
    /// 2. sᵗʳ = s + Δt(Ws − sW) + 2GΔt dev(D) (Jaumann rotation, then elastic trial);
    /// 3. elastic if σ̄ᵗʳ = √(3/2)‖sᵗʳ‖ ≤ σ_y(ε̄ᵖ, 0) (C-S with the `"total"` rate measure:
    ///    σ_y at the step's total equivalent strain rate, here and in step 4);
    /// 4. otherwise Δε̄ᵖ from [`return_map::radial_return`], s = sᵗʳ σ_y/σ̄ᵗʳ;
    /// 5. η = p/σ_vm (guarded), ΔD = Δε̄ᵖ/ε_f(η, Δε̄ᵖ/Δt), Δwᵖ = σ_y Δε̄ᵖ.
    fn update(
        &self,
        input: &PointInput,
        stress_dev: &SymTensor3,
        state: &PlasticState,
    ) -> Result<PointUpdate, ConstitutiveError> {
        check_inputs(input, stress_dev, state)?;
        let out = match &self.strength {
            Strength::CowperSymonds(cs) if cs.rate == StrainRateMeasure::Total => {
                let d = input.strain_rate.dev();
                let rate = (2.0 / 3.0 * d.double_dot(&d)).sqrt();
                self.update_with(&strength::cowper_symonds::AtFixedRate { model: cs, rate }, input, stress_dev, state)?
            }
            other => self.update_with(other, input, stress_dev, state)?,
        };
        if !(out.pressure.is_finite()
            && out.stress_dev.is_finite()
            && out.d_damage.is_finite()
            && out.d_plastic_work.is_finite())
        {
            return Err(ConstitutiveError::NonFinite { what: "updated stress, damage or plastic work" });
        }
        Ok(out)
    }

    fn wave_speed(&self, density: f64) -> f64 {
        (self.elastic.p_wave_modulus() / density).sqrt()
    }

    fn model_name(&self) -> &'static str {
        self.strength.model_name()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cowper_symonds(rate: &str) -> Material {
        let text = library::embedded_material("ti-6al-4v").expect("embedded material");
        let over: toml::Table = format!("[cowper-symonds]\nrate = \"{rate}\"\n").parse().expect("toml");
        library::load_material_str(text, "ti-6al-4v.toml", ModelName::CowperSymonds, &over).expect("material")
    }

    /// One step of pure shear D_xy = d from a stress-free virgin point, with ε̇_eq = (2/√3)d.
    fn shear_step(m: &Material, rate_eq: f64, trial_over_a: f64) -> PointUpdate {
        let (a, g) = (1098e6, m.shear_modulus());
        let d = rate_eq * 3f64.sqrt() / 2.0;
        // σ̄ᵗʳ = √3 · 2GΔt d
        let dt = trial_over_a * a / (3f64.sqrt() * 2.0 * g * d);
        let input = PointInput {
            dt,
            density: m.density0,
            strain_rate: SymTensor3([0.0, 0.0, 0.0, d, 0.0, 0.0]),
            spin: Mat3::zeros(),
        };
        m.update(&input, &SymTensor3::ZERO, &PlasticState::default()).expect("update")
    }

    #[test]
    fn cowper_symonds_total_rate_raises_the_yield_surface_by_the_rate_factor_of_the_imposed_rate() {
        // ε̇_eq = 1e6 1/s: factor 1 + (1e6/120)^(1/9) = 3.727 (Table 2: R 120, p 9).
        let rate = 1e6;
        let factor = 1.0 + (rate / 120.0f64).powf(1.0 / 9.0);
        let (plastic, total) = (cowper_symonds("plastic"), cowper_symonds("total"));
        // A trial 1.2 A: yields with the plastic-rate measure (elastic test at zero rate) ...
        let up = shear_step(&plastic, rate, 1.2);
        assert!(up.d_eqps > 0.0, "plastic measure: 1.2 A must yield");
        // ... and stays elastic with the total-rate measure (yield at 3.73 A).
        let ut = shear_step(&total, rate, 1.2);
        assert_eq!(ut.d_eqps, 0.0, "total measure: 1.2 A is below {factor:.3} A");
        assert!((ut.flow_stress - 1098e6 * factor).abs() <= 1e-12 * 1098e6 * factor);
        // Beyond it, the converged flow stress is (A + B ε̄ᵖⁿ)(1 + (ε̇_eq/R)^{1/p}) at the imposed ε̇_eq.
        let ut = shear_step(&total, rate, 5.0);
        assert!(ut.d_eqps > 0.0);
        let want = (1098e6 + 1092e6 * ut.d_eqps.powf(0.93)) * factor;
        let rel = (ut.flow_stress - want).abs() / want;
        assert!(rel < 1e-9, "flow stress {:.6e} vs {want:.6e} ({rel:.1e})", ut.flow_stress);
        assert!((ut.stress_dev.von_mises() - ut.flow_stress).abs() < 1e-9 * want, "on the yield surface");
    }

    #[test]
    fn jaumann_rotation_matches_matrix_form() {
        let s = SymTensor3([1.0, 2.0, 3.0, 0.5, -0.25, 0.75]);
        let w = Mat3::new(0.0, 0.3, -0.2, -0.3, 0.0, 0.1, 0.2, -0.1, 0.0);
        let dt = 0.01;
        let sm = s.to_matrix();
        let expect = sm + (w * sm - sm * w) * dt;
        let got = jaumann_rotation(&s, &w, dt).to_matrix();
        // entries O(1), a handful of roundings each
        assert!((expect - got).norm() < 1e-14, "‖difference‖ = {}", (expect - got).norm());
        assert!((expect - sm).norm() > 1e-3, "the rotation term must not vanish");
    }
}
