"""Shared helpers of the sweep figure scripts (plot_angle_curve.py, plot_friction.py,
plot_damage_sets.py, plot_velocity.py).

A sweep table (``DIR/sweep.csv`` written by ``fvpm sweep``) has the columns ``case``, one
column per swept key path (``target.model``, ``erodent.angle_deg``, ...), then the result
columns listed in :data:`RESULT_COLUMNS`, ``status`` last. Empty fields are missing values.

Only rows whose status is ``completed`` are plotted; the others are reported on stderr.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from collections import OrderedDict
from pathlib import Path
from typing import Callable, Iterable, Sequence

import numpy as np

RESULT_COLUMNS = [
    "erosion_rate_mg_per_g",
    "erosion_rate_ci95_mg_per_g",
    "steady",
    "steady_from_impact",
    "n_impacts",
    "mean_plastic_work_density_at_failure_J_per_m3",
    "mean_ultimate_stress_Pa",
    "mean_failure_plastic_strain",
    "status",
]

ANGLE = "erodent.angle_deg"
VELOCITY = "erodent.velocity"
FRICTION = "erodent.friction"
MODEL = "target.model"
D2 = "material.johnson-cook.damage.d2"
D3 = "material.johnson-cook.damage.d3"

MODEL_SHORT = {"linear-hardening": "L-H", "cowper-symonds": "C-S", "johnson-cook": "J-C"}

# The study's J-C damage sets (method.md §0, result 4), by (D2, D3).
DAMAGE_SETS = {(0.27, 0.48): "original", (0.27, 0.96): "A", (0.27, 1.2): "B", (0.20, 1.5): "C"}


class SweepTable:
    """The rows of a sweep.csv, with its axis keys."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        with open(self.path, newline="") as f:
            reader = csv.DictReader(f)
            if reader.fieldnames is None:
                raise SystemExit(f"{self.path}: empty file, no header")
            self.columns: list[str] = list(reader.fieldnames)
            rows = list(reader)
        missing = [c for c in ["case"] + RESULT_COLUMNS if c not in self.columns]
        if missing:
            raise SystemExit(f"{self.path}: not a sweep table, missing columns {missing}")
        first = self.columns.index(RESULT_COLUMNS[0])
        self.keys: list[str] = self.columns[1:first]
        self.all_rows = rows
        self.rows = [r for r in rows if r["status"] == "completed"]
        skipped = [r["case"] for r in rows if r["status"] != "completed"]
        if skipped:
            print(f"{self.path}: {len(skipped)} case(s) not completed, left out: {', '.join(skipped)}",
                  file=sys.stderr)

    def require(self, *keys: str) -> None:
        """Exits with a message when one of ``keys`` is not an axis of the sweep."""
        for k in keys:
            if k not in self.keys:
                raise SystemExit(f"{self.path}: the sweep has no axis {k!r} (axes: {', '.join(self.keys)})")


def num(text: str | None) -> float:
    """A CSV field as a float; empty or missing is NaN."""
    if text is None or text.strip() == "":
        return math.nan
    return float(text)


def value_label(key: str, value: str) -> str:
    """A short label for one axis value (``J-C``, ``μ = 0.5``, ``D3 = 1.2``)."""
    if key == MODEL:
        return MODEL_SHORT.get(value, value)
    if key == FRICTION:
        return f"μ = {value}"
    if key == ANGLE:
        return f"α = {value}°"
    if key == VELOCITY:
        return f"C = {value} m/s"
    return f"{key.rsplit('.', 1)[-1].upper() if key.startswith('material.') else key} = {value}"


def damage_set_label(d2: str, d3: str) -> str:
    """The study's name of a (D2, D3) pair (``original``, ``A``, ``B``, ``C``), else the values."""
    try:
        key = (round(float(d2), 6), round(float(d3), 6))
    except ValueError:
        return f"D2 = {d2}, D3 = {d3}"
    for (a, b), name in DAMAGE_SETS.items():
        if math.isclose(key[0], a) and math.isclose(key[1], b):
            return f"set {name} (D2 = {d2}, D3 = {d3})"
    return f"D2 = {d2}, D3 = {d3}"


def default_series_label(row: dict, keys: Sequence[str]) -> str:
    """Label of a row's series: its values of ``keys``, with D2/D3 pairs named as damage sets."""
    keys = list(keys)
    parts = []
    if D2 in keys and D3 in keys:
        parts.append(damage_set_label(row[D2], row[D3]))
        keys = [k for k in keys if k not in (D2, D3)]
    parts.extend(value_label(k, row[k]) for k in keys)
    return ", ".join(parts) if parts else "all cases"


def group_series(rows: Iterable[dict], x_key: str, series_keys: Sequence[str],
                 label: Callable[[dict, Sequence[str]], str] = default_series_label) -> "OrderedDict[str, list[dict]]":
    """Rows grouped by series (first appearance order), each sorted by ``x_key``."""
    groups: "OrderedDict[str, list[dict]]" = OrderedDict()
    for r in rows:
        groups.setdefault(label(r, series_keys), []).append(r)
    for g in groups.values():
        g.sort(key=lambda r: num(r[x_key]))
    return groups


def series_arrays(rows: Sequence[dict], *columns: str) -> list[np.ndarray]:
    """One float array per column over ``rows``."""
    return [np.array([num(r[c]) for r in rows], dtype=float) for c in columns]


def write_csv(path: str | Path, header: Sequence[str], rows: Iterable[Sequence]) -> None:
    """Writes a CSV of plotted numbers (floats in repr form, NaN as empty)."""

    def fmt(v):
        if isinstance(v, (float, np.floating)):
            return "" if not math.isfinite(float(v)) else repr(float(v))
        return v

    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for r in rows:
            w.writerow([fmt(v) for v in r])


def beside(out_png: str | Path, suffix: str = "", ext: str = ".csv") -> Path:
    """``OUT.png`` → ``OUT<suffix><ext>`` in the same folder."""
    p = Path(out_png)
    return p.with_name(p.stem + suffix + ext)


# --- Student's t quantile (no scipy) -----------------------------------------------------------

def _betacf(a: float, b: float, x: float) -> float:
    """Continued fraction of the regularised incomplete beta function (modified Lentz)."""
    tiny, eps = 1e-300, 3e-16
    qab, qap, qam = a + b, a + 1.0, a - 1.0
    c, d = 1.0, 1.0 - qab * x / qap
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 400):
        m2 = 2 * m
        aa = m * (b - m) * x / ((qam + m2) * (a + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > tiny else tiny)
        c = 1.0 + aa / c
        c = c if abs(c) > tiny else tiny
        h *= d * c
        aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > tiny else tiny)
        c = 1.0 + aa / c
        c = c if abs(c) > tiny else tiny
        delta = d * c
        h *= delta
        if abs(delta - 1.0) < eps:
            break
    return h


def betainc(a: float, b: float, x: float) -> float:
    """Regularised incomplete beta function I_x(a, b)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    ln = math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)
    front = math.exp(ln)
    if x < (a + 1.0) / (a + b + 2.0):
        return front * _betacf(a, b, x) / a
    return 1.0 - front * _betacf(b, a, 1.0 - x) / b


def t_cdf(t: float, df: float) -> float:
    """CDF of Student's t with ``df`` degrees of freedom."""
    x = df / (df + t * t)
    tail = 0.5 * betainc(0.5 * df, 0.5, x)
    return 1.0 - tail if t > 0 else tail


def t_ppf(p: float, df: float) -> float:
    """Quantile of Student's t (bisection on :func:`t_cdf`; |error| < 1e-12)."""
    if not 0.0 < p < 1.0:
        raise ValueError(f"p must be in (0, 1), got {p}")
    if p == 0.5:
        return 0.0
    lo, hi = -1.0, 1.0
    while t_cdf(lo, df) > p:
        lo *= 2.0
    while t_cdf(hi, df) < p:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if t_cdf(mid, df) < p:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-12:
            break
    return 0.5 * (lo + hi)


def power_law_fit(x: np.ndarray, y: np.ndarray, confidence: float = 0.95) -> dict:
    """OLS fit of log y = log c + n log x over the points with x, y > 0.

    Returns ``exponent`` n, ``exponent_ci`` (half-width of its ``confidence`` interval,
    t quantile with N − 2 degrees of freedom; NaN with fewer than 3 points), ``prefactor`` c,
    ``n_points`` and ``r2``.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    ok = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    lx, ly = np.log(x[ok]), np.log(y[ok])
    n = int(ok.sum())
    out = {"exponent": math.nan, "exponent_ci": math.nan, "prefactor": math.nan, "n_points": n, "r2": math.nan}
    if n < 2 or np.ptp(lx) == 0.0:
        return out
    xm, ym = lx.mean(), ly.mean()
    sxx = float(((lx - xm) ** 2).sum())
    slope = float(((lx - xm) * (ly - ym)).sum() / sxx)
    intercept = ym - slope * xm
    resid = ly - (intercept + slope * lx)
    out.update(exponent=slope, prefactor=math.exp(intercept))
    sst = float(((ly - ym) ** 2).sum())
    out["r2"] = 1.0 - float((resid ** 2).sum()) / sst if sst > 0 else 1.0
    if n >= 3:
        s2 = float((resid ** 2).sum()) / (n - 2)
        se = math.sqrt(s2 / sxx)
        out["exponent_ci"] = t_ppf(0.5 + 0.5 * confidence, n - 2) * se
    return out


def setup_matplotlib():
    """matplotlib with the non-interactive Agg backend; returns pyplot."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figure_args(doc: str, argv: list[str] | None, logy: bool = True,
                extra: Callable[[argparse.ArgumentParser], None] | None = None) -> argparse.Namespace:
    """The arguments of a sweep figure script: SWEEP_CSV OUT, ``--logy`` (when ``logy``) and
    whatever ``extra`` adds."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sweep_csv")
    ap.add_argument("out")
    if logy:
        ap.add_argument("--logy", action="store_true", help="logarithmic erosion-rate axis")
    if extra is not None:
        extra(ap)
    return ap.parse_args(argv)


def completed_series(t: "SweepTable", x_key: str, exclude: Sequence[str] = ()) -> "OrderedDict[str, list[dict]]":
    """The completed cases of ``t`` grouped into series by its axes other than ``x_key`` and
    ``exclude``; exits with a message naming the table when there is none."""
    others = [k for k in t.keys if k != x_key and k not in exclude]
    groups = group_series(t.rows, x_key, others)
    if not groups:
        raise SystemExit(f"{t.path}: no completed case to plot")
    return groups
