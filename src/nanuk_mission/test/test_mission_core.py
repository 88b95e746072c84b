"""The mission logic core, fed poses, local planner states, planner paths and simulator events by hand."""
from __future__ import annotations

import math

import numpy as np
import pytest

from nanuk_mission.mission_core import (BLOCKED, LOCALISATION_LOST, NO_ROUTE, OUTCOME_NAMES, PREEMPTED, REACHED,
                                        STUCK, TIMED_OUT, TIPPED, MissionCore, MissionParams)

WPS = [(10.0, 0.0), (10.0, 10.0)]


def core(**kw):
    params = MissionParams(**{k: v for k, v in kw.items() if hasattr(MissionParams, k)})
    return MissionCore(WPS, [0.0, 2.0], [None, None], params)


def drive(c, t0, xy0, xy1, speed=1.0, dt=0.1):
    """Feed poses along a straight segment at `speed`; returns (t, the first command that is not None)."""
    d = math.hypot(xy1[0] - xy0[0], xy1[1] - xy0[1])
    n = max(1, int(round(d / speed / dt)))
    for k in range(1, n + 1):
        t = t0 + k * dt
        x, y = xy0[0] + (xy1[0] - xy0[0]) * k / n, xy0[1] + (xy1[1] - xy0[1]) * k / n
        cmd = c.on_pose(t, x, y) or c.tick(t, t)
        if cmd is not None:
            return t, cmd
    return t0 + n * dt, None


def test_legs_switch_within_tolerance_and_mission_reaches():
    c = core()
    cmd = c.start(0.0, 0.0, 0.0)
    assert (cmd.kind, cmd.leg) == ("goal", 0)
    t, cmd = drive(c, 0.0, (0, 0), (10, 0))
    assert (cmd.kind, cmd.leg) == ("goal", 1)
    assert c.arrival_times[0] == pytest.approx(9.0, abs=0.11)        # within 1 m (the default tolerance)
    t, cmd = drive(c, t, (9.0, 0.0), (10, 10))
    assert cmd.kind == "finish" and cmd.outcome == REACHED and OUTCOME_NAMES[cmd.outcome] == "reached"
    d_end = math.hypot(c.track[-1].x - 10, c.track[-1].y - 10)
    assert d_end <= 2.0 and d_end > 1.0                              # waypoint 1's own tolerance, 2 m
    assert c.driven_m == pytest.approx(9.0 + math.hypot(1, 8.0) + 0.0, abs=0.5)
    assert len(c.track) > 20 and all(p.leg in (0, 1) for p in c.track)


def test_feedback_distance_eta_speed():
    c = core()
    c.start(0.0, 0.0, 0.0)
    drive(c, 0.0, (0, 0), (4, 0), speed=0.5)                        # 8 s at 0.5 m/s
    f = c.feedback()
    assert (f.leg, f.legs) == (0, 2)
    assert f.leg_distance_left_m == pytest.approx(6.0, abs=1e-6)    # straight line without a route
    assert f.mission_distance_left_m == pytest.approx(16.0, abs=1e-6)
    assert f.speed_mps == pytest.approx(0.5, rel=1e-3)
    assert f.eta_s == pytest.approx(32.0, rel=1e-3)
    # the planner's route of the leg replaces the straight line: a detour via (4, 4)
    assert c.on_route(8.5, np.array([[4, 0], [4, 4], [10, 4], [10, 0]], float)) is None
    assert c.feedback().leg_distance_left_m == pytest.approx(14.0, abs=1e-6)


def test_standing_vehicle_has_unknown_eta():
    c = core()
    c.start(0.0, 0.0, 0.0)
    for k in range(1, 50):
        c.on_pose(k * 0.1, 0.0, 0.0)
    assert c.feedback().eta_s == -1.0


def test_no_route_state_after_the_grace_only():
    c = core(state_grace_s=2.0)
    c.start(0.0, 0.0, 0.0)
    assert c.on_state(1.0, 6, "NO_ROUTE", "old path") is None       # of the previous goal
    cmd = c.on_state(2.5, 6, "NO_ROUTE", "no route round the trench")
    assert cmd.outcome == NO_ROUTE and "no route round the trench" in cmd.reason and "leg 0" in cmd.reason


def test_empty_global_path_is_no_route():
    c = core()
    c.start(0.0, 0.0, 0.0)
    assert c.on_route(0.5, np.zeros((0, 2))) is None
    assert c.on_route(3.0, np.zeros((0, 2))).outcome == NO_ROUTE


def test_blocked_only_when_it_lasts():
    c = core(blocked_timeout_s=10.0)
    c.start(0.0, 0.0, 0.0)
    for t in np.arange(3.0, 12.0, 0.5):
        assert c.on_state(t, 3, "BLOCKED") is None
    assert c.on_state(12.0, 0, "OK") is None                         # a break resets it
    for t in np.arange(12.5, 22.5, 0.5):
        assert c.on_state(t, 3, "BLOCKED") is None
    assert c.on_state(23.0, 3, "BLOCKED", "wall").outcome == BLOCKED


def test_stuck_tipped_localisation_timeouts():
    c = core(stuck_time_s=20.0, stuck_distance_m=0.5)
    c.start(0.0, 0.0, 0.0)
    for k in range(1, 200):                                          # creeping 0.2 m in 20 s
        t = k * 0.1
        assert c.on_pose(t, 0.001 * k, 0.0) is None and c.tick(t, t) is None
    assert c.tick(20.5, 20.5).outcome == STUCK

    c = core()
    c.start(0.0, 0.0, 0.0)
    assert c.on_pose(1.0, 0.5, 0.0, math.radians(30)) is None
    assert c.on_pose(1.1, 0.6, 0.0, math.radians(50)).outcome == TIPPED

    c = core(localisation_timeout_s=2.0)
    c.start(0.0, 0.0, 0.0)
    assert c.tick(3.0, 1.5) is None
    cmd = c.tick(4.0, 1.5)
    assert cmd.outcome == LOCALISATION_LOST and "2.5 s old" in cmd.reason
    assert core().tick(0.0, math.nan) is None                        # not started: no rule applies

    c = MissionCore(WPS, [0, 0], [None, None], MissionParams(leg_timeout_s=100, total_timeout_s=0), leg_timeout_s=5.0)
    c.start(0.0, 0.0, 0.0)
    t, cmd = drive(c, 0.0, (0, 0), (3, 0), speed=0.5)
    assert cmd.outcome == TIMED_OUT and "leg 0 took longer than its limit 5 s" in cmd.reason
    c = MissionCore(WPS, [0, 0], [None, None], MissionParams(total_timeout_s=12.0))
    c.start(0.0, 0.0, 0.0)
    t, cmd = drive(c, 0.0, (0, 0), (10, 0))
    t, cmd = drive(c, t, (10, 0), (10, 5))
    assert cmd.outcome == TIMED_OUT and "mission time limit 12 s" in cmd.reason


def test_sim_events_and_preempt():
    c = core()
    c.start(0.0, 0.0, 0.0)
    assert c.on_sim_event(1.0, "HAZARD_ENTERED", "hazard 2") is None
    assert c.on_sim_event(1.0, "TIPPED_OVER").outcome == TIPPED
    c = core()
    c.start(0.0, 0.0, 0.0)
    assert c.on_sim_event(1.0, "STUCK").outcome == STUCK
    c = core()
    c.start(0.0, 0.0, 0.0)
    assert c.preempt("cancelled").outcome == PREEMPTED
    assert c.on_pose(1.0, 10.0, 0.0) is None                          # finished: nothing more happens
    assert c.result.outcome == PREEMPTED


def test_foreign_goal_is_answered_then_preempted():
    c = core(max_goal_resends=2)
    c.start(5.0, 0.0, 0.0)
    far = np.array([[0, 0], [40, 0]], float)
    assert c.on_route(4.0, far) is None                               # planned before this leg's goal
    assert c.on_route(5.5, far).kind == "goal"
    assert c.on_route(6.0, far).kind == "goal"
    assert c.on_route(6.5, far).outcome == PREEMPTED
    c = core()
    c.start(0.0, 0.0, 0.0)
    assert c.on_route(0.2, np.array([[0, 0], [9.8, 0.2]], float)) is None   # ends at the waypoint's cell
    assert c.route is not None


def test_bad_construction():
    with pytest.raises(ValueError, match="at least one waypoint"):
        MissionCore([], [], [])
    with pytest.raises(ValueError, match="one tolerance"):
        MissionCore(WPS, [0.0], [None, None])
