//! Crater geometry from the target's top surface: depth, lip height and volume below the
//! original surface, per impact.
//!
//! The body is the union of the particles' supports (method.md §1), so its top surface over a
//! point (x, y) is the height map
//!
//! `H(x, y) = maxᵢ { zᵢ + √(hᵢ² − dᵢ²) : dᵢ² = (x − xᵢ)² + (y − yᵢ)² < hᵢ² }`.
//!
//! It is sampled on a square grid over the finest box (spacing half the finest particle
//! spacing), for the initial lattice and for the deformed target, and compared cell by cell
//! (the bumps of the union of spheres are the same in both, so a flat, untouched target gives
//! exactly zero):
//!
//! * crater depth `max (H₀ − H)` — the deepest point below the original surface (m);
//! * lip height `max (H − H₀)` — the highest point raised above it (m);
//! * crater volume `Σ (H₀ − H) ΔA` — the net volume below the original surface (m³): removed
//!   and pushed-down material less the raised lips.
//!
//! Cells that no support covers now (a hole through the top layer cannot happen before the
//! whole fine box is eroded) are left out.

use crate::particles::Particles;

/// Top-surface height map of the union of supports on a square grid centred on x = y = 0.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightMap {
    /// Grid spacing (m).
    pub step: f64,
    /// Cells per side (odd: a cell centre at x = y = 0).
    pub n: usize,
    /// Heights `H` (m), row-major in y then x; `−∞` where no support covers the cell centre.
    pub heights: Vec<f64>,
}

impl HeightMap {
    /// The height map of `p` over `|x|, |y| ≤ half_width` with spacing `step`.
    pub fn of(p: &Particles, half_width: f64, step: f64) -> HeightMap {
        let half = (half_width / step).floor().max(0.0) as usize;
        Self::on_grid(p, 2 * half + 1, step)
    }

    /// The height map of `p` on the grid of `self` (same cells, so the two compare cell by cell).
    pub fn same_grid(&self, p: &Particles) -> HeightMap {
        Self::on_grid(p, self.n, self.step)
    }

    fn on_grid(p: &Particles, n: usize, step: f64) -> HeightMap {
        let half = n / 2;
        let half_width = half as f64 * step;
        let mut heights = vec![f64::NEG_INFINITY; n * n];
        let origin = -(half as f64) * step;
        for (x, &h) in p.position.iter().zip(&p.support_radius) {
            // Only supports that reach into the grid.
            if x.x.abs() > half_width + h || x.y.abs() > half_width + h {
                continue;
            }
            let lo = |c: f64| (((c - h - origin) / step).ceil().max(0.0) as usize).min(n);
            let hi = |c: f64| ((((c + h - origin) / step).floor() + 1.0).max(0.0) as usize).min(n);
            for iy in lo(x.y)..hi(x.y) {
                let dy = origin + iy as f64 * step - x.y;
                for ix in lo(x.x)..hi(x.x) {
                    let dx = origin + ix as f64 * step - x.x;
                    let d2 = dx * dx + dy * dy;
                    if d2 < h * h {
                        let top = x.z + (h * h - d2).sqrt();
                        let cell = &mut heights[iy * n + ix];
                        if top > *cell {
                            *cell = top;
                        }
                    }
                }
            }
        }
        HeightMap { step, n, heights }
    }
}

/// Depth, lip height and net volume of the crater (see the module docs).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CraterGeometry {
    /// `max (H₀ − H)`, ≥ 0 (m).
    pub depth_m: f64,
    /// `max (H − H₀)`, ≥ 0 (m).
    pub lip_height_m: f64,
    /// `Σ (H₀ − H) ΔA` (m³).
    pub volume_m3: f64,
}

/// The crater of `now` against the `initial` map (the same grid).
pub fn crater_geometry(initial: &HeightMap, now: &HeightMap) -> CraterGeometry {
    debug_assert!(initial.n == now.n && initial.step == now.step, "height maps on different grids");
    let mut g = CraterGeometry::default();
    let area = now.step * now.step;
    for (&h0, &h) in initial.heights.iter().zip(&now.heights) {
        if h0.is_finite() && h.is_finite() {
            let down = h0 - h;
            g.depth_m = g.depth_m.max(down);
            g.lip_height_m = g.lip_height_m.max(-down);
            g.volume_m3 += down * area;
        }
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::lattice::TargetSpec;

    fn target() -> Particles {
        TargetSpec {
            finest_spacing: 1e-5,
            levels: 1,
            kappa: 1.05,
            fine_width: 1.2e-4,
            fine_depth: 4e-5,
            buffer_layers: 2,
            fixed_layers: 1,
            damping_layers: 0,
        }
        .build()
    }

    #[test]
    fn an_untouched_target_has_no_crater_and_a_pressed_patch_has_its_depth_and_volume() {
        let p0 = target();
        let (hw, step) = (4e-5, 5e-6);
        let m0 = HeightMap::of(&p0, hw, step);
        assert!(m0.heights.iter().all(|h| h.is_finite()), "the top layer covers the grid");
        assert_eq!(crater_geometry(&m0, &m0.same_grid(&p0)), CraterGeometry::default());

        // Push every particle within 15 µm of the axis down by 2 µm, raise the ring 25–35 µm
        // by 1 µm: the deepest point is 2 µm down, the lip 1 µm up.
        let mut p = p0.clone();
        for x in p.position.iter_mut() {
            let r = x.x.hypot(x.y);
            if r < 1.5e-5 {
                x.z -= 2e-6;
            } else if (2.5e-5..3.5e-5).contains(&r) {
                x.z += 1e-6;
            }
        }
        let g = crater_geometry(&m0, &m0.same_grid(&p));
        assert!((g.depth_m - 2e-6).abs() < 1e-12, "depth {:e}", g.depth_m);
        assert!((g.lip_height_m - 1e-6).abs() < 1e-12, "lip {:e}", g.lip_height_m);
        // Removing the top particles over the axis digs at least a particle spacing deep.
        let mut q = p0.clone();
        let top = q.position.iter().map(|x| x.z).fold(f64::MIN, f64::max);
        let keep: Vec<bool> = q.position.iter().map(|x| !(x.z == top && x.x.hypot(x.y) < 1e-5)).collect();
        q.retain(&keep);
        let g = crater_geometry(&m0, &m0.same_grid(&q));
        assert!(g.depth_m > 0.9e-5 && g.volume_m3 > 0.0 && g.lip_height_m == 0.0, "{g:?}");
    }
}
