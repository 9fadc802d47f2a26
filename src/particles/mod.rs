//! Per-particle state of the target, struct-of-arrays.
//!
//! Index `i` is valid only until the next compaction (`removal`); anything that outlives a
//! step keys by the stable [`ParticleId`].

pub mod lattice;
pub mod ordering;

use crate::math::{SymTensor3, Vec3};
use serde::{Deserialize, Serialize};

/// Stable particle tag, unchanged by removal and reordering.
pub type ParticleId = u64;

/// History variables shared by every strength and damage model (deal.II `PointHistory`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlasticState {
    /// Equivalent plastic strain ε̄ᵖ (–).
    pub eqps: f64,
    /// Equivalent plastic strain rate ε̄̇ᵖ of the last step (1/s).
    pub eqps_rate: f64,
    /// Damage D = Σ Δε̄ᵖ/ε_f (–); the particle is removed at D ≥ 1.
    pub damage: f64,
    /// Accumulated plastic work density wᵖ = Σ σ_y Δε̄ᵖ (J/m³).
    pub plastic_work: f64,
    /// Peak von Mises stress seen so far (Pa).
    pub peak_von_mises: f64,
}

/// All per-particle state of the target, struct-of-arrays (one `Vec` per field).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Particles {
    /// Stable tag.
    pub id: Vec<ParticleId>,
    /// Refinement level, 0 = finest.
    pub level: Vec<u8>,
    /// Position x (m).
    pub position: Vec<Vec3>,
    /// Velocity u (m/s).
    pub velocity: Vec<Vec3>,
    /// Nominal spacing Δx of the particle's level (m).
    pub spacing: Vec<f64>,
    /// Support radius h = κ Δx of the top-hat kernel (m).
    pub support_radius: Vec<f64>,
    /// FVPM volume Vᵢ = ∫ψᵢ dx (m³).
    pub volume: Vec<f64>,
    /// Mass mᵢ = ρ₀ Vᵢ(0) (kg), constant in the Lagrangian scheme.
    pub mass: Vec<f64>,
    /// Void volume V̂ᵢ (m³): the part of the geometric volume Vᵢ that holds no material of
    /// particle i. When a neighbour is removed, Vᵢ jumps up by its share of the hole; when the
    /// exact geometry is re-evaluated, Vᵢ jumps by the amortisation drift. Both jumps are added
    /// here, so `ρᵢ = mᵢ/(Vᵢ − V̂ᵢ)` and the mass stay as they were (no pressure jump, no mass
    /// handed over). 0 for an intact target.
    #[serde(default)]
    pub void_volume: Vec<f64>,
    /// Density ρᵢ = mᵢ / (Vᵢ − V̂ᵢ) (kg/m³).
    pub density: Vec<f64>,
    /// Pressure p = a²(ρ − ρ₀) (Pa, positive in compression).
    pub pressure: Vec<f64>,
    /// Deviatoric Cauchy stress s (Pa).
    pub stress_dev: Vec<SymTensor3>,
    /// Plastic history.
    pub plastic: Vec<PlasticState>,
    /// `true` for particles of the fixed bottom layer (prescribed zero velocity).
    pub fixed: Vec<bool>,
    /// Damping coefficient of the absorbing outer layers (1/s), 0 in the interior.
    pub damping: Vec<f64>,
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// `true` when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Total mass Σ mᵢ (kg), summed in index order.
    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }

    /// Material volume Vᵢ − V̂ᵢ of particle `i` (m³): the volume its mass fills.
    #[inline]
    pub fn material_volume(&self, i: usize) -> f64 {
        self.volume[i] - self.void_volume[i]
    }

    /// Total linear momentum Σ mᵢ uᵢ (kg m/s), summed in index order.
    pub fn total_momentum(&self) -> Vec3 {
        self.mass.iter().zip(&self.velocity).fold(Vec3::zeros(), |acc, (m, v)| acc + v * *m)
    }

    /// Appends one particle at rest with undeformed state.
    pub fn push(&mut self, id: ParticleId, level: u8, x: Vec3, spacing: f64, h: f64) {
        self.id.push(id);
        self.level.push(level);
        self.position.push(x);
        self.velocity.push(Vec3::zeros());
        self.spacing.push(spacing);
        self.support_radius.push(h);
        self.volume.push(0.0);
        self.mass.push(0.0);
        self.void_volume.push(0.0);
        self.density.push(0.0);
        self.pressure.push(0.0);
        self.stress_dev.push(SymTensor3::ZERO);
        self.plastic.push(PlasticState::default());
        self.fixed.push(false);
        self.damping.push(0.0);
    }

    /// Keeps only the particles with `keep[i]`, preserving order (stable compaction).
    pub fn retain(&mut self, keep: &[bool]) {
        fn r<T: Copy>(v: &mut Vec<T>, keep: &[bool]) {
            let mut k = 0;
            for i in 0..v.len() {
                if keep[i] {
                    v[k] = v[i];
                    k += 1;
                }
            }
            v.truncate(k);
        }
        r(&mut self.id, keep);
        r(&mut self.level, keep);
        r(&mut self.position, keep);
        r(&mut self.velocity, keep);
        r(&mut self.spacing, keep);
        r(&mut self.support_radius, keep);
        r(&mut self.volume, keep);
        r(&mut self.mass, keep);
        r(&mut self.void_volume, keep);
        r(&mut self.density, keep);
        r(&mut self.pressure, keep);
        r(&mut self.stress_dev, keep);
        r(&mut self.plastic, keep);
        r(&mut self.fixed, keep);
        r(&mut self.damping, keep);
    }
}
