#!/usr/bin/env python3
"""The reference study's figures and comparison page from the study folders that
``scripts/reproduce-study`` fills (``study/<name>/``, one ``fvpm sweep`` folder per study).

    python study.py [--study study] [--page docs/study.md] [--cases-dir cases/study]

The studies share runs instead of repeating them (cases/study/*.toml say which): the J-C rows of
``models`` are the original damage set of Figures 7 and 8 and the μ = 0 rows of Figure 6; the 45°
rows of ``damage-sets`` are the 55 m/s points of Figure 8. So every figure is drawn from one
merged table: each case's parameters are read from its own resolved ``case.toml`` (the model,
angle, μ, speed, D2, D3 and finest spacing it ran with), the results from its study's
``sweep.csv`` and ``summary.json``. The merged tables are written in the ``sweep.csv`` format
(``study/figures/figN-*.csv``) and drawn by the ordinary sweep scripts (plot_angle_curve.py,
plot_friction.py, plot_damage_sets.py, plot_velocity.py), so a study figure and a sweep figure
are the same drawing.

Writes ``study/figures/*.png`` (with the plotted numbers beside them as CSV) and the page: the
figures, the study's five results (method.md §0) with fvpm's numbers and a verdict by the rule
stated in each row, and one row per run (rate, interval, steady, impacts, wall time). A figure
with no completed case is left out and the page says so; cases that are not completed are listed
as such and never plotted.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import tomllib
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import sweep_plots as sp  # noqa: E402

#: ``damage-friction`` and ``velocity-friction`` are not the study's figures: set B with μ = 0.5
#: against angle and against speed, the investigations of results 4 and 5 (the study does not
#: state the μ of its Figures 7 and 8).
STUDIES = ["models", "damage-sets", "damage-friction", "friction", "velocity", "velocity-friction", "resolution"]

#: The case parameters a figure may select on, with the key path in ``case.toml``.
PARAMS = {
    sp.MODEL: ("target", "model"),
    sp.ANGLE: ("erodent", "angle_deg"),
    sp.FRICTION: ("erodent", "friction"),
    sp.VELOCITY: ("erodent", "velocity"),
    "target.finest_spacing": ("target", "finest_spacing"),
}

ORIGINAL = (0.27, 0.48)
STUDY_SPEED = 55.0
#: The μ of the damage-friction study (set B against angle with friction; Figure 7's μ is not stated).
FRICTION_SETS = (0.5, 1.0)


def fmt_value(v) -> str:
    """An axis value as the sweep files write it (``45``, ``0.5``, ``johnson-cook``)."""
    if isinstance(v, float) and v.is_integer() and abs(v) < 1e6:
        return str(int(v))
    return str(v)


class Run:
    """One case of one study: parameters from its case.toml, results from sweep.csv/summary.json."""

    def __init__(self, study: str, row: dict, case_dir: Path, defaults: dict):
        self.study = study
        self.case = row["case"]
        self.row = row
        self.status = row["status"]
        self.params: dict = {}
        self.summary: dict = {}
        self.cfl = None
        case_toml = case_dir / "case.toml"
        if case_toml.is_file():
            c = tomllib.loads(case_toml.read_text())
            for key, (table, name) in PARAMS.items():
                self.params[key] = c.get(table, {}).get(name)
            dmg = c.get("material", {}).get("johnson-cook", {}).get("damage", {})
            self.params[sp.D2] = dmg.get("d2", defaults.get("d2"))
            self.params[sp.D3] = dmg.get("d3", defaults.get("d3"))
            # The acoustic CFL the run used (0.3 before issue 16's validation, 0.45 after).
            self.cfl = c.get("numerics", {}).get("cfl")
        summary = case_dir / "summary.json"
        if summary.is_file():
            try:
                self.summary = json.loads(summary.read_text())
            except json.JSONDecodeError:
                self.summary = {}

    def get(self, key: str):
        return self.params.get(key)

    def num(self, column: str) -> float:
        return sp.num(self.row.get(column))

    @property
    def completed(self) -> bool:
        return self.status == "completed" and bool(self.params)

    def is_original_set(self) -> bool:
        d2, d3 = self.get(sp.D2), self.get(sp.D3)
        return d2 is not None and d3 is not None and math.isclose(d2, ORIGINAL[0]) and math.isclose(d3, ORIGINAL[1])


def base_case(cases_dir: Path) -> dict:
    """The study's base case (cases_dir/base.toml) as a table; empty when it cannot be read."""
    try:
        return tomllib.loads((cases_dir / "base.toml").read_text())
    except (OSError, tomllib.TOMLDecodeError):
        return {}


def material_defaults(cases_dir: Path) -> dict:
    """D2, D3 of the base case's material file (what a case without an override ran with)."""
    mat = base_case(cases_dir).get("target", {}).get("material", "ti-6al-4v")
    for root in (cases_dir, *cases_dir.resolve().parents):
        f = root / "materials" / f"{mat}.toml"
        if f.is_file():
            return tomllib.loads(f.read_text()).get("johnson-cook", {}).get("damage", {})
    return {}


def impact_budget(cases_dir: Path) -> int | None:
    """`erodent.impacts` of the study's base case: the budget of a run that does not become steady."""
    try:
        return int(base_case(cases_dir)["erodent"]["impacts"])
    except (KeyError, TypeError, ValueError):
        return None


def load_runs(study_dir: Path, cases_dir: Path) -> list[Run]:
    defaults = material_defaults(cases_dir)
    runs = []
    for name in STUDIES:
        table = study_dir / name / "sweep.csv"
        if not table.is_file():
            continue
        with open(table, newline="") as f:
            for row in csv.DictReader(f):
                runs.append(Run(name, row, study_dir / name / row["case"], defaults))
    return runs


def default_spacing(runs: list[Run]) -> float | None:
    """The finest spacing of the models study (the default resolution)."""
    for r in runs:
        if r.study == "models" and r.get("target.finest_spacing") is not None:
            return r.get("target.finest_spacing")
    return None


def select(runs, spacing, **want) -> list[Run]:
    """Completed runs at the default spacing whose parameters match ``want`` (callables or values)."""
    out = []
    for r in runs:
        if not r.completed or (spacing is not None and not math.isclose(r.get("target.finest_spacing"), spacing)):
            continue
        ok = True
        for key, w in want.items():
            v = r.get({"model": sp.MODEL, "angle": sp.ANGLE, "mu": sp.FRICTION, "speed": sp.VELOCITY}[key])
            ok &= w(v) if callable(w) else (v == w if isinstance(w, str) else math.isclose(float(v), float(w)))
        if ok:
            out.append(r)
    return out


def write_table(path: Path, keys: list[str], runs: list[Run]) -> None:
    """A merged table in the ``sweep.csv`` format of ``fvpm sweep``."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["case"] + keys + sp.RESULT_COLUMNS)
        for r in runs:
            w.writerow([f"{r.study}/{r.case}"] + [fmt_value(r.get(k)) for k in keys]
                       + [r.row.get(c, "") for c in sp.RESULT_COLUMNS])


def draw(script: str, table: Path, png: Path, *extra: str) -> bool:
    import importlib

    mod = importlib.import_module(script)
    try:
        return mod.main([str(table), str(png), *extra]) == 0
    except SystemExit as e:  # "no completed case to plot" and the like
        print(f"{png.name}: {e}", file=sys.stderr)
        return False


def make_figures(runs: list[Run], fig_dir: Path) -> dict[str, Path]:
    fig_dir.mkdir(parents=True, exist_ok=True)
    spacing = default_spacing(runs)
    frictionless = dict(mu=0.0, speed=STUDY_SPEED)
    figs: dict[str, Path] = {}
    plans = [
        ("fig2-5-models", "plot_angle_curve", [sp.MODEL, sp.ANGLE],
         [r for r in select(runs, spacing, **frictionless) if r.is_original_set()], ["--logy"]),
        ("fig6-friction", "plot_friction", [sp.MODEL, sp.FRICTION, sp.ANGLE],
         [r for r in select(runs, spacing, speed=STUDY_SPEED, model=lambda m: m != "linear-hardening")
          if r.is_original_set()], []),
        ("fig7-damage-sets", "plot_damage_sets", [sp.D2, sp.D3, sp.ANGLE],
         select(runs, spacing, model="johnson-cook", **frictionless), []),
        ("fig7b-damage-sets-friction", "plot_damage_sets", [sp.D2, sp.D3, sp.ANGLE],
         select(runs, spacing, model="johnson-cook", mu=0.5, speed=STUDY_SPEED), []),
        ("fig7c-damage-sets-friction-1", "plot_damage_sets", [sp.D2, sp.D3, sp.ANGLE],
         select(runs, spacing, model="johnson-cook", mu=1.0, speed=STUDY_SPEED), []),
        ("fig8-velocity", "plot_velocity", [sp.D2, sp.D3, sp.VELOCITY],
         select(runs, spacing, model="johnson-cook", mu=0.0, angle=45.0), []),
        ("fig8b-velocity-friction", "plot_velocity", [sp.D2, sp.D3, sp.VELOCITY],
         select(runs, spacing, model="johnson-cook", mu=0.5, angle=45.0), []),
    ]
    for stem, script, keys, rows, extra in plans:
        if "--logy" in extra and not all(r.num("erosion_rate_mg_per_g") > 0 for r in rows):
            extra = [e for e in extra if e != "--logy"]  # a log axis needs positive rates
        table = fig_dir / f"{stem}-table.csv"
        write_table(table, keys, rows)
        png = fig_dir / f"{stem}.png"
        if rows and draw(script, table, png, *extra):
            figs[stem] = png
        elif png.exists():
            png.unlink()
    return figs


# --- the five results ---------------------------------------------------------------------------

def rate_str(r: Run) -> str:
    return f"{r.num('erosion_rate_mg_per_g'):.3g} ± {r.num('erosion_rate_ci95_mg_per_g'):.2g}"


def slope(xs, ys) -> float:
    n = len(xs)
    if n < 2:
        return math.nan
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx if sxx > 0 else math.nan


def friction_verdict(pairs: list[tuple[float, float, float, float]]) -> str:
    """Result 3 from (μ = 0 rate, its ± 95 %, μ = 1 rate, its ± 95 %) per model and angle: agree
    when every μ = 1 interval lies above its μ = 0 interval, undecided when the μ = 1 rates are
    all the larger but some intervals overlap, disagree otherwise."""
    if not pairs:
        return "not run yet"
    if all((r1 - c1) > (r0 + c0) for r0, c0, r1, c1 in pairs):
        return "agree"
    if all(r1 > r0 for r0, _, r1, _ in pairs):
        # The rates order as the study's, but the intervals overlap: more impacts decide it.
        return "undecided (the μ = 1 rate is the larger, the intervals overlap)"
    return "disagree"


def velocity_fits(fit_csv: Path) -> list[tuple[str, float, float, str]]:
    """(series, exponent n, its 95 % half-width, steady speeds fitted) per series of a
    plot_velocity.py fit table, in its order; none when the table is missing."""
    if not fit_csv.is_file():
        return []
    out, seen = [], set()
    with open(fit_csv, newline="") as f:
        for row in csv.DictReader(f):
            if row["series"] not in seen:
                seen.add(row["series"])
                out.append((row["series"], sp.num(row["exponent"]), sp.num(row["exponent_ci"]), row["n_points"]))
    return out


def fit_str(series: str, n: float, ci: float, points: str) -> str:
    # n_points counts the steady speeds (plot_velocity.py fits only those).
    if not math.isfinite(n):
        return f"{series}: {points} steady speed(s) so far, no exponent yet"
    if not math.isfinite(ci):
        return f"{series}: n = {n:.3g} from {points} steady speeds (no interval yet)"
    return f"{series}: n = {n:.3g} ± {ci:.2g} ({points} steady speeds)"


def result_rows(runs: list[Run], fig_dir: Path) -> list[tuple[str, str, str, str]]:
    spacing = default_spacing(runs)
    base = [r for r in select(runs, spacing, mu=0.0, speed=STUDY_SPEED) if r.is_original_set()]
    by = {(r.get(sp.MODEL), float(r.get(sp.ANGLE))): r for r in base}
    out = []

    # 1. L-H over-predicts by almost an order of magnitude.
    ratios = []
    for ang in sorted({a for _, a in by}):
        lh, jc, cs = (by.get((m, ang)) for m in ("linear-hardening", "johnson-cook", "cowper-symonds"))
        if lh and jc and cs and jc.num("erosion_rate_mg_per_g") > 0 and cs.num("erosion_rate_mg_per_g") > 0:
            ratios.append((ang, lh.num("erosion_rate_mg_per_g") / jc.num("erosion_rate_mg_per_g"),
                           lh.num("erosion_rate_mg_per_g") / cs.num("erosion_rate_mg_per_g")))
    if ratios:
        text = "; ".join(f"{a:g}°: L-H/J-C {x:.2g}, L-H/C-S {y:.2g}" for a, x, y in ratios)
        lo = min(min(x, y) for _, x, y in ratios)
        verdict = "agree" if lo >= 5 else ("partly" if lo >= 2 else "disagree")
    else:
        text, verdict = "the three models at one angle have not all completed with a positive rate", "not run yet"
    out.append(("1", "L-H over-predicts erosion by almost an order of magnitude; C-S and J-C close to experiment",
                text, f"{verdict} (rule: L-H ≥ 5× both at every angle run agrees, ≥ 2× partly)"))

    # 2. Plastic work density at failure rises with angle for C-S and J-C; L-H's ultimate stress flat.
    parts, ok = [], []
    for m in ("cowper-symonds", "johnson-cook"):
        pts = sorted((a, r.num("mean_plastic_work_density_at_failure_J_per_m3")) for (mm, a), r in by.items()
                     if mm == m and math.isfinite(r.num("mean_plastic_work_density_at_failure_J_per_m3")))
        if len(pts) >= 3:
            s = slope([a for a, _ in pts], [w / 1e6 for _, w in pts])
            parts.append(f"{sp.MODEL_SHORT[m]} work density slope {s:.3g} MJ/m³ per degree over {len(pts)} angles")
            ok.append(s > 0)
    lh_pts = [r.num("mean_ultimate_stress_Pa") / 1e6 for (m, _), r in by.items() if m == "linear-hardening"]
    if len(lh_pts) >= 3:
        spread = (max(lh_pts) - min(lh_pts)) / (sum(lh_pts) / len(lh_pts))
        parts.append(f"L-H ultimate stress spread {100 * spread:.2g} % over {len(lh_pts)} angles")
        ok.append(spread < 0.05)
    if len(ok) == 3:
        verdict = "agree" if all(ok) else "disagree"
    elif ok:
        # The models that ran at three angles are judged; the others are still missing.
        verdict = ("agrees so far" if all(ok) else "disagrees so far") + " (not every model at ≥ 3 angles yet)"
    else:
        verdict = "not run yet (needs ≥ 3 angles per model)"
    out.append(("2", "C-S and J-C plastic work density at failure rises with angle; L-H ultimate stress does not "
                "depend on angle", "; ".join(parts) or "—",
                f"{verdict} (rule: both slopes > 0 and the L-H spread < 5 %)"))

    # 3. Friction raises low-angle erosion.
    fr = [r for r in select(runs, spacing, speed=STUDY_SPEED) if r.is_original_set()]
    parts, pairs = [], []
    for m in ("johnson-cook", "cowper-symonds"):
        for ang in (15.0, 30.0):
            r0 = [r for r in fr if r.get(sp.MODEL) == m and math.isclose(r.get(sp.ANGLE), ang) and r.get(sp.FRICTION) == 0]
            r1 = [r for r in fr if r.get(sp.MODEL) == m and math.isclose(r.get(sp.ANGLE), ang)
                  and math.isclose(r.get(sp.FRICTION), 1.0)]
            if r0 and r1:
                a, b = r0[0], r1[0]
                r_a, r_b = a.num("erosion_rate_mg_per_g"), b.num("erosion_rate_mg_per_g")
                factor = f" ({r_b / r_a:.2g}×)" if r_a > 0 else ""
                parts.append(f"{sp.MODEL_SHORT[m]} {ang:g}°: μ = 0 {rate_str(a)}, μ = 1 {rate_str(b)} mg/g{factor}")
                pairs.append((r_a, a.num("erosion_rate_ci95_mg_per_g"), r_b, b.num("erosion_rate_ci95_mg_per_g")))
    verdict = friction_verdict(pairs)
    # "J-C responds to μ more consistently than C-S": each model's rate against μ = 0, 0.5, 1.0 at
    # every angle where both models ran all three (reported, not judged: the study gives no rule).
    mus = (0.0, 0.5, 1.0)
    for ang in sorted({float(r.get(sp.ANGLE)) for r in fr}):
        curves = {}
        for m in ("johnson-cook", "cowper-symonds"):
            got = [next((r for r in fr if r.get(sp.MODEL) == m and math.isclose(r.get(sp.ANGLE), ang)
                         and math.isclose(r.get(sp.FRICTION), mu)), None) for mu in mus]
            if all(got):
                curves[m] = [r.num("erosion_rate_mg_per_g") for r in got]
        if len(curves) == 2:
            parts.append(f"{ang:g}° against μ = 0, 0.5, 1: " + ", ".join(
                f"{sp.MODEL_SHORT[m]} " + " → ".join(f"{x:.3g}" for x in c)
                + (" (rising)" if all(b > a for a, b in zip(c, c[1:])) else " (not monotonic)")
                for m, c in curves.items()) + " mg/g")
    out.append(("3", "Without friction low-angle erosion is far too small; μ up to 1.0 raises it greatly; J-C "
                "responds to μ more consistently than C-S", "; ".join(parts) or "—",
                f"{verdict} (rule: the μ = 1 interval lies above the μ = 0 interval; the response to μ is reported, "
                "not judged)"))

    # 4. Triaxiality sensitivity: failure strain rises with D3; set B has its maximum at 45°.
    jc = select(runs, spacing, model="johnson-cook", mu=0.0, speed=STUDY_SPEED)
    sets: dict[tuple, dict[float, Run]] = {}
    for r in jc:
        sets.setdefault((round(r.get(sp.D2), 6), round(r.get(sp.D3), 6)), {})[float(r.get(sp.ANGLE))] = r
    parts, ok = [], []
    both = sorted(set.intersection(*(set(v) for v in sets.values()))) if len(sets) >= 2 else []
    # A run that removed nothing has no failure strain: its angle is left out, and said so.
    common = [a for a in both if all(math.isfinite(v[a].num("mean_failure_plastic_strain")) for v in sets.values())]
    if common:
        order = sorted(sets, key=lambda k: k[1])
        strains = [sum(sets[k][a].num("mean_failure_plastic_strain") for a in common) / len(common) for k in order]
        parts.append("mean failure strain over " + ", ".join(f"{a:g}°" for a in common) + ": "
                     + ", ".join(f"D3 = {k[1]:g}: {s:.3g}" for k, s in zip(order, strains))
                     + "".join(f" ({a:g}° left out: no removal in a set)" for a in both if a not in common))
        ok.append(all(b >= a for a, b in zip(strains, strains[1:])))
    # "Most at high angles": each raised set's failure strain over the original set's, per angle
    # at which both removed particles; the ratio at the highest such angle must exceed the lowest's.
    orig = sets.get(ORIGINAL, {})
    ratio_parts, rising = [], []
    for key in sorted(k for k in sets if k != ORIGINAL):
        rat = {a: r.num("mean_failure_plastic_strain") / orig[a].num("mean_failure_plastic_strain")
               for a, r in sorted(sets[key].items())
               if a in orig and math.isfinite(r.num("mean_failure_plastic_strain"))
               and orig[a].num("mean_failure_plastic_strain") > 0}
        if len(rat) >= 2:
            ratio_parts.append(f"D3 = {key[1]:g}: " + ", ".join(f"{a:g}° {x:.3g}" for a, x in rat.items()))
            rising.append(rat[max(rat)] > rat[min(rat)])
    if ratio_parts:
        parts.append("failure strain over the original set's: " + "; ".join(ratio_parts))
        ok.append(all(rising))
    b = sets.get((0.27, 1.2), {})
    has_b = len(b) >= 3
    if has_b:
        best = max(b, key=lambda a: b[a].num("erosion_rate_mg_per_g"))
        parts.append(f"set B maximum at {best:g}° ({rate_str(b[best])} mg/g) over {len(b)} angles")
        ok.append(math.isclose(best, 45.0))
    # The study does not state Figure 7's μ: set B with μ = 0.5 and 1.0 (damage-friction), reported
    # beside the frictionless verdict, not in it.
    for mu in FRICTION_SETS:
        bf = {float(r.get(sp.ANGLE)): r for r in select(runs, spacing, model="johnson-cook", mu=mu, speed=STUDY_SPEED)
              if math.isclose(r.get(sp.D2), 0.27) and math.isclose(r.get(sp.D3), 1.2)}
        if not bf:
            continue
        best = max(bf, key=lambda a: bf[a].num("erosion_rate_mg_per_g"))
        lo = bf[best].num("erosion_rate_mg_per_g") - bf[best].num("erosion_rate_ci95_mg_per_g")
        # Angles whose interval reaches the largest rate's: the maximum is not told apart from them.
        tied = [a for a in sorted(bf) if a != best
                and bf[a].num("erosion_rate_mg_per_g") + bf[a].num("erosion_rate_ci95_mg_per_g") >= lo]
        tie = f" (its interval overlaps {', '.join(f'{a:g}°' for a in tied)})" if tied else ""
        parts.append(f"with μ = {mu:g}: " + ", ".join(f"{a:g}° {rate_str(bf[a])}" for a in sorted(bf))
                     + (f" mg/g, maximum at {best:g}° over {len(bf)} angles{tie}" if len(bf) >= 2 else " mg/g"))
    verdict = ("agree" if all(ok) else "disagree") if common and has_b else "not run yet"
    out.append(("4", "Raising D3 raises the failure strain, most at high angles; set B erodes most at 45°",
                "; ".join(parts) or "—",
                f"{verdict} (rule, at μ = 0: failure strain non-decreasing in D3, its ratio to the original set's "
                "larger at the highest angle than at the lowest, and set B's maximum at 45°)"))

    # 5. Power law in speed, exponent near 2.35 for sets B and C.
    parts, ok = [], []
    for series, n, ci, points in velocity_fits(fig_dir / "fig8-velocity.csv"):
        parts.append(fit_str(series, n, ci, points))
        if ("set B" in series or "set C" in series) and math.isfinite(n) and math.isfinite(ci):
            ok.append(abs(n - 2.35) <= ci)
    # The study does not state Figure 8's μ either: the fits at μ = 0.5 (velocity-friction and
    # the 45° runs of damage-friction and friction) are reported beside the verdict, not in it.
    friction_fits = [fit_str(*f) for f in velocity_fits(fig_dir / "fig8b-velocity-friction.csv")]
    if friction_fits:
        parts.append("with μ = 0.5: " + "; ".join(friction_fits))
    verdict = ("agree" if all(ok) else "disagree") if len(ok) == 2 else "not run yet (needs ≥ 3 speeds for sets B and C)"
    out.append(("5", "Erosion follows a power law in speed; sets B and C give an exponent close to 2.35",
                "; ".join(parts) or "—", f"{verdict} (rule, at μ = 0: 2.35 inside the exponent's 95 % interval for B and C)"))
    return out


# --- resolution -----------------------------------------------------------------------------------

def resolution_difference(other: tuple[float, float], default: tuple[float, float]) -> tuple[float, float, str]:
    """The rate at another spacing less the rate at the default, Δ = r_s − r_d, with the 95 %
    half-width of independent runs, c = √(c_s² + c_d²), and a verdict: the rate does not depend on
    the spacing within the runs' scatter when |Δ| ≤ c, and does otherwise."""
    (rf, cf), (rd, cd) = other, default
    d, c = rf - rd, math.hypot(cf, cd)
    return d, c, ("the same within the runs' scatter (the interval holds 0)" if abs(d) <= c
                  else ("more" if d > 0 else "less") + " than at the default (the interval excludes 0)")


def resolution_rows(runs: list[Run]) -> list[str]:
    """One row per run of the ``resolution`` study against the run at the default spacing with the
    same model, angle, μ, speed, D2 and D3 (from whichever study ran it)."""
    spacing = default_spacing(runs)
    keys = (sp.MODEL, sp.ANGLE, sp.FRICTION, sp.VELOCITY, sp.D2, sp.D3)

    def same(a: Run, b: Run) -> bool:
        for k in keys:
            x, y = a.get(k), b.get(k)
            if isinstance(x, str) or isinstance(y, str) or x is None or y is None:
                if x != y:
                    return False
            elif not math.isclose(float(x), float(y)):
                return False
        return True

    lines = ["| case | spacing (µm) | its rate (mg/g) | default spacing (µm) | its rate (mg/g) | "
             "Δ = this − default (mg/g) | verdict |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in runs:
        if r.study != "resolution":
            continue
        if not r.params:  # not started: no case.toml to match a partner with yet
            fine = sp.num(r.row.get("target.finest_spacing"))
            lines.append(f"| `{r.case}` | {'' if not math.isfinite(fine) else f'{fine * 1e6:.3g}'} | {r.status} "
                         "| | | | waiting for the run |")
            continue
        partner = [b for b in select(runs, spacing) if b.study != "resolution" and same(r, b)]
        fine_s = r.get("target.finest_spacing")
        cells = [f"`{r.case}`", "" if fine_s is None else f"{fine_s * 1e6:.3g}"]
        cells.append(rate_str(r) + ("" if r.row.get("steady") == "true" else ", not steady") if r.completed
                     else r.status)
        if partner:
            b = partner[0]
            cells += [f"{spacing * 1e6:.3g}", f"{rate_str(b)} ({b.study})"
                      + ("" if b.row.get("steady") == "true" else ", not steady")]
        else:
            cells += ["" if spacing is None else f"{spacing * 1e6:.3g}", "not run at the default spacing"]
        if r.completed and partner:
            b = partner[0]
            d, c, verdict = resolution_difference(
                (r.num("erosion_rate_mg_per_g"), r.num("erosion_rate_ci95_mg_per_g")),
                (b.num("erosion_rate_mg_per_g"), b.num("erosion_rate_ci95_mg_per_g")))
            if r.row.get("steady") != "true" or b.row.get("steady") != "true":
                verdict = "not comparable: a run is not steady"
            cells += [f"{d:+.3g} ± {c:.2g}", verdict]
        else:
            cells += ["", "waiting for the run" if not r.completed else "waiting for the run at the default spacing"]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


# --- the page -----------------------------------------------------------------------------------

FIGURE_TEXT = {
    "fig2-5-models": ("Figures 2–5: the three models against angle (frictionless, 55 m/s)",
                      ["fig2-5-models.png", "fig2-5-models_failure.png"]),
    "fig6-friction": ("Figure 6: friction (J-C and C-S, μ = 0, 0.5, 1.0)", ["fig6-friction.png"]),
    "fig7-damage-sets": ("Figure 7: J-C damage sets (μ = 0)", ["fig7-damage-sets.png"]),
    "fig7b-damage-sets-friction": ("Figure 7 with friction (not the study's): J-C damage sets at μ = 0.5",
                                   ["fig7b-damage-sets-friction.png"]),
    "fig7c-damage-sets-friction-1": ("Figure 7 with friction (not the study's): J-C damage sets at μ = 1.0",
                                     ["fig7c-damage-sets-friction-1.png"]),
    "fig8-velocity": ("Figure 8: erosion against speed at 45° with power-law fits (μ = 0)", ["fig8-velocity.png"]),
    "fig8b-velocity-friction": ("Figure 8 with friction (not the study's): erosion against speed at 45°, μ = 0.5",
                                ["fig8b-velocity-friction.png"]),
}


def run_rows(runs: list[Run]) -> list[str]:
    lines = ["| study | case | status | rate (mg/g) | ± 95 % | steady | from impact | impacts | removed mass (µg) "
             "| highest damage | crater depth (µm) | timed-out impacts | wall time (h) | CFL |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in runs:
        s = r.summary
        wall = s.get("wall_time_s")
        eroded = s.get("eroded_mass_kg")
        depth = s.get("crater_depth_m")
        # The incubation's progress after the last impact (removal at 1); impacts recorded
        # before fvpm wrote it have none.
        impacts = s.get("impacts") or [{}]
        dmax = impacts[-1].get("max_damage")
        # Impacts whose sphere was still in contact, or on a path back into the target, at
        # numerics.max_impact_time (docs/study-findings.md, result 1, says what they carry).
        timed_out = s.get("timed_out_impacts")
        lines.append("| {} | `{}` | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |".format(
            r.study, r.case, r.status,
            r.row.get("erosion_rate_mg_per_g", "") and f"{r.num('erosion_rate_mg_per_g'):.3g}",
            r.row.get("erosion_rate_ci95_mg_per_g", "") and f"{r.num('erosion_rate_ci95_mg_per_g'):.2g}",
            r.row.get("steady", ""), r.row.get("steady_from_impact", ""), r.row.get("n_impacts", ""),
            "" if eroded is None else f"{eroded * 1e9:.3g}",
            "" if dmax is None else f"{dmax:.2f}",
            "" if depth is None else f"{depth * 1e6:.3g}",
            "" if timed_out is None else str(timed_out),
            "" if wall is None else f"{wall / 3600:.2f}",
            "" if r.cfl is None else f"{r.cfl:g}"))
    return lines


def write_page(runs: list[Run], figs: dict[str, Path], fig_dir: Path, page: Path, budget: int | None = None) -> None:
    page.parent.mkdir(parents=True, exist_ok=True)
    rel = os.path.relpath(fig_dir, page.parent)
    done = sum(r.status == "completed" for r in runs)
    steady = sum(r.status == "completed" and r.row.get("steady") == "true" for r in runs)
    lines = [
        "# The reference study, reproduced",
        "",
        "<!-- Generated by postprocess/study.py from study/*/ (scripts/reproduce-study); do not edit by hand. -->",
        "",
        "Leguizamón et al. 2016 (method.md §0) at the default resolution (5.3 µm, 3 levels), 55 m/s unless",
        "stated, translating erodents, eroded mass = mass of the removed particles, each run until its",
        "erosion curve is steady with its 95 % interval within ± 50 % of the rate (`steady.early_stop`, `steady.early_stop_relative_ci`; before the sixteenth session at the first steady verdict), "
        + (f"at most {budget} impacts" if budget else "within the impact budget") + " (`erodent.impacts` of cases/study/base.toml).",
        "Impacts overlap, as in the study (erodent–erodent contact neglected): a sphere is launched every",
        "100 ns (`erodent.launch_interval`, about the 108 ns contact time), with no relaxation between",
        "impacts. On the coarse validation case this reproduces sequential impacts at 45° and 90° within",
        "the seeds' scatter at 2–3× fewer steps (BENCHMARKS.md); the study's runs before the twelfth",
        "session were sequential, and the one that had finished (J-C 45°, 0.355 ± 0.194 mg/g) is kept in",
        "`study/sequential/jc45/`. The acoustic CFL is 0.45 (issue 16's validation against 0.3).",
        "From the thirteenth session on the runs use the amortisation tolerance 0.005 (0.002 before; the",
        "J-C and L-H 45° runs completed at 0.002) and keep their geometry across impact ends; both were",
        "validated on the coarse case within the seeds' scatter (BENCHMARKS.md). A run that was under way",
        "when the setting changed says so in its `case.previous.toml`.",
        f"Runs: {len(runs)} listed, {done} completed ({steady} steady); the others are pending or running",
        "and are never plotted. `scripts/reproduce-study` continues them. Checkpoints and field files",
        "stay out of git: a submission that carried the study's checkpoints again and again was refused",
        "for its size. A run still running at the end of a session is committed part-way (`case.toml`,",
        "`summary.json`, `impacts.csv`) and continues from its checkpoint where that machine's files",
        "survive, or from its first impact elsewhere: the same seed gives the same impacts.",
        "",
        "## The study's five results",
        "",
        "What the runs show result by result, and why fvpm agrees or not: [study-findings.md](study-findings.md).",
        "",
        "| # | the study | fvpm | verdict |",
        "| --- | --- | --- | --- |",
    ]
    lines += [f"| {n} | {claim} | {ours} | {verdict} |" for n, claim, ours, verdict in result_rows(runs, fig_dir)]
    lines += ["", "## Figures", ""]
    for stem, (title, pngs) in FIGURE_TEXT.items():
        lines.append(f"### {title}")
        lines.append("")
        if stem in figs:
            lines += [f"![{p}]({rel}/{p})" for p in pngs if (fig_dir / p).exists()]
            lines.append(f"Plotted numbers: [{stem}.csv]({rel}/{stem}.csv).")
        else:
            lines.append("No completed run yet.")
        lines.append("")
    res = resolution_rows(runs)
    if len(res) > 2:
        lines += ["## Resolution", "",
                  "The rate at other spacings against the same case at the default one (`cases/study/resolution.toml`;",
                  "the fine region keeps its size in metres). Δ's interval combines the two runs' 95 % intervals",
                  "as independent, √(c_s² + c_d²).", ""] + res + [""]
    lines += ["## Every run", ""] + run_rows(runs) + [""]
    page.write_text("\n".join(lines))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--study", default="study", help="the study folder (one sweep folder per study)")
    ap.add_argument("--page", default="docs/study.md", help="the comparison page to write")
    ap.add_argument("--cases-dir", default="cases/study", help="the study files (for the material defaults)")
    a = ap.parse_args(argv)
    study = Path(a.study)
    runs = load_runs(study, Path(a.cases_dir))
    fig_dir = study / "figures"
    figs = make_figures(runs, fig_dir)
    write_page(runs, figs, fig_dir, Path(a.page), impact_budget(Path(a.cases_dir)))
    print(f"study: {len(runs)} runs, {sum(r.completed for r in runs)} completed; figures {', '.join(figs) or 'none'};"
          f" page {a.page}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
