#!/usr/bin/env python3
"""Upper bound of the gain from stepping the coarse refinement levels at 2^k Δt (issue 16).

Reads one checkpoint (`checkpoint.h5` of any run) and reports, per refinement level, the
particles, the neighbour slots (the work of the pair passes: fluxes, stress gradients,
kinematics, the geometry's dirty test) and the acoustic stable step `C Δx / c_L`, whose ratio
to the finest level's is 2^k for level k of a 2:1 refinement. With level k stepped at 2^k Δt, a
row's particle work runs at its level's rate and a pair's work at the finer partner's rate
(conservative multi-rate schemes evaluate an interface pair at the finer step):

    work per fine step = Σ_slots 2^-min(l_i, l_j) / #slots      (pair passes)
                       = Σ_i 2^-l_i / N                           (per-particle stages)

and the bound on the speed-up is its inverse. It ignores the bookkeeping a multi-rate
integrator adds, and assumes the finest level's step stays what it is now (the contact limit
acts on the finest particles only).

    .venv/bin/python benches/multirate_bound.py CHECKPOINT.h5
"""

import sys

import h5py
import numpy as np


def main(path: str) -> None:
    with h5py.File(path, "r") as f:
        level = f["particles/level"][:].astype(int)
        spacing = f["particles/spacing"][:]
        ptr = f["geometry/ptr"][:]
        index = f["geometry/index"][:]
    rows = np.repeat(np.arange(len(level)), np.diff(ptr))
    pair_level = np.minimum(level[rows], level[index])
    print(f"{path}: {len(level)} particles, {len(index)} neighbour slots")
    print("level  spacing (m)  particles  share  slots    share  cross-level slots")
    for k in np.unique(level):
        on = level == k
        slots = on[rows]
        cross = slots & (level[index] != k)
        print(
            f"{k:5d}  {spacing[on].min():.3e}    {on.sum():9d}  {on.mean():.3f}  "
            f"{slots.sum():7d}  {slots.mean():.3f}  {cross.sum():7d}"
        )
    ratio = spacing / spacing.min()
    if not np.allclose(ratio, 2.0 ** level):
        print("note: spacings are not 2^level times the finest; the bound uses 2^level")
    pair_work = float(np.mean(2.0 ** -pair_level))
    particle_work = float(np.mean(2.0 ** -level))
    print(f"pair passes:         work {pair_work:.3f} of single-rate -> bound {1 / pair_work:.2f}x")
    print(f"per-particle stages: work {particle_work:.3f} of single-rate -> bound {1 / particle_work:.2f}x")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
