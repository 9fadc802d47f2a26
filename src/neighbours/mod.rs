//! Neighbour search for variable support radii.
//!
//! Two particles interact when their top-hat supports overlap, `|x_i − x_j| < h_i + h_j`.
//! [`NeighbourSearch`] keeps a *candidate* list built with a Verlet skin
//! (`|x_i − x_j| < h_i + h_j + skin`) by a per-level cell list ([`cell_list`]) and rebuilds it
//! only when some particle has moved more than `skin/2` since the last build (LAMMPS
//! `neighbor->decide()`); every step the exact list is brought up to date from the candidates,
//! testing only the rows of the particles that moved far enough to flip a pair and rewriting
//! only the rows that changed (`ExactWatch`).
//! [`brute_force`] is the O(N²) reference the tests compare against, and [`kdtree`] wraps
//! kiddo as a second, independent oracle.

pub mod brute_force;
pub mod cell_list;
pub mod kdtree;

use crate::math::Vec3;
use rayon::prelude::*;

/// Symmetric neighbour lists in CSR form: the neighbours of particle `i` are
/// `index[ptr[i]..ptr[i+1]]`, sorted ascending; `mirror[s]` is the slot of the reverse entry
/// (for slot `s` = (i → j), `mirror[s]` = (j → i)).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NeighbourCsr {
    /// Row pointers, length n + 1.
    pub ptr: Vec<u32>,
    /// Neighbour indices.
    pub index: Vec<u32>,
    /// Slot of the reverse entry.
    pub mirror: Vec<u32>,
    /// First slot of each row whose neighbour index is above the row's ([`Self::upper_start`]),
    /// filled with `mirror` (empty: found by binary search instead).
    pub upper: Vec<u32>,
}

impl NeighbourCsr {
    /// Number of particles.
    pub fn n(&self) -> usize {
        self.ptr.len().saturating_sub(1)
    }
    /// Slot range of particle `i`.
    #[inline]
    pub fn range(&self, i: usize) -> std::ops::Range<usize> {
        self.ptr[i] as usize..self.ptr[i + 1] as usize
    }
    /// The first slot of row `i` whose neighbour index is above `i` (rows are sorted): the
    /// lower slots `j < i` are `range(i).start..upper_start(i)`, the upper ones the rest.
    #[inline]
    pub fn upper_start(&self, i: usize) -> usize {
        if self.upper.len() == self.n() {
            let u = self.upper[i] as usize;
            debug_assert_eq!(u, self.lower_end(i, i), "upper of row {i} out of step with the row");
            return u;
        }
        self.lower_end(i, i)
    }
    /// The end of row `i`'s prefix of neighbours with index below `bound` (rows are sorted).
    #[inline]
    pub fn lower_end(&self, i: usize, bound: usize) -> usize {
        prefix_end(&self.ptr, &self.index, i, bound)
    }
    /// Number of unique pairs (each is stored twice).
    pub fn pairs(&self) -> usize {
        self.index.len() / 2
    }
    /// Fills `mirror` and `upper` from `ptr` and `index` (binary search in the sorted rows).
    pub fn compute_mirror(&mut self) {
        let n = self.n();
        resize_with_slack(&mut self.mirror, self.index.len(), 0);
        resize_with_slack(&mut self.upper, n, 0);
        let ptr = &self.ptr;
        let index = &self.index;
        let mirror = crate::par::SyncSlice::new(&mut self.mirror);
        let upper = crate::par::SyncSlice::new(&mut self.upper);
        (0..n).into_par_iter().for_each(|i| {
            for s in ptr[i] as usize..ptr[i + 1] as usize {
                let j = index[s] as usize;
                let m = mirror_slot(ptr, index, i, j);
                // SAFETY: slot s belongs to row i only; rows are processed by one task each.
                unsafe { mirror.write(s, m) };
            }
            // SAFETY: entry i belongs to row i only.
            unsafe { upper.write(i, upper_slot(ptr, index, i)) };
        });
    }
    /// `true` when every slot has a valid reverse entry.
    pub fn is_symmetric(&self) -> bool {
        self.mirror.len() == self.index.len()
            && self
                .mirror
                .iter()
                .enumerate()
                .all(|(s, &m)| (m as usize) < self.index.len() && self.mirror[m as usize] as usize == s)
    }
}

/// Result of [`NeighbourSearch::update`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RebuildKind {
    /// The candidate list was rebuilt from the cell list.
    Rebuilt,
    /// The candidates were reused; only the exact list was filtered.
    Filtered,
}

/// Skin-based neighbour search: owns the candidate list, the exact list and the reference
/// positions of the last build.
#[derive(Debug, Default)]
pub struct NeighbourSearch {
    /// Verlet skin (m): candidates are pairs closer than `h_i + h_j + skin`.
    pub skin: f64,
    candidates: NeighbourCsr,
    exact: NeighbourCsr,
    reference_positions: Vec<Vec3>,
    grid: cell_list::CellList,
    counts: Vec<u32>,
    force_rebuild: bool,
    /// Number of candidate rebuilds so far.
    pub rebuilds: u64,
    /// Incremented whenever the exact list is rewritten (see [`NeighbourSearch::exact_generation`]).
    generation: u64,
    watch: ExactWatch,
    /// The previous exact list's storage, reused by the next partial rewrite.
    spare: NeighbourCsr,
}

/// Relative margin (of `hᵢ`) by which [`ExactWatch`] keeps its bound clear of rounding: the
/// distances and displacements it compares carry errors of a few ulps of the coordinates
/// (≈ 10⁻¹⁸ m here), six orders of magnitude below `10⁻⁶ hᵢ`.
const WATCH_MARGIN: f64 = 1e-6;

/// An exact list is rewritten from scratch once more than `n / MOVED_DIVISOR` particles have
/// moved since the last full filter (each such row is tested at every update).
const MOVED_DIVISOR: usize = 8;

/// What tells, without testing every candidate pair, which rows of the exact list can have
/// changed since the last full filter. At that filter every candidate pair had the gap
/// `gᵢⱼ = | |xᵢ − xⱼ| − (hᵢ + hⱼ) |`; since then `|xᵢ − xⱼ|` changed by at most `δᵢ + δⱼ`, with
/// `δᵢ = |xᵢ − xᵢ at the filter|`. With `mᵢ = minⱼ gᵢⱼ`, a particle is *quiet* while
/// `δᵢ < mᵢ/2 − μᵢ`; a pair of two quiet particles has `δᵢ + δⱼ < max(mᵢ, mⱼ) ≤ gᵢⱼ`, so it kept
/// its side of the criterion. A particle that was not quiet at some update since the filter has
/// *moved* (for good, until the next full filter): its row is tested whole at every update, and
/// a pair of two particles that never moved is as it was at the filter. So the rows that
/// changed are the changed rows of the moved particles and their partners in the pairs that
/// flipped; only those are filtered again, the others copied ([`NeighbourSearch::update`]),
/// which gives the list that filtering every pair gives ([`filter_exact`]).
#[derive(Debug, Default)]
struct ExactWatch {
    /// Positions and radii at the last full filter.
    positions: Vec<Vec3>,
    radii: Vec<f64>,
    /// `mᵢ` at the last full filter (m; ∞ for a row without candidates).
    gap: Vec<f64>,
    /// Not quiet at some update since the last full filter.
    moved: Vec<bool>,
    /// Rows to filter again at this update (scratch), and the list of those found first.
    rewrite: Vec<bool>,
    found: Vec<u32>,
    /// Row lengths of the new list (scratch).
    length: Vec<u32>,
}

impl ExactWatch {
    /// Whether the watch describes the last full filter of these particles (radii unchanged).
    fn covers(&self, positions: &[Vec3], radii: &[f64]) -> bool {
        let n = positions.len();
        self.positions.len() == n && self.gap.len() == n && self.moved.len() == n && self.radii == radii
    }

    /// Marks the particles that are not quiet as moved and the moved rows that differ from
    /// `current` as to be rewritten; returns the number of moved particles and whether any row
    /// differs.
    fn scan(&mut self, cand: &NeighbourCsr, x: &[Vec3], h: &[f64], current: &NeighbourCsr) -> (usize, bool) {
        let (x0, gap) = (&self.positions, &self.gap);
        self.rewrite.resize(x.len(), false);
        self.moved.par_iter_mut().zip(self.rewrite.par_iter_mut()).enumerate().with_min_len(256).for_each(
            |(i, (moved, rewrite))| {
                // Written so that a NaN displacement counts as not quiet.
                let quiet = (x[i] - x0[i]).norm() < 0.5 * gap[i] - WATCH_MARGIN * h[i];
                *moved |= !quiet;
                *rewrite = *moved && row_changed(cand, x, h, current, i);
            },
        );
        (self.moved.iter().filter(|&&m| m).count(), self.rewrite.iter().any(|&r| r))
    }

    /// Adds to the rows to rewrite the partners of the pairs that flipped in them (a pair is
    /// in both rows).
    fn add_partners(&mut self, cand: &NeighbourCsr, x: &[Vec3], h: &[f64], current: &NeighbourCsr) {
        self.found.clear();
        self.found.extend((0..self.rewrite.len() as u32).filter(|&i| self.rewrite[i as usize]));
        for &i in &self.found {
            let i = i as usize;
            let mut old = current.index[current.range(i)].iter().peekable();
            for s in cand.range(i) {
                let j = cand.index[s];
                let kept = overlap(x, h, i, j as usize);
                // Both rows are subsequences of the candidate row, in its order.
                let was = old.peek() == Some(&&j);
                if was {
                    old.next();
                }
                if kept != was {
                    self.rewrite[j as usize] = true;
                }
            }
        }
    }

    /// Records the positions and radii of a full filter (`gap` was filled by [`filter_exact`]).
    fn reset(&mut self, positions: &[Vec3], radii: &[f64]) {
        self.positions.clear();
        self.positions.extend_from_slice(positions);
        self.radii.clear();
        self.radii.extend_from_slice(radii);
        let n = positions.len();
        self.moved.clear();
        self.moved.resize(n, false);
        // The scratch of the partial rewrites, sized here rather than in the time-step loop.
        self.rewrite.resize(n, false);
        self.length.resize(n, 0);
        if self.found.capacity() < n {
            self.found.reserve(n - self.found.len());
        }
    }
}

/// The exact list with the rows marked in `rewrite` filtered again from `cand` and the others
/// copied from `old`, with its mirror, into `out`: what [`filter_exact`] gives when the unmarked
/// rows of `old` are exact. A slot between two copied rows keeps its offset in the partner's
/// row; the other slots find theirs by binary search.
#[allow(clippy::too_many_arguments)]
fn rewrite_rows(
    cand: &NeighbourCsr,
    x: &[Vec3],
    h: &[f64],
    old: &NeighbourCsr,
    rewrite: &[bool],
    length: &mut Vec<u32>,
    out: &mut NeighbourCsr,
) {
    let n = cand.n();
    let keep = |i: usize, j: usize| overlap(x, h, i, j);
    length.resize(n, 0);
    length.par_iter_mut().enumerate().with_min_len(256).for_each(|(i, l)| {
        *l = if rewrite[i] {
            cand.range(i).filter(|&s| keep(i, cand.index[s] as usize)).count() as u32
        } else {
            old.range(i).len() as u32
        };
    });
    let acc = row_pointers_into(length, &mut out.ptr);
    resize_with_slack(&mut out.index, acc as usize, 0);
    resize_with_slack(&mut out.mirror, acc as usize, 0);
    resize_with_slack(&mut out.upper, n, 0);
    let ptr = &out.ptr;
    {
        let idx = crate::par::SyncSlice::new(&mut out.index);
        (0..n).into_par_iter().with_min_len(64).for_each(|i| {
            // SAFETY: row i owns slots ptr[i]..ptr[i+1].
            let row = unsafe { idx.slice_mut(ptr[i] as usize, ptr[i + 1] as usize) };
            if rewrite[i] {
                let mut w = 0;
                for s in cand.range(i) {
                    let j = cand.index[s];
                    if keep(i, j as usize) {
                        row[w] = j;
                        w += 1;
                    }
                }
            } else {
                row.copy_from_slice(&old.index[old.range(i)]);
            }
        });
    }
    let index = &out.index;
    let mirror = crate::par::SyncSlice::new(&mut out.mirror);
    let upper = crate::par::SyncSlice::new(&mut out.upper);
    (0..n).into_par_iter().with_min_len(64).for_each(|i| {
        let (start, end) = (ptr[i] as usize, ptr[i + 1] as usize);
        for s in start..end {
            let j = index[s] as usize;
            let m = if !rewrite[i] && !rewrite[j] {
                let old_slot = old.ptr[i] as usize + (s - start);
                ptr[j] + (old.mirror[old_slot] - old.ptr[j])
            } else {
                mirror_slot(ptr, index, i, j)
            };
            // SAFETY: slot s belongs to row i only; rows are processed by one task each.
            unsafe { mirror.write(s, m) };
        }
        // SAFETY: entry i belongs to row i only.
        unsafe { upper.write(i, upper_slot(ptr, index, i)) };
    });
}

/// The end of sorted row `i`'s prefix of neighbours with index below `bound`.
#[inline]
fn prefix_end(ptr: &[u32], index: &[u32], i: usize, bound: usize) -> usize {
    let (start, end) = (ptr[i] as usize, ptr[i + 1] as usize);
    start + index[start..end].partition_point(|&j| (j as usize) < bound)
}

/// The first slot of sorted row `i` whose neighbour index is above `i`.
fn upper_slot(ptr: &[u32], index: &[u32], i: usize) -> u32 {
    prefix_end(ptr, index, i, i) as u32
}

/// CSR row pointers of rows with these lengths (`ptr[0] = 0`, `ptr[i+1] = ptr[i] + length[i]`);
/// returns the number of slots.
fn row_pointers_into(length: &[u32], ptr: &mut Vec<u32>) -> u32 {
    ptr.clear();
    ptr.reserve(length.len() + 1);
    ptr.push(0);
    let mut acc = 0u32;
    for &l in length {
        acc += l;
        ptr.push(acc);
    }
    acc
}

/// The exact-neighbour criterion `|xᵢ − xⱼ| < hᵢ + hⱼ` (the top-hat supports overlap): one
/// definition, so that every test of it decides bitwise alike (and symmetrically: neither the
/// distance nor the sum depends on the order of i and j).
#[inline]
fn overlap(x: &[Vec3], h: &[f64], i: usize, j: usize) -> bool {
    (x[i] - x[j]).norm() < h[i] + h[j]
}

/// The slot of i in row j of a CSR with sorted rows (`u32::MAX` when i is missing: that cannot
/// happen for a symmetric criterion, and is marked so that a consistency check catches it
/// rather than silently aliasing).
#[inline]
fn mirror_slot(ptr: &[u32], index: &[u32], i: usize, j: usize) -> u32 {
    let row = &index[ptr[j] as usize..ptr[j + 1] as usize];
    row.binary_search(&(i as u32)).map_or(u32::MAX, |k| ptr[j] + k as u32)
}

/// Whether row i of `cand` filtered at `x` differs from row i of `current`.
fn row_changed(cand: &NeighbourCsr, x: &[Vec3], h: &[f64], current: &NeighbourCsr, i: usize) -> bool {
    let mut row = current.index[current.range(i)].iter();
    for s in cand.range(i) {
        let j = cand.index[s] as usize;
        if overlap(x, h, i, j) && row.next() != Some(&(j as u32)) {
            return true;
        }
    }
    row.next().is_some()
}

impl NeighbourSearch {
    /// New search with the given skin (m).
    pub fn new(skin: f64) -> Self {
        NeighbourSearch { skin, force_rebuild: true, ..Default::default() }
    }

    /// Forces a rebuild at the next update (after removal or reordering: indices changed).
    pub fn invalidate(&mut self) {
        self.force_rebuild = true;
    }

    /// Brings the exact list up to date for `positions`/`radii`; rebuilds the candidates iff
    /// the largest displacement since the last build exceeds `skin/2` (or after `invalidate`).
    pub fn update(&mut self, positions: &[Vec3], radii: &[f64]) -> RebuildKind {
        let n = positions.len();
        let need = self.force_rebuild
            || self.reference_positions.len() != n
            || max_displacement(&self.reference_positions, positions) > 0.5 * self.skin;
        let kind = if need {
            self.grid.build(positions, radii, self.skin);
            self.grid.pairs_within_into(positions, radii, self.skin, &mut self.counts, &mut self.candidates);
            self.reference_positions.clear();
            self.reference_positions.extend_from_slice(positions);
            self.force_rebuild = false;
            self.rebuilds += 1;
            RebuildKind::Rebuilt
        } else {
            RebuildKind::Filtered
        };
        // Between rebuilds the exact set rarely changes from one step to the next: the watch (or,
        // without one, a read-only pass) finds out, and the list (with its mirror) is rewritten
        // only when it did.
        let n = positions.len();
        let full = if kind == RebuildKind::Rebuilt {
            true
        } else if self.watch.covers(positions, radii) {
            let (moved, changed) = self.watch.scan(&self.candidates, positions, radii, &self.exact);
            if !changed {
                return kind;
            }
            if moved <= n / MOVED_DIVISOR {
                let w = &mut self.watch;
                w.add_partners(&self.candidates, positions, radii, &self.exact);
                rewrite_rows(
                    &self.candidates,
                    positions,
                    radii,
                    &self.exact,
                    &w.rewrite,
                    &mut w.length,
                    &mut self.spare,
                );
                std::mem::swap(&mut self.exact, &mut self.spare);
                self.generation += 1;
                return kind;
            }
            true
        } else {
            exact_changed(&self.candidates, positions, radii, &self.exact)
        };
        if full {
            filter_exact(&self.candidates, positions, radii, &mut self.counts, &mut self.exact, &mut self.watch.gap);
            self.watch.reset(positions, radii);
            self.generation += 1;
            // The partial rewrites between full filters write into `spare`: its room is taken
            // here, not inside the time-step loop.
            let (e, sp) = (&self.exact, &mut self.spare);
            sp.ptr.reserve(e.ptr.capacity().saturating_sub(sp.ptr.len()));
            sp.index.reserve(e.index.capacity().saturating_sub(sp.index.len()));
            sp.mirror.reserve(e.mirror.capacity().saturating_sub(sp.mirror.len()));
            sp.upper.reserve(e.upper.capacity().saturating_sub(sp.upper.len()));
        }
        kind
    }

    /// Changes whenever the exact list of [`NeighbourSearch::exact`] is rewritten, so a user can
    /// tell an unchanged list by one comparison instead of comparing the arrays.
    pub fn exact_generation(&self) -> u64 {
        self.generation
    }

    /// Exact neighbour lists (`|x_i − x_j| < h_i + h_j`) of the last update.
    pub fn exact(&self) -> &NeighbourCsr {
        &self.exact
    }

    /// Particles whose centre lies within `radius` of `centre` (for contact), ascending.
    pub fn query_ball_into(&self, positions: &[Vec3], centre: &Vec3, radius: f64, out: &mut Vec<u32>) {
        self.grid.query_ball_into(positions, centre, radius, out);
    }
}

/// `v.resize(len, value)`, but when the vector must grow it takes a quarter more capacity than
/// needed: a neighbour list grows by a few per cent while a sphere indents the target, and
/// without slack every such step would reallocate (the step is meant not to allocate).
pub(crate) fn resize_with_slack<T: Clone>(v: &mut Vec<T>, len: usize, value: T) {
    if len > v.capacity() {
        v.reserve_exact(len + len / 4 - v.len());
    }
    v.resize(len, value);
}

/// Largest |x − x_ref| over all particles (exact max, order-independent).
pub fn max_displacement(reference: &[Vec3], positions: &[Vec3]) -> f64 {
    reference.par_iter().zip(positions.par_iter()).map(|(a, b)| (a - b).norm()).reduce(|| 0.0, f64::max)
}

/// Whether filtering `cand` at `x` would give another list than `current`, both filtered
/// from `cand` (so in its order). Only the pairs with `j > i` are tested: the criterion is
/// symmetric bitwise (`|xᵢ − xⱼ|` and `hᵢ + hⱼ` do not depend on the order) and both lists are
/// symmetric, so row i's lower part is the other rows' upper parts, and one test per pair
/// decides what two tests did.
pub fn exact_changed(cand: &NeighbourCsr, x: &[Vec3], h: &[f64], current: &NeighbourCsr) -> bool {
    let n = cand.n();
    if current.n() != n || current.mirror.len() != current.index.len() {
        return true;
    }
    (0..n).into_par_iter().with_min_len(256).any(|i| {
        let mut upper = current.index[current.range(i)].iter().filter(|&&j| j as usize > i);
        for s in cand.range(i) {
            let j = cand.index[s] as usize;
            if j > i && overlap(x, h, i, j) && upper.next() != Some(&(j as u32)) {
                return true;
            }
        }
        upper.next().is_some()
    })
}

/// Keeps the candidate entries with `|x_i − x_j| < h_i + h_j` (symmetric test, so the result is
/// symmetric) and rebuilds `mirror`; `gap[i]` = `minⱼ | |xᵢ − xⱼ| − (hᵢ + hⱼ) |` over row i's
/// candidates (∞ without any), for the exact list's watch (`ExactWatch`).
pub fn filter_exact(
    cand: &NeighbourCsr,
    x: &[Vec3],
    h: &[f64],
    counts: &mut Vec<u32>,
    out: &mut NeighbourCsr,
    gap: &mut Vec<f64>,
) {
    let n = cand.n();
    let keep = |i: usize, j: usize| overlap(x, h, i, j);
    counts.clear();
    counts.resize(n, 0);
    gap.resize(n, f64::INFINITY);
    counts.par_iter_mut().zip(gap.par_iter_mut()).enumerate().for_each(|(i, (c, g))| {
        let (mut kept, mut least) = (0u32, f64::INFINITY);
        for s in cand.range(i) {
            let j = cand.index[s] as usize;
            let (d, reach) = ((x[i] - x[j]).norm(), h[i] + h[j]);
            kept += (d < reach) as u32;
            least = least.min((d - reach).abs());
        }
        (*c, *g) = (kept, least);
    });
    let acc = row_pointers_into(counts, &mut out.ptr);
    resize_with_slack(&mut out.index, acc as usize, 0);
    let ptr = &out.ptr;
    let idx = crate::par::SyncSlice::new(&mut out.index);
    (0..n).into_par_iter().for_each(|i| {
        let mut w = ptr[i] as usize;
        for s in cand.range(i) {
            let j = cand.index[s] as usize;
            if keep(i, j) {
                // SAFETY: row i owns slots ptr[i]..ptr[i+1].
                unsafe { idx.write(w, j as u32) };
                w += 1;
            }
        }
    });
    out.compute_mirror();
}
