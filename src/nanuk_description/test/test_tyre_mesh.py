"""The tyres' collision mesh (nanuk_description.tyre_mesh): the committed OBJ is what the generator makes from
the URDF's tyre, its vertices lie on the tyre's sphere within the tyre's width, and the URDF's meshes are
measured (package://, relative paths, clear errors)."""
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


def robot_with_mesh(tmp_path, filename: str) -> str:
    pkg = tmp_path / "my_robot"
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "meshes").mkdir()
    (pkg / "package.xml").write_text("<package><name>my_robot</name></package>")
    tyre_mesh.write_obj(pkg / "meshes" / "w.obj", 0.2, 0.1)
    wheels = "".join(f"""
  <link name="w{i}"><visual><origin rpy="1.5708 0 0"/><geometry><cylinder radius="0.2" length="0.1"/></geometry>
    </visual><collision><geometry><mesh filename="{filename}"/></geometry></collision></link>
  <joint name="j{i}" type="continuous"><parent link="base"/><child link="w{i}"/><origin xyz="{x} {y} 0"/>
    <axis xyz="0 1 0"/><limit effort="30" velocity="5.0"/></joint>""" for i, (x, y) in
                     enumerate([(0.3, 0.25), (0.3, -0.25), (-0.3, 0.25), (-0.3, -0.25)]))
    urdf = pkg / "urdf" / "robot.urdf"
    urdf.write_text(f"""<robot name="t"><link name="base"><visual><geometry><box size="0.8 0.4 0.2"/></geometry>
  </visual></link>{wheels}</robot>""")
    return str(urdf)


@pytest.mark.parametrize("filename", ["package://my_robot/meshes/w.obj", "../meshes/w.obj"])
def test_a_mesh_collision_is_measured_from_its_vertices(tmp_path, filename):
    d = vehicle_dimensions(robot_with_mesh(tmp_path, filename))
    # cut spheres 0.1 wide at y = +-0.25: as wide as the tyres' visuals, 0.6 m; 0.2 m of radius beyond x = +-0.3
    assert d.collision_width_m == pytest.approx(d.width_m, abs=1e-4) and d.width_m == pytest.approx(0.6, abs=1e-4)
    assert d.collision_length_m == pytest.approx(1.0, abs=1e-4)


def test_a_missing_mesh_or_package_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="no directory above it holds package 'other'"):
        vehicle_dimensions(robot_with_mesh(tmp_path / "a", "package://other/meshes/w.obj"))
    with pytest.raises(FileNotFoundError, match="gone.obj not found"):
        vehicle_dimensions(robot_with_mesh(tmp_path / "b", "package://my_robot/meshes/gone.obj"))
