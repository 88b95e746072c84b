"""Evaluation metrics against hand-built trajectories, hazard masks and simulator events (issue 5 section 4,
issue 9 section 1)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from nanuk_description.dimensions import vehicle_footprint_m

from nanuk_evaluation.metrics import MetricParams, Trajectory, evaluate_trial, resample_by_distance
from nanuk_sim.terrain import Terrain

RES = 0.1


def flat_terrain(rows: int = 100, cols: int = 500, height: np.ndarray | None = None) -> Terrain:
    """x from -5 to 45 m, y from -5 to 5 m at 0.1 m."""
    h = np.zeros((rows, cols), np.float32) if height is None else height
    return Terrain(height=h, hazard=np.zeros((rows, cols), bool), resolution=RES, x_west=-5.0, y_north=5.0)


def add_square_hazard(t: Terrain, cx: float, cy: float, half: float) -> None:
    xs, ys = t.cell_centres()
    cols = (xs >= cx - half) & (xs <= cx + half)
    rows = (ys >= cy - half) & (ys <= cy + half)
    t.hazard[np.ix_(rows, cols)] = True


def straight(x0: float, x1: float, y: float, speed: float = 1.0, dt: float = 0.1) -> Trajectory:
    n = int(round((x1 - x0) / (speed * dt))) + 1
    x = np.linspace(x0, x1, n)
    return Trajectory(t=np.arange(n) * dt, x=x, y=np.full(n, y), yaw=np.zeros(n))


REFERENCE = np.array([[0.0, 0.0], [40.0, 0.0]])
LENGTH, WIDTH = vehicle_footprint_m()
NO_EVENTS: list[dict] = []


def goal_at(t: float) -> list[dict]:
    """The simulator's GOAL_REACHED at sim time t (s)."""
    return [{"t": 0.0, "type": "RESET", "detail": ""}, {"t": t, "type": "GOAL_REACHED", "detail": ""}]


def test_through_one_pit_of_three_gives_two_thirds():
    t = flat_terrain()
    for cx in (10.0, 20.0, 30.0):
        add_square_hazard(t, cx, 0.0, 0.5)
    # Drive straight through the first pit, then swerve around the other two (lateral offset 2 m).
    xs = np.arange(0.0, 40.01, 0.1)
    ys = np.where((xs > 17.0) & (xs < 33.0), 2.0, 0.0)
    traj = Trajectory(t=np.arange(len(xs)) * 0.1, x=xs, y=ys, yaw=np.zeros(len(xs)))
    m = evaluate_trial(t, traj, REFERENCE, goal_at(40.0), time_limit_s=100.0)
    assert m.hazards_on_route == 3
    assert m.hazards_on_route_entered == 1
    assert m.avoidance_rate == pytest.approx(2 / 3)
    assert m.reached_goal and not m.success          # entered a hazard
    assert m.min_clearance_m == 0.0


def test_hazard_off_the_route_is_not_counted():
    t = flat_terrain()
    add_square_hazard(t, 20.0, 3.5, 0.4)   # 3.1 m off the line: outside the half corridor (vehicle width / 2)
    m = evaluate_trial(t, straight(0, 40, 0.0), REFERENCE, goal_at(40.0), time_limit_s=100.0)
    assert m.hazards_on_route == 0 and m.hazards_met == 0 and m.avoidance_rate is None   # the paper's "*"
    assert m.success
    # Clearance: footprint edge at y = WIDTH / 2, hazard cells start at y = 3.1 (edge) -> about 2.77 m.
    assert m.min_clearance_m == pytest.approx(3.1 - WIDTH / 2, abs=0.1)


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_a_5_cm_graze_on_either_side_is_entered(side):
    """A hazard whose near edge lies 5 cm inside the footprint's left (side 1) or right (-1) edge."""
    t = flat_terrain()
    xs, ys = t.cell_centres()
    near = 0.3   # the hazard's edge nearest the line, |y| (m): a cell boundary
    rows = (side * ys > near) & (side * ys < near + 0.5)
    t.hazard[np.ix_(rows, (xs > 19.5) & (xs < 20.5))] = True
    for overlap, entered in ((0.05, 1), (-0.05, 0)):     # 5 cm in; and 5 cm clear of it
        y = side * (near - WIDTH / 2 + overlap)
        m = evaluate_trial(t, straight(0, 40, y), REFERENCE, goal_at(40.0), time_limit_s=100.0)
        assert m.hazards_entered == entered, f"side {side:+.0f}, overlap {overlap} m"
        assert m.success == (not entered)
        if not entered:
            assert m.min_clearance_m == pytest.approx(0.05, abs=0.06)


def test_a_graze_by_the_front_edge_while_heading_north_is_entered():
    """Length and width follow the heading: driving north, the vehicle's front is +y."""
    t = flat_terrain()
    add_square_hazard(t, 2.0, 3.0, 0.5)                     # cells y 2.5 .. 3.5
    n = 21
    stop = 2.5 - LENGTH / 2 + 0.05                          # the front edge ends 5 cm inside the hazard
    traj = Trajectory(t=np.arange(n) * 0.1, x=np.full(n, 2.0), y=np.linspace(0.0, stop, n), yaw=np.full(n, math.pi / 2))
    ref = np.array([[2.0, 0.0], [2.0, 4.0]])
    assert evaluate_trial(t, traj, ref, NO_EVENTS, time_limit_s=100.0).hazards_entered == 1
    traj.y = np.linspace(0.0, stop - 0.1, n)                # 5 cm short of it
    assert evaluate_trial(t, traj, ref, NO_EVENTS, time_limit_s=100.0).hazards_entered == 0


def test_a_swerve_into_an_off_route_hazard_lowers_avoidance():
    t = flat_terrain()
    add_square_hazard(t, 20.0, 3.0, 0.5)                     # well off the route
    xs = np.arange(0.0, 40.01, 0.1)
    ys = np.interp(xs, [0, 15, 20, 25, 40], [0, 0, 3, 0, 0])  # out through the hazard and back
    traj = Trajectory(t=np.arange(len(xs)) * 0.1, x=xs, y=ys, yaw=np.zeros(len(xs)))
    m = evaluate_trial(t, traj, REFERENCE, goal_at(40.0), time_limit_s=100.0)
    assert (m.hazards_on_route, m.hazards_met, m.hazards_entered, m.hazards_entered_off_route) == (0, 1, 1, 1)
    assert m.avoidance_rate == 0.0 and not m.success


@pytest.mark.parametrize("angle_deg", [0.0, 5.0, 12.0])
def test_average_slope_on_a_tilted_plane(angle_deg):
    probe = flat_terrain()
    xs, ys = probe.cell_centres()
    gx, gy = np.meshgrid(xs, ys)
    # Plane rising along a direction 30 degrees from +x.
    d = math.cos(math.radians(30)) * gx + math.sin(math.radians(30)) * gy
    t = flat_terrain(height=(math.tan(math.radians(angle_deg)) * d).astype(np.float32))
    m = evaluate_trial(t, straight(0, 30, 0.0), REFERENCE, NO_EVENTS, time_limit_s=100.0)
    assert m.average_slope_deg == pytest.approx(angle_deg, abs=0.05)
    assert m.max_slope_deg == pytest.approx(angle_deg, abs=0.05)
    assert m.route_covered_m == pytest.approx(30.0) and m.route_covered_share == pytest.approx(0.75)


def test_deviation_from_a_known_path():
    t = flat_terrain()
    m = evaluate_trial(t, straight(0, 40, 0.5), REFERENCE, goal_at(39.0), time_limit_s=100.0)
    assert m.deviation_mean_m == pytest.approx(0.5, abs=1e-6)
    assert m.deviation_max_m == pytest.approx(0.5, abs=1e-6)
    assert m.path_length_m == pytest.approx(40.0, abs=1e-6)
    assert m.reference_length_m == pytest.approx(40.0)
    assert m.time_to_goal_s == pytest.approx(39.0)
    assert m.end == "goal" and m.route_covered_share == 1.0


def test_standing_still_does_not_weigh_on_distance_sampled_metrics():
    x = np.concatenate([np.linspace(0, 10, 101), np.full(500, 10.0)])
    traj = Trajectory(t=np.arange(len(x)) * 0.1, x=x, y=np.zeros(len(x)), yaw=np.zeros(len(x)))
    sx, _, _, s = resample_by_distance(traj, 0.25)
    assert len(sx) == 41 and s[-1] == pytest.approx(10.0)


def test_stuck_is_the_simulators_event_alone():
    # Drives 10 m then sits for 20 s.
    x = np.concatenate([np.linspace(0, 10, 101), np.full(200, 10.0)])
    halted = Trajectory(t=np.arange(len(x)) * 0.1, x=x, y=np.zeros(len(x)), yaw=np.zeros(len(x)))
    m = evaluate_trial(flat_terrain(), halted, REFERENCE, [{"t": 15.0, "type": "STUCK", "detail": ""}], 100.0)
    assert m.stuck and m.end == "stuck" and not m.reached_goal and not m.success and m.time_to_goal_s is None
    # Without the simulator's STUCK (e.g. it was not commanded to move) there is no second rule: time limit.
    m = evaluate_trial(flat_terrain(), halted, REFERENCE, NO_EVENTS, time_limit_s=100.0)
    assert not m.stuck and m.end == "time_limit" and not m.success


def test_late_arrival_is_not_a_success():
    m = evaluate_trial(flat_terrain(), straight(0, 40, 0.0, speed=0.5), REFERENCE, goal_at(78.0), time_limit_s=30.0)
    assert not m.reached_goal and not m.success and m.time_to_goal_s is None and m.time_limit_s == 30.0


def test_tipped_is_the_simulators_event():
    traj = straight(0, 40, 0.0)
    traj.tilt = np.where(traj.x > 20, math.radians(70), 0.0)
    m = evaluate_trial(flat_terrain(), traj, REFERENCE, NO_EVENTS, time_limit_s=100.0)
    assert not m.tipped and m.max_tilt_deg == pytest.approx(70.0)   # recorded, but the simulator did not say so
    m = evaluate_trial(flat_terrain(), traj, REFERENCE, [{"t": 20.5, "type": "TIPPED_OVER", "detail": ""}], 100.0)
    assert m.tipped and m.end == "tipped" and not m.success


def test_rejects_bad_trajectory():
    with pytest.raises(ValueError):
        Trajectory(t=[0.0, 1.0], x=[0.0, float("nan")], y=[0.0, 0.0], yaw=[0.0, 0.0])


def test_hazards_beyond_where_the_trial_ended_are_not_counted_as_avoided():
    t = flat_terrain()
    for cx in (10.0, 20.0, 30.0):
        add_square_hazard(t, cx, 0.0, 0.5)
    # Drives into the first pit and stays there (the baseline getting stuck).
    x = np.concatenate([np.linspace(0, 10, 101), np.full(200, 10.0)])
    traj = Trajectory(t=np.arange(len(x)) * 0.1, x=x, y=np.zeros(len(x)), yaw=np.zeros(len(x)))
    m = evaluate_trial(t, traj, REFERENCE, [{"t": 15.0, "type": "STUCK", "detail": ""}], time_limit_s=100.0)
    assert (m.hazards_on_route, m.hazards_beyond_reach, m.hazards_on_route_entered) == (1, 2, 1)
    assert m.hazards_met == 1 and m.avoidance_rate == 0.0


def test_simulator_events_decide_goal_and_add_entered_hazards():
    traj = straight(0, 38.999, 0.0)          # last sample just outside the 1 m tolerance
    m = evaluate_trial(flat_terrain(), traj, REFERENCE, goal_at(39.0), time_limit_s=100.0)
    assert m.reached_goal and m.success and m.time_to_goal_s == pytest.approx(39.0)
    assert m.route_covered_m == pytest.approx(38.999) and m.route_covered_share == 1.0   # an arrival covers it
    # A trajectory inside the goal tolerance is not an arrival unless the simulator said so.
    assert not evaluate_trial(flat_terrain(), straight(0, 40, 0.0), REFERENCE, NO_EVENTS, 100.0).reached_goal
    # A HAZARD_ENTERED event counts even where the recorded poses missed it (between two samples).
    t = flat_terrain()
    add_square_hazard(t, 20.0, 3.0, 0.3)
    labels, _ = t.hazard_labels()
    ev = goal_at(39.0) + [{"t": 20.0, "type": "HAZARD_ENTERED", "detail": f"hazard {labels.max()}"}]
    m = evaluate_trial(t, traj, REFERENCE, ev, time_limit_s=100.0)
    assert (m.hazards_entered, m.hazards_entered_events, m.hazards_met) == (1, 1, 1) and not m.success


def test_metric_footprint_is_the_urdfs():
    p = MetricParams()
    assert (p.vehicle_length_m, p.vehicle_width_m) == (LENGTH, WIDTH)


def test_a_trial_the_stack_ended_with_no_route_ends_no_route_not_time_limit():
    t = flat_terrain()
    m = evaluate_trial(t, straight(0, 20, 0.0), REFERENCE, NO_EVENTS, time_limit_s=100.0, end_reason="NO_ROUTE")
    assert m.end == "no_route" and not m.success and not m.reached_goal
    assert evaluate_trial(t, straight(0, 20, 0.0), REFERENCE, NO_EVENTS, time_limit_s=100.0).end == "time_limit"
    # The stack stopped at its own estimate of the goal, beyond the tolerance in truth: missed_goal.
    m = evaluate_trial(t, straight(0, 38, 0.0), REFERENCE, NO_EVENTS, time_limit_s=100.0, end_reason="GOAL_DECLARED")
    assert m.end == "missed_goal" and not m.success and not m.reached_goal
    # The goal reached first wins (NO_ROUTE can only come after it if the recorder saw both).
    assert evaluate_trial(t, straight(0, 40, 0.0), REFERENCE, goal_at(40.0), time_limit_s=100.0,
                          end_reason="NO_ROUTE").end == "goal"


def test_side_swings_counts_the_hazards_whose_side_changed_on_the_approach():
    # Pits on the line at 10, 20, 30 m: left of the first from 5 m on, then at 17 m a swing to the right,
    # 3 m before the second, and right of the third all the way.
    t = flat_terrain()
    for cx in (10.0, 20.0, 30.0):
        add_square_hazard(t, cx, 0.0, 0.5)
    xs = np.arange(0.0, 40.01, 0.1)
    ys = np.select([xs < 5.0, xs < 17.0, xs < 35.0], [0.0, 1.5, -1.5], 0.0)
    traj = Trajectory(t=np.arange(len(xs)) * 0.1, x=xs, y=ys, yaw=np.zeros(len(xs)))
    m = evaluate_trial(t, traj, REFERENCE, goal_at(40.0), time_limit_s=100.0)
    assert m.hazards_entered == 0 and m.hazards_met == 3
    assert m.side_swings == 1
    # One pit at 25 m (near edge 24.5 m): a swing 10.5 m before its edge is beyond swing_range_m, 9 m before
    # it counts, past its centre it does not.
    one = flat_terrain()
    add_square_hazard(one, 25.0, 0.0, 0.5)
    for swing_x, expected in ((14.0, 0), (15.5, 1), (26.0, 0)):
        ys = np.select([xs < 5.0, xs < swing_x, xs < 35.0], [0.0, 1.5, -1.5], 0.0)
        traj = Trajectory(t=np.arange(len(xs)) * 0.1, x=xs, y=ys, yaw=np.zeros(len(xs)))
        assert evaluate_trial(one, traj, REFERENCE, goal_at(40.0), time_limit_s=100.0).side_swings == expected


def test_a_wobble_within_the_margin_takes_no_side():
    # Through a pit wobbling 0.4 m either side of its centre: entered, but never on a side of it.
    t = flat_terrain()
    add_square_hazard(t, 20.0, 0.0, 0.5)
    xs = np.arange(0.0, 40.01, 0.1)
    traj = Trajectory(t=np.arange(len(xs)) * 0.1, x=xs, y=0.4 * np.sin(xs), yaw=np.zeros(len(xs)))
    m = evaluate_trial(t, traj, REFERENCE, goal_at(40.0), time_limit_s=100.0)
    assert m.hazards_entered == 1 and m.side_swings == 0
    wide = Trajectory(t=traj.t, x=xs, y=1.0 * np.sin(xs), yaw=np.zeros(len(xs)))
    assert evaluate_trial(t, wide, REFERENCE, goal_at(40.0), time_limit_s=100.0).side_swings == 1
