"""The vehicle's size where a C++ node reads it from a YAML file and cannot read the URDF: each value is the
one derived from nanuk_description's URDF (the rule the YAML's comment states), to the YAML's precision.
The simulator, the outcomes and the metrics read the URDF themselves (nanuk_description.dimensions)."""
from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from nanuk_description.dimensions import vehicle_dimensions

SRC = Path(__file__).resolve().parents[2]
LOCAL_PLANNER = yaml.safe_load((SRC / "terrain_local_planner" / "config" / "local_planner.yaml").read_text())
CORRECTOR = yaml.safe_load((SRC / "lidar_local_corrector" / "config" / "local_corrector.yaml").read_text())
VEHICLE = vehicle_dimensions()
YAML_PRECISION_M = 0.005   # the YAML files give metres to 0.01


def test_local_planner_front_is_half_the_footprint_length():
    assert LOCAL_PLANNER["footprint_front_m"] == pytest.approx(VEHICLE.length_m / 2, abs=1e-9)


def test_local_planner_inflation_is_the_front_corners_reach_at_15_deg():
    # "hazards grown by half the vehicle width + the front corners' sweep at 15 deg": the lateral reach of a
    # front corner when the body is turned 15 deg off the path heading.
    turn = math.radians(15.0)
    reach = VEHICLE.length_m / 2 * math.sin(turn) + VEHICLE.width_m / 2 * math.cos(turn)
    assert LOCAL_PLANNER["inflation_radius_m"] == pytest.approx(reach, abs=YAML_PRECISION_M)


def test_local_planner_footprint_radius_is_the_circle_covering_the_footprint():
    assert LOCAL_PLANNER["footprint_radius_m"] == pytest.approx(VEHICLE.half_diagonal_m, abs=YAML_PRECISION_M)


def test_corrector_corridor_is_half_the_vehicle_width_plus_its_margin():
    # local_corrector.yaml: "half the vehicle width (0.335) plus a 0.415 margin" (set when the wheels' collision
    # spheres made the vehicle 0.885 m wide: half that + 0.3; kept, the paper method's tuning).
    margin_m = 0.415
    assert CORRECTOR["corridor_half_width"] == pytest.approx(VEHICLE.width_m / 2 + margin_m, abs=0.01)
