#!/usr/bin/env python3
"""The figures a user of an erosion code looks at first, for one run or a sweep, into DIR/report/.

    python report.py RUN_DIR [--out DIR]
    python report.py SWEEP_DIR [--out DIR] [--cases]

A folder with a sweep.csv is a sweep (the sweep report below); otherwise a run folder.

Writes (DIR defaults to RUN_DIR/report):
  erosion.png    cumulative eroded mass against erodent mass with the detected steady part and
                 its 95 % band (plot_erosion.py)
  impacts.png    per impact: restitution, peak normal force, penetration, eroded mass and
                 removed particles, crater depth, lip height and highest damage (impacts.csv)
  section.png    the crater as a section through the impact spot (the row of finest particles
                 nearest y = 0) at the last frame of fields.vtkhdf: equivalent plastic strain and
                 damage, true aspect ratio, one marker per particle sized to its spacing
  surface.png    the top surface of the union of supports over the finest box at the last frame,
                 H(x, y) − H of the untouched rim, sampled over the finest lattice's columns (the
                 height map of fvpm's crater numbers, src/run/crater.rs, which compares it with the
                 initial lattice cell by cell), with the crater depth and lip height of summary.json
  index.md       the four figures and the run's numbers, linked

Reads fields.vtkhdf with h5py (no VTK needed): the last step's points and point arrays.

Sweep report (DIR defaults to SWEEP_DIR/report):
  rates.png      erosion rate ± its 95 % interval against the sweep's numeric axis with the most
                 values (angle, velocity, μ, ...), one curve per combination of the other axes;
                 not-steady cases drawn hollow; rates.csv the plotted numbers
  erosion.png    cumulative eroded against erodent mass of every case that ran, one line each
  index.md       the two figures and a table of every case: status, rate, steady onset,
                 impacts, removed mass, crater depth, wall time (and, with --cases, a link to
                 each completed case's own report, written into CASE/report/)
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from fvpm_post import read_impacts, read_summary  # noqa: E402


def last_frame(path: Path, names: list[str]) -> dict[str, np.ndarray]:
    """Points and the named point arrays of the last step of a VTKHDF PolyData file."""
    import h5py

    with h5py.File(path, "r") as h:
        root = h["VTKHDF"]
        steps = root["Steps"]
        k = int(steps.attrs["NSteps"]) - 1
        if k < 0:
            raise SystemExit(f"{path}: no frames")
        n = int(root["NumberOfPoints"][k])
        off = int(steps["PointOffsets"][k])
        out = {"points": np.asarray(root["Points"][off:off + n], dtype=float)}
        for name in names:
            o = int(steps["PointDataOffsets"][name][k])
            out[name] = np.asarray(root["PointData"][name][o:o + n])
        out["time"] = float(steps["Values"][k])
    return out


def impacts_figure(imp: dict[str, np.ndarray], out: Path) -> None:
    i = imp["index"].astype(int) + 1
    panels = [
        ("restitution", 1.0, "restitution (–)"),
        ("max_normal_force_N", 1.0, "peak normal force (N)"),
        ("max_penetration_m", 1e6, "max penetration (µm)"),
        ("eroded_mass_kg", 1e9, "eroded mass (µg)"),
        ("crater_depth_m", 1e6, "crater depth (µm)"),
    ]
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5), dpi=110, sharex=True)
    for ax, (col, scale, label) in zip(axes.flat, panels):
        if col in imp:
            ax.plot(i, imp[col] * scale, "o-", ms=3, lw=1)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    if "eroded_mass_kg" in imp and "failed_particles" in imp:
        ax2 = axes.flat[3].twinx()
        ax2.bar(i, imp["failed_particles"], color="C1", alpha=0.3, width=0.8)
        ax2.set_ylabel("removed particles", color="C1")
    ax = axes.flat[5]
    if "lip_height_m" in imp:
        ax.plot(i, imp["lip_height_m"] * 1e6, "o-", ms=3, lw=1, color="C2")
    ax.set_ylabel("lip height (µm)")
    ax.grid(alpha=0.3)
    # The incubation's progress: removal starts where the highest damage reaches 1 (the
    # column is empty for impacts recorded before it existed).
    if "max_damage" in imp and np.isfinite(imp["max_damage"]).any():
        ax3 = ax.twinx()
        ax3.plot(i, imp["max_damage"], "-", lw=1, color="C3")
        ax3.set_ylim(0.0, 1.05)
        ax3.set_ylabel("highest damage (–)", color="C3")
    for ax in axes[1]:
        ax.set_xlabel("impact")
    fig.suptitle("Per impact")
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)


def section_figure(fr: dict, out: Path) -> None:
    x, spacing = fr["points"], fr["spacing"]
    dx = float(spacing.min())
    # The row of finest particles nearest the section plane y = 0 (centres at ±Δx/2).
    row = (x[:, 1] > 0.0) & (x[:, 1] < dx) & (spacing <= dx * 1.0001)
    if not row.any():
        row = np.abs(x[:, 1]) < 0.5 * spacing
    xs, zs = x[row, 0] * 1e6, x[row, 2] * 1e6
    fig, axes = plt.subplots(2, 1, figsize=(10, 6.5), dpi=120, sharex=True)
    size = (dx * 1e6) ** 2 * 1.2
    for ax, (name, label, cmap, vmax) in zip(axes, [
        ("equivalent_plastic_strain", "equivalent plastic strain (–)", "viridis", None),
        ("damage", "damage D (–; removed at 1)", "magma", 1.0),
    ]):
        v = fr[name][row]
        sc = ax.scatter(xs, zs, c=v, s=size, marker="s", cmap=cmap, vmin=0.0,
                        vmax=vmax if vmax is not None else max(float(v.max()), 1e-12), linewidths=0)
        ax.set_aspect("equal")
        ax.set_ylabel("z (µm)")
        cb = fig.colorbar(sc, ax=ax, fraction=0.04, pad=0.02)
        cb.set_label(label)
        ax.set_title(f"{label.split(' (')[0]} in the section y ≈ {dx * 0.5e6:.2g} µm")
    axes[-1].set_xlabel("x (µm)")
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)


def height_map(x: np.ndarray, h: np.ndarray, half_width: float, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Top of the union of supports, H = max zᵢ + √(hᵢ² − dᵢ²) (as src/run/crater.rs), sampled
    over the columns of the finest lattice (x, y = (k + ½) step): there an untouched lattice is
    flat, so the picture shows the crater, not the bumps of the union of spheres."""
    half = int(math.floor(half_width / step))
    g = (np.arange(2 * half) - half + 0.5) * step
    H = np.full((g.size, g.size), -np.inf)
    top = (x[:, 2] + h).max()
    near = (x[:, 2] + h > top - 6 * h.min()) & (np.abs(x[:, 0]) < half_width + h) & (np.abs(x[:, 1]) < half_width + h)
    for (px, py, pz), r in zip(x[near], h[near]):
        ix = np.nonzero(np.abs(g - px) < r)[0]
        iy = np.nonzero(np.abs(g - py) < r)[0]
        if ix.size == 0 or iy.size == 0:
            continue
        d2 = (g[iy, None] - py) ** 2 + (g[None, ix] - px) ** 2
        cap = np.where(d2 < r * r, pz + np.sqrt(np.maximum(r * r - d2, 0.0)), -np.inf)
        sub = H[np.ix_(iy, ix)]
        H[np.ix_(iy, ix)] = np.maximum(sub, cap)
    return g, H


def surface_figure(fr: dict, s: dict, out: Path) -> None:
    x, h, spacing = fr["points"], fr["support_radius"], fr["spacing"]
    dx = float(spacing.min())
    fine = spacing <= dx * 1.0001
    half_width = 0.5 * (np.abs(x[fine, 0]).max() * 2 + dx)
    g, H = height_map(x, h, half_width, dx)
    ok = np.isfinite(H)
    ring = ok.copy()
    r = np.hypot(g[None, :], g[:, None])
    ring &= r > 0.8 * half_width
    ref = float(np.median(H[ring])) if ring.any() else float(np.median(H[ok]))
    rel = np.where(ok, H - ref, np.nan) * 1e6
    lim = float(np.nanmax(np.abs(rel))) if np.isfinite(rel).any() else 1.0
    fig, ax = plt.subplots(figsize=(7, 6), dpi=120)
    im = ax.imshow(rel, origin="lower", extent=[g[0] * 1e6, g[-1] * 1e6, g[0] * 1e6, g[-1] * 1e6],
                   cmap="RdBu_r", vmin=-lim, vmax=lim)
    cb = fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
    cb.set_label("surface height − untouched rim (µm)")
    ax.set_xlabel("x (µm)")
    ax.set_ylabel("y (µm)")
    ax.set_title(f"Top surface after {s.get('n_impacts', '?')} impacts: crater depth "
                 f"{s.get('crater_depth_m', float('nan')) * 1e6:.2f} µm, lip {s.get('lip_height_m', float('nan')) * 1e6:.2f} µm",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)


def index_page(run_dir: Path, s: dict, out_dir: Path, figs: list[tuple[str, str]]) -> None:
    rate = (f"{s['erosion_rate_mg_per_g']:.4g} ± {s['erosion_rate_ci95_mg_per_g']:.2g} mg/g (95 %), steady from impact "
            f"{(s.get('steady_from_impact') or 0) + 1}" if s.get("steady") else "not steady (no rate reported)")
    lines = [
        f"# Run report: {run_dir}",
        "",
        f"- case: `{s.get('case', '')}`, {s.get('material', '')}, {s.get('model', '')}, status {s.get('status')}",
        f"- erosion rate: {rate}",
        f"- impacts: {s.get('n_impacts')}; eroded mass {s.get('eroded_mass_kg', 0.0):.4e} kg of "
        f"{s.get('erodent_mass_kg', 0.0):.4e} kg erodent",
        f"- crater: depth {s.get('crater_depth_m', 0.0) * 1e6:.2f} µm, lip {s.get('lip_height_m', 0.0) * 1e6:.2f} µm, "
        f"net volume {s.get('crater_volume_m3', 0.0):.3e} m³",
        f"- wall time {s.get('wall_time_s', 0.0):.0f} s, {s.get('steps')} steps, {s.get('threads')} threads",
        "",
    ]
    for title, name in figs:
        lines += [f"## {title}", "", f"![{title}]({name})", ""]
    (out_dir / "index.md").write_text("\n".join(lines))


def sweep_x_axis(table) -> str | None:
    """The numeric axis with the most distinct values (the x of the rate figure), if any."""
    import sweep_plots as sp

    def numeric(v: str) -> bool:
        try:
            return math.isfinite(sp.num(v))
        except ValueError:
            return False

    best, n_best = None, 1
    for k in table.keys:
        vals = {r[k] for r in table.all_rows}
        if vals and all(numeric(v) for v in vals) and len(vals) > n_best:
            best, n_best = k, len(vals)
    return best


def sweep_report(sweep_dir: Path, out_dir: Path, cases: bool) -> int:
    """Rate figure, overlaid erosion curves and the case table of a sweep (module docs)."""
    import sweep_plots as sp

    table = sp.SweepTable(sweep_dir / "sweep.csv")
    out_dir.mkdir(parents=True, exist_ok=True)
    x_key = sweep_x_axis(table)
    figs = []
    if x_key is not None and table.rows:
        others = [k for k in table.keys if k != x_key]
        groups = sp.group_series(table.rows, x_key, others)
        fig, ax = plt.subplots(figsize=(7, 4.5))
        plotted = []
        for label, rows in groups.items():
            x, y, ci = sp.series_arrays(rows, x_key, "erosion_rate_mg_per_g", "erosion_rate_ci95_mg_per_g")
            steady = np.array([r["steady"] == "true" for r in rows])
            line = ax.errorbar(x, y, yerr=ci, marker="o", capsize=3, label=label, linestyle="-")
            c = line[0].get_color()
            if (~steady).any():
                ax.plot(x[~steady], y[~steady], "o", mfc="white", mec=c, zorder=3)
            plotted += [(label, xv, yv, cv, s) for xv, yv, cv, s in zip(x, y, ci, steady)]
        ax.set_xlabel(sp.value_label(x_key, "").split(" =")[0] if x_key not in (sp.ANGLE, sp.VELOCITY, sp.FRICTION)
                      else {sp.ANGLE: "impact angle α (°)", sp.VELOCITY: "impact velocity (m/s)",
                            sp.FRICTION: "friction coefficient μ"}[x_key])
        ax.set_ylabel("erosion rate (mg/g)")
        ax.set_title(f"{sweep_dir.name}: erosion rate (hollow: not steady)", fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out_dir / "rates.png")
        plt.close(fig)
        sp.write_csv(out_dir / "rates.csv", ["series", x_key, "erosion_rate_mg_per_g", "ci95_mg_per_g", "steady"],
                     plotted)
        figs.append(("Erosion rate", "rates.png"))
    fig, ax = plt.subplots(figsize=(7, 4.5))
    rows_md = []
    for r in table.all_rows:
        d = sweep_dir / r["case"]
        s = read_summary(d) if (d / "summary.json").is_file() else {}
        if (d / "impacts.csv").is_file():
            imp = read_impacts(d)
            if len(imp.get("cumulative_erodent_mass_kg", [])):
                ax.plot(imp["cumulative_erodent_mass_kg"] * 1e6, imp["cumulative_eroded_mass_kg"] * 1e9, lw=1,
                        label=r["case"] if len(table.all_rows) <= 12 else None)
        link = ""
        if cases and r["status"] == "completed" and s:
            main([str(d)])
            link = f"[report]({Path('..') / r['case'] / 'report' / 'index.md'})"
        rate = (f"{sp.num(r['erosion_rate_mg_per_g']):.3g} ± {sp.num(r['erosion_rate_ci95_mg_per_g']):.2g}"
                if r["erosion_rate_mg_per_g"] else "–")
        onset = r["steady_from_impact"]

        def g(key: str, scale: float = 1.0, fmt: str = ".3e") -> str:
            v = s.get(key)
            return "–" if v is None or not math.isfinite(float(v)) else format(float(v) * scale, fmt)

        rows_md.append(
            f"| {r['case']} | {r['status']} | {rate} | {r['steady'] or '–'} | "
            f"{int(sp.num(onset)) + 1 if onset else '–'} | {s.get('n_impacts', '–')} | "
            f"{g('eroded_mass_kg')} | {g('crater_depth_m', 1e6, '.2f')} | {g('wall_time_s', 1 / 3600, '.2f')} | {link} |"
        )
    ax.set_xlabel("erodent mass (µg)")
    ax.set_ylabel("eroded mass (ng)")
    ax.set_title(f"{sweep_dir.name}: cumulative erosion of every case", fontsize=10)
    ax.grid(alpha=0.3)
    if len(table.all_rows) <= 12:
        ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(out_dir / "erosion.png")
    plt.close(fig)
    figs.append(("Cumulative erosion", "erosion.png"))
    n_done = sum(r["status"] == "completed" for r in table.all_rows)
    lines = [f"# Sweep report: {sweep_dir}", "",
             f"{len(table.all_rows)} cases, {n_done} completed; axes: {', '.join(table.keys)}.", ""]
    for title, name in figs:
        lines += [f"## {title}", "", f"![{title}]({name})", ""]
    lines += ["## Cases", "",
              "| case | status | rate (mg/g, 95 %) | steady | steady from impact | impacts | eroded (kg) | crater depth (µm) | wall (h) | |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"] + rows_md + [""]
    (out_dir / "index.md").write_text("\n".join(lines))
    print(f"report: {len(figs)} figures and index.md in {out_dir}", file=sys.stderr)
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir", help="a run folder, or a sweep folder (with sweep.csv)")
    ap.add_argument("--out", help="output folder (default DIR/report)")
    ap.add_argument("--cases", action="store_true", help="sweep: also write each completed case's report")
    a = ap.parse_args(argv)
    run_dir = Path(a.run_dir)
    out_dir = Path(a.out) if a.out else run_dir / "report"
    if (run_dir / "sweep.csv").is_file():
        return sweep_report(run_dir, out_dir, a.cases)
    if not (run_dir / "summary.json").is_file():
        print(f"{run_dir}: neither a run folder (summary.json) nor a sweep folder (sweep.csv)", file=sys.stderr)
        return 2
    out_dir.mkdir(parents=True, exist_ok=True)
    s = read_summary(run_dir)
    imp = read_impacts(run_dir)

    import plot_erosion

    figs = []
    plot_erosion.main([str(run_dir), str(out_dir / "erosion.png")])
    figs.append(("Cumulative erosion", "erosion.png"))
    impacts_figure(imp, out_dir / "impacts.png")
    figs.append(("Per impact", "impacts.png"))
    fields = run_dir / "fields.vtkhdf"
    if fields.is_file():
        fr = last_frame(fields, ["equivalent_plastic_strain", "damage", "spacing", "support_radius"])
        section_figure(fr, out_dir / "section.png")
        figs.append(("Crater section", "section.png"))
        surface_figure(fr, s, out_dir / "surface.png")
        figs.append(("Top surface", "surface.png"))
    else:
        print(f"{fields}: missing, no section or surface figure", file=sys.stderr)
    index_page(run_dir, s, out_dir, figs)
    print(f"report: {len(figs)} figures and index.md in {out_dir}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
