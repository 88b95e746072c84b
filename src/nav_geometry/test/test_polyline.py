"""Polyline: cross-track error, progress and look-ahead against hand-computed cases (straight, corners,
both sides); the batch projection against the one-point projection and against brute force."""
import math

import numpy as np
import pytest

from nav_geometry.polyline import Polyline, arc_lengths, drop_repeated_points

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


def test_batch_projection_equals_the_one_point_projection():
    rng = np.random.default_rng(7)
    for path in (STRAIGHT, LEFT_CORNER, HAIRPIN, U_PATH):
        pts = rng.uniform(-3.0, 13.0, size=(200, 2))
        dist, arc = path.project_points(pts)
        one = [path.project(x, y) for x, y in pts]
        assert dist == pytest.approx([q.distance for q in one], abs=1e-12)
        assert arc == pytest.approx([q.progress for q in one], abs=1e-9)
        assert np.array_equal(path.distances(pts), dist)


def test_batch_projection_against_dense_samples_of_the_path():
    rng = np.random.default_rng(3)
    pts = rng.uniform(-3.0, 13.0, size=(100, 2))
    dense = np.array([U_PATH.point_at(s) for s in np.linspace(0.0, U_PATH.length, 22001)])   # every 1 mm
    brute = np.min(np.hypot(pts[:, None, 0] - dense[None, :, 0], pts[:, None, 1] - dense[None, :, 1]), axis=1)
    assert U_PATH.distances(pts) == pytest.approx(brute, abs=1e-3)


def test_one_point_path_batch_projection():
    dist, arc = Polyline([(2, 3)]).project_points(np.array([[5.0, 7.0], [2.0, 3.0]]))
    assert dist == pytest.approx([5.0, 0.0]) and np.all(arc == 0.0)


def test_arc_lengths_and_repeated_points():
    pts = np.array([[0, 0], [3, 4], [3, 4], [3, 4 + 1e-12], [6, 8]], dtype=float)
    assert arc_lengths(pts) == pytest.approx([0.0, 5.0, 5.0, 5.0, 10.0])
    assert drop_repeated_points(pts).tolist() == [[0, 0], [3, 4], [6, 8]]
    assert arc_lengths(np.zeros((1, 2))).tolist() == [0.0]


def test_batch_distance_uses_the_nearest_segment_at_a_corner():
    pts = np.array([[5.0, 1.0], [11.0, 5.0], [12.0, -1.0], [9.0, 1.0]])
    np.testing.assert_allclose(LEFT_CORNER.distances(pts), [1.0, 1.0, math.hypot(2, 1), 1.0])
