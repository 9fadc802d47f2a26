#!/usr/bin/env python3
"""Effect of Coulomb friction on erosion against angle (result 3 of the reference study), from a
sweep over erodent.friction and erodent.angle_deg (cases/sweeps/friction.toml).

    python plot_friction.py SWEEP_CSV OUT.png [--logy]

Writes OUT.png — one panel per value of the remaining axes (the model), erosion rate (mg/g) ± its
95 % interval against angle, one curve per friction coefficient μ — and OUT.csv with the
plotted numbers. Only completed cases are plotted.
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
    t.require(sp.ANGLE, sp.FRICTION)
    panels = sp.completed_series(t, sp.ANGLE, exclude=[sp.FRICTION])
    mus = sorted({sp.num(r[sp.FRICTION]) for r in t.rows})

    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 4.5), dpi=120, sharey=True, squeeze=False)
    rows = []
    for ax, (panel, prow) in zip(axes[0], panels.items()):
        for i, mu in enumerate(mus):
            g = [r for r in prow if sp.num(r[sp.FRICTION]) == mu]
            if not g:
                continue
            ang, rate, ci = sp.series_arrays(g, sp.ANGLE, "erosion_rate_mg_per_g", "erosion_rate_ci95_mg_per_g")
            ax.errorbar(ang, rate, yerr=np.nan_to_num(ci), fmt="o-", ms=4, capsize=3, color=f"C{i}",
                        label=f"μ = {mu:g}")
            rows += [(panel, mu, x, y, e) for x, y, e in zip(ang, rate, ci)]
        ax.set_title(panel)
        ax.set_xlabel("impact angle α (°)")
        if a.logy:
            ax.set_yscale("log")
        ax.grid(alpha=0.3)
        ax.legend()
    axes[0][0].set_ylabel("erosion rate (mg/g)")
    fig.suptitle("Erosion rate against angle for several friction coefficients")
    fig.tight_layout()
    fig.savefig(a.out)
    plt.close(fig)
    sp.write_csv(sp.beside(a.out),
                 ["panel", "friction", "angle_deg", "erosion_rate_mg_per_g", "erosion_rate_ci95_mg_per_g"], rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
