#!/usr/bin/env python3
"""Renders one step of fields.vtkhdf to a PNG, off-screen.

    python render_crater.py FIELDS.vtkhdf OUT.png [--array damage] [--step -1]
                            [--size 1200x900] [--clim LO HI]

Particles are drawn as spheres coloured by the point array; the camera looks at the impacted
(top, +z) surface from above at an angle so the crater shows.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

sys.path.insert(0, str(Path(__file__).resolve().parent))

import pyvista as pv  # noqa: E402

from fvpm_post import open_fields  # noqa: E402

pv.OFF_SCREEN = True


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("fields", help="fields.vtkhdf (or the run folder)")
    ap.add_argument("out", help="output PNG")
    ap.add_argument("--array", default="damage", help="point array to colour by (default damage)")
    ap.add_argument("--step", type=int, default=-1, help="step index, negative from the end (default -1)")
    ap.add_argument("--size", default="1200x900", help="image size WxH (default 1200x900)")
    ap.add_argument("--clim", type=float, nargs=2, default=None, help="colour range")
    a = ap.parse_args(argv)

    f = open_fields(a.fields)
    mesh = f.step(a.step)
    if a.array not in mesh.point_data:
        names = ", ".join(mesh.point_data.keys())
        print(f"{a.fields}: no point array {a.array!r}; available: {names}", file=sys.stderr)
        return 2
    w, h = (int(v) for v in a.size.lower().split("x"))
    k = a.step + f.n_steps if a.step < 0 else a.step
    pl = pv.Plotter(off_screen=True, window_size=(w, h))
    clim = a.clim
    if clim is None and a.array == "damage":
        clim = (0.0, 1.0)
    pl.add_mesh(
        mesh,
        scalars=a.array,
        render_points_as_spheres=True,
        point_size=max(2.0, 6.0 * (200_000 / max(mesh.n_points, 1)) ** (1 / 3) / 10.0),
        cmap="inferno",
        clim=clim,
        scalar_bar_args={"title": a.array},
    )
    pl.add_text(f"step {k}/{f.n_steps - 1}  t = {f.times[k]:.4g} s  ({mesh.n_points} particles)", font_size=10)
    pl.camera_position = "iso"
    pl.camera.elevation = 25
    pl.reset_camera()
    pl.screenshot(a.out)
    pl.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
