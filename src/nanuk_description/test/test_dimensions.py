"""The vehicle's dimensions from its URDF (nanuk_description.dimensions): the figures the URDF's own header
states, rotations and joints on hand-made URDFs, and errors that name the problem."""
from __future__ import annotations

import math

import pytest

from nanuk_description import tyre_mesh
from nanuk_description.dimensions import URDF_PATH, vehicle_dimensions, vehicle_footprint_m

WHEELS = """
  <link name="w{i}"><visual><origin rpy="1.5708 0 0"/><geometry><cylinder radius="{r}" length="0.1"/></geometry>
    </visual><collision><geometry>{collision}</geometry></collision></link>
  <joint name="j{i}" type="continuous"><parent link="base"/><child link="w{i}"/><origin xyz="{x} {y} 0"/>
    <axis xyz="0 1 0"/><limit effort="{effort}" velocity="5.0"/></joint>"""


def write_robot(tmp_path, radii=(0.2, 0.2, 0.2, 0.2), efforts=(30, 30, 30, 30), collision='<sphere radius="{r}"/>'):
    """A four-wheeled robot's URDF in tmp_path/urdf (tmp_path a package, my_robot); `collision`: each wheel's
    collision geometry ({r}: its radius)."""
    corners = [(0.3, 0.25), (0.3, -0.25), (-0.3, 0.25), (-0.3, -0.25)]
    wheels = "".join(WHEELS.format(i=i, r=r, x=x, y=y, effort=e, collision=collision.format(r=r))
                     for i, (r, e, (x, y)) in enumerate(zip(radii, efforts, corners)))
    (tmp_path / "urdf").mkdir(parents=True, exist_ok=True)
    (tmp_path / "package.xml").write_text("<package><name>my_robot</name></package>")
    urdf = tmp_path / "urdf" / "robot.urdf"
    urdf.write_text(f"""<robot name="t"><link name="base"><visual><geometry><box size="0.8 0.4 0.2"/></geometry>
  </visual></link>{wheels}</robot>""")
    return str(urdf)


def test_vehicle_footprint_from_the_urdf():
    length, width = vehicle_footprint_m()
    # Chassis box 0.98 m long; tyres 0.114 m wide centred at y = +-0.2775 m (the URDF's figures).
    assert length == pytest.approx(0.98)
    assert width == pytest.approx(2 * (0.2775 + 0.114 / 2), abs=1e-4)


def test_vehicle_footprint_follows_rotations_and_joints(tmp_path):
    urdf = tmp_path / "box.urdf"
    urdf.write_text("""<robot name="t">
  <link name="base"><visual><origin xyz="0.1 0 0" rpy="0 0 1.5707963267948966"/>
    <geometry><box size="0.4 1.0 0.2"/></geometry></visual></link>
  <link name="arm"><visual><origin rpy="1.5707963267948966 0 0"/>
    <geometry><cylinder radius="0.1" length="0.3"/></geometry></visual></link>
  <joint name="j" type="fixed"><parent link="base"/><child link="arm"/><origin xyz="0 0.6 0"/></joint>
</robot>""")
    length, width = vehicle_footprint_m(str(urdf))
    # The box turned 90 deg spans x 0.1 +- 0.5 -> |x| <= 0.6; the cylinder (axis along y) at y = 0.6
    # spans y 0.6 +- 0.15 -> |y| <= 0.75; both mirrored about the origin.
    assert (length, width) == pytest.approx((1.2, 1.5))
    with pytest.raises(FileNotFoundError, match="not found"):
        vehicle_footprint_m(str(tmp_path / "missing.urdf"))


def test_nanuk_dimensions_are_the_urdf_header_figures():
    d = vehicle_dimensions()
    assert URDF_PATH.is_file()
    assert (d.length_m, d.width_m) == vehicle_footprint_m()
    # Header of urdf/nanuk.urdf: wheel radius 0.165 m, wheelbase 0.512 m (axles at x = +-0.256 m), track
    # 0.555 m (wheels at y = +-0.2775 m), joint limits 6.06 rad/s and 40 N m.
    assert d.wheel_radius_m == 0.165 and d.track_m == 0.555
    assert d.wheelbase_m == pytest.approx(0.512)
    assert (d.wheel_rate_limit_rps, d.wheel_effort_limit_nm) == (6.06, 40.0)
    # The tyres' collision shapes (spheres cut to the tyre width, meshes/tyre_collision.obj) are as wide as the tyres.
    assert d.collision_width_m == pytest.approx(2 * (0.2775 + 0.114 / 2), abs=1e-4)
    assert d.half_diagonal_m == pytest.approx(math.hypot(0.49, 0.669 / 2))


def test_wheels_of_a_hand_made_robot(tmp_path):
    d = vehicle_dimensions(write_robot(tmp_path))
    assert (d.track_m, d.wheelbase_m, d.wheel_radius_m) == pytest.approx((0.5, 0.6, 0.2))
    assert d.length_m == pytest.approx(1.0)                  # wheel centres at +-0.3 plus the radius 0.2
    assert d.width_m == pytest.approx(0.6, abs=1e-4)         # tyres 0.1 wide at y = +-0.25
    assert (d.wheel_rate_limit_rps, d.wheel_effort_limit_nm) == (5.0, 30.0)


def test_wheels_that_disagree_are_an_error(tmp_path):
    with pytest.raises(ValueError, match="radii differ"):
        vehicle_dimensions(write_robot(tmp_path, radii=(0.2, 0.2, 0.2, 0.25)))
    with pytest.raises(ValueError, match="effort limits differ"):
        vehicle_dimensions(write_robot(tmp_path, efforts=(30, 30, 30, 31)))


def test_a_robot_without_wheels_is_an_error(tmp_path):
    urdf = tmp_path / "box.urdf"
    urdf.write_text('<robot name="t"><link name="base"><visual><geometry><box size="1 1 1"/></geometry>'
                    '</visual></link></robot>')
    with pytest.raises(ValueError, match="no wheel"):
        vehicle_dimensions(str(urdf))


@pytest.mark.parametrize("filename", ["package://my_robot/meshes/w.obj", "../meshes/w.obj"])
def test_a_mesh_collision_is_measured_from_its_vertices(tmp_path, filename):
    (tmp_path / "meshes").mkdir()
    tyre_mesh.write_obj(tmp_path / "meshes" / "w.obj", 0.2, 0.1)
    d = vehicle_dimensions(write_robot(tmp_path, collision=f'<mesh filename="{filename}"/>'))
    # cut spheres 0.1 wide at y = +-0.25: as wide as the tyres' visuals, 0.6 m; 0.2 m of radius beyond x = +-0.3
    assert d.collision_width_m == pytest.approx(d.width_m, abs=1e-4) and d.width_m == pytest.approx(0.6, abs=1e-4)
    assert d.collision_length_m == pytest.approx(1.0, abs=1e-4)


def test_a_missing_mesh_or_package_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="no directory above it holds package 'other'"):
        vehicle_dimensions(write_robot(tmp_path / "a", collision='<mesh filename="package://other/meshes/w.obj"/>'))
    with pytest.raises(FileNotFoundError, match="gone.obj not found"):
        vehicle_dimensions(write_robot(tmp_path / "b", collision='<mesh filename="package://my_robot/meshes/gone.obj"/>'))
