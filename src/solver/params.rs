//! Numerical parameters of the solver and their defaults (the case's `[numerics]` resolves into them).

use super::ale::AleParams;
use crate::math::Vec3;

/// Default acoustic CFL number, shared by the case's `numerics.cfl` and [`SolverParams`]. 0.45
/// instead of 0.3 (issue 16): 1.44× fewer steps per impact; on the coarse validation case
/// (45°, 60 impacts, 3 seeds) the erosion rate, the mean restitution and the mean peak force
/// stay within their scatter (BENCHMARKS.md "Time-step validation"). The erosion-20 case is
/// stable up to 0.8 and blows up at 1.0.
pub const DEFAULT_CFL: f64 = 0.45;

/// Default safety factor of the contact limit on Δt, shared by `numerics.contact_cfl` and
/// [`SolverParams`]. 0.9 instead of 0.6 raised the mean peak force by 15 % (3.2 standard errors)
/// on the validation case, so it stays at 0.6.
pub const DEFAULT_CONTACT_CFL: f64 = 0.6;

/// Default clip κ of the curvature correction of the central traction, shared by
/// `numerics.stress_reconstruction` and [`SolverParams::curvature_clip`].
pub const DEFAULT_CURVATURE_CLIP: f64 = 1.0;

/// Default geometry amortisation tolerance, shared by `numerics.geometry_tolerance` and
/// [`SolverParams::geometry_tolerance`]: a sphere is re-evaluated once a neighbour moved by
/// 0.005 Δx relative to it. On the quickstart impact 0.002 kept contact time, peak force and
/// restitution within 0.03 % of exact geometry every step, 0.01 within 0.24 % (BENCHMARKS.md
/// "Geometry amortisation"); 0.005 against 0.002 moved a default-resolution impact by < 0.1 %
/// and the coarse 3-seed erosion rate within its interval, with 2.7× fewer re-evaluations
/// (BENCHMARKS.md "A looser amortisation tolerance").
pub const DEFAULT_GEOMETRY_TOLERANCE: f64 = 0.005;

/// Default ALE parameters (Lagrangian: no shift; threshold 0.02 Δx), shared by
/// `numerics.ale_shift` / `numerics.ale_distortion` and [`SolverParams::ale`].
pub const DEFAULT_ALE: AleParams = AleParams { shift: 0.0, distortion: 0.02 };

/// Numerical parameters of the solver, with documented defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct SolverParams {
    /// Acoustic CFL number C in `Δt = C min Δxᵢ/(c_L + |uᵢ|)`. Default [`DEFAULT_CFL`].
    pub cfl: f64,
    /// Safety factor on the contact limit `2√(mᵢ/kᵢ)`. Default [`DEFAULT_CONTACT_CFL`].
    pub contact_cfl: f64,
    /// Verlet skin as a fraction of the finest spacing. Default 0.3.
    pub skin_fraction: f64,
    /// Limited linear reconstruction of the velocity jump in the Riemann term. Default true.
    pub reconstruct: bool,
    /// Clip κ of the curvature correction of the central traction (the mean of the limited
    /// linear reconstructions of the stresses at the pair midpoints, [`super::fluxes`]):
    /// `|cᵢⱼ| ≤ κ|qⱼ − qᵢ|`; 0 = central traction only. Default 1.
    pub curvature_clip: f64,
    /// Smallest det Mᵢ for which the gradient correction is applied. Default 0.05.
    pub min_moment_det: f64,
    /// Gravity g (m/s²). Default (0, 0, −9.81).
    pub gravity: Vec3,
    /// Peak rate of the absorbing outer layers, `f = −c(x) m u` (1/s). Default 0 (set by the run).
    pub boundary_damping: f64,
    /// Geometry amortisation: a sphere's interaction vectors are re-evaluated only when some
    /// neighbour has moved relative to it by more than `geometry_tolerance · Δxᵢ` since its last
    /// evaluation; volumes then follow the exact `dVᵢ/dt` of the current Γ (a discrete GCL).
    /// 0 = exact geometry every step (the reference, [`SolverParams::exact_geometry`]).
    /// Default [`DEFAULT_GEOMETRY_TOLERANCE`].
    pub geometry_tolerance: f64,
    /// Component mask on the particle velocities (1 = free, 0 = held at zero): (0,1,1)-type
    /// masks give plane or uniaxial-strain kinematics for verification. Default (1, 1, 1).
    pub velocity_constraint: Vec3,
    /// ALE particle shifting where the neighbourhood has distorted since the solver was built
    /// ([`super::ale`]). Default off (`shift = 0`; threshold 0.02 Δx).
    pub ale: AleParams,
    /// Two particles are connected (for the detection of detached fragments, [`super::removal`]) when
    /// their interface area |βᵢⱼ| is at least this fraction of the face area min(Δxᵢ, Δxⱼ)².
    /// Default 0.07: on a cubic lattice at κ = 1.05 the face, edge and corner pairs have
    /// |βᵢⱼ| ≥ 0.087 Δx² and the (2,0,0) pairs, whose supports overlap by a 0.1Δx sliver,
    /// 0.030–0.057 Δx², so a particle held only by such slivers is detached.
    pub connection_area_fraction: f64,
    /// Multi-rate stepping ([`super::multirate`]): refinement level l steps at `2ˡ Δt` (nested
    /// kick–drift–kick by pair class `min(lᵢ, lⱼ)`), a cycle of `2^{l_max}` substeps per
    /// [`super::Solver::advance`]. Default false (every level at the finest level's Δt).
    pub multirate: bool,
    /// What removes a particle by damage ([`super::removal`]). Default
    /// [`DamageRegularisation::Local`].
    pub damage_regularisation: DamageRegularisation,
    /// Factor on the impedances `Z_p = ρ̄c_L`, `Z_s = ρ̄c_S` of the acoustic Riemann dissipation
    /// of the pair fluxes ([`super::fluxes`]): 1 is the linear acoustic Riemann solver, 0 the
    /// central traction alone. Default 1.
    pub riemann_dissipation: f64,
}

/// The removal criterion (method.md §6.3–6.4).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum DamageRegularisation {
    /// A particle goes when its own damage reaches 1, `Dᵢ ≥ 1` (the study's rule).
    #[default]
    Local,
    /// A particle goes when the damage averaged over a ball of radius `length` (m) reaches 1,
    /// `D̄ᵢ ≥ 1` ([`super::nonlocal_damage`]).
    Nonlocal {
        /// The material length ℓ (m), the radius of the bell weight.
        length: f64,
    },
}

impl Default for SolverParams {
    fn default() -> Self {
        SolverParams {
            cfl: DEFAULT_CFL,
            contact_cfl: DEFAULT_CONTACT_CFL,
            skin_fraction: 0.3,
            reconstruct: true,
            curvature_clip: DEFAULT_CURVATURE_CLIP,
            min_moment_det: 0.05,
            gravity: Vec3::new(0.0, 0.0, -9.81),
            boundary_damping: 0.0,
            geometry_tolerance: DEFAULT_GEOMETRY_TOLERANCE,
            velocity_constraint: Vec3::new(1.0, 1.0, 1.0),
            ale: DEFAULT_ALE,
            connection_area_fraction: 0.07,
            multirate: false,
            damage_regularisation: DamageRegularisation::Local,
            riemann_dissipation: 1.0,
        }
    }
}

impl SolverParams {
    /// The defaults with exact geometry every step (`geometry_tolerance = 0`): the reference
    /// the amortised geometry is measured against, and what tests of the exact scheme use.
    pub fn exact_geometry() -> Self {
        SolverParams { geometry_tolerance: 0.0, ..Default::default() }
    }
}
