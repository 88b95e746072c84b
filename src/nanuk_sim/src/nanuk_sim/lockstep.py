"""Lock-step between the simulator and the nodes it drives (ROS-free core of sim_node's sync).

Run as fast as possible (real_time_factor 0), a simulator races ahead of nodes that are slower than it
on a loaded machine: a decision made from a cloud then reaches the vehicle late by a varying amount, and
the same seed gives different outcomes on a busy and an idle machine. Lock-step bounds that latency
(timing inside the margin still varies, so reruns of a seed can still differ slightly): the
simulator never advances past the newest stamp each sync topic has published plus that topic's period
(the longest of its recent stamp intervals) plus `margin_s`: the node's next output is then all it
waits for. The corrector stamps its state with the cloud it came from, the adjuster its status with
the time of its control step. A topic silent for `timeout_s` of wall time with no publisher connected is
dropped from the sync (the node died or never ran: the vehicle's own watchdog must then act, and the
simulator keeps going) and rejoins when it publishes again. A topic whose publisher is still connected is
waited for `alive_timeout_s`: a live node stalled by a loaded machine (seconds at a time on a busy CI
runner) would otherwise be dropped, the simulator would run ahead of it, and the trial would depend on the
machine's load.
"""
from __future__ import annotations

import logging
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Callable

log = logging.getLogger(__name__)


@dataclass
class LockstepParams:
    topics: list[str] = field(default_factory=list)  # stamped topics to wait for (empty: no lock-step)
    margin_s: float = 0.02         # sim time allowed beyond a topic's newest stamp + its period, s (sim)
    initial_period_s: float = 0.1  # a topic's period until two of its stamps are heard, s (sim)
    max_period_s: float = 1.0      # a longer stamp interval counts as this, s (sim)
    period_window: int = 8         # recent stamp intervals whose longest is the topic's period (count)
    timeout_s: float = 2.0         # a topic silent this long (wall) with no publisher is dropped, s (wall)
    alive_timeout_s: float = 30.0  # ... and one whose publisher is still connected (at least timeout_s), s (wall)
    startup_timeout_s: float = 60.0  # at the start, wait this long (wall) for a publisher on every topic, s

    def validate(self) -> None:
        if self.margin_s < 0 or self.initial_period_s <= 0 or self.max_period_s <= 0 or self.period_window < 1:
            raise ValueError(f"sync margin_s must be >= 0, initial_period_s and max_period_s > 0 (sim s) and "
                             f"period_window >= 1, got {self.margin_s}, {self.initial_period_s}, "
                             f"{self.max_period_s}, {self.period_window}")
        if self.timeout_s <= 0 or self.alive_timeout_s <= 0 or self.startup_timeout_s < 0:
            raise ValueError(f"sync timeout_s and alive_timeout_s must be > 0 and startup_timeout_s >= 0 (wall s), "
                             f"got {self.timeout_s}, {self.alive_timeout_s}, {self.startup_timeout_s}")


class Lockstep:
    """Newest stamp per sync topic, and the blocking rule of the simulator's loop (thread-safe)."""

    def __init__(self, params: LockstepParams, wall=time.monotonic,
                 connected: Callable[[str], bool] = lambda topic: False) -> None:
        """connected(topic): whether a publisher of the topic is connected now (default: never known)."""
        params.validate()
        self.p = params
        self.wall = wall
        self.connected = connected
        self.cv = threading.Condition()
        self.stamp: dict[str, float | None] = {t: None for t in params.topics}
        self.active: dict[str, bool] = {t: True for t in params.topics}
        self.intervals: dict[str, deque] = {t: deque(maxlen=params.period_window) for t in params.topics}
        self.waited: dict[str, float] = {t: 0.0 for t in params.topics}   # wall s spent waiting on each topic

    @property
    def enabled(self) -> bool:
        return bool(self.p.topics)

    def heard(self, topic: str, stamp: float) -> None:
        """A message of `topic` stamped `stamp` (sim s) arrived; a dropped topic rejoins."""
        with self.cv:
            old = self.stamp[topic]
            if old is not None and stamp > old:
                self.intervals[topic].append(min(stamp - old, self.p.max_period_s))
            self.stamp[topic] = stamp if old is None else max(old, stamp)
            if not self.active[topic]:
                log.info("lockstep: %s publishes again (stamp %.2f s); back in the sync", topic, stamp)
                self.active[topic] = True
            self.cv.notify_all()

    def anchor(self, sim_time: float) -> None:
        """Count every topic as heard at sim_time (s): the start, once its nodes are up. Before the
        anchor an unheard topic does not block (nothing may be listening yet)."""
        with self.cv:
            for t, s in self.stamp.items():
                self.stamp[t] = sim_time if s is None else max(s, sim_time)
                self.active[t] = True

    def period(self, topic: str) -> float:
        """The longest recent stamp interval of a topic (sim s): when its next output is due."""
        iv = self.intervals[topic]
        return max(iv) if iv else self.p.initial_period_s

    def blocking(self, t_next: float) -> list[str]:
        """Active topics whose newest stamp + period + margin is before t_next (sim s): the step must wait."""
        return [t for t, s in self.stamp.items() if self.active[t] and s is not None
                and s + self.period(t) + self.p.margin_s < t_next - 1e-9]

    def _patience(self, topic: str) -> float:
        """Wall s to wait for a late topic before dropping it: longer while its publisher is connected."""
        return max(self.p.alive_timeout_s, self.p.timeout_s) if self.connected(topic) else self.p.timeout_s

    def wait_for(self, t_next: float, stop=lambda: False) -> list[str]:
        """Block until every active topic allows stepping to t_next (sim s); a topic silent for its patience
        (_patience) is dropped. Returns the topics dropped by this call (for the caller to report)."""
        dropped: list[str] = []
        with self.cv:
            t0 = start = self.wall()
            while not stop():
                late = self.blocking(t_next)
                if not late:
                    break
                expired = [t for t in late if self.wall() - t0 >= self._patience(t)]
                for t in expired:
                    self.active[t] = False
                    dropped.append(t)
                if expired:
                    continue
                self.cv.wait(timeout=0.1)
                self.waited[late[0]] += self.wall() - start
                start = self.wall()
        for t in dropped:
            log.warning("lockstep: %s not heard in time for step %.2f s for %.1f s of wall time; the simulator goes on "
                        "without it until it publishes again", t, t_next, self._patience(t))
        return dropped
