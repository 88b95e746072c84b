"""Cross-track error, progress and look-ahead against hand-computed cases (straight, corners, both sides)."""
import math

import pytest

from path_adjuster.geometry import Polyline, wrap_angle

STRAIGHT = Polyline([(0, 0), (10, 0)])
LEFT_CORNER = Polyline([(0, 0), (10, 0), (10, 10)])     # east, then north
RIGHT_CORNER = Polyline([(0, 0), (10, 0), (10, -10)])   # east, then south
HAIRPIN = Polyline([(0, 0), (10, 0), (0, 2)])            # east, then back west-north-west
U_PATH = Polyline([(0, 0), (10, 0), (10, 2), (0, 2)])


@pytest.mark.parametrize("x, y, e_y, progress", [
    (3.0, 2.0, -2.0, 3.0),     # robot left of the path: the path is to its right
    (3.0, -1.5, 1.5, 3.0),     # robot right of the path
    (7.25, 0.0, 0.0, 7.25),    # on the path
])
def test_straight_path_is_minus_y(x, y, e_y, progress):
    proj = STRAIGHT.project(x, y)
    assert proj.cross_track == pytest.approx(e_y)
    assert proj.progress == pytest.approx(progress)
    assert proj.point == pytest.approx((x, 0.0))


def test_projection_clamped_beyond_the_end():
    proj = STRAIGHT.project(12.0, 1.0)
    assert proj.point == pytest.approx((10.0, 0.0))
    assert proj.distance == pytest.approx(math.sqrt(5.0))
    assert proj.cross_track == pytest.approx(-math.sqrt(5.0))
    assert proj.progress == pytest.approx(10.0)


def test_projection_clamped_before_the_start():
    proj = STRAIGHT.project(-3.0, -4.0)
    assert proj.point == pytest.approx((0.0, 0.0))
    assert proj.cross_track == pytest.approx(5.0)
    assert proj.progress == pytest.approx(0.0)


def test_left_corner_inside_nearest_first_segment():
    proj = LEFT_CORNER.project(8.0, 1.0)        # 1 m from segment 0, 2 m from segment 1
    assert proj.segment == 0
    assert proj.cross_track == pytest.approx(-1.0)
    assert proj.progress == pytest.approx(8.0)


def test_left_corner_inside_nearest_second_segment():
    proj = LEFT_CORNER.project(9.0, 3.0)        # 3 m from segment 0, 1 m from segment 1
    assert proj.segment == 1
    assert proj.point == pytest.approx((10.0, 3.0))
    assert proj.cross_track == pytest.approx(-1.0)   # heading north, the robot is west: left
    assert proj.progress == pytest.approx(13.0)
    assert proj.tangent == pytest.approx((0.0, 1.0))


def test_left_corner_outside_is_right_of_path():
    proj = LEFT_CORNER.project(12.0, -2.0)
    assert proj.point == pytest.approx((10.0, 0.0))
    assert proj.cross_track == pytest.approx(math.sqrt(8.0))
    assert proj.progress == pytest.approx(10.0)


def test_right_corner_outside_is_left_of_path():
    proj = RIGHT_CORNER.project(12.0, 2.0)
    assert proj.point == pytest.approx((10.0, 0.0))
    assert proj.cross_track == pytest.approx(-math.sqrt(8.0))


def test_right_corner_inside_is_right_of_path():
    proj = RIGHT_CORNER.project(9.0, -3.0)      # nearest segment 1 at (10, -3); heading south, west = right
    assert proj.segment == 1
    assert proj.cross_track == pytest.approx(1.0)
    assert proj.progress == pytest.approx(13.0)


def test_hairpin_vertex_side_uses_the_bisector():
    # (12, 1) is outside the hairpin's left turn, i.e. right of the path; the first segment alone
    # would say "left" (1 m north of its line).
    proj = HAIRPIN.project(12.0, 1.0)
    assert proj.point == pytest.approx((10.0, 0.0))
    assert proj.cross_track == pytest.approx(math.sqrt(5.0))


def test_window_picks_the_returning_leg_of_a_folded_path():
    assert U_PATH.project(5.0, 0.9).segment == 0
    proj = U_PATH.project(5.0, 0.9, s_min=15.0, s_max=30.0)
    assert proj.segment == 2
    assert proj.progress == pytest.approx(17.0)
    assert proj.cross_track == pytest.approx(-1.1)   # heading west, the robot is south: left


def test_point_at_arc_length_clamped():
    assert U_PATH.length == pytest.approx(22.0)
    assert U_PATH.point_at(12.0) == pytest.approx((10.0, 2.0))
    assert U_PATH.point_at(13.5) == pytest.approx((8.5, 2.0))
    assert U_PATH.point_at(100.0) == pytest.approx((0.0, 2.0))
    assert U_PATH.point_at(-1.0) == pytest.approx((0.0, 0.0))


def test_duplicate_points_dropped_and_single_point_path():
    path = Polyline([(0, 0), (0, 0), (4, 0), (4, 0)])
    assert path.segment_count == 1 and path.length == pytest.approx(4.0)
    one = Polyline([(2, 3)])
    proj = one.project(5.0, 7.0)
    assert proj.distance == pytest.approx(5.0) and proj.cross_track == 0.0
    assert one.point_at(3.0) == (2.0, 3.0)


def test_bad_paths_rejected_with_a_reason():
    with pytest.raises(ValueError, match="empty"):
        Polyline([])
    with pytest.raises(ValueError, match="NaN"):
        Polyline([(0, 0), (float("nan"), 1)])


@pytest.mark.parametrize("angle, wrapped", [(0.0, 0.0), (3 * math.pi / 2, -math.pi / 2),
                                             (-3 * math.pi / 2, math.pi / 2), (2 * math.pi, 0.0)])
def test_wrap_angle(angle, wrapped):
    assert wrap_angle(angle) == pytest.approx(wrapped)


def test_straight_path_spacing_and_ends():
    from path_adjuster.straight import straight_path
    pts = straight_path((0, 0), (10, 0), 3.0)
    assert pts[0] == (0.0, 0.0) and pts[-1] == (10.0, 0.0)
    assert len(pts) == 5                          # ceil(10 / 3) = 4 steps of 2.5 m
    assert pts[1] == pytest.approx((2.5, 0.0))
    diag = straight_path((1, 1), (4, 5), 1.0)     # 5 m long
    assert len(diag) == 6 and diag[3] == pytest.approx((2.8, 3.4))
    with pytest.raises(ValueError, match="spacing"):
        straight_path((0, 0), (1, 0), 0.0)
