#!/usr/bin/env python3
"""Plots the cumulative erosion curve of a run and its steady fit.

    python plot_erosion.py RUN_DIR OUT.png

Points: cumulative eroded target mass (mg) against cumulative erodent mass (g), one per
impact, from impacts.csv. Line: the steady part from summary.json — slope
erosion_rate_mg_per_g from impact steady_from_impact on, through the mean of those points
(where the least-squares line passes), with the 95 % band of the slope.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from fvpm_post import read_impacts, read_summary  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir")
    ap.add_argument("out")
    a = ap.parse_args(argv)

    s = read_summary(a.run_dir)
    imp = read_impacts(a.run_dir)
    x_g = imp["cumulative_erodent_mass_kg"] * 1e3
    y_mg = imp["cumulative_eroded_mass_kg"] * 1e6
    idx = imp["index"].astype(int)

    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=120)
    ax.plot(x_g, y_mg, "o", ms=4, color="0.3", label="impacts")
    rate = s.get("erosion_rate_mg_per_g")
    ci = s.get("erosion_rate_ci95_mg_per_g") or 0.0
    b = s.get("steady_from_impact")
    if rate is not None and b is not None and len(x_g) > 0:
        sel = idx >= int(b)
        if sel.any():
            xs, ys = x_g[sel], y_mg[sel]
            xm, ym = xs.mean(), ys.mean()
            xx = np.linspace(xs.min(), xs.max(), 50)
            style = "-" if s.get("steady") else "--"
            ax.plot(xx, ym + rate * (xx - xm), style, color="C3",
                    label=f"steady fit: {rate:.4g} ± {ci:.2g} mg/g" + ("" if s.get("steady") else " (not steady)"))
            ax.fill_between(xx, ym + (rate - ci) * (xx - xm), ym + (rate + ci) * (xx - xm),
                            color="C3", alpha=0.15, lw=0)
            ax.axvline(xs.min(), color="C3", lw=0.8, ls=":")
    ax.set_xlabel("cumulative erodent mass (g)")
    ax.set_ylabel("cumulative eroded mass (mg)")
    title = f"{s.get('material', '')} {s.get('model', '')} — {s.get('status', '')}, {len(x_g)} impacts"
    ax.set_title(title.strip())
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(a.out)
    plt.close(fig)
    return 0


if __name__ == "__main__":
    sys.exit(main())
