"""Loaders for the files of an fvpm run (see docs/contracts.md, "Files of a run").

    from fvpm_post import open_fields, read_summary, read_impacts
    f = open_fields("fvpm-out/quickstart/fields.vtkhdf")
    f.n_steps, f.times          # number of output steps, their times (s)
    mesh = f.step(-1)           # pyvista.PolyData of the last step (one vertex per particle)
    mesh["damage"]              # point arrays: velocity, pressure, von_mises_stress, damage, ...
    s = read_summary("fvpm-out/quickstart")      # dict from summary.json
    imp = read_impacts("fvpm-out/quickstart")    # dict column -> numpy array from impacts.csv
    fl = read_failures("fvpm-out/quickstart")    # the same from failures.csv (one removed particle a row)

``fields.vtkhdf`` is VTKHDF PolyData with a transient ``Steps`` group; steps are selected with
the VTK reader's ``SetStep`` (``pyvista.read`` alone returns the first step only).
"""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

import numpy as np  # noqa: E402


class Fields:
    """Steps of a ``fields.vtkhdf`` file, read through VTK's ``vtkHDFReader``."""

    def __init__(self, path: str | os.PathLike):
        import pyvista as pv
        from vtkmodules.vtkIOHDF import vtkHDFReader

        self.path = Path(path)
        if not self.path.is_file():
            raise FileNotFoundError(f"{self.path}: no such file")
        self._pv = pv
        self._reader = vtkHDFReader()
        self._reader.SetFileName(str(self.path))
        self._reader.UpdateInformation()
        self.n_steps = int(self._reader.GetNumberOfSteps())
        self.times = self._read_times()

    def _read_times(self) -> np.ndarray:
        import h5py

        with h5py.File(self.path, "r") as h:
            steps = h["VTKHDF/Steps"]
            n = int(steps.attrs["NSteps"])
            return np.asarray(steps["Values"][:n], dtype=float)

    def step(self, i: int):
        """PolyData of step ``i`` (negative counts from the end), a copy owned by the caller."""
        if self.n_steps == 0:
            raise IndexError(f"{self.path}: the file has no steps")
        k = i + self.n_steps if i < 0 else i
        if not 0 <= k < self.n_steps:
            raise IndexError(f"{self.path}: step {i} out of range (n_steps = {self.n_steps})")
        self._reader.SetStep(k)
        self._reader.Update()
        return self._pv.wrap(self._reader.GetOutput()).copy()

    def __len__(self) -> int:
        return self.n_steps

    def __repr__(self) -> str:
        return f"Fields({str(self.path)!r}, n_steps={self.n_steps})"


def open_fields(path: str | os.PathLike) -> Fields:
    """Opens ``fields.vtkhdf`` (or a run folder containing it)."""
    p = Path(path)
    if p.is_dir():
        p = p / "fields.vtkhdf"
    return Fields(p)


def read_summary(run_dir: str | os.PathLike) -> dict:
    """``summary.json`` of a run folder (or the file itself) as a dict."""
    p = Path(run_dir)
    if p.is_dir():
        p = p / "summary.json"
    with open(p, encoding="utf-8") as fh:
        return json.load(fh)


def _read_table(run_dir: str | os.PathLike, name: str) -> dict[str, np.ndarray]:
    """A CSV of a run folder (or the file itself) as column name -> float array: empty fields
    become NaN, ``true``/``false`` 1 and 0."""
    p = Path(run_dir)
    if p.is_dir():
        p = p / name
    with open(p, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    if not rows:
        raise ValueError(f"{p}: empty file, no header")
    header, body = rows[0], rows[1:]
    word = {"": np.nan, "true": 1.0, "false": 0.0}
    cols: dict[str, np.ndarray] = {}
    for j, name in enumerate(header):
        cols[name] = np.array([word[r[j]] if r[j] in word else float(r[j]) for r in body], dtype=float)
    return cols


def read_impacts(run_dir: str | os.PathLike) -> dict[str, np.ndarray]:
    """``impacts.csv`` of a run folder (or the file itself): column name -> float array
    (empty fields, i.e. no failure in that impact, become NaN)."""
    return _read_table(run_dir, "impacts.csv")


def read_failures(run_dir: str | os.PathLike) -> dict[str, np.ndarray]:
    """``failures.csv`` of a run folder (or the file itself): column name -> float array, one
    entry per removed particle (``fragment`` and ``at_strain_floor`` as 1/0; the position and
    stress of records older than those columns NaN)."""
    return _read_table(run_dir, "failures.csv")
