"""The fused method's local path in the adjuster: followed while fresh, the global path otherwise, and
the local planner's speed limit applied."""
import math

import pytest

from path_adjuster.core import AdjusterCore, AdjusterParams
from path_adjuster.mux import Mode

GLOBAL = [(0.0, 0.0), (40.0, 0.0)]                      # map frame: straight east
DETOUR = [(1.0, 0.0), (3.0, 2.0), (8.0, 2.0)]          # local frame: swerve left round something


def fused_core(**over) -> AdjusterCore:
    core = AdjusterCore(AdjusterParams(use_corrector=False, require_points=False, use_local_path=True, **over))
    core.set_path(GLOBAL)
    return core


def feed(core: AdjusterCore, now: float) -> None:
    core.set_pose(1.0, 0.0, 0.0, now)          # on the global path, heading along it
    core.set_local_pose(1.0, 0.0, 0.0)         # the same pose in the local path's frame


def test_fresh_local_path_steers_the_vehicle():
    core = fused_core()
    feed(core, 1.0)
    assert core.step(1.0).command.angular == pytest.approx(0.0, abs=1e-9)   # global: straight on
    core.set_local_path(DETOUR, 1.0)
    r = core.step(1.1)
    assert r.mode is Mode.ADJUST and r.command.angular > 0.3 and r.command.linear > 0   # left, round it


def test_stale_local_path_falls_back_to_the_global_path():
    core = fused_core(local_path_timeout=0.5)
    feed(core, 1.0)
    core.set_local_path(DETOUR, 1.0)
    feed(core, 1.7)
    assert core.step(1.7).command.angular == pytest.approx(0.0, abs=1e-9)


def test_local_path_is_ignored_without_use_local_path():
    core = AdjusterCore(AdjusterParams(use_corrector=False, require_points=False))
    core.set_path(GLOBAL)
    feed(core, 1.0)
    core.set_local_path(DETOUR, 1.0)
    assert core.step(1.0).command.angular == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("limit,expect", [(0.3, 0.3), (5.0, 0.8), (float("nan"), 0.0), (-1.0, 0.0)])
def test_speed_limit_caps_the_forward_speed(limit, expect):
    core = fused_core()
    feed(core, 1.0)
    core.set_speed_limit(limit, 1.0)
    assert core.step(1.0).command.linear == pytest.approx(expect)


def test_stale_speed_limit_is_not_applied():
    core = fused_core(local_path_timeout=0.5)
    core.set_speed_limit(0.1, 0.0)
    feed(core, 1.0)
    assert core.step(1.0).command.linear == pytest.approx(0.8)


def test_goal_still_comes_from_the_global_path():
    core = fused_core()
    core.set_pose(39.8, 0.0, 0.0, 1.0)
    core.set_local_pose(39.8, 0.0, 0.0)
    core.set_local_path([(39.8, 0.0), (45.0, 3.0)], 1.0)   # a local path past the goal
    r = core.step(1.0)
    assert r.mode is Mode.GOAL and r.command.linear == 0.0 and math.isfinite(r.command.angular)


def test_at_the_end_of_a_short_local_path_the_global_path_leads_to_the_goal():
    core = fused_core()
    core.set_pose(37.9, 0.0, 0.0, 1.0)
    core.set_local_pose(37.9, 0.0, 0.0)
    core.set_local_path([(37.9, 0.0), (38.0, 0.0)], 1.0)   # ends within the goal tolerance of the robot
    r = core.step(1.0)
    assert r.mode is Mode.ADJUST and r.command.linear > 0.1   # not stopped 2 m short of the goal


LEAD_IN = [(1.0, 0.0), (1.6, 0.0), (2.2, 0.3), (8.0, 0.3)]   # local frame: a step sideways onto a passage's middle


def _drive(core: AdjusterCore, limit: float, seconds: float = 8.0, dt: float = 0.05) -> list:
    """Closed loop: a unicycle from (1, 0) heading east following LEAD_IN under speed limit `limit` (m/s);
    the (x, y) it drives."""
    x, y, yaw, track = 1.0, 0.0, 0.0, []
    for k in range(int(seconds / dt)):
        now = 1.0 + k * dt
        core.set_pose(x, y, yaw, now)
        core.set_local_pose(x, y, yaw)
        core.set_local_path(LEAD_IN, now)
        core.set_speed_limit(limit, now)
        cmd = core.step(now).command
        x, y = x + cmd.linear * math.cos(yaw) * dt, y + cmd.linear * math.sin(yaw) * dt
        yaw += cmd.angular * dt
        track.append((x, y))
    return track


def test_under_a_speed_limit_the_local_look_ahead_shrinks_and_the_lead_in_is_followed_closely():
    # A narrow passage's lead-in: 0.3 m sideways over 0.6 m, then straight. At 0.3 m/s the look-ahead is
    # 2 m x 0.3 / 0.8 = 0.75 m and the vehicle is within 1 cm of the passage's line from 0.8 m after the step; with the
    # fixed 2 m look-ahead it cut the step and was still 6 cm off there (a passage gives 4-12 cm a side).
    def off_line(track):
        return max(abs(py - 0.3) for px, py in track if 3.0 <= px <= 4.0)
    tight = off_line(_drive(fused_core(), 0.3))
    fixed = off_line(_drive(fused_core(local_min_lookahead=0.0), 0.3))
    assert tight < 0.03 < fixed
    assert fused_core()._local_lookahead(0.3) == pytest.approx(0.75)
    assert fused_core()._local_lookahead(None) is None and fused_core()._local_lookahead(0.8) is None
    assert fused_core()._local_lookahead(0.05) == pytest.approx(0.6)     # never below local_min_lookahead
