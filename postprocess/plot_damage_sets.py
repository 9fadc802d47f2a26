#!/usr/bin/env python3
"""Johnson-Cook triaxiality sensitivity (result 4 of the reference study): erosion rate and
failure plastic strain against angle for the damage sets original, A, B, C, from a sweep over
material.johnson-cook.damage.d2/d3 (zipped) and erodent.angle_deg
(cases/sweeps/damage-sets.toml).

    python plot_damage_sets.py SWEEP_CSV OUT.png [--logy]

Writes OUT.png — left: erosion rate (mg/g) ± its 95 % interval against angle, right: mean failure
plastic strain against angle, one curve per damage set (named as in the study when (D2, D3)
match a known set) — and OUT.csv with the plotted numbers. Only completed cases are plotted.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402

import sweep_plots as sp  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    a = sp.figure_args(__doc__, argv)
    plt = sp.setup_matplotlib()

    t = sp.SweepTable(a.sweep_csv)
    t.require(sp.ANGLE)
    if sp.D2 not in t.keys and sp.D3 not in t.keys:
        raise SystemExit(f"{a.sweep_csv}: the sweep varies neither {sp.D2} nor {sp.D3}")
    groups = sp.completed_series(t, sp.ANGLE)

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.5), dpi=120)
    rows = []
    for i, (label, g) in enumerate(groups.items()):
        ang, rate, ci, ef = sp.series_arrays(g, sp.ANGLE, "erosion_rate_mg_per_g", "erosion_rate_ci95_mg_per_g",
                                             "mean_failure_plastic_strain")
        ax.errorbar(ang, rate, yerr=np.nan_to_num(ci), fmt="o-", ms=4, capsize=3, color=f"C{i}", label=label)
        bx.plot(ang, ef, "o-", ms=4, color=f"C{i}", label=label)
        rows += [(label, *v) for v in zip(ang, rate, ci, ef)]
    ax.set_ylabel("erosion rate (mg/g)")
    if a.logy:
        ax.set_yscale("log")
    bx.set_ylabel("failure plastic strain (–)")
    bx.axhline(0.18, color="0.5", lw=0.8, ls=":", label="ε_f = 0.18 (L-H, C-S)")
    for x in (ax, bx):
        x.set_xlabel("impact angle α (°)")
        x.grid(alpha=0.3)
    ax.legend(fontsize=8)
    bx.legend(fontsize=8)
    fig.suptitle("Johnson-Cook damage sets")
    fig.tight_layout()
    fig.savefig(a.out)
    plt.close(fig)
    sp.write_csv(sp.beside(a.out), ["series", "angle_deg", "erosion_rate_mg_per_g", "erosion_rate_ci95_mg_per_g",
                                    "mean_failure_plastic_strain"], rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
