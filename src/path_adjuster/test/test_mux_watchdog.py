"""Watchdog, mux priority, output validation and the whole step with explicit time."""
import math

import pytest

from path_adjuster.control import Command
from path_adjuster.core import AdjusterCore, AdjusterParams
from path_adjuster.mux import Mode, MuxInput, Watchdog, describe_stale, sanitize, select

NAN = float("nan")


def test_watchdog_never_fresh_stale_and_clock_back():
    w = Watchdog({"odom": 0.5, "points": 0.5})
    assert w.stale(10.0) == [("odom", None), ("points", None)]
    w.stamp("odom", 10.0)
    w.stamp("points", 10.2)
    assert w.stale(10.5) == []
    assert w.stale(10.6) == [("odom", pytest.approx(0.6))]
    assert w.stale(9.0) == [("odom", None), ("points", None)]   # clock moved back: untrusted
    with pytest.raises(KeyError, match="watched"):
        w.stamp("imu", 1.0)
    with pytest.raises(ValueError, match="odom"):
        Watchdog({"odom": 0.0})


def test_describe_stale():
    assert describe_stale([("odom", None), ("points", 0.734)]) == "odom never received; points 0.73 s old"


def test_sanitize_rejects_nan_and_clamps():
    assert sanitize(Command(NAN, 0.1), 1.0, 1.0) == (Command(0.0, 0.0), False)
    assert sanitize(Command(0.1, math.inf), 1.0, 1.0) == (Command(0.0, 0.0), False)
    assert sanitize(Command(3.0, -4.0), 1.5, 2.5) == (Command(1.5, -2.5), True)


def test_mux_priority():
    adj, cor = Command(0.8, 0.1), Command(0.3, -0.5)
    assert select(MuxInput(adj)) == (adj, Mode.ADJUST)
    assert select(MuxInput(adj, override=True, corrector=cor)) == (cor, Mode.OVERRIDE)
    assert select(MuxInput(adj, override=False, corrector=cor)) == (adj, Mode.ADJUST)
    assert select(MuxInput(adj, override=True, corrector=None)) == (Command(), Mode.STALE)
    assert select(MuxInput(adj, goal_reached=True, override=True, corrector=cor)) == (Command(), Mode.GOAL)
    assert select(MuxInput(None, override=True, corrector=cor)) == (Command(), Mode.IDLE)
    assert select(MuxInput(adj, override=True, corrector=cor, stale=[("odom", None)])) == (Command(), Mode.STALE)


def paper_core(**kw) -> AdjusterCore:
    core = AdjusterCore(AdjusterParams(**kw))
    core.set_path([(0, 0), (40, 0)])
    return core


def feed_all(core: AdjusterCore, now: float, override: bool = False) -> None:
    core.set_pose(1.0, 0.0, 0.0, now)
    core.mark_points(now)
    core.set_override(override, now)
    core.set_corrector_command(Command(0.2, 0.6), now)


def test_step_waits_for_every_input_then_adjusts():
    core = paper_core()
    r = core.step(0.0)
    assert r.mode is Mode.STALE and r.command == Command()
    assert "odom never received" in r.problems[0] and "corrector never received" in r.problems[0]
    feed_all(core, 1.0)
    r = core.step(1.1)
    assert r.mode is Mode.ADJUST and r.command.linear == pytest.approx(0.8)


def test_override_passes_the_corrector_through():
    core = paper_core()
    feed_all(core, 1.0, override=True)
    r = core.step(1.2)
    assert r.mode is Mode.OVERRIDE and r.command == Command(0.2, 0.6)


def test_corrector_dies_then_resumes():
    core = paper_core()
    feed_all(core, 1.0)
    for t in (1.2, 1.4, 1.6):                   # odom and points keep coming, the corrector is silent
        core.set_pose(1.0, 0.0, 0.0, t)
        core.mark_points(t)
    r = core.step(1.6)
    assert r.mode is Mode.STALE and r.command == Command()
    assert r.problems == ("corrector 0.60 s old",)
    core.set_override(False, 1.7)
    assert core.step(1.7).mode is Mode.ADJUST


def test_override_with_stale_corrector_command_stops():
    core = paper_core()
    feed_all(core, 1.0, override=True)
    core.set_pose(1.0, 0.0, 0.0, 1.8)
    core.mark_points(1.8)
    core.set_override(True, 1.8)                # override keeps coming, corrector/cmd_vel does not
    r = core.step(1.8)
    assert r.mode is Mode.STALE and r.command == Command()
    assert "corrector/cmd_vel" in r.problems[0]


def test_baseline_never_waits_for_the_corrector():
    core = paper_core(use_corrector=False, require_points=False)
    core.set_pose(1.0, 0.0, 0.0, 5.0)
    core.set_override(True, 5.0)                # ignored in baseline
    core.set_corrector_command(Command(0.0, 2.0), 5.0)
    r = core.step(5.0 + 0.8 * core.params.stale_timeout)   # the pose still fresh, no corrector ever heard
    assert r.mode is Mode.ADJUST and r.command.angular == pytest.approx(0.0)


def test_nan_inputs_never_reach_the_output():
    core = paper_core()
    feed_all(core, 1.0, override=True)
    core.set_corrector_command(Command(NAN, 0.3), 1.1)
    r = core.step(1.1)
    assert r.command == Command() and any("non-finite" in p for p in r.problems)
    assert core.set_pose(NAN, 0.0, 0.0, 1.2) is False


def test_goal_mode():
    core = paper_core()
    feed_all(core, 1.0)
    core.set_pose(39.8, 0.0, 0.0, 1.1)
    r = core.step(1.1)
    assert r.mode is Mode.GOAL and r.command == Command() and r.state.goal_reached


def test_rejoin_hold_after_an_override():
    core = paper_core()
    feed_all(core, 1.0, override=True)
    core.set_pose(5.0, 1.0, 0.6, 1.0)                 # the corrector left the vehicle 1 m left, heading away
    assert core.step(1.0).mode is Mode.OVERRIDE
    core.set_override(False, 1.1)
    r = core.step(1.1)
    assert r.mode is Mode.HOLD and r.command == Command(0.8, 0.0)
    core.set_pose(5.5, 1.3, 0.6, 1.2)                 # 0.58 m on: still holding
    core.mark_points(1.2)
    core.set_override(False, 1.2)
    assert core.step(1.2).mode is Mode.HOLD
    core.set_pose(5.9, 1.5, 0.6, 1.3)                 # 1.0 m from where the override ended: rejoin
    core.mark_points(1.3)
    core.set_override(False, 1.3)
    r = core.step(1.3)
    assert r.mode is Mode.ADJUST and r.command.angular < 0.0
    assert core.step(1.3).mode is Mode.ADJUST         # no second hold without a new override


def test_rejoin_hold_disabled():
    core = paper_core(rejoin_hold_distance=0.0)
    feed_all(core, 1.0, override=True)
    assert core.step(1.0).mode is Mode.OVERRIDE
    core.set_override(False, 1.1)
    assert core.step(1.1).mode is Mode.ADJUST
