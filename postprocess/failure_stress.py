#!/usr/bin/env python3
"""The stress state the removed particles of a run failed in, from its ``failures.csv``.

    python failure_stress.py RUN_DIR [--first-impacts N] [--csv OUT.csv]

For every damage failure (fragments are left out): its depth below the original top surface in
spacings, ``−z/Δx`` (a particle of the top layer sits at ≈ 0.5), the traction on the plane
parallel to that surface, ``σ_zz/σ_vm`` and ``√(σ_xz² + σ_yz²)/σ_vm``, which the free surface
outside the contact cannot carry (traction-free: ``σ·e_z = 0``; under the sphere it carries the
contact pressure), the recorded triaxiality ``η = p/σ_vm`` and ``η_ps``,
the triaxiality of the same stress in plane stress (``σ_zz = σ_xz = σ_yz = 0``). With the J-C
damage parameters of the run's ``case.toml`` (the material defaults otherwise) it gives the
failure strain ``ε_f = D1 + D2 exp(D3 η)`` of both (without the rate factor, which they share).

Prints a table by depth layer and by the sign of η, and with ``--csv`` writes the per-failure
table with these derived columns. ``--first-impacts N`` keeps the failures of impacts 0 … N−1
(the flat virgin surface, where ``e_z`` is the surface normal).

``--layers`` adds the same components for every particle of the finest level under the impact
zone (within 30 µm of the axis, with plastic strain above 0.01), by depth layer, from the last
frame of the run's ``fields.vtkhdf`` (the residual state after the last impact): whether the
top layer carries a normal stress its free surface cannot.
"""

from __future__ import annotations

import argparse
import csv
import sys
import tomllib
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fvpm_post import read_failures  # noqa: E402

#: Voigt order of failures.csv's stress columns.
SIGMA = ["sigma_xx_Pa", "sigma_yy_Pa", "sigma_zz_Pa", "sigma_xy_Pa", "sigma_yz_Pa", "sigma_xz_Pa"]


def von_mises(s: np.ndarray) -> np.ndarray:
    """σ_vm = √(3/2 s:s) of rows of Voigt stresses [xx, yy, zz, xy, yz, xz] (s = dev σ)."""
    d = s[:, :3] - s[:, :3].mean(axis=1, keepdims=True)
    return np.sqrt(1.5 * ((d**2).sum(axis=1) + 2.0 * (s[:, 3:] ** 2).sum(axis=1)))


def triaxiality(s: np.ndarray) -> np.ndarray:
    """η = p/σ_vm with p = −tr σ/3 (positive in compression), for rows of Voigt stresses."""
    vm = von_mises(s)
    return -s[:, :3].mean(axis=1) / np.where(vm > 0, vm, np.nan)


def plane_stress(s: np.ndarray) -> np.ndarray:
    """The same stresses with the components on planes z = const removed (σ_zz = σ_yz = σ_xz = 0)."""
    out = s.copy()
    out[:, 2] = out[:, 4] = out[:, 5] = 0.0
    return out


def damage_parameters(run_dir: Path) -> tuple[float, float, float]:
    """D1, D2, D3 of the run's case.toml, else of materials/<material>.toml."""
    case = tomllib.loads((run_dir / "case.toml").read_text()) if (run_dir / "case.toml").is_file() else {}
    dmg = dict(case.get("material", {}).get("johnson-cook", {}).get("damage", {}))
    name = case.get("target", {}).get("material", "ti-6al-4v")
    for root in (run_dir, *run_dir.resolve().parents, Path(__file__).resolve().parent.parent):
        f = root / "materials" / f"{name}.toml"
        if f.is_file():
            for k, v in tomllib.loads(f.read_text()).get("johnson-cook", {}).get("damage", {}).items():
                dmg.setdefault(k, v)
            break
    return float(dmg.get("d1", np.nan)), float(dmg.get("d2", np.nan)), float(dmg.get("d3", np.nan))


def analyse(run_dir: Path, first_impacts: int | None = None) -> dict[str, np.ndarray]:
    """Per-failure derived columns (damage failures with a recorded stress)."""
    f = read_failures(run_dir)
    keep = (f["fragment"] == 0) & np.isfinite(f["sigma_xx_Pa"])
    if first_impacts is not None:
        keep &= f["impact"] < first_impacts
    s = np.column_stack([f[c][keep] for c in SIGMA])
    vm = von_mises(s)
    d1, d2, d3 = damage_parameters(run_dir)
    eta, eta_ps = triaxiality(s), triaxiality(plane_stress(s))
    return {
        "impact": f["impact"][keep],
        "particle_id": f["particle_id"][keep],
        "depth_in_spacings": -f["z_m"][keep] / f["spacing_m"][keep],
        "sigma_zz_over_vm": s[:, 2] / vm,
        "shear_on_z_plane_over_vm": np.hypot(s[:, 4], s[:, 5]) / vm,
        "triaxiality": eta,
        "recorded_triaxiality": f["triaxiality"][keep],
        "plane_stress_triaxiality": eta_ps,
        "failure_plastic_strain": f["failure_plastic_strain"][keep],
        "eps_f": d1 + d2 * np.exp(d3 * eta),
        "eps_f_plane_stress": d1 + d2 * np.exp(d3 * eta_ps),
    }


def summarise(a: dict[str, np.ndarray]) -> list[str]:
    """The table printed: mean values by depth layer and by the sign of η."""
    cols = ["sigma_zz_over_vm", "shear_on_z_plane_over_vm", "triaxiality", "plane_stress_triaxiality",
            "eps_f", "eps_f_plane_stress", "failure_plastic_strain"]
    lines = ["group | n | depth/Δx | σzz/σvm | τ_z/σvm | η | η plane stress | ε_f(η) | ε_f(η_ps) | ε̄p at failure",
             "--- | --- | --- | --- | --- | --- | --- | --- | --- | ---"]
    layer = np.ceil(a["depth_in_spacings"]).astype(int)
    groups = [(f"layer {k}", layer == k) for k in sorted(set(layer.tolist()))]
    groups += [("η < −1/3 (tension)", a["triaxiality"] < -1 / 3), ("η ≥ −1/3", a["triaxiality"] >= -1 / 3),
               ("all", np.ones_like(a["triaxiality"], dtype=bool))]
    for name, m in groups:
        if not m.any():
            continue
        cells = [name, str(int(m.sum())), f"{a['depth_in_spacings'][m].mean():.2f}"]
        cells += [f"{np.nanmean(a[c][m]):.3g}" for c in cols]
        lines.append(" | ".join(cells))
    return lines


def layers(fields: Path, frame: int = -1, radius: float = 30e-6, min_eqps: float = 0.01) -> list[str]:
    """Mean σ_zz/σ_vm, τ_z/σ_vm and η by depth layer (top layer 1) of one frame of ``fields``."""
    import h5py

    with h5py.File(fields, "r") as h:
        f = h["VTKHDF"]
        n, off = f["NumberOfPoints"][:], f["Steps/PointOffsets"][:]
        k = frame % len(n)
        sl = slice(off[k], off[k] + n[k])
        x = f["Points"][sl]
        dev, p = f["PointData/deviatoric_stress"][sl], f["PointData/pressure"][sl]
        dx, eqps = f["PointData/spacing"][sl], f["PointData/equivalent_plastic_strain"][sl]
    s = dev.copy()
    s[:, :3] -= p[:, None]  # σ = s − pI, Voigt xx yy zz xy yz xz like failures.csv
    fine = dx <= dx.min() * (1 + 1e-9)
    sel = fine & (np.hypot(x[:, 0], x[:, 1]) < radius) & (eqps > min_eqps)
    depth = -x[:, 2] / dx.min()  # z = 0 is the original top surface
    vm = von_mises(s)
    out = [f"frame {k} of {fields}: {int(sel.sum())} finest particles within {radius * 1e6:g} µm of the axis "
           f"with ε̄p > {min_eqps:g}",
           "layer | n | depth/Δx | σzz/σvm | τ_z/σvm | η", "--- | --- | --- | --- | --- | ---"]
    layer = np.ceil(depth).astype(int)
    for L in sorted(set(layer[sel].tolist())):
        m = sel & (layer == L)
        out.append(f"{L} | {int(m.sum())} | {depth[m].mean():.2f} | {np.mean(s[m, 2] / vm[m]):.3g} | "
                   f"{np.mean(np.hypot(s[m, 4], s[m, 5]) / vm[m]):.3g} | {np.nanmean(triaxiality(s[m])):.3g}")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir", type=Path)
    ap.add_argument("--first-impacts", type=int, help="only the failures of impacts 0 … N−1")
    ap.add_argument("--csv", type=Path, help="write the per-failure table here")
    ap.add_argument("--layers", action="store_true", help="also the residual stress by layer (fields.vtkhdf)")
    a = ap.parse_args(argv)
    if not (a.run_dir / "failures.csv").is_file():
        print(f"{a.run_dir / 'failures.csv'}: no such file (runs before failures.csv existed have none)",
              file=sys.stderr)
        return 2
    res = analyse(a.run_dir, a.first_impacts)
    if len(res["impact"]) == 0:
        print(f"{a.run_dir}: no damage failure with a recorded stress", file=sys.stderr)
        return 1
    print("\n".join(summarise(res)))
    if a.layers:
        print()
        print("\n".join(layers(a.run_dir / "fields.vtkhdf")))
    if a.csv:
        with open(a.csv, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(list(res))
            for row in zip(*res.values()):
                w.writerow([f"{v:.6g}" for v in row])
    return 0


if __name__ == "__main__":
    sys.exit(main())
