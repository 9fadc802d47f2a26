#!/usr/bin/env python3
"""Erosion rate against impact angle, one curve per constitutive model (results 1 and 2 of the
reference study), from a sweep over erodent.angle_deg (cases/sweeps/angle-curve.toml).

    python plot_angle_curve.py SWEEP_CSV OUT.png [--logy]

Writes
  OUT.png          erosion rate (mg/g) ± its 95 % interval against angle, one curve per series
  OUT.csv          the plotted numbers
  OUT_failure.png  plastic work density at failure, ultimate stress and failure plastic strain
                   against angle, one curve per series
  OUT_failure.csv  the plotted numbers

A series is one combination of the sweep's other axes (the model for angle-curve.toml).
Only completed cases are plotted.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402

import sweep_plots as sp  # noqa: E402

FAILURE = [
    ("mean_plastic_work_density_at_failure_J_per_m3", 1e-6, "plastic work density\nat failure (MJ/m³)"),
    ("mean_ultimate_stress_Pa", 1e-6, "ultimate stress (MPa)"),
    ("mean_failure_plastic_strain", 1.0, "failure plastic strain (–)"),
]


def main(argv: list[str] | None = None) -> int:
    a = sp.figure_args(__doc__, argv)
    plt = sp.setup_matplotlib()

    t = sp.SweepTable(a.sweep_csv)
    t.require(sp.ANGLE)
    groups = sp.completed_series(t, sp.ANGLE)

    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=120)
    rows = []
    for i, (label, g) in enumerate(groups.items()):
        ang, rate, ci = sp.series_arrays(g, sp.ANGLE, "erosion_rate_mg_per_g", "erosion_rate_ci95_mg_per_g")
        ax.errorbar(ang, rate, yerr=np.nan_to_num(ci), fmt="o-", ms=4, capsize=3, color=f"C{i}", label=label)
        rows += [(label, x, y, e) for x, y, e in zip(ang, rate, ci)]
    ax.set_xlabel("impact angle α (°)")
    ax.set_ylabel("erosion rate (mg/g)")
    if a.logy:
        ax.set_yscale("log")
    ax.set_title("Erosion rate against impact angle")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(a.out)
    plt.close(fig)
    sp.write_csv(sp.beside(a.out), ["series", "angle_deg", "erosion_rate_mg_per_g", "erosion_rate_ci95_mg_per_g"],
                 rows)

    fig, axes = plt.subplots(1, 3, figsize=(13, 4), dpi=120)
    frows = []
    for i, (label, g) in enumerate(groups.items()):
        cols = sp.series_arrays(g, sp.ANGLE, *(c for c, _, _ in FAILURE))
        ang = cols[0]
        for ax, (col, scale, _), vals in zip(axes, FAILURE, cols[1:]):
            ax.plot(ang, vals * scale, "o-", ms=4, color=f"C{i}", label=label)
        frows += [(label, *vals) for vals in zip(*cols)]
    for ax, (_, _, ylabel) in zip(axes, FAILURE):
        ax.set_xlabel("impact angle α (°)")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Failed particles: mean values at removal")
    fig.tight_layout()
    fail_png = sp.beside(a.out, "_failure", ".png")
    fig.savefig(fail_png)
    plt.close(fig)
    sp.write_csv(sp.beside(a.out, "_failure"), ["series", "angle_deg"] + [c for c, _, _ in FAILURE], frows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
