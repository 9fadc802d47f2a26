//! # fvpm — Finite Volume Particle Method for repeated-impact erosion
//!
//! A meshless, Lagrangian FVPM solid-mechanics code that predicts how fast a metal target
//! (Ti-6Al-4V by default) erodes under repeated impacts of hard spheres.
//!
//! ## Method in brief
//!
//! * **Partition of unity** (method.md §1): particle `i` has a spherical top-hat kernel
//!   `Wᵢ = wᵢ 1[|x − xᵢ| < hᵢ]`, `ψᵢ = Wᵢ/Σₖ Wₖ`, volume `Vᵢ = ∫ψᵢ dx`; the body Ω is the union of
//!   supports.
//! * **Interaction vectors** (§1.2–2.2): `βᵢⱼ = Γᵢⱼ − Γⱼᵢ`,
//!   `Γᵢⱼ = −∫_{∂Bⱼ∩Bᵢ} wᵢwⱼ/(σ⁻σ⁺) nⱼ dS`, computed exactly by the arc method
//!   ([`geometry::interaction`]); closure `Σⱼβᵢⱼ + βᵇᵢ = 0` holds to round-off, and volumes are
//!   exact through the scalar twin of Γ. `dVᵢ/dt = Σⱼ(Γᵢⱼ·ẋⱼ − Γⱼᵢ·ẋᵢ) + βᵇᵢ·ẋᵢ`.
//! * **Momentum** (§3): `mᵢ u̇ᵢ = Σⱼ [½(σᵢ + σⱼ)βᵢⱼ + ½|βᵢⱼ|(Z_p Δu_n n + Z_s Δu_t)] + fᶜᵢ + mᵢg`
//!   (central traction plus an acoustic Riemann dissipation on limited, reconstructed jumps;
//!   between interior particles the stresses are reconstructed linearly to the pair midpoints
//!   with a clip, which cuts the plane-wave lag at 20 particles per wavelength from 1.8 % to
//!   0.56 %, `numerics.stress_reconstruction`),
//!   `σ = s − pI`, mass constant per particle (Lagrangian), `ρᵢ = mᵢ/Vᵢ`. Optional ALE shifting
//!   ([`solver::ale`], `numerics.ale_shift`): particles move with `uᵢ + δuᵢ` where their
//!   neighbourhood distorts, and mass, momentum and history cross the interfaces upwind at the
//!   rates `qᵢⱼ = Γᵢⱼ·δuⱼ − Γⱼᵢ·δuᵢ`.
//! * **Stress** (§4): `L̃ᵢ = [(1/2Vᵢ)Σⱼ(uⱼ − uᵢ)⊗βᵢⱼ] Mᵢ⁻¹`; `p = a²(ρ − ρ₀)`,
//!   `a² = E/(3ρ₀(1 − 2ν))`; Jaumann rate and radial return with rate-dependent yield
//!   (linear hardening, Cowper–Symonds, Johnson–Cook) and damage `D = Σ Δε̄ᵖ/ε_f`.
//! * **Contact** (§5): Hertz-based penalty `f = k_p (4/3)E*√R* δ^{3/2}` per particle, Coulomb
//!   friction with a Mindlin stick spring, a translating sphere (the study's equation of
//!   motion; spin optional), one after another or overlapping (`erodent.launch_interval`, several
//!   erodents in flight, erodent–erodent contact neglected); removal at `D ≥ 1`, the eroded mass being the removed particles'
//!   mass, the neighbours' volume growth booked as void volume (§6.3).
//! * **Time integration** (§4.4): kick–drift–kick with one geometry evaluation per step,
//!   `Δt = C min Δxᵢ/(c_L + |uᵢ|)` and the contact limit; the geometry of a sphere is
//!   re-evaluated only where its neighbourhood has deformed (BENCHMARKS.md).
//!
//! ## Module map and dependency direction
//!
//! ```text
//! math ← particles ← neighbours ← geometry ← solver ← run ← cli
//! math ← material ──────────────────────────↗   ↑
//! math ← contact ───────────────────────────────┘
//! case, io, diagnostics, correlations depend on the layers below `run`;
//! nothing below `run` depends on case/io/cli.
//! ```
//!
//! | module | what lives there |
//! | --- | --- |
//! | [`math`] | `Vec3`, `Mat3`, [`math::SymTensor3`] (Voigt, tensor shear) |
//! | [`par`] | disjoint-write slices and fixed-order reductions for rayon loops |
//! | [`particles`] | struct-of-arrays particle state, target generation with refinement levels, Morton ordering |
//! | [`neighbours`] | variable-radius cell lists with a Verlet skin; brute-force and kd-tree oracles |
//! | [`geometry`] | exact Γ, β, βᵇ and volumes of top-hat kernels |
//! | [`material`] | the pure `Constitutive` trait, EOS, radial return, strength and damage models (each strength model with its material-file table, `material::table`), material files |
//! | [`contact`] | rigid spheres, Hertz penalty, friction, impact records |
//! | [`solver`] | one time step in named stages, a file each: `state` (the world), `params`, `workspace`, `time_step`, `integrator` (kicks, drift, body forces), `geometry_refresh`, `dirty_watch` (which spheres the amortised dirty test visits), `kinematics`, `constitutive`, `fluxes`, `stress_gradients` (the curvature correction's ∇q, in AVX2 vectors), `contact_forces`, `removal`, `ale`, `multirate` (level l at 2ˡ Δt, `numerics.multirate`), `pair_lanes` (pass A in AVX2 lanes) |
//! | [`run`] | the impact loop (`Simulation::run_with`, which writes nothing itself) and its observers (`observer`: the run folder's frames, checkpoints and summaries; `progress`: the progress bar on a terminal, log lines otherwise), impact sequence, steady-state detection, crater geometry, sweeps, calibration (Nelder–Mead) |
//! | [`case`] | case, sweep and calibration files (serde, validation) |
//! | [`io`] | atomic writes, `summary.json`/`impacts.csv`/`failures.csv`, VTKHDF fields and their XDMF sidecar, checkpoints |
//! | [`diagnostics`] | geometry-quality report |
//! | [`correlations`] | analytical erosion models (Finnie, Bitter, semi-empirical, Dong et al.) |
//! | [`cli`] | the `fvpm` command line |
#![warn(missing_docs)]

pub mod case;
pub mod cli;
pub mod contact;
pub mod correlations;
pub mod diagnostics;
pub mod error;
pub mod geometry;
pub mod io;
pub mod material;
pub mod math;
pub mod neighbours;
pub mod par;
pub mod particles;
pub mod run;
pub mod solver;
