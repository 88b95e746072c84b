"""The tyres' collision shape: a sphere of the tyre radius cut to the tyre's width, as a convex mesh.

Why not the tyre's cylinder: Bullet's cylinder-on-heightfield contact jitters (the skid-steer drifted ~1 m
sideways in 10 m of straight driving). Why not a sphere of the tyre radius: its sides stick out 0.11 m beyond
the tyre (radius 0.165 m against half a width of 0.057 m), so the simulated vehicle was 0.885 m wide at axle
height where its outline is 0.669 m, and a passage the outline fits could not be driven. The cut sphere rolls
like the sphere (one contact point on the crown for rolls up to asin(width / (2 radius)), 20 deg for the
Nanuk's tyres) and is as wide as the tyre.

The mesh is rings of `sides` vertices on the sphere at heights y = k (width / 2) / rings, k = -rings..rings
(y along the axle), joined by triangles; Bullet takes the convex hull of the vertices. With 32 sides the
crown is within radius (1 - cos(pi / 32)) = 0.8 mm of the sphere.

    python3 -m nanuk_description.tyre_mesh --radius 0.165 --width 0.114 meshes/tyre_collision.obj
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np


def tyre_vertices(radius_m: float, width_m: float, sides: int = 32, rings: int = 1) -> np.ndarray:
    """Vertices [(2 rings + 1) sides, 3] (x, y, z in metres; y along the axle) of the cut sphere."""
    if not (radius_m > 0 and 0 < width_m < 2 * radius_m):
        raise ValueError(f"tyre radius {radius_m} m and width {width_m} m: need 0 < width < 2 radius")
    if sides < 8 or rings < 1:
        raise ValueError(f"tyre mesh of {sides} sides and {rings} rings: need sides >= 8 and rings >= 1")
    angles = 2 * math.pi * np.arange(sides) / sides
    out = []
    for k in range(-rings, rings + 1):
        y = (width_m / 2) * k / rings
        r = math.sqrt(radius_m**2 - y**2)
        out.append(np.column_stack([r * np.cos(angles), np.full(sides, y), r * np.sin(angles)]))
    return np.concatenate(out)


def tyre_faces(sides: int = 32, rings: int = 1) -> list[tuple[int, int, int]]:
    """Triangles (0-based vertex indices, outward) of tyre_vertices(..., sides, rings): bands between
    consecutive rings, and a fan over each side face."""
    faces = []
    for k in range(2 * rings):
        a, b = k * sides, (k + 1) * sides
        for i in range(sides):
            j = (i + 1) % sides
            faces += [(a + i, a + j, b + i), (a + j, b + j, b + i)]
    last = 2 * rings * sides
    for i in range(1, sides - 1):
        faces += [(0, i + 1, i), (last, last + i, last + i + 1)]
    return faces


def write_obj(path: Path, radius_m: float, width_m: float, sides: int = 32, rings: int = 1) -> None:
    """Writes the cut sphere as a Wavefront OBJ file (metres)."""
    verts = tyre_vertices(radius_m, width_m, sides, rings)
    lines = [f"# tyre collision shape: sphere of radius {radius_m} m cut to a width of {width_m} m "
             f"({sides} sides, {rings} rings per half); made by python3 -m nanuk_description.tyre_mesh"]
    lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in verts]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in tyre_faces(sides, rings)]
    Path(path).write_text("\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", type=Path, help="OBJ file to write")
    ap.add_argument("--radius", type=float, required=True, help="tyre radius (m)")
    ap.add_argument("--width", type=float, required=True, help="tyre width along the axle (m)")
    ap.add_argument("--sides", type=int, default=32, help="vertices per ring (default 32)")
    ap.add_argument("--rings", type=int, default=1, help="rings between the axle's middle and a side (default 1)")
    a = ap.parse_args(argv)
    write_obj(a.out, a.radius, a.width, a.sides, a.rings)


if __name__ == "__main__":
    main()
