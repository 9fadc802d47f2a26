//! Which spheres the amortised geometry's dirty test must look at: a bound that tells, from
//! one pass over the particles, which spheres cannot have a neighbour that moved by more than
//! the tolerance relative to them, so that only the others are tested slot by slot. The
//! decisions are those of testing every sphere (bitwise the same run).
//!
//! Sphere j is dirty when `maxₛ |xₖ − xⱼ − rₛ| > limⱼ = tol·Δxⱼ` over its slots s = (j → k),
//! `rₛ` the reference of its last evaluation. At an *epoch* every sphere is tested and its
//! residual `ρⱼ = maxₛ |xₖ − xⱼ − rₛ|` kept with the positions `x⁰`. Later, with the
//! displacements `Δᵢ = xᵢ − x⁰ᵢ`, `δᵢ = |Δᵢ|`,
//!
//! `|xₖ − xⱼ − rₛ| = |(x⁰ₖ − x⁰ⱼ − rₛ) + Δₖ − Δⱼ| ≤ ρⱼ + δⱼ + maxₖ δₖ`,
//!
//! as long as j's references and neighbours are those of the epoch (a sphere evaluated since,
//! or whose neighbour set changed, is *stale* and tested every step). The neighbours' largest
//! displacement is bounded without visiting j's slots: each particle that moved by `δₖ ≥ θ`
//! hands `δₖ` to its neighbours (its own row; the lists are symmetric), every other one moved
//! less than θ. So sphere j is tested only when
//!
//! `ρⱼ + δⱼ + max(θ, handed maxⱼ) ≥ limⱼ − μⱼ`,
//!
//! with `μⱼ = 10⁻⁶ limⱼ` far above the rounding of these sums (≈ 10⁻¹⁸ m against 10⁻¹⁴ m).
//! When more than an eighth of the spheres need the test, the next step is an epoch again.

use crate::math::Vec3;
use crate::neighbours::NeighbourCsr;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

/// θ as a fraction of the smallest tolerance `tol·min Δx`: smaller hands on more
/// displacements (more slots visited), larger tests more spheres whose residual is near the
/// limit. On the standard impact 1/8, 1/4 and 1/2 hand on 30 %, 9 % and 0.3 % of the particles
/// per step and take the same time within 10 %; 1/2 needs 4× the epochs.
const HANDOVER_FRACTION: f64 = 0.25;
/// `μⱼ / limⱼ` (module docs).
const ROUNDING_MARGIN: f64 = 1e-6;
/// An epoch follows a step in which more than `n / RENEW_DIVISOR` spheres needed the test.
const RENEW_DIVISOR: usize = 8;

/// The bound's state between epochs (module docs).
#[derive(Debug, Default)]
pub(super) struct DirtyWatch {
    /// The next dirty test is an epoch (set by [`DirtyWatch::invalidate`] and the renewal rule).
    renew: bool,
    /// The last dirty test was an epoch (its evaluations are references at `x0`, not stale).
    epoch_now: bool,
    /// Positions at the epoch.
    x0: Vec<Vec3>,
    /// `ρⱼ` at the epoch (0 for the spheres evaluated at it).
    residual: Vec<f64>,
    /// Evaluated, or its neighbour set changed, since the epoch.
    stale: Vec<bool>,
    /// `δᵢ` of this step (∞ for a NaN displacement, so that it is tested).
    disp: Vec<f64>,
    /// The largest `δₖ ≥ θ` handed to each particle by its neighbours this step (f64 bits; the
    /// values are ≥ 0, whose bit patterns order as the values, so `fetch_max` takes the max).
    handed: Vec<AtomicU64>,
    /// θ of this epoch (m).
    theta: f64,
    /// Spheres tested slot by slot, and spheres offered, so far (diagnostics).
    pub(super) tested: u64,
    pub(super) offered: u64,
}

impl DirtyWatch {
    /// The next test is an epoch: the references, neighbours or indices changed wholesale.
    pub(super) fn invalidate(&mut self) {
        self.renew = true;
        self.x0.clear();
    }

    /// The dirty test: `mask[j]` becomes true for the dirty spheres; spheres whose mask is
    /// already set (their neighbour set changed) are left as they are. `rel[s]` are the slots'
    /// references; sphere j's tolerance is `limⱼ = tol · spacing[j]` (module docs).
    pub(super) fn dirty_into(
        &mut self,
        x: &[Vec3],
        nb: &NeighbourCsr,
        rel: &[Vec3],
        spacing: &[f64],
        tol: f64,
        mask: &mut [bool],
    ) {
        let n = x.len();
        let residual_of =
            |j: usize| nb.range(j).map(|s| (x[nb.index[s] as usize] - x[j] - rel[s]).norm()).fold(0.0, f64::max);
        self.offered += n as u64;
        self.epoch_now = self.renew || self.x0.len() != n;
        if self.epoch_now {
            // Epoch: every sphere tested. `max > lim` decides what `any(> lim)` decided (NaN
            // terms fall out of both).
            self.residual.resize(n, 0.0);
            self.stale.clear();
            self.stale.resize(n, false);
            mask.par_iter_mut().zip(self.residual.par_iter_mut()).enumerate().for_each(|(j, (m, r))| {
                if *m {
                    *r = 0.0;
                    return;
                }
                let rho = residual_of(j);
                *m = rho > tol * spacing[j];
                *r = if *m { 0.0 } else { rho };
            });
            self.x0.clear();
            self.x0.extend_from_slice(x);
            self.theta = HANDOVER_FRACTION * tol * spacing.iter().cloned().fold(f64::INFINITY, f64::min);
            self.renew = false;
            self.tested += n as u64;
            return;
        }
        let theta = self.theta;
        self.disp.resize(n, 0.0);
        let x0 = &self.x0;
        self.disp.par_iter_mut().enumerate().for_each(|(i, d)| {
            let v = (x[i] - x0[i]).norm();
            *d = if v.is_nan() { f64::INFINITY } else { v };
        });
        if self.handed.len() != n {
            self.handed.clear();
            self.handed.resize_with(n, || AtomicU64::new(0));
        }
        self.handed.par_iter().for_each(|h| h.store(0, Ordering::Relaxed));
        let (disp, handed) = (&self.disp, &self.handed);
        (0..n).into_par_iter().with_min_len(256).for_each(|k| {
            if disp[k] >= theta {
                let bits = disp[k].to_bits();
                for s in nb.range(k) {
                    let h = &handed[nb.index[s] as usize];
                    // A plain load first: most neighbours already hold a larger value, and a
                    // read-modify-write costs tens of cycles.
                    if h.load(Ordering::Relaxed) < bits {
                        h.fetch_max(bits, Ordering::Relaxed);
                    }
                }
            }
        });
        let (residual, stale) = (&self.residual, &self.stale);
        let tested = mask
            .par_iter_mut()
            .enumerate()
            .with_min_len(256)
            .map(|(j, m)| {
                if *m {
                    return 0u64;
                }
                let lim = tol * spacing[j];
                let reach = theta.max(f64::from_bits(handed[j].load(Ordering::Relaxed)));
                let clear = residual[j] + disp[j] + reach < lim - ROUNDING_MARGIN * lim;
                if stale[j] || !clear {
                    *m = residual_of(j) > lim;
                    1
                } else {
                    0
                }
            })
            .sum::<u64>();
        self.tested += tested;
        self.renew = tested as usize > n / RENEW_DIVISOR;
    }

    /// Marks the spheres evaluated this step (`list`, or whose neighbour set changed) stale.
    pub(super) fn evaluated(&mut self, list: &[u32]) {
        if !self.epoch_now && self.stale.len() == self.x0.len() {
            for &j in list {
                self.stale[j as usize] = true;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neighbours::brute_force;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn the_watched_dirty_test_decides_what_testing_every_sphere_decides() {
        // A 10³ lattice (Δx = 1, h = 1.05): a hot corner moves by up to 0.4 tol per step, the
        // rest jitters by 10⁻³ tol on a slow stretch along x (4·10⁻³ tol per step at the far
        // end, which renews the epoch); dirty spheres are evaluated (references reset) as the
        // solver does. Every step the watched mask equals the brute-force one, and the steps
        // between epochs visit few spheres.
        let (dx, tol, nside) = (1.0, 0.005, 10);
        let mut x = Vec::new();
        for k in 0..nside {
            for j in 0..nside {
                for i in 0..nside {
                    x.push(Vec3::new(i as f64, j as f64, k as f64) * dx);
                }
            }
        }
        let n = x.len();
        let h = vec![1.05 * dx; n];
        let spacing = vec![dx; n];
        let nb = brute_force::pairs_within(&x, &h, 0.0);
        let mut rel: Vec<Vec3> = vec![Vec3::zeros(); nb.index.len()];
        let reset = |rel: &mut [Vec3], x: &[Vec3], j: usize| {
            for s in nb.range(j) {
                rel[s] = x[nb.index[s] as usize] - x[j];
            }
        };
        for j in 0..n {
            reset(&mut rel, &x, j);
        }
        let mut watch = DirtyWatch::default();
        watch.invalidate();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (mut dirty_steps, mut epochs) = (0, 0);
        for step in 0..300 {
            for (i, p) in x.iter_mut().enumerate() {
                let hot = p.x < 3.0 && p.y < 3.0 && p.z < 3.0;
                let a = if hot { 0.4 * tol * dx } else { 1e-3 * tol * dx };
                let stretch = Vec3::new(4e-3 * tol * p.x / nside as f64, 0.0, 0.0);
                *p += Vec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5) * a
                    + stretch;
                let _ = i;
            }
            let brute: Vec<bool> = (0..n)
                .map(|j| nb.range(j).any(|s| (x[nb.index[s] as usize] - x[j] - rel[s]).norm() > tol * spacing[j]))
                .collect();
            let before = watch.tested;
            let mut mask = vec![false; n];
            watch.dirty_into(&x, &nb, &rel, &spacing, tol, &mut mask);
            assert_eq!(mask, brute, "step {step}");
            epochs += watch.epoch_now as usize;
            if !watch.epoch_now {
                assert!(watch.tested - before < n as u64 / 2, "step {step}: {} tested", watch.tested - before);
            }
            let list: Vec<u32> = (0..n as u32).filter(|&j| mask[j as usize]).collect();
            dirty_steps += !list.is_empty() as usize;
            for &j in &list {
                reset(&mut rel, &x, j as usize);
            }
            watch.evaluated(&list);
        }
        assert!(dirty_steps > 50 && epochs > 1 && epochs < 150, "dirty steps {dirty_steps}, epochs {epochs}");
    }
}
