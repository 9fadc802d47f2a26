#!/usr/bin/env python3
"""Erosion rate against impact speed on log-log axes with a fitted power law E = c·Cⁿ (result 5
of the reference study: n close to the experimental 2.35 for J-C sets B and C), from a sweep
over erodent.velocity (cases/sweeps/velocity.toml).

    python plot_velocity.py SWEEP_CSV OUT.png [--confidence 0.95]

The exponent n of each series (one combination of the other axes, e.g. a damage set) is the
ordinary least-squares slope of log E against log C over its completed cases with E > 0 that
became steady; its interval is ± t(1 − (1 − confidence)/2, N − 2) · se(n) (no interval with
fewer than 3 points). A case that ended after its impact budget without a steady verdict is
drawn hollow and left out of the fit: its rate belongs to an erosion curve that is not linear
yet (incubation), so it is not the steady rate the power law describes.

Writes OUT.png and OUT.csv: one row per plotted point (series, velocity, erosion rate and its
95 % interval, the fitted rate at that velocity, whether the case was steady) with the series'
fit repeated on every row (exponent, exponent_ci, confidence, prefactor, n_points, r2). The fits are also printed on
stdout, one line per series.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402

import sweep_plots as sp  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    a = sp.figure_args(__doc__, argv, logy=False, extra=lambda ap: ap.add_argument(
        "--confidence", type=float, default=0.95, help="confidence level of the exponent's interval"))
    if not 0.0 < a.confidence < 1.0:
        raise SystemExit(f"--confidence must be in (0, 1), got {a.confidence}")
    plt = sp.setup_matplotlib()
    from matplotlib import ticker

    t = sp.SweepTable(a.sweep_csv)
    t.require(sp.VELOCITY)
    groups = sp.completed_series(t, sp.VELOCITY)

    if not any(sp.num(r["erosion_rate_mg_per_g"]) > 0 for r in t.rows):
        raise SystemExit(f"{a.sweep_csv}: no completed case with a positive erosion rate (nothing to draw on log axes)")
    fig, ax = plt.subplots(figsize=(7, 5), dpi=120)
    rows = []
    for i, (label, g) in enumerate(groups.items()):
        v, rate, ci = sp.series_arrays(g, sp.VELOCITY, "erosion_rate_mg_per_g", "erosion_rate_ci95_mg_per_g")
        steady = np.array([r.get("steady", "true") == "true" for r in g])
        fit = sp.power_law_fit(v[steady], rate[steady], a.confidence)
        pos = np.isfinite(rate) & (rate > 0)
        fitted_pts = pos & steady  # the points the fit uses (power_law_fit drops rate <= 0 itself)
        if (~pos).any():
            print(f"{label}: {int((~pos).sum())} point(s) with erosion rate <= 0 left out of the fit and the plot",
                  file=sys.stderr)
        # Error bars clipped so that they stay on the positive side of a log axis.
        lo = np.minimum(np.nan_to_num(ci), 0.999 * rate)
        for shown, face in ((fitted_pts, f"C{i}"), (pos & ~steady, "none")):
            if shown.any():
                ax.errorbar(v[shown], rate[shown], yerr=[lo[shown], np.nan_to_num(ci)[shown]], fmt="o", ms=5,
                            capsize=3, color=f"C{i}", mfc=face)
        if (pos & ~steady).any():
            print(f"{label}: {int((pos & ~steady).sum())} point(s) not steady after the impact budget, drawn hollow"
                  " and left out of the fit", file=sys.stderr)
        n, dn = fit["exponent"], fit["exponent_ci"]
        fitted = fit["prefactor"] * v ** n if math.isfinite(n) else np.full_like(v, math.nan)
        if math.isfinite(n) and fitted_pts.sum() >= 2:
            vv = np.geomspace(v[fitted_pts].min(), v[fitted_pts].max(), 50)
            ci_text = f" ± {dn:.2f}" if math.isfinite(dn) else ""
            ax.plot(vv, fit["prefactor"] * vv ** n, "-", color=f"C{i}", label=f"{label}: n = {n:.3f}{ci_text}")
        else:
            ax.plot([], [], "o", color=f"C{i}", label=f"{label}: no fit")
        print(f"{label}: exponent {n:.4f} ± {dn:.4f} ({a.confidence:.0%}), prefactor {fit['prefactor']:.4e}, "
              f"{fit['n_points']} points, r² {fit['r2']:.4f}")
        rows += [(label, x, y, e, f, n, dn, a.confidence, fit["prefactor"], fit["n_points"], fit["r2"],
                  "true" if st else "false")
                 for x, y, e, f, st in zip(v, rate, ci, fitted, steady)]
    ax.set_xscale("log")
    ax.set_yscale("log")
    speeds = sorted({float(x) for r in t.rows for x in [sp.num(r[sp.VELOCITY])] if x > 0})
    ax.set_xticks(speeds)
    ax.xaxis.set_major_formatter(ticker.FormatStrFormatter("%g"))
    ax.xaxis.set_minor_formatter(ticker.NullFormatter())
    ax.set_xlabel("impact speed C (m/s)")
    ax.set_ylabel("erosion rate (mg/g)")
    ax.set_title(f"Erosion rate against impact speed (power-law fit, {a.confidence:.0%} interval of n;"
                 " hollow: not steady, not fitted)", fontsize=9)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(a.out)
    plt.close(fig)
    sp.write_csv(sp.beside(a.out),
                 ["series", "velocity_m_per_s", "erosion_rate_mg_per_g", "erosion_rate_ci95_mg_per_g",
                  "fit_erosion_rate_mg_per_g", "exponent", "exponent_ci", "confidence", "prefactor", "n_points", "r2",
                  "steady"],
                 rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
