#!/usr/bin/env python3
"""Does the damage field converge as the particle spacing falls? (method.md §6.4)

    python damage_convergence.py RUN_DIR [RUN_DIR ...] [--impacts 5,10,15,20] [--lengths 5,10,15,20]
                                 [--radius 30] [--md OUT.md]

Each RUN_DIR is a run folder with ``fields.vtkhdf`` holding one frame at the end of every impact
(``numerics.output_interval = 0``), ``case.toml`` and ``failures.csv`` (e.g. the four runs of
``cases/study/damage-diagnosis.toml``). For each run and each impact of ``--impacts`` it gives,
over the finest-level particles:

* ``D_max``: the highest local damage D;
* ``∫wᵖ dV`` and ``∫ε̄ᵖ dV``: the plastic work (µJ) and plastic strain (µm³) integrated over the
  material volume, which converge where the impact's deformation converges;
* ``∫D dV``: the damage integrated over the material volume (µm³; ``m/ρ`` per particle), the
  field's content, which converges when the field converges in the mean even where the local
  maximum does not;
* ``D̄ℓ max``: the highest value (at the 300 most damaged particles and a sample of 2000 with D
  above a third of the maximum) of the damage averaged over a ball of radius ℓ with the bell weight
  ``(1 − r²/ℓ²)²``, normalised over the body (the nonlocal rule's ``D̄``,
  ``src/solver/nonlocal_damage.rs``), for each ℓ of ``--lengths`` (µm). The particles removed up
  to that impact count with the centre of ``failures.csv``, its material volume (m/ρ₀ in files
  older than that column) and damage max(1, D) (1 in files older than the ``damage`` column);

and for the last impact the depth profile under the impact spot (particles within ``--radius``
µm of the axis): mean and maximum D and ε̄ᵖ by layer, the layer's centre depth in µm.

Prints Markdown tables (and writes them to ``--md``); the ratio of each run's figure to the
finest run's says which ℓ makes the averaged field independent of Δx.
"""

from __future__ import annotations

import argparse
import sys
import tomllib
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fvpm_post import read_failures  # noqa: E402

#: Reference density of Ti-6Al-4V (kg/m³) when the case's material file cannot be read.
RHO0_FALLBACK = 4430.0


def read_frames(fields: Path) -> tuple[int, callable]:
    """(number of frames, reader(k) -> dict of arrays of frame k)."""
    import h5py

    h = h5py.File(fields, "r")
    f = h["VTKHDF"]
    n, off = f["NumberOfPoints"][:], f["Steps/PointOffsets"][:]

    def frame(k: int) -> dict[str, np.ndarray]:
        sl = slice(off[k], off[k] + n[k])
        pd = f["PointData"]
        return {
            "x": f["Points"][sl],
            "damage": pd["damage"][sl],
            "eqps": pd["equivalent_plastic_strain"][sl],
            "work": pd["plastic_work_density"][sl],
            "spacing": pd["spacing"][sl],
            "volume": pd["mass"][sl] / pd["density"][sl],  # material volume V − V̂
        }

    return len(n), frame


def removed_up_to(run: Path, impact: int, rho0: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centres, volumes and damages of the particles removed in impacts 0 … impact (failures.csv's
    0-based ``impact``)."""
    if not (run / "failures.csv").is_file():
        return np.zeros((0, 3)), np.zeros(0), np.zeros(0)
    f = read_failures(run)
    keep = (f["impact"] <= impact) & np.isfinite(f["x_m"])
    x = np.column_stack([f["x_m"], f["y_m"], f["z_m"]])[keep]
    v = f["material_volume_m3"][keep] if "material_volume_m3" in f else np.full(int(keep.sum()), np.nan)
    v = np.where(np.isfinite(v), v, f["eroded_mass_kg"][keep] / rho0)
    d = f["damage"][keep] if "damage" in f else np.full(int(keep.sum()), np.nan)
    return x, v, np.where(np.isfinite(d), np.maximum(d, 1.0), 1.0)


def averaged_max(x: np.ndarray, v: np.ndarray, d: np.ndarray, query: np.ndarray, length: float) -> float:
    """max over ``query`` of Σ α V D / Σ α V, α = (1 − r²/ℓ²)² for r < ℓ."""
    best = 0.0
    for start in range(0, len(query), 256):
        q = query[start:start + 256]
        r2 = ((q[:, None, :] - x[None, :, :]) ** 2).sum(axis=2)
        a = np.clip(1.0 - r2 / length**2, 0.0, None) ** 2
        den = a @ v
        num = a @ (v * d)
        best = max(best, float(np.max(num / den)))
    return best


def case_facts(run: Path) -> tuple[float, float]:
    """(finest spacing m, reference density kg/m³) of the run's case.toml."""
    case = tomllib.loads((run / "case.toml").read_text())
    dx = float(case["target"]["finest_spacing"])
    rho0 = RHO0_FALLBACK
    mat = Path(__file__).resolve().parent.parent / "materials" / f"{case['target']['material']}.toml"
    if mat.is_file():
        rho0 = float(tomllib.loads(mat.read_text()).get("density", RHO0_FALLBACK))
    return dx, rho0


def analyse(run: Path, impacts: list[int], lengths: list[float], radius: float) -> dict:
    dx, rho0 = case_facts(run)
    n_frames, frame = read_frames(run / "fields.vtkhdf")
    out = {"run": run, "dx": dx, "rows": {}, "profile": None}
    for imp in impacts:
        k = imp  # frame 0 is the initial state, frame k the end of impact k
        if k >= n_frames:
            continue
        f = frame(k)
        fine = f["spacing"] <= dx * (1 + 1e-9)
        x, v, d = f["x"][fine], f["volume"][fine], f["damage"][fine]
        gx, gv, gd = removed_up_to(run, imp - 1, rho0)
        allx, allv, alld = np.vstack([x, gx]), np.concatenate([v, gv]), np.concatenate([d, gd])
        row = {"dmax": float(d.max()), "dint": float((v * d).sum()) * 1e18, "removed": len(gd),
               "eint": float((v * f["eqps"][fine]).sum()) * 1e18, "wint": float((v * f["work"][fine]).sum()) * 1e6}
        # D̄ peaks where D is high: it is evaluated at the 300 most damaged particles and at up to
        # 2000 others (a fixed-seed sample) with D above a third of the maximum.
        order = np.argsort(d)
        top = order[-300:]
        rest = np.flatnonzero(d > d.max() / 3.0)
        rest = np.setdiff1d(rest, top)
        if len(rest) > 2000:
            rest = np.random.default_rng(1).choice(rest, 2000, replace=False)
        query = x[np.concatenate([top, rest])]
        for ell in lengths:
            lo, hi = query.min(axis=0) - ell * 1e-6, query.max(axis=0) + ell * 1e-6
            box = np.all((allx >= lo) & (allx <= hi), axis=1)
            row[ell] = averaged_max(allx[box], allv[box], alld[box], query, ell * 1e-6)
        out["rows"][imp] = row
    last = min(max(impacts), n_frames - 1)
    f = frame(last)
    fine = f["spacing"] <= dx * (1 + 1e-9)
    axis = fine & (np.hypot(f["x"][:, 0], f["x"][:, 1]) < radius * 1e-6)
    layer = np.ceil(-f["x"][:, 2] / dx).astype(int)
    prof = []
    for L in sorted(set(layer[axis].tolist()))[:8]:
        m = axis & (layer == L)
        prof.append((float(np.mean(-f["x"][m, 2])) * 1e6, int(m.sum()), float(f["damage"][m].mean()),
                     float(f["damage"][m].max()), float(f["eqps"][m].mean()), float(f["eqps"][m].max())))
    out["profile"] = (last, prof)
    return out


def energy_book(run: Path) -> dict[str, float] | None:
    """The energy book (J) of the run's ``checkpoint.h5`` (its world's ``energy``), or None."""
    import json

    import h5py

    path = run / "checkpoint.h5"
    if not path.is_file():
        return None
    with h5py.File(path, "r") as h:
        raw = h["state_json"][()]
    text = raw.decode() if isinstance(raw, bytes) else bytes(raw).decode()
    state = json.loads(text)
    return state.get("world", state).get("energy")


def tables(results: list[dict], lengths: list[float]) -> list[str]:
    lines = []
    finest = min(results, key=lambda r: r["dx"])
    impacts = sorted(set().union(*[r["rows"].keys() for r in results]))
    head = ("| Δx (µm) | impact | removed | ∫wᵖ dV (µJ) | ∫ε̄ᵖ dV (µm³) | D_max | ∫D dV (µm³) | "
            + " | ".join(f"D̄ ℓ={e:g} µm" for e in lengths) + " |")
    lines += [head, "|" + " --- |" * (7 + len(lengths))]
    for imp in impacts:
        for r in sorted(results, key=lambda r: -r["dx"]):
            row = r["rows"].get(imp)
            if row is None:
                continue
            cells = [f"{r['dx'] * 1e6:.2f}", str(imp), str(row["removed"]), f"{row['wint']:.2f}", f"{row['eint']:.0f}",
                     f"{row['dmax']:.3f}", f"{row['dint']:.0f}"]
            cells += [f"{row[e]:.3f}" for e in lengths]
            lines.append("| " + " | ".join(cells) + " |")
    lines += ["", f"Ratio to the finest run (Δx = {finest['dx'] * 1e6:.2f} µm) at each impact:", ""]
    lines += ["| Δx (µm) | impact | ∫wᵖ dV | ∫ε̄ᵖ dV | D_max | ∫D dV | " + " | ".join(f"D̄ ℓ={e:g}" for e in lengths) + " |",
              "|" + " --- |" * (6 + len(lengths))]
    for imp in impacts:
        ref = finest["rows"].get(imp)
        if ref is None:
            continue
        for r in sorted(results, key=lambda r: -r["dx"]):
            row = r["rows"].get(imp)
            if row is None or r is finest:
                continue
            cells = [f"{r['dx'] * 1e6:.2f}", str(imp)]
            cells += [f"{row[k] / ref[k]:.2f}" if ref[k] else "–" for k in ("wint", "eint", "dmax", "dint")]
            cells += [f"{row[e] / ref[e]:.2f}" if ref[e] else "–" for e in lengths]
            lines.append("| " + " | ".join(cells) + " |")
    books = [(r, energy_book(r["run"])) for r in sorted(results, key=lambda r: -r["dx"])]
    if any(b for _, b in books):
        lines += ["", "Where the energy the sphere gave the target went, over the run so far (µJ; the checkpoint's "
                  "energy book):", "",
                  "| Δx (µm) | contact work | plastic work | Riemann (flux) dissipation | damping | plastic + flux |",
                  "| --- | --- | --- | --- | --- | --- |"]
        for r, b in books:
            if b:
                lines.append(f"| {r['dx'] * 1e6:.2f} | {b['contact_work'] * 1e6:.2f} | {b['plastic_work'] * 1e6:.2f} | "
                             f"{b['flux_dissipation'] * 1e6:.2f} | {b['damping'] * 1e6:.2f} | "
                             f"{(b['plastic_work'] + b['flux_dissipation']) * 1e6:.2f} |")
    for r in sorted(results, key=lambda r: -r["dx"]):
        imp, prof = r["profile"]
        lines += ["", f"Depth profile after impact {imp}, Δx = {r['dx'] * 1e6:.2f} µm (finest particles within the "
                  "radius of the axis):", "",
                  "| depth (µm) | n | mean D | max D | mean ε̄ᵖ | max ε̄ᵖ |", "| --- | --- | --- | --- | --- | --- |"]
        for depth, n, dm, dx_, em, ex in prof:
            lines.append(f"| {depth:.2f} | {n} | {dm:.3f} | {dx_:.3f} | {em:.3f} | {ex:.3f} |")
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--impacts", default="5,10,15,20")
    ap.add_argument("--lengths", default="5,10,15,20", help="averaging radii ℓ in µm")
    ap.add_argument("--radius", type=float, default=30.0, help="radius of the depth profile's column, µm")
    ap.add_argument("--md", type=Path)
    a = ap.parse_args(argv)
    impacts = [int(s) for s in a.impacts.split(",")]
    lengths = [float(s) for s in a.lengths.split(",")]
    results = []
    for run in a.runs:
        if not (run / "fields.vtkhdf").is_file():
            print(f"damage_convergence: {run}: no fields.vtkhdf", file=sys.stderr)
            return 2
        results.append(analyse(run, impacts, lengths, a.radius))
    text = "\n".join(tables(results, lengths))
    print(text)
    if a.md:
        a.md.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
