//! Target block generation with nested refinement levels.
//!
//! Geometry (all lengths in m): the material occupies `z ≤ 0`, the top surface is `z = 0`,
//! centred on `x = y = 0`. Level 0 (finest, spacing Δx₀) fills the box
//! `|x|, |y| ≤ W₀/2, −D₀ ≤ z ≤ 0`; level `l` (spacing Δx_l = 2ˡ Δx₀) fills the shell between
//! box `l−1` and box `l`, which adds `buffer_layers` layers of level `l` on the sides and below.
//! Box sizes are rounded up to multiples of the coarsest spacing so every level's cubic cells
//! tile its shell exactly; a particle sits at the centre of its cell with support radius
//! `h = κ Δx_l`. Since `κ > √3/2` makes each ball cover its own cell, the union of supports
//! covers the whole block, level interfaces included (no coverage holes).

use super::Particles;
use crate::math::Vec3;

/// What the target generator needs (a plain struct: the case layer fills it).
#[derive(Clone, Debug, PartialEq)]
pub struct TargetSpec {
    /// Spacing of the finest level Δx₀ (m).
    pub finest_spacing: f64,
    /// Number of refinement levels (≥ 1).
    pub levels: u32,
    /// Support radius factor κ, h = κΔx (–).
    pub kappa: f64,
    /// Lateral size of the finest box W₀ (m).
    pub fine_width: f64,
    /// Depth of the finest box D₀ (m).
    pub fine_depth: f64,
    /// Layers each coarser level adds around the finer box (–).
    pub buffer_layers: u32,
    /// Bottom layers with prescribed zero velocity (–).
    pub fixed_layers: u32,
    /// Outer layers (sides and bottom, coarsest level) with absorbing damping (–).
    pub damping_layers: u32,
}

/// Half-width and depth of each level's outer box (m).
#[derive(Clone, Debug, PartialEq)]
pub struct LevelBoxes {
    /// Spacing per level (m).
    pub spacing: Vec<f64>,
    /// Half-width per level (m).
    pub half_width: Vec<f64>,
    /// Depth per level (m).
    pub depth: Vec<f64>,
}

impl TargetSpec {
    /// Box sizes per level, rounded up to multiples of the coarsest spacing.
    pub fn boxes(&self) -> LevelBoxes {
        let nl = self.levels.max(1) as usize;
        let coarse = self.finest_spacing * 2f64.powi(nl as i32 - 1);
        let round_up = |v: f64| (v / coarse - 1e-9).ceil().max(1.0) * coarse;
        let mut b = LevelBoxes { spacing: vec![], half_width: vec![], depth: vec![] };
        let mut hw = round_up(0.5 * self.fine_width);
        let mut d = round_up(self.fine_depth);
        for l in 0..nl {
            let dx = self.finest_spacing * 2f64.powi(l as i32);
            if l > 0 {
                hw = round_up(hw + self.buffer_layers as f64 * dx);
                d = round_up(d + self.buffer_layers as f64 * dx);
            }
            b.spacing.push(dx);
            b.half_width.push(hw);
            b.depth.push(d);
        }
        b
    }

    /// Particle count per level without building the target, in floating point so that a
    /// lattice of any size is counted without wrapping: `nₓ² n_z` of the level's box minus that
    /// of the box inside it, `nₓ = round(2 half-width/Δx)`, `n_z = round(depth/Δx)`.
    pub fn count_per_level_f64(&self) -> Vec<f64> {
        let b = self.boxes();
        (0..b.spacing.len())
            .map(|l| {
                let dx = b.spacing[l];
                let n = |hw: f64, d: f64| (2.0 * hw / dx).round().powi(2) * (d / dx).round();
                let inner = if l == 0 { 0.0 } else { n(b.half_width[l - 1], b.depth[l - 1]) };
                n(b.half_width[l], b.depth[l]) - inner
            })
            .collect()
    }

    /// Particle count per level without building the target (exact for every lattice that
    /// [`TargetSpec::count_per_level_f64`] counts below 2⁵³; callers refuse larger ones first).
    pub fn count_per_level(&self) -> Vec<usize> {
        self.count_per_level_f64().into_iter().map(|c| c as usize).collect()
    }

    /// Builds the target: positions, spacings, support radii, fixed and damping flags. Volumes,
    /// masses and densities are set later from the exact geometry. Particle ids are 0..n in
    /// generation order (level by level, then z, y, x).
    pub fn build(&self) -> Particles {
        let b = self.boxes();
        let nl = b.spacing.len();
        let mut p = Particles::default();
        let mut id = 0u64;
        let outer_hw = b.half_width[nl - 1];
        let outer_d = b.depth[nl - 1];
        let dxc = b.spacing[nl - 1];
        for l in 0..nl {
            let dx = b.spacing[l];
            let (hw, d) = (b.half_width[l], b.depth[l]);
            let nx = (2.0 * hw / dx).round() as i64;
            let nz = (d / dx).round() as i64;
            for k in 0..nz {
                let z = -(k as f64 + 0.5) * dx;
                for jy in 0..nx {
                    let y = -hw + (jy as f64 + 0.5) * dx;
                    for ix in 0..nx {
                        let x = -hw + (ix as f64 + 0.5) * dx;
                        if l > 0 {
                            let (ihw, id_) = (b.half_width[l - 1], b.depth[l - 1]);
                            if x.abs() < ihw && y.abs() < ihw && -z < id_ {
                                continue;
                            }
                        }
                        p.push(id, l as u8, Vec3::new(x, y, z), dx, self.kappa * dx);
                        let i = p.len() - 1;
                        p.fixed[i] = z < -outer_d + self.fixed_layers as f64 * dxc;
                        // Damping ramp: 0 inside, rising quadratically to 1 at the outer faces.
                        let band = self.damping_layers as f64 * dxc;
                        if band > 0.0 {
                            let dist = (outer_hw - x.abs()).min(outer_hw - y.abs()).min(outer_d + z);
                            let r = ((band - dist) / band).clamp(0.0, 1.0);
                            p.damping[i] = r * r;
                        }
                        id += 1;
                    }
                }
            }
        }
        p
    }

    /// Volume of the block (the union of cells), m³.
    pub fn block_volume(&self) -> f64 {
        let b = self.boxes();
        let l = b.spacing.len() - 1;
        4.0 * b.half_width[l] * b.half_width[l] * b.depth[l]
    }
}
