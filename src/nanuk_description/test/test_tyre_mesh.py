"""The tyres' collision mesh (nanuk_description.tyre_mesh): the committed OBJ is what the generator makes from
the URDF's tyre, and its vertices lie on the tyre's sphere within the tyre's width (meshes in a URDF are
measured by test_dimensions.py)."""
from __future__ import annotations

import numpy as np
import pytest

from nanuk_description import tyre_mesh
from nanuk_description.dimensions import URDF_PATH, vehicle_dimensions

MESH = URDF_PATH.parents[1] / "meshes" / "tyre_collision.obj"
TYRE_WIDTH_M = 0.114   # the URDF's visual cylinders' length


def test_the_committed_mesh_is_the_generators_for_the_urdfs_tyre(tmp_path):
    made = tmp_path / "tyre.obj"
    tyre_mesh.main([str(made), "--radius", str(vehicle_dimensions().wheel_radius_m), "--width", str(TYRE_WIDTH_M)])
    assert MESH.read_text() == made.read_text(), "meshes/tyre_collision.obj is stale: make it again (module docstring)"


def test_the_vertices_lie_on_the_sphere_within_the_tyre_width():
    r = 0.165
    v = tyre_mesh.tyre_vertices(r, TYRE_WIDTH_M, sides=32, rings=2)
    assert v.shape == (5 * 32, 3)
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), r, atol=1e-12)
    assert np.abs(v[:, 1]).max() == pytest.approx(TYRE_WIDTH_M / 2)
    # the crown (y = 0) reaches the radius straight down: the wheel stands at its radius like the sphere did
    assert v[:, 2].min() == pytest.approx(-r)
    faces = tyre_mesh.tyre_faces(32, 2)
    assert len(faces) == 2 * 32 * 4 + 2 * 30 and max(max(f) for f in faces) == 5 * 32 - 1


def test_bad_tyres_are_refused():
    with pytest.raises(ValueError, match="width < 2 radius"):
        tyre_mesh.tyre_vertices(0.1, 0.25)
    with pytest.raises(ValueError, match="sides >= 8"):
        tyre_mesh.tyre_vertices(0.1, 0.05, sides=4)
