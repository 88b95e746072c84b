"""Lock-step rule of the simulator (nanuk_sim.lockstep) with a fake wall clock and real threads."""
import threading
import time

import pytest

from nanuk_sim.lockstep import Lockstep, LockstepParams


class FakeWall:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def make(topics=("a", "b"), margin=0.02, timeout=2.0, wall=None):
    return Lockstep(LockstepParams(topics=list(topics), margin_s=margin, initial_period_s=0.1, timeout_s=timeout),
                    wall=wall or time.monotonic)


def test_unheard_topics_do_not_block_before_the_anchor():
    ls = make()
    assert ls.blocking(100.0) == []


def test_anchor_then_step_only_to_the_next_output_of_the_slowest_topic():
    ls = make()
    ls.anchor(1.0)
    assert ls.blocking(1.12) == []                # 1.0 + initial period 0.1 + margin 0.02
    assert ls.blocking(1.13) == ["a", "b"]
    ls.heard("a", 1.1)
    assert ls.blocking(1.13) == ["b"]             # b is still at 1.0
    ls.heard("b", 1.05)                           # b's period is now 0.05 s
    assert ls.blocking(1.12) == [] and ls.blocking(1.13) == ["b"]
    ls.heard("b", 0.5)                            # an older stamp never moves a topic back
    assert ls.blocking(1.12) == []


def test_the_period_is_the_longest_recent_interval():
    ls = make(topics=["s"])
    ls.anchor(0.0)
    for t in (0.05, 0.1, 0.16, 0.21):             # one interval of 0.06 s among 0.05 s ones
        ls.heard("s", t)
    assert ls.period("s") == pytest.approx(0.06)
    assert ls.blocking(0.21 + 0.06 + 0.02) == [] and ls.blocking(0.30) == ["s"]
    ls.heard("s", 50.0)                           # a long silence counts as max_period_s
    assert ls.period("s") == pytest.approx(1.0)


def test_wait_returns_when_the_node_catches_up():
    ls = make(topics=["state"])
    ls.anchor(0.0)
    threading.Timer(0.05, ls.heard, args=("state", 0.1)).start()
    t0 = time.monotonic()
    assert ls.wait_for(0.2) == []
    assert 0.03 < time.monotonic() - t0 < 1.5
    assert ls.blocking(0.22) == []


def test_a_silent_topic_is_dropped_after_the_timeout_and_rejoins():
    wall = FakeWall()
    ls = make(topics=["state"], timeout=2.0, wall=wall)
    ls.anchor(0.0)
    done = []
    th = threading.Thread(target=lambda: done.append(ls.wait_for(0.5)))
    th.start()
    time.sleep(0.15)
    assert not done                               # still waiting: 0 s of fake wall time passed
    wall.t = 2.5
    th.join(timeout=2.0)
    assert done == [["state"]]
    assert ls.blocking(50.0) == []                # dropped: no longer holds the simulator
    ls.heard("state", 10.0)                       # publishes again: back in the sync
    assert ls.blocking(12.0) == ["state"]


def test_stop_ends_the_wait():
    ls = make(topics=["state"], timeout=60.0)
    ls.anchor(0.0)
    assert ls.wait_for(5.0, stop=lambda: True) == []


@pytest.mark.parametrize("kw", [dict(margin_s=-0.1), dict(initial_period_s=0.0), dict(period_window=0), dict(timeout_s=0.0),
                                dict(startup_timeout_s=-1.0), dict(alive_timeout_s=0.0)])
def test_bad_parameters_are_refused(kw):
    with pytest.raises(ValueError):
        Lockstep(LockstepParams(topics=["x"], **kw))


def test_a_late_topic_whose_publisher_is_connected_is_waited_for_longer():
    # A live node stalled by a loaded machine must not be left behind after timeout_s; a dead one must.
    wall = FakeWall()
    alive = {"state": True, "other": False}
    ls = Lockstep(LockstepParams(topics=["state", "other"], initial_period_s=0.1, timeout_s=2.0, alive_timeout_s=30.0),
                  wall=wall, connected=alive.get)
    ls.anchor(0.0)
    done = []
    th = threading.Thread(target=lambda: done.append(ls.wait_for(0.5)))
    th.start()
    wall.t = 2.5
    time.sleep(0.3)
    assert not done                               # "other" (no publisher) dropped, "state" still awaited
    assert ls.blocking(0.5) == ["state"]
    ls.heard("state", 0.45)                       # the stalled node catches up: the step goes on
    th.join(timeout=2.0)
    assert done == [["other"]]
    done.clear()
    th = threading.Thread(target=lambda: done.append(ls.wait_for(5.0)))
    th.start()
    time.sleep(0.15)
    wall.t = 40.0                                 # silent beyond alive_timeout_s: dropped even though connected
    th.join(timeout=2.0)
    assert done == [["state"]]
