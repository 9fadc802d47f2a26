//! Removal with a length: integral nonlocal damage (method.md §6.4).
//!
//! The local rule removes particle i when its own damage `Dᵢ = Σ Δε̄ᵖ/ε_f` reaches 1: the
//! quantum of erosion is one particle and, where one impact's plastic layer is thinner than a
//! particle, `Dᵢ` samples a sub-particle field, so the erosion rate depends on Δx. The nonlocal
//! rule (Pijaudier-Cabot & Bažant, J. Eng. Mech. 113 (1987) 1512) removes particle i when the
//! average of the damage over a ball of radius ℓ reaches 1:
//!
//! `D̄ᵢ = Σⱼ αᵢⱼ Vⱼ Dⱼ / Σⱼ αᵢⱼ Vⱼ`, `αᵢⱼ = (1 − rᵢⱼ²/ℓ²)²` for `rᵢⱼ < ℓ`, 0 beyond,
//!
//! with `Vⱼ` the material volume `Vⱼ − V̂ⱼ` and the sums over the body only: the denominator
//! normalises the weight over the part of the ball that holds material, so a uniform field
//! averages to itself at a free surface too (Bažant & Jirásek, J. Eng. Mech. 128 (2002) 1119).
//! Removed particles stay in both sums with the centre, material volume and damage they were
//! removed with ([`Contributor::from_failure`]): the material they were is damaged material of
//! the body's history, and dropping it would lower the neighbours' averages, i.e. heal them.
//! Elasticity, plasticity and the local `Dⱼ` are untouched (they are the field averaged): only
//! the removal criterion is nonlocal, and a particle whose local D passed 1 stays until its
//! average does.
//!
//! Since `D̄ᵢ` is a weighted mean, `D̄ᵢ ≤ max Dⱼ` over the ball; a particle can fail only within
//! ℓ of a contributor with `Dⱼ ≥ 1`. [`NonlocalScratch::evaluate`] therefore averages only there,
//! over a grid of cell size ℓ built around those points, so the criterion costs nothing before
//! the first local damage reaches 1 and little after.

use super::FailureRecord;
use crate::math::Vec3;
use crate::particles::Particles;
use rayon::prelude::*;

/// Bell weight of the nonlocal average, `α = (1 − r²/ℓ²)²` for `r < ℓ`, else 0 (–); `r2` = r²
/// (m²), `length` = ℓ (m).
#[inline]
pub fn bell_weight(r2: f64, length: f64) -> f64 {
    let q = 1.0 - r2 / (length * length);
    if q > 0.0 {
        q * q
    } else {
        0.0
    }
}

/// One term of the nonlocal average: a centre, the material volume it stands for and its local
/// damage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contributor {
    /// Centre (m).
    pub x: Vec3,
    /// Material volume Vⱼ − V̂ⱼ (m³).
    pub volume: f64,
    /// Local damage Dⱼ (–).
    pub damage: f64,
}

impl Contributor {
    /// The contribution a removed particle keeps: its centre, material volume and local damage
    /// at removal. `None` for records without them (checkpoints written before the fields
    /// existed).
    pub fn from_failure(f: &FailureRecord) -> Option<Contributor> {
        let x = f.position?;
        Some(Contributor { x: Vec3::new(x[0], x[1], x[2]), volume: f.volume?, damage: f.damage? })
    }
}

/// A uniform grid of cubic cells of edge ℓ over a box, holding contributors sorted by cell
/// (a stable counting sort: within a cell, in the order they were added), so that the ball of
/// radius ℓ around any point lies in the 27 cells around the point's cell and every sum runs
/// in the same order whatever the thread count.
#[derive(Debug, Default)]
pub struct BallGrid {
    length: f64,
    origin: Vec3,
    dims: [usize; 3],
    /// `start[c]..start[c + 1]` are the items of cell c.
    start: Vec<u32>,
    items: Vec<Contributor>,
    /// Unsorted input and its cells (scratch kept across builds).
    added: Vec<(u32, Contributor)>,
}

impl BallGrid {
    /// Sets the grid over the box `[lo, hi]` with cells of edge `length`; clears its items.
    pub fn reset(&mut self, length: f64, lo: Vec3, hi: Vec3) {
        self.length = length;
        self.origin = lo;
        for k in 0..3 {
            self.dims[k] = (((hi[k] - lo[k]) / length).floor().max(0.0) as usize) + 1;
        }
        self.added.clear();
        self.items.clear();
        self.start.clear();
    }

    /// Cell coordinates of `x`, or `None` outside the grid.
    #[inline]
    fn cell_of(&self, x: &Vec3) -> Option<[usize; 3]> {
        let mut c = [0usize; 3];
        for k in 0..3 {
            let f = ((x[k] - self.origin[k]) / self.length).floor();
            if !(f >= 0.0 && (f as usize) < self.dims[k]) {
                return None;
            }
            c[k] = f as usize;
        }
        Some(c)
    }

    #[inline]
    fn flat(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// Adds a contributor (ignored outside the grid's box).
    pub fn add(&mut self, c: Contributor) {
        if let Some(cell) = self.cell_of(&c.x) {
            let f = self.flat(cell) as u32;
            self.added.push((f, c));
        }
    }

    /// Sorts the added contributors by cell; call once after the last [`BallGrid::add`].
    pub fn finish(&mut self) {
        let n_cells = self.cells();
        self.start.clear();
        self.start.resize(n_cells + 1, 0);
        for (c, _) in &self.added {
            self.start[*c as usize + 1] += 1;
        }
        for c in 0..n_cells {
            self.start[c + 1] += self.start[c];
        }
        self.items.clear();
        self.items.resize(self.added.len(), Contributor { x: Vec3::zeros(), volume: 0.0, damage: 0.0 });
        // `start[c]` walks through cell c's slots as its items are placed, then is restored.
        for (c, item) in &self.added {
            let slot = &mut self.start[*c as usize];
            self.items[*slot as usize] = *item;
            *slot += 1;
        }
        for c in (1..=n_cells).rev() {
            self.start[c] = self.start[c - 1];
        }
        self.start[0] = 0;
    }

    /// `(D̄(q), hot)`: the bell-weighted, body-normalised average of the damage over the ball of
    /// radius ℓ around `q` (module docs), and whether a contributor with `D ≥ 1` lies in the
    /// ball. `None` when no contributor of the grid lies in the ball.
    pub fn average(&self, q: &Vec3) -> Option<(f64, bool)> {
        let l = self.length;
        let mut lo = [0usize; 3];
        let mut hi = [0usize; 3];
        for k in 0..3 {
            let f = ((q[k] - self.origin[k]) / l).floor();
            let (a, b) = (f - 1.0, f + 1.0);
            if b < 0.0 || a >= self.dims[k] as f64 || f.is_nan() {
                return None;
            }
            lo[k] = a.max(0.0) as usize;
            hi[k] = (b as usize).min(self.dims[k] - 1);
        }
        let (mut num, mut den, mut hot) = (0.0, 0.0, false);
        for cz in lo[2]..=hi[2] {
            for cy in lo[1]..=hi[1] {
                for cx in lo[0]..=hi[0] {
                    let c = self.flat([cx, cy, cz]);
                    for it in &self.items[self.start[c] as usize..self.start[c + 1] as usize] {
                        let w = bell_weight((it.x - q).norm_squared(), l);
                        if w > 0.0 {
                            num += w * it.volume * it.damage;
                            den += w * it.volume;
                            hot |= it.damage >= 1.0;
                        }
                    }
                }
            }
        }
        (den > 0.0).then(|| (num / den, hot))
    }
}

/// The nonlocal criterion's buffers, kept across steps so the step does not allocate.
#[derive(Debug, Default)]
pub struct NonlocalScratch {
    grid: BallGrid,
    /// Per cell of `grid`: Chebyshev distance in cells to the nearest cell holding a
    /// contributor with D ≥ 1, capped at 3.
    reach: Vec<u8>,
    hot: Vec<Vec3>,
    candidates: Vec<u32>,
    values: Vec<f64>,
    /// `D̄ᵢ` of the particles evaluated by the last [`NonlocalScratch::evaluate`], NaN for the
    /// others (those that cannot fail: no contributor with D ≥ 1 within ℓ).
    pub nonlocal: Vec<f64>,
}

impl NonlocalScratch {
    /// Evaluates `D̄ᵢ` (module docs) with length ℓ = `length` (m) for the particles of `p` within
    /// ℓ of a contributor with `D ≥ 1` — a live particle or a removed one of `removed` — into
    /// [`NonlocalScratch::nonlocal`] (NaN elsewhere). Returns whether any `D̄ᵢ ≥ 1`; when it
    /// returns `false` before any average was taken, `nonlocal` is left as it was.
    pub fn evaluate(&mut self, length: f64, p: &Particles, removed: &[FailureRecord]) -> bool {
        self.hot.clear();
        let live_hot = (0..p.len()).filter(|&i| p.plastic[i].damage >= 1.0).map(|i| p.position[i]);
        let removed_hot = removed.iter().filter_map(Contributor::from_failure).filter(|c| c.damage >= 1.0).map(|c| c.x);
        self.hot.extend(live_hot.chain(removed_hot));
        if self.hot.is_empty() {
            return false;
        }
        // The box of the hot points, widened by 2ℓ: the candidates lie within ℓ of a hot point
        // and their contributors within ℓ of a candidate.
        let mut lo = self.hot[0];
        let mut hi = self.hot[0];
        for x in &self.hot {
            lo = lo.inf(x);
            hi = hi.sup(x);
        }
        let pad = Vec3::repeat(2.0 * length);
        self.grid.reset(length, lo - pad, hi + pad);
        self.mark_reach();
        self.candidates.clear();
        for i in 0..p.len() {
            let x = p.position[i];
            let r = self.reach_of(&x);
            if r <= 2 {
                self.grid.add(Contributor { x, volume: p.material_volume(i), damage: p.plastic[i].damage });
                if r <= 1 {
                    self.candidates.push(i as u32);
                }
            }
        }
        for c in removed.iter().filter_map(Contributor::from_failure) {
            if self.reach_of(&c.x) <= 2 {
                self.grid.add(c);
            }
        }
        self.grid.finish();
        let grid = &self.grid;
        self.values.clear();
        self.values.resize(self.candidates.len(), f64::NAN);
        self.values.par_iter_mut().zip(self.candidates.par_iter()).for_each(|(v, &i)| {
            if let Some((d, true)) = grid.average(&p.position[i as usize]) {
                *v = d;
            }
        });
        self.nonlocal.clear();
        self.nonlocal.resize(p.len(), f64::NAN);
        let mut any = false;
        for (&i, &v) in self.candidates.iter().zip(&self.values) {
            self.nonlocal[i as usize] = v;
            any |= v >= 1.0;
        }
        any
    }

    /// Chebyshev distance in cells from `x`'s cell to the nearest hot cell (3: beyond 2, or
    /// outside the grid).
    #[inline]
    fn reach_of(&self, x: &Vec3) -> u8 {
        self.grid.cell_of(x).map_or(3, |c| self.reach[self.grid.flat(c)])
    }

    /// Fills `reach` for the hot points: 0 in their cells, then the Chebyshev distance in cells
    /// up to 2 (3 beyond).
    fn mark_reach(&mut self) {
        let g = &self.grid;
        self.reach.clear();
        self.reach.resize(g.cells(), 3);
        for x in &self.hot {
            let Some(c) = g.cell_of(x) else { continue };
            for dz in -2i64..=2 {
                for dy in -2i64..=2 {
                    for dx in -2i64..=2 {
                        let n = [c[0] as i64 + dx, c[1] as i64 + dy, c[2] as i64 + dz];
                        if (0..3).any(|k| n[k] < 0 || n[k] >= g.dims[k] as i64) {
                            continue;
                        }
                        let d = dx.abs().max(dy.abs()).max(dz.abs()) as u8;
                        let f = g.flat([n[0] as usize, n[1] as usize, n[2] as usize]);
                        self.reach[f] = self.reach[f].min(d);
                    }
                }
            }
        }
    }
}
