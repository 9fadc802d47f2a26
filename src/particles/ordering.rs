//! Space-filling-curve ordering of the particles (Morton / Z-order), so that neighbours in
//! space are neighbours in memory.
//!
//! Measured, not assumed (BENCHMARKS.md, `cargo bench --bench step`, which runs every size in
//! lattice and in Morton order): the run keeps the generation order. The target is generated
//! level by level in row-major order, a solid's particles stay within a fraction of a spacing
//! of their lattice sites, and removal keeps the order, so a row's neighbours already sit in
//! three short index bands (±1, ±nₓ, ±nₓn_y); the Z-curve's jumps at octant boundaries were
//! no faster. The ordering is kept for targets that mix (fragments, ALE) and for the benchmark.
//!
//! Key of a particle: its position quantised on a grid of cell `cell` centred on the lower
//! corner of the bounding box, the three 21-bit cell indices bit-interleaved (x lowest). Ties (two
//! particles in one cell) are broken by the stable [`ParticleId`](super::ParticleId), so the
//! order is a function of positions and ids alone: sorting an already sorted set gives the
//! same order (a resumed run reorders nothing).

use super::Particles;
use crate::math::Vec3;

/// Spreads the low 21 bits of `v` to every third bit (`…b₂b₁b₀ → …b₂00b₁00b₀`).
#[inline]
fn spread3(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | x << 32) & 0x001f_0000_0000_ffff;
    x = (x | x << 16) & 0x001f_0000_ff00_00ff;
    x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
    x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
    x = (x | x << 2) & 0x1249_2492_4924_9249;
    x
}

/// Morton key of cell indices (i, j, k): `spread(i) | spread(j) << 1 | spread(k) << 2`.
#[inline]
pub fn morton_key(i: u64, j: u64, k: u64) -> u64 {
    spread3(i) | spread3(j) << 1 | spread3(k) << 2
}

/// The permutation that sorts `x` along the Morton curve on cells of size `cell` (m), ties by
/// `id`: `order[k]` is the old index of the particle that goes to place `k`.
pub fn morton_order(x: &[Vec3], id: &[u64], cell: f64) -> Vec<usize> {
    let lo = x.iter().fold(Vec3::repeat(f64::INFINITY), |a, p| a.inf(p));
    let max_cell = ((1u64 << 21) - 1) as f64;
    // Half a cell of offset keeps lattice points away from cell faces (no rounding ties).
    let q = |v: f64, o: f64| (((v - o) / cell + 0.5).floor().clamp(0.0, max_cell)) as u64;
    let mut keyed: Vec<(u64, u64, usize)> =
        x.iter().enumerate().map(|(i, p)| (morton_key(q(p.x, lo.x), q(p.y, lo.y), q(p.z, lo.z)), id[i], i)).collect();
    keyed.sort_unstable_by_key(|&(k, id, _)| (k, id));
    keyed.into_iter().map(|(_, _, i)| i).collect()
}

/// Applies [`morton_order`] with cells of the finest spacing to `particles` and to the
/// per-particle `extra` array (the accelerations); returns whether anything moved.
pub fn sort_along_curve(particles: &mut Particles, extra: &mut Vec<Vec3>) -> bool {
    let cell = particles.spacing.iter().cloned().fold(f64::INFINITY, f64::min);
    if particles.is_empty() || !(cell.is_finite() && cell > 0.0) {
        return false;
    }
    let order = morton_order(&particles.position, &particles.id, cell);
    if order.iter().enumerate().all(|(k, &i)| k == i) {
        return false;
    }
    particles.permute(&order);
    if extra.len() == order.len() {
        let old = std::mem::take(extra);
        extra.extend(order.iter().map(|&i| old[i]));
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn morton_key_interleaves_bits_x_lowest() {
        assert_eq!(morton_key(1, 0, 0), 0b001);
        assert_eq!(morton_key(0, 1, 0), 0b010);
        assert_eq!(morton_key(0, 0, 1), 0b100);
        assert_eq!(morton_key(3, 0, 0), 0b001_001);
        assert_eq!(morton_key((1 << 21) - 1, 0, 0), 0x1249_2492_4924_9249);
    }

    #[test]
    fn morton_order_is_a_permutation_and_idempotent() {
        let mut p = Particles::default();
        let mut id = 0;
        for k in 0..5 {
            for j in 0..6 {
                for i in 0..7 {
                    p.push(1000 - id, 0, Vec3::new(i as f64, j as f64, k as f64) * 1e-6, 1e-6, 1.05e-6);
                    id += 1;
                }
            }
        }
        let mut acc: Vec<Vec3> = (0..p.len()).map(|i| Vec3::new(i as f64, 0.0, 0.0)).collect();
        let before = p.clone();
        assert!(sort_along_curve(&mut p, &mut acc));
        let mut ids = p.id.clone();
        ids.sort_unstable();
        let mut ids0 = before.id.clone();
        ids0.sort_unstable();
        assert_eq!(ids, ids0, "not a permutation");
        for (k, a) in acc.iter().enumerate() {
            let old = a.x as usize;
            assert_eq!(p.id[k], before.id[old], "fields and extra array permuted differently");
            assert_eq!(p.position[k], before.position[old]);
        }
        // The first eight places hold the 2×2×2 corner cube: the Z-order's first octant.
        for k in 0..8 {
            let x = p.position[k] / 1e-6;
            assert!(x.x.round() < 2.0 && x.y.round() < 2.0 && x.z.round() < 2.0, "place {k}: {x:?}");
        }
        assert!(!sort_along_curve(&mut p, &mut acc), "a sorted set must stay as it is");
    }
}
