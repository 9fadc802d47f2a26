//! Counting-sort cell lists for variable support radii: the production search.
//!
//! Particles are binned into radius classes (`⌊log₂(h/h_min) + ½⌋`, so one class per refinement
//! level), and each class gets its own uniform grid with cell size `2 h_max,class + skin`. A
//! query of particle `i` against class `c` visits the cells within `h_i + h_max,c + skin`; the
//! exact test `|x_i − x_j| < h_i + h_j + skin` filters the visited particles. Cells store particle
//! indices in ascending order, so results are deterministic.

use super::NeighbourCsr;
use crate::math::Vec3;
use crate::par::SyncSlice;
use rayon::prelude::*;

/// Uniform grid of one radius class.
#[derive(Clone, Debug, Default)]
struct ClassGrid {
    h_max: f64,
    cell: f64,
    origin: Vec3,
    dims: [usize; 3],
    /// Prefix offsets into `items`, length cells + 1.
    cell_start: Vec<u32>,
    /// Particle indices sorted by cell, ascending within each cell.
    items: Vec<u32>,
}

impl ClassGrid {
    #[inline]
    fn coord(&self, x: &Vec3) -> [i64; 3] {
        let r = (x - self.origin) / self.cell;
        [r.x.floor() as i64, r.y.floor() as i64, r.z.floor() as i64]
    }
    #[inline]
    fn flat(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }
    /// Visits every particle of this class in the cells overlapping the ball (centre, r).
    #[inline]
    fn visit(&self, centre: &Vec3, r: f64, mut f: impl FnMut(u32)) {
        if self.items.is_empty() {
            return;
        }
        let lo = self.coord(&(centre - Vec3::repeat(r)));
        let hi = self.coord(&(centre + Vec3::repeat(r)));
        let clamp = |v: i64, d: usize| v.clamp(0, d as i64 - 1) as usize;
        if hi.iter().zip(self.dims.iter()).any(|(&h, _)| h < 0)
            || lo.iter().zip(self.dims.iter()).any(|(&l, &d)| l >= d as i64)
        {
            return;
        }
        let (x0, x1) = (clamp(lo[0], self.dims[0]), clamp(hi[0], self.dims[0]));
        let (y0, y1) = (clamp(lo[1], self.dims[1]), clamp(hi[1], self.dims[1]));
        let (z0, z1) = (clamp(lo[2], self.dims[2]), clamp(hi[2], self.dims[2]));
        for cz in z0..=z1 {
            for cy in y0..=y1 {
                let base = self.flat([x0, cy, cz]);
                let a = self.cell_start[base] as usize;
                let b = self.cell_start[base + (x1 - x0) + 1] as usize;
                for &p in &self.items[a..b] {
                    f(p);
                }
            }
        }
    }
}

/// Per-radius-class cell lists over one configuration.
#[derive(Clone, Debug, Default)]
pub struct CellList {
    classes: Vec<ClassGrid>,
    class_of: Vec<u8>,
    skin: f64,
    scratch: Vec<u32>,
}

impl CellList {
    /// Builds the grids for `positions`/`radii` with the given skin (m).
    pub fn build(&mut self, positions: &[Vec3], radii: &[f64], skin: f64) {
        let n = positions.len();
        self.class_of.clear();
        self.skin = skin;
        if n == 0 {
            self.classes.clear();
            return;
        }
        let h_min = radii.iter().cloned().fold(f64::INFINITY, f64::min);
        self.class_of.extend(radii.iter().map(|&h| ((h / h_min).log2() + 0.5).floor().clamp(0.0, 15.0) as u8));
        let nclass = *self.class_of.iter().max().unwrap_or(&0) as usize + 1;
        let mut lo = positions[0];
        let mut hi = positions[0];
        for x in positions {
            lo = lo.inf(x);
            hi = hi.sup(x);
        }
        self.classes.resize(nclass, ClassGrid::default());
        for (c, g) in self.classes.iter_mut().enumerate() {
            g.h_max = 0.0;
            for (i, &h) in radii.iter().enumerate() {
                if self.class_of[i] as usize == c {
                    g.h_max = g.h_max.max(h);
                }
            }
            g.cell = (2.0 * g.h_max + skin).max(f64::MIN_POSITIVE);
            g.origin = lo;
            for k in 0..3 {
                g.dims[k] = (((hi[k] - lo[k]) / g.cell).floor() as usize + 1).max(1);
            }
            let ncell = g.dims[0] * g.dims[1] * g.dims[2];
            g.cell_start.clear();
            g.cell_start.resize(ncell + 1, 0);
            // Counting sort, ascending particle index within each cell.
            for (i, x) in positions.iter().enumerate() {
                if self.class_of[i] as usize == c {
                    let q = g.coord(x);
                    let f = g.flat([q[0] as usize, q[1] as usize, q[2] as usize]);
                    g.cell_start[f + 1] += 1;
                }
            }
            for k in 0..ncell {
                g.cell_start[k + 1] += g.cell_start[k];
            }
            g.items.resize(g.cell_start[ncell] as usize, 0);
            self.scratch.clear();
            self.scratch.extend_from_slice(&g.cell_start[..ncell]);
            for (i, x) in positions.iter().enumerate() {
                if self.class_of[i] as usize == c {
                    let q = g.coord(x);
                    let f = g.flat([q[0] as usize, q[1] as usize, q[2] as usize]);
                    g.items[self.scratch[f] as usize] = i as u32;
                    self.scratch[f] += 1;
                }
            }
        }
    }

    /// Fills `out` with all pairs `|x_i − x_j| < h_i + h_j + skin` (i ≠ j), rows sorted, and
    /// their mirror slots. `counts` is scratch.
    pub fn pairs_within_into(
        &self,
        positions: &[Vec3],
        radii: &[f64],
        skin: f64,
        counts: &mut Vec<u32>,
        out: &mut NeighbourCsr,
    ) {
        let n = positions.len();
        let each = |i: usize, mut f: &mut dyn FnMut(u32)| {
            let xi = positions[i];
            let hi = radii[i];
            for g in &self.classes {
                g.visit(&xi, hi + g.h_max + skin, |j| {
                    let ju = j as usize;
                    if ju != i && (positions[ju] - xi).norm() < hi + radii[ju] + skin {
                        f(j);
                    }
                });
            }
            let _ = &mut f;
        };
        counts.clear();
        counts.resize(n, 0);
        counts.par_iter_mut().enumerate().for_each(|(i, c)| {
            let mut k = 0u32;
            each(i, &mut |_| k += 1);
            *c = k;
        });
        out.ptr.clear();
        out.ptr.push(0);
        let mut acc = 0u32;
        for &c in counts.iter() {
            acc += c;
            out.ptr.push(acc);
        }
        super::resize_with_slack(&mut out.index, acc as usize, 0);
        let ptr = &out.ptr;
        let idx = SyncSlice::new(&mut out.index);
        (0..n).into_par_iter().for_each(|i| {
            let (a, b) = (ptr[i] as usize, ptr[i + 1] as usize);
            // SAFETY: row i owns slots a..b.
            let row = unsafe { idx.slice_mut(a, b) };
            let mut w = 0usize;
            each(i, &mut |j| {
                row[w] = j;
                w += 1;
            });
            row.sort_unstable();
        });
        out.compute_mirror();
    }

    /// Indices of particles whose current centre is within `radius` of `centre`, ascending.
    /// Particles sit in the cells of their position at the last build and have moved less
    /// than skin/2 since, so the visited range is widened by skin/2.
    pub fn query_ball_into(&self, positions: &[Vec3], centre: &Vec3, radius: f64, out: &mut Vec<u32>) {
        out.clear();
        for g in &self.classes {
            g.visit(centre, radius + 0.5 * self.skin, |j| {
                if (positions[j as usize] - centre).norm() < radius {
                    out.push(j);
                }
            });
        }
        out.sort_unstable();
    }
}
