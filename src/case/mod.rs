//! Case files: what a user writes (`cases/*.toml`) and the fully resolved case a run uses.
//!
//! Each key is declared once, as a field of [`ResolvedCase`]'s sections with its doc comment
//! (meaning, unit, default in brackets) and its default in the section's `Default`: a file is
//! deserialised straight into it (`#[serde(default)]`: a key the file leaves out takes the
//! default). Unknown keys are errors (`#[serde(deny_unknown_fields)]` on every section, plus a
//! walk against the schema that names the dotted key path of the offending key). The resolved
//! case is validated ([`validate`]) and is what a run writes as `DIR/case.toml`; re-reading that
//! file gives the same `ResolvedCase` again. `docs/reference.md` is generated from the same
//! declarations.
//!
//! Keys are snake_case, exactly as in the contract (`target.finest_spacing`, `erodent.angle_deg`).
//! All quantities are SI (m, kg, s, Pa) unless the name carries a unit suffix (`_deg`).
//!
//! ## Geometry of the target (what the `target` keys mean)
//!
//! The target is a block with its top surface at `z = 0` and material at `z ≤ 0`. The finest level
//! (level 0, spacing `Δx₀ = target.finest_spacing`) fills a box of lateral size
//! `target.fine_width` (in x and in y, centred on `x = y = 0`) and depth `target.fine_depth`.
//! Level `l` has spacing `Δx_l = 2ˡ·Δx₀` and surrounds the box of level `l − 1` with
//! `target.buffer_layers` layers of its own spacing on the four sides and below. Every particle of
//! level `l` has the support radius `h_l = κ·Δx_l`, `κ = target.kappa`.
//!
//! ## Errors
//!
//! Every error is an [`InputError`] `{ file, key, reason }` displayed as the contract's one line
//! `file: key: reason`, e.g. `cases/x.toml: erodent.velocity: must be > 0, got -55`. TOML syntax
//! errors use `line L, column C` as the key.
#![deny(clippy::unwrap_used, clippy::expect_used)]

pub mod calibration;
pub mod sweep;
mod validate;

pub use validate::{validate, CRATER_ALLOWANCE_DIAMETERS, KAPPA_MAX, KAPPA_MIN, MAX_LEVELS};

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::InputError;

/// The constitutive model names accepted by `target.model`, in the order of the study (linear
/// hardening, Cowper-Symonds, Johnson-Cook): [`crate::material::ModelName::as_str`] of every model.
pub const MODEL_NAMES: [&str; crate::material::ModelName::ALL.len()] = {
    let mut out = [""; crate::material::ModelName::ALL.len()];
    let mut k = 0;
    while k < out.len() {
        out[k] = crate::material::ModelName::ALL[k].as_str();
        k += 1;
    }
    out
};

/// Default of `numerics.relaxation_step_factor`: 1, the acoustic step. 1.6 (the default of the
/// ninth and tenth sessions) doubled the removed particles of the coarse validation case and
/// gave every seed a fragment of ≈ 140 particles that neither factor 1 nor no relaxation at all
/// produce (BENCHMARKS.md, "The relaxation's longer step made damage").
pub const DEFAULT_RELAXATION_STEP_FACTOR: f64 = 1.0;

/// The built-in quickstart case (`cases/quickstart.toml`), run by `fvpm run` without a case file.
pub const QUICKSTART: &str = include_str!("../../cases/quickstart.toml");

/// The file label used in error messages and in `summary.json` for the built-in quickstart case.
pub const QUICKSTART_LABEL: &str = "quickstart";

// ---------------------------------------------------------------------------------------------
// The schema: each key declared once, with its meaning, unit and default
// ---------------------------------------------------------------------------------------------

/// A case with every default written out: what a run uses and writes as `DIR/case.toml`.
///
/// Serialising it with [`ResolvedCase::to_toml_string`] and parsing the result with
/// [`parse_case_str`] gives back an equal value.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ResolvedCase {
    /// `[target]`: the eroded block.
    pub target: Target,
    /// `[erodent]`: the impacting spheres.
    pub erodent: Erodent,
    /// `[numerics]`: time stepping and output.
    pub numerics: Numerics,
    /// `[steady]`: steady-state detection.
    pub steady: Steady,
    /// `[damage]`: what removes a particle by damage.
    pub damage: Damage,
    /// `[material]`: overrides of the material file, free-form key paths such as
    /// `johnson-cook.damage.d3 = 1.2`; empty by default. Validated by the material loader.
    pub material: toml::Table,
}

/// `[target]`: material, model and the refined block of particles. Defaults in brackets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Target {
    /// Material file stem in `materials/` (a plain file stem, no path separators)
    /// \[`"ti-6al-4v"`\].
    pub material: String,
    /// Constitutive model: one of [`MODEL_NAMES`] \[`"johnson-cook"`\].
    pub model: String,
    /// Particle spacing Δx₀ of the finest level, m [5.3e-6, the study's converged resolution].
    pub finest_spacing: f64,
    /// Number of refinement levels, 1 to [`MAX_LEVELS`]; level l has spacing 2ˡ·Δx₀ \[3\].
    pub levels: u32,
    /// Support radius factor κ: h = κ·Δx, dimensionless, in [[`KAPPA_MIN`], [`KAPPA_MAX`]]
    /// [1.05]. Spheres of radius h around lattice points cover space only for κ > √3/2 (half the
    /// cube diagonal); accuracy does not improve with overlap (method.md §2.2) while the arcs per
    /// sphere grow like κ⁶, so the smallest robust overlap is best. κ = 1.0 is avoided because the
    /// (2,0,0) neighbours at 2Δx = hᵢ + hⱼ would be exactly tangent (a degenerate pair that jitter
    /// switches on and off); at 1.05 the interacting neighbours are those within 2.1Δx (32 on a
    /// cubic lattice: face, edge, corner and (2,0,0)), and the closure residual (≤ 2e-15) and the
    /// interior-hole count (0) of the default 3-level target are verified by
    /// `fvpm check --geometry` and tests/geometry_lattice.rs.
    pub kappa: f64,
    /// Lateral size (in x and in y) of the finest box, centred on x = y = 0, m [1.2e-4].
    pub fine_width: f64,
    /// Depth of the finest box below the surface z = 0, m [5.0e-5].
    pub fine_depth: f64,
    /// Layers of each coarser level around the next finer box, on the four sides and below \[6\].
    pub buffer_layers: u32,
    /// Bottom layers of the coarsest level whose velocity is prescribed to zero \[1\].
    pub fixed_layers: u32,
    /// Outer layers of the coarsest level (sides and bottom) that absorb outgoing waves \[2\].
    pub damping_layers: u32,
    /// Damping rate in the absorbing layers, 1/s; 0 = automatic (chosen by the solver from the
    /// wave transit time of the layers) [0.0].
    pub damping_rate: f64,
}

impl Default for Target {
    fn default() -> Self {
        Target {
            material: "ti-6al-4v".to_owned(),
            model: crate::material::ModelName::JohnsonCook.as_str().to_owned(),
            finest_spacing: 5.3e-6,
            levels: 3,
            kappa: 1.05,
            fine_width: 1.2e-4,
            fine_depth: 5.0e-5,
            buffer_layers: 6,
            fixed_layers: 1,
            damping_layers: 2,
            damping_rate: 0.0,
        }
    }
}

/// `[erodent]`: the spheres and the impact sequence. Defaults in brackets (a 100 µm SiC sphere
/// at 55 m/s and 45°, translating, frictionless, as in the reference study's model curves).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Erodent {
    /// Sphere diameter, m [1.0e-4].
    pub diameter: f64,
    /// Sphere density, kg/m³ [3100.0, SiC].
    pub density: f64,
    /// `true`: rigid sphere; `false`: [`Erodent::youngs_modulus`] and [`Erodent::poisson_ratio`]
    /// enter the contact modulus E* [true].
    pub rigid: bool,
    /// Young's modulus of the sphere, Pa (used when not rigid) [410e9, SiC].
    pub youngs_modulus: f64,
    /// Poisson's ratio of the sphere, in (0, 0.5) (used when not rigid) [0.17, SiC].
    pub poisson_ratio: f64,
    /// Impact speed, m/s, > 0 [55.0].
    pub velocity: f64,
    /// Impact angle from the surface, degrees, in (0, 90]; 90 is normal impact [45.0].
    pub angle_deg: f64,
    /// Coulomb friction coefficient μ between sphere and target, ≥ 0 \[0.0\]: the reference
    /// study's model curves (its Figs. 2–5) are frictionless; its friction sweep (Fig. 6) uses
    /// μ up to 1.0.
    pub friction: f64,
    /// `false`: the sphere only translates, as in the reference study's equation of motion
    /// `m dC/dt = mg + f_c`; `true`: it is a rigid body that also spins under the friction
    /// torque (rolling then caps the friction work near (2/7)·½mv_t²) [false].
    pub rotation: bool,
    /// Number of impacts, ≥ 1 \[200\].
    pub impacts: u32,
    /// Seed of the impact-point sequence \[1\].
    pub seed: u64,
    /// Impact points are uniform in a disc of this diameter around the origin on the surface,
    /// m, ≥ 0 [4.0e-5].
    pub spot_diameter: f64,
    /// Initial clearance at the start of each impact: the sphere starts this height above the
    /// point of its flight line where it would first touch any material (crater lips included),
    /// m, ≥ 0 [1.0e-7].
    pub start_gap: f64,
    /// Overlapping impacts: `0` launches each sphere once the previous impact has ended (the
    /// sphere left, then the damped relaxation); `τ > 0` launches sphere k (0-based) at the
    /// run's time `t = kτ`, whether or not earlier spheres are still in flight, with no
    /// relaxation, as the reference study did ("contact between erodent particles is neglected
    /// … allowing more frequent impacts"); erodent–erodent contact is neglected. An impact
    /// ends once its sphere has left and every earlier impact has ended; its eroded mass is
    /// what was removed since the previous impact ended. s, ≥ 0 \[0\].
    pub launch_interval: f64,
}

impl Default for Erodent {
    fn default() -> Self {
        Erodent {
            diameter: 1.0e-4,
            density: 3100.0,
            rigid: true,
            youngs_modulus: 410e9,
            poisson_ratio: 0.17,
            velocity: 55.0,
            angle_deg: 45.0,
            friction: 0.0,
            rotation: false,
            impacts: 200,
            seed: 1,
            spot_diameter: 4.0e-5,
            start_gap: 1.0e-7,
            launch_interval: 0.0,
        }
    }
}

/// `[numerics]`: time stepping, contact penalty and output. Defaults in brackets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Numerics {
    /// Courant number of the acoustic time step Δt = cfl·Δx/(c_L + v), in (0, 1] [0.45].
    /// 0.45 takes 1.44× fewer steps than 0.3 with the erosion rate, restitution and peak force
    /// within their scatter over 3 seeds × 60 impacts (BENCHMARKS.md "Time-step validation").
    pub cfl: f64,
    /// Steps between frames of `fields.vtkhdf`; 0 = one frame at the end of each impact \[0\].
    pub output_interval: u64,
    /// Multiplier k_p ≥ 1 of the Hertz-based penalty stiffness \[100\]. Large enough that the
    /// per-particle penalty overlap is a small fraction of the indentation (the target's own
    /// deformation carries the compliance; `max_penalty_overlap_m` in impacts.csv shows it);
    /// with k_p = 1 the penalty alone would absorb about half the Hertz indentation.
    pub penalty_factor: f64,
    /// Safety factor C_c of the contact limit `Δt ≤ C_c · 2√(mᵢ/kᵢ)` (explicit stability of a
    /// particle on its Hertz-penalty spring, kᵢ = dfₙ/dδ), in (0, 1] \[0.6\]. Measured on the
    /// standard case (BENCHMARKS.md): 0.6 instead of 0.3 takes 18 % fewer steps per impact and
    /// moves restitution and peak force by < 0.02 %; 0.9 raised the mean peak force by 15 %.
    pub contact_cfl: f64,
    /// Time-out of one impact, s, > 0 [1.0e-6]: a sphere still in contact, or not yet on a clear
    /// way out, is taken away then (`timed_out` in impacts.csv, its `v_out` the velocity at
    /// that moment). Spheres sliding along deep grooves (L-H) need up to 1.6 µs; a longer cap
    /// changes their restitution, not the eroded mass (docs/study-findings.md, result 1).
    pub max_impact_time: f64,
    /// Longest duration of the damped relaxation phase after each impact, s, ≥ 0 [2.0e-7].
    pub relaxation_time: f64,
    /// Velocity damping rate during relaxation, 1/s, ≥ 0; 0 = automatic [0.0].
    pub relaxation_damping: f64,
    /// The relaxation ends early once the target's kinetic energy has stayed below this
    /// fraction of the erodent's incoming energy ½mv² for a quarter period of the block's
    /// lowest thickness mode, in [0, 1); 0 = always relax for `relaxation_time` \[1e-4\].
    pub relaxation_energy_fraction: f64,
    /// Time step of the relaxation as a multiple of the acoustic step `cfl`·Δx/c_L, ≥ 1, capped
    /// at 1/`cfl` (an acoustic factor of at most 1): the sphere has left, so no contact limit
    /// applies. 1 steps the relaxation like the impact. Larger factors are not physics-neutral:
    /// 1.6 (acoustic 0.72 at the default cfl) doubled the damage-driven removals of the coarse
    /// validation case over 60 impacts, although its first impacts and its steady-rate interval
    /// matched (BENCHMARKS.md) \[1\].
    pub relaxation_step_factor: f64,
    /// Displacement, relative to the particle spacing, in [0, 1), that triggers re-evaluation of a
    /// particle's interaction vectors; 0 = re-evaluate every step [0.005]. See BENCHMARKS.md for
    /// the measured error against exact every-step geometry.
    pub geometry_tolerance: f64,
    /// ALE particle shifting: relative step per time step back towards each particle's
    /// neighbourhood at the start of the impact, where it has distorted by more than
    /// `ale_distortion` (solver::ale), in [0, 0.5]; 0 = Lagrangian [0.0]. History variables are
    /// advected upwind; the energy this diffuses is reported.
    pub ale_shift: f64,
    /// Distortion, relative to the particle spacing, above which ALE shifting acts, > 0 [0.02].
    pub ale_distortion: f64,
    /// Worker threads of the solver's pool; 0 = all cores \[0\].
    pub threads: usize,
    /// Limited linear reconstruction of the stresses to the pair midpoints in the central
    /// traction (MUSCL, solver::fluxes): the curvature correction ¼(∇qᵢ − ∇qⱼ)·(xⱼ − xᵢ) is
    /// clipped at this multiple of the pair's jump |qⱼ − qᵢ|, ≥ 0; 0 = central traction only
    /// \[1.0\]. A plane wave at 20 particles per wavelength lags by 0.56 % with 1, by 1.8 % with 0.
    pub stress_reconstruction: f64,
    /// Multi-rate stepping (solver::multirate): refinement level l steps at 2ˡ times the finest
    /// level's Δt, its own acoustic limit, with nested kick–drift–kick by pair class, so the
    /// coarse levels cost less per unit of simulated time. Not with `ale_shift` > 0. Not
    /// physics-neutral: see BENCHMARKS.md "Multi-rate stepping" for its validation \[false\].
    pub multirate: bool,
    /// Factor on the impedances of the acoustic Riemann dissipation of the pair fluxes
    /// (solver::fluxes, `½|βᵢⱼ|(Z_p Δuₙ n + Z_s Δuₜ)` with `Z = ρ̄c`), from 0 to 1: 1 is the linear
    /// acoustic Riemann solver, 0 the central traction alone. The dissipation is first order in
    /// Δx and takes part of an impact's energy that the plastic work would otherwise get
    /// (docs/convergence.md) \[1.0\].
    pub riemann_dissipation: f64,
}

impl Numerics {
    /// The relaxation's step factor as applied: `relaxation_step_factor`, capped at 1/`cfl` so
    /// that the relaxation's acoustic factor stays ≤ 1.
    pub fn effective_relaxation_step_factor(&self) -> f64 {
        self.relaxation_step_factor.min(1.0 / self.cfl)
    }
}

impl Default for Numerics {
    fn default() -> Self {
        Numerics {
            cfl: crate::solver::DEFAULT_CFL,
            output_interval: 0,
            penalty_factor: 100.0,
            contact_cfl: crate::solver::DEFAULT_CONTACT_CFL,
            max_impact_time: 1.0e-6,
            relaxation_time: 2.0e-7,
            relaxation_damping: 0.0,
            relaxation_energy_fraction: 1.0e-4,
            relaxation_step_factor: DEFAULT_RELAXATION_STEP_FACTOR,
            geometry_tolerance: crate::solver::DEFAULT_GEOMETRY_TOLERANCE,
            ale_shift: crate::solver::DEFAULT_ALE.shift,
            ale_distortion: crate::solver::DEFAULT_ALE.distortion,
            threads: 0,
            stress_reconstruction: crate::solver::DEFAULT_CURVATURE_CLIP,
            multirate: false,
            riemann_dissipation: 1.0,
        }
    }
}

/// `[steady]`: detection of the steady erosion rate. Defaults in brackets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Steady {
    /// Fewest impacts in the steady part before the rate counts as steady (and before an early
    /// stop), ≥ 2 (a slope needs two points; below 4 acts as 4) \[20\].
    pub min_impacts: u32,
    /// Least mass eroded over the steady part, in finest-particle masses ρ₀Δx³, before a rate
    /// counts as steady: erosion comes in whole particles, so a slope over a few removals is
    /// not a rate \[10\].
    pub min_eroded_particles: u32,
    /// Stop the run once the rate is steady and its confidence interval is settled [false].
    pub early_stop: bool,
    /// With `early_stop`: stop only at a steady verdict whose interval half-width is at most
    /// this fraction of the rate (`ci95 ≤ x · rate`), in [0, 1); 0 stops at the first steady
    /// verdict, whose interval can be ± 90 % when few impacts have removed particles \[0\].
    pub early_stop_relative_ci: f64,
    /// Confidence level of the reported interval (`erosion_rate_ci95_mg_per_g` keeps its name)
    /// and of the rate's significance test, in (0, 1) [0.95].
    pub confidence: f64,
}

impl Default for Steady {
    fn default() -> Self {
        Steady {
            min_impacts: 20,
            min_eroded_particles: 10,
            early_stop: false,
            early_stop_relative_ci: 0.0,
            confidence: 0.95,
        }
    }
}

/// `[damage]`: the removal criterion (method.md §6.3–6.4). Defaults in brackets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Damage {
    /// `"local"`: a particle is removed when its own damage D = Σ Δε̄ᵖ/ε_f reaches 1 (the study's
    /// rule; the removed mass per impact depends on Δx where one impact's plastic layer is
    /// thinner than a particle). `"nonlocal"`: when the damage averaged over a ball of radius
    /// `length` with the bell weight (1 − r²/ℓ²)², normalised over the body and with the removed
    /// particles keeping their share, reaches 1 (solver::nonlocal_damage; Pijaudier-Cabot &
    /// Bažant 1987); the local damage, plasticity and elasticity are unchanged \[`"local"`\].
    pub regularisation: Regularisation,
    /// Material length ℓ of the nonlocal rule, m, > 0 with `"nonlocal"` (ignored by
    /// `"local"`) [0.0]. It stands for the size of the material volume that fails as a whole, a
    /// length of the alloy's microstructure: choose it from the material, not from the mesh,
    /// and keep it fixed in a study. The average is a sum over the particles in the ball, whose
    /// error for a damage layer ℓ/4 thick is 8–13 % at Δx = ℓ/2 and ≤ 4 % at ℓ/4
    /// (tests/nonlocal_damage.rs): run at Δx ≤ ℓ/3.
    pub length: f64,
}

/// The spellings of [`Damage::regularisation`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Regularisation {
    /// `"local"`: Dᵢ ≥ 1.
    #[default]
    Local,
    /// `"nonlocal"`: D̄ᵢ ≥ 1 over the length ℓ.
    Nonlocal,
}

impl Default for Damage {
    fn default() -> Self {
        Damage { regularisation: Regularisation::Local, length: 0.0 }
    }
}

impl Damage {
    /// The solver's removal criterion.
    pub fn solver_rule(&self) -> crate::solver::DamageRegularisation {
        match self.regularisation {
            Regularisation::Local => crate::solver::DamageRegularisation::Local,
            Regularisation::Nonlocal => crate::solver::DamageRegularisation::Nonlocal { length: self.length },
        }
    }
}

impl ResolvedCase {
    /// The constitutive model name, one of [`MODEL_NAMES`] (validated).
    pub fn model_name(&self) -> &str {
        &self.target.model
    }

    /// The case as TOML text with every key written out: the content of a run's `case.toml`.
    ///
    /// Floats are written in the shortest form that reads back to the same value, with an
    /// exponent for small and large magnitudes (`finest_spacing = 5.3e-6`,
    /// `youngs_modulus = 4.1e11`).
    pub fn to_toml_string(&self) -> Result<String, InputError> {
        let raw = toml::to_string(self)
            .map_err(|e| InputError::new("case.toml", "case", format!("cannot be written as TOML: {e}")))?;
        if raw.contains("'''") || raw.contains("\"\"\"") {
            return Ok(raw); // multi-line strings: leave every line as toml wrote it
        }
        let mut out = String::with_capacity(raw.len());
        for line in raw.lines() {
            match line.split_once(" = ") {
                Some((key, value)) if value.contains('.') && !value.contains(['"', '\'', '[', '{']) => {
                    match value.parse::<f64>() {
                        Ok(v) => out.push_str(&format!("{key} = {}", toml_float(v))),
                        Err(_) => out.push_str(line),
                    }
                }
                _ => out.push_str(line),
            }
            out.push('\n');
        }
        Ok(out)
    }

    /// The case as a TOML table (every key present).
    pub fn to_table(&self) -> Result<toml::Table, InputError> {
        toml::Table::try_from(self)
            .map_err(|e| InputError::new("case.toml", "case", format!("cannot be written as TOML: {e}")))
    }

    /// A copy with the value at `key_path` replaced (see [`apply_override`]), resolved and
    /// validated again. `file_label` names the source of the override in errors.
    pub fn with_override(
        &self,
        key_path: &str,
        value: toml::Value,
        file_label: &str,
    ) -> Result<ResolvedCase, InputError> {
        let mut table = self.to_table()?;
        apply_override(&mut table, key_path, value).map_err(|reason| InputError::new(file_label, key_path, reason))?;
        resolve_table(table, file_label, None)
    }

    /// The erodent's mass m = ρ·π·d³/6, kg.
    pub fn erodent_mass(&self) -> f64 {
        self.erodent.density * std::f64::consts::PI * self.erodent.diameter.powi(3) / 6.0
    }
}

// ---------------------------------------------------------------------------------------------
// Loading
// ---------------------------------------------------------------------------------------------

/// Reads, resolves and validates a case file. Errors name `path` as given.
pub fn load_case(path: &Path) -> Result<ResolvedCase, InputError> {
    let label = path.display().to_string();
    let text = read_input_file(path, &label)?;
    parse_case_str(&text, &label)
}

/// The built-in quickstart case ([`QUICKSTART`]), resolved and validated.
pub fn quickstart() -> Result<ResolvedCase, InputError> {
    parse_case_str(QUICKSTART, QUICKSTART_LABEL)
}

/// Parses, resolves and validates case text; `file_label` is the file named in errors.
///
/// Errors: syntax errors as `file: line L, column C: message`; unknown keys as
/// `file: section.key: unknown key (...)`; wrong types as `file: section.key: invalid type ...`;
/// range checks as in [`validate`].
pub fn parse_case_str(text: &str, file_label: &str) -> Result<ResolvedCase, InputError> {
    let table = parse_table(text, file_label)?;
    resolve_table(table, file_label, Some(text))
}

/// Reads a UTF-8 input file; a missing or unreadable file is an [`InputError`] with key
/// `file`.
pub(crate) fn read_input_file(path: &Path, label: &str) -> Result<String, InputError> {
    std::fs::read_to_string(path)
        .map_err(|e| InputError::new(label, "file", format!("cannot be read: {}", one_line(&e.to_string()))))
}

/// Parses TOML text into a table; syntax errors are located by line and column.
pub(crate) fn parse_table(text: &str, file_label: &str) -> Result<toml::Table, InputError> {
    text.parse::<toml::Table>().map_err(|e| {
        let key = match e.span() {
            Some(span) => line_column(text, span.start),
            None => "syntax".to_owned(),
        };
        InputError::new(file_label, key, one_line(e.message()))
    })
}

/// Checks a case table for unknown keys, deserialises, resolves and validates it. With `text`
/// (the source of `table`), type errors also carry their line and column.
pub(crate) fn resolve_table(
    table: toml::Table,
    file_label: &str,
    text: Option<&str>,
) -> Result<ResolvedCase, InputError> {
    check_unknown_keys(&table, file_label)?;
    let resolved: ResolvedCase = toml::Value::Table(table).try_into().map_err(|e: toml::de::Error| {
        let key = error_key_path(&e).unwrap_or_else(|| "case".to_owned());
        let mut reason = one_line(e.message());
        if let Some(text) = text {
            if let Err(located) = toml::from_str::<ResolvedCase>(text) {
                if let Some(span) = located.span() {
                    reason = format!("{reason} ({})", line_column(text, span.start));
                }
            }
        }
        InputError::new(file_label, key, reason)
    })?;
    validate(&resolved, file_label)?;
    Ok(resolved)
}

/// The schema as a table: every key of a resolved case with its default value.
fn schema() -> toml::Table {
    // A derived `Serialize` of plain numbers, strings and booleans cannot fail.
    toml::Table::try_from(ResolvedCase::default()).unwrap_or_default()
}

/// Rejects keys that are not in the schema (below `material`, anything goes).
fn check_unknown_keys(table: &toml::Table, file_label: &str) -> Result<(), InputError> {
    fn walk(user: &toml::Table, schema: &toml::Table, prefix: &str, file: &str) -> Result<(), InputError> {
        for (key, value) in user {
            let path = if prefix.is_empty() { key.clone() } else { format!("{prefix}.{key}") };
            if path == "material" {
                continue;
            }
            match schema.get(key) {
                None => {
                    let known: Vec<&str> = schema.keys().map(String::as_str).collect();
                    return Err(InputError::new(
                        file,
                        path,
                        format!("unknown key (expected one of: {})", known.join(", ")),
                    ));
                }
                Some(toml::Value::Table(sub_schema)) => {
                    if let toml::Value::Table(sub_user) = value {
                        walk(sub_user, sub_schema, &path, file)?;
                    }
                }
                Some(_) => {}
            }
        }
        Ok(())
    }
    walk(table, &schema(), "", file_label)
}

/// Sets `value` at the dotted `key_path` in a case table (as parsed from a case file), creating
/// missing sections. This is how sweeps vary a case.
///
/// Paths outside `material` must be keys of the case schema (`erodent.angle_deg`); paths below
/// `material` are free-form (`material.johnson-cook.damage.d3`) and are checked later by the
/// material loader. Types and ranges are checked when the table is resolved. Returns the reason
/// when the path is not a valid key path.
pub fn apply_override(table: &mut toml::Table, key_path: &str, value: toml::Value) -> Result<(), String> {
    let parts: Vec<&str> = key_path.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(format!("`{key_path}` is not a dotted key path"));
    }
    if parts[0] == "material" {
        if parts.len() < 2 {
            return Err(
                "a material override needs a key below `material`, e.g. material.johnson-cook.damage.d3".to_owned()
            );
        }
    } else {
        let schema = schema();
        let mut node = &schema;
        for (i, part) in parts.iter().enumerate() {
            let last = i + 1 == parts.len();
            match (node.get(*part), last) {
                (Some(toml::Value::Table(sub)), false) => node = sub,
                (Some(toml::Value::Table(_)), true) => {
                    return Err(format!("`{key_path}` is a section, not a key"));
                }
                (Some(_), true) => {}
                _ => return Err("unknown key path".to_owned()),
            }
        }
    }
    let (leaf, sections) = match parts.split_last() {
        Some(split) => split,
        None => return Err(format!("`{key_path}` is not a dotted key path")),
    };
    let mut node = table;
    let mut walked = String::new();
    for part in sections {
        if !walked.is_empty() {
            walked.push('.');
        }
        walked.push_str(part);
        let entry = node.entry((*part).to_owned()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        node = match entry {
            toml::Value::Table(t) => t,
            _ => return Err(format!("`{walked}` is a value, not a section")),
        };
    }
    node.insert((*leaf).to_owned(), value);
    Ok(())
}

/// `line L, column C` (1-based, columns in characters) of a byte offset in `text`.
pub(crate) fn line_column(text: &str, offset: usize) -> String {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    format!("line {line}, column {column}")
}

/// Collapses a possibly multi-line message into one line (the contract's one stderr line).
/// The key path a deserialisation error names: deserialising from a span-less value appends
/// "in `a.b`" to the message.
pub(crate) fn error_key_path(e: &toml::de::Error) -> Option<String> {
    e.to_string()
        .lines()
        .rev()
        .find_map(|l| l.strip_prefix("in `").and_then(|r| r.strip_suffix('`')).map(str::to_owned))
}

pub(crate) fn one_line(message: &str) -> String {
    message.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// A float as a TOML float literal: exponent form below 1e-3 and from 1e6 in magnitude
/// (`5.3e-6`, `4.1e11`), else decimal with at least one fractional digit (`3100.0`, `0.17`).
/// Both are the shortest digits that read back to the same `f64`.
fn toml_float(v: f64) -> String {
    if v.is_nan() {
        return "nan".to_owned();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf".to_owned() } else { "-inf".to_owned() };
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e6).contains(&a) {
        format!("{v:e}")
    } else if v == v.trunc() {
        format!("{v:.1}")
    } else {
        format!("{v}")
    }
}

/// A number formatted for error messages: integers without a decimal point (`-55`), small and
/// large magnitudes in exponent form (`5.3e-6`), others as the shortest round-trip decimal.
pub(crate) fn fmt_num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if (v == v.trunc() && a < 1e15) || (1e-3..1e6).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> InputError {
        match parse_case_str(text, "t.toml") {
            Ok(c) => panic!("expected an error for {text:?}, got {c:?}"),
            Err(e) => e,
        }
    }

    #[test]
    fn empty_file_resolves_to_all_defaults() {
        let c = parse_case_str("", "t.toml");
        assert_eq!(c, Ok(ResolvedCase::default()));
    }

    #[test]
    fn resolved_case_round_trips_through_its_toml() {
        let mut c = parse_case_str(
            "[target]\nmodel = \"cowper-symonds\"\nfinest_spacing = 7.1e-6\n\
             [erodent]\nangle_deg = 30\nseed = 987654321\n\
             [material.johnson-cook.damage]\nd3 = 1.2\n",
            "t.toml",
        )
        .unwrap_or_else(|e| panic!("{e}"));
        c.numerics.geometry_tolerance = 0.1 + 0.2; // a value with a long decimal expansion
        let text = c.to_toml_string().unwrap_or_else(|e| panic!("{e}"));
        let back = parse_case_str(&text, "case.toml").unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(back, c, "re-read case.toml differs:\n{text}");
        // Every key is written out.
        for key in ["finest_spacing", "kappa", "start_gap", "relaxation_damping", "confidence", "d3"] {
            assert!(text.contains(key), "`{key}` missing from resolved TOML:\n{text}");
        }
    }

    #[test]
    fn the_schema_table_of_the_defaults_reads_back_as_the_defaults() {
        // The full default table (every key written out) parses into the defaults: the serialised
        // and the deserialised forms of each key are the same declaration.
        let table = schema();
        let case: ResolvedCase = toml::Value::Table(table.clone()).try_into().unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(case, ResolvedCase::default());
        assert_eq!(table.len(), 6, "sections: {:?}", table.keys().collect::<Vec<_>>());
    }

    #[test]
    fn integer_values_are_accepted_for_real_keys() {
        let c =
            parse_case_str("[erodent]\nvelocity = 80\nangle_deg = 90\n", "t.toml").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((c.erodent.velocity, c.erodent.angle_deg), (80.0, 90.0));
    }

    #[test]
    fn syntax_error_is_located_by_line_and_column() {
        let e = err("[target]\nlevels = = 3\n");
        assert_eq!(e.file, "t.toml");
        assert!(e.key.starts_with("line 2, column"), "{e}");
    }

    #[test]
    fn unknown_nested_key_names_its_dotted_path() {
        let e = err("[erodent]\nvelocty = 3.0\n");
        assert_eq!(e.key, "erodent.velocty", "{e}");
        assert!(e.reason.starts_with("unknown key"), "{e}");
        let e = err("colour = 1\n");
        assert_eq!(e.key, "colour", "{e}");
    }

    #[test]
    fn wrong_type_names_key_and_location() {
        let e = err("[erodent]\n\nvelocity = \"fast\"\n");
        assert_eq!(e.key, "erodent.velocity", "{e}");
        assert!(e.reason.contains("line 3, column 12"), "{e}");
        let e = err("[target]\nlevels = 2.5\n");
        assert_eq!(e.key, "target.levels", "{e}");
    }

    #[test]
    fn negative_velocity_matches_the_contract_message() {
        let e = err("[erodent]\nvelocity = -55\n");
        assert_eq!(e.to_string(), "t.toml: erodent.velocity: must be > 0, got -55");
    }

    #[test]
    fn override_sets_schema_and_material_paths() {
        let mut t = toml::Table::new();
        apply_override(&mut t, "erodent.angle_deg", toml::Value::Integer(15)).unwrap_or_else(|e| panic!("{e}"));
        apply_override(&mut t, "material.johnson-cook.damage.d3", toml::Value::Float(1.2))
            .unwrap_or_else(|e| panic!("{e}"));
        let c = resolve_table(t, "t", None).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(c.erodent.angle_deg, 15.0);
        let d3 = c
            .material
            .get("johnson-cook")
            .and_then(|v| v.get("damage"))
            .and_then(|v| v.get("d3"))
            .and_then(toml::Value::as_float);
        assert_eq!(d3, Some(1.2));
    }

    #[test]
    fn override_rejects_unknown_paths_and_sections() {
        let mut t = toml::Table::new();
        for bad in ["erodent.angle", "erodent", "wind.speed", "material", "erodent..x", ""] {
            assert!(apply_override(&mut t, bad, toml::Value::Integer(1)).is_err(), "{bad:?} accepted");
        }
        assert!(t.is_empty(), "a rejected override changed the table: {t:?}");
    }

    #[test]
    fn with_override_revalidates() {
        let c = ResolvedCase::default();
        let e = c.with_override("erodent.angle_deg", toml::Value::Float(95.0), "s.toml");
        assert_eq!(e.map_err(|e| e.key), Err("erodent.angle_deg".to_owned()));
        let ok = c.with_override("erodent.impacts", toml::Value::Integer(3), "s.toml");
        assert_eq!(ok.map(|c| c.erodent.impacts), Ok(3));
    }

    #[test]
    fn toml_floats_read_back_exactly() {
        for v in [5.3e-6, 410e9, 3100.0, 0.17, 0.0, -55.0, 0.1 + 0.2, 1.0e-300, f64::MAX, 123456.789] {
            let text = format!("x = {}", toml_float(v));
            let back = text.parse::<toml::Table>().ok().and_then(|t| t.get("x").and_then(toml::Value::as_float));
            assert_eq!(back, Some(v), "{text}");
        }
        assert_eq!(toml_float(5.3e-6), "5.3e-6");
        assert_eq!(toml_float(410e9), "4.1e11");
        assert_eq!(toml_float(3100.0), "3100.0");
    }

    #[test]
    fn line_column_counts_characters() {
        assert_eq!(line_column("ab\ncdé = x", 9), "line 2, column 6");
        assert_eq!(line_column("", 5), "line 1, column 1");
    }

    #[test]
    fn numbers_in_messages_are_short() {
        assert_eq!(fmt_num(-55.0), "-55");
        assert_eq!(fmt_num(5.3e-6), "5.3e-6");
        assert_eq!(fmt_num(0.5), "0.5");
        assert_eq!(fmt_num(f64::NAN), "NaN");
    }

    #[test]
    fn quickstart_is_valid() {
        let q = quickstart().unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(q.erodent.impacts, 8);
        assert_eq!(q.model_name(), "johnson-cook");
    }
}
