#!/usr/bin/env python3
"""Renders one step of fields.vtkhdf to a PNG, off-screen.

    python render_crater.py FIELDS.vtkhdf OUT.png [--array damage] [--step -1]
                            [--size 1200x900] [--clim LO HI] [--section]

Each particle is drawn as a cube of its spacing, coloured by the point array, so the lattice
reads as solid material and removed particles leave a visible crater; the camera looks at the
impacted (top, +z) surface from above at an angle. --section keeps the half y >= centre to show
the crater's depth profile.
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
    ap.add_argument("--section", action="store_true", help="cut the target in half at the centre (y) plane")
    a = ap.parse_args(argv)

    f = open_fields(a.fields)
    mesh = f.step(a.step)
    if a.array not in mesh.point_data:
        names = ", ".join(mesh.point_data.keys())
        print(f"{a.fields}: no point array {a.array!r}; available: {names}", file=sys.stderr)
        return 2
    w, h = (int(v) for v in a.size.lower().split("x"))
    k = a.step + f.n_steps if a.step < 0 else a.step
    n_particles = mesh.n_points
    if a.section and mesh.n_points > 0:
        # Keep the half y >= centre so the crater's depth profile shows in the cut face.
        c = mesh.center
        mesh = mesh.extract_points(mesh.points[:, 1] >= c[1] - 1e-12 * mesh.length, adjacent_cells=False)
    pl = pv.Plotter(off_screen=True, window_size=(w, h))
    clim = a.clim
    if clim is None and a.array == "damage":
        clim = (0.0, 1.0)
    cube = pv.Cube(x_length=1.0, y_length=1.0, z_length=1.0)
    if mesh.n_points > 0 and "spacing" in mesh.point_data:
        # One cube of the particle's spacing per particle: the lattice reads as solid material
        # and removed particles leave a visible crater.
        mesh["glyph_size"] = mesh["spacing"]
        shape = mesh.glyph(geom=cube, scale="glyph_size", orient=False)
    else:
        shape = mesh
    pl.add_mesh(
        shape,
        scalars=a.array,
        cmap="inferno",
        clim=clim,
        scalar_bar_args={"title": a.array, "vertical": True, "position_x": 0.86, "position_y": 0.15},
        render_points_as_spheres=shape is mesh,
        point_size=8,
    )
    pl.add_text(f"step {k}/{f.n_steps - 1}  t = {f.times[k]:.4g} s  ({n_particles} particles)", font_size=10)
    if mesh.n_points > 0:
        c = mesh.center
        L = mesh.length
        pl.camera_position = [(c[0] + 0.7 * L, c[1] - 1.2 * L, c[2] + 0.9 * L), c, (0.0, 0.0, 1.0)]
    pl.reset_camera()
    pl.screenshot(a.out)
    pl.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
