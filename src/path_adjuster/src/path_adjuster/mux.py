"""Command mux and freshness watchdog, with explicit time (seconds of whatever clock the caller uses)."""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

from path_adjuster.control import STOP, Command


class Mode(str, enum.Enum):
    """Who commands the vehicle in one step."""

    IDLE = "IDLE"          # no path yet: stopped
    ADJUST = "ADJUST"      # the path adjuster's command
    OVERRIDE = "OVERRIDE"  # the corrector's command passed through
    HOLD = "HOLD"          # just after an override: straight on for rejoin_hold_distance, then ADJUST
    STALE = "STALE"        # an input is stale or missing: stopped
    GOAL = "GOAL"          # goal reached: stopped


class Watchdog:
    """Tracks when each named input last arrived; an input never seen or older than its timeout is stale.

    A clock that moves backwards (simulator reset, bag loop) makes the affected input stale until it
    arrives again: the safe reading of an age that cannot be trusted.
    """

    def __init__(self, timeouts: Dict[str, float]):
        for name, timeout in timeouts.items():
            if not (math.isfinite(timeout) and timeout > 0):
                raise ValueError(f"watchdog timeout of '{name}' must be > 0 s, got {timeout}")
        self.timeouts = dict(timeouts)
        self._last: Dict[str, Optional[float]] = {name: None for name in timeouts}

    def stamp(self, name: str, now: float) -> None:
        if name not in self._last:
            raise KeyError(f"watchdog does not watch '{name}'; watched: {sorted(self._last)}")
        self._last[name] = now

    def age(self, name: str, now: float) -> Optional[float]:
        """Seconds since the input arrived; None if never (or if the clock moved back past it)."""
        last = self._last[name]
        if last is None:
            return None
        if now < last:
            self._last[name] = None
            return None
        return now - last

    def stale(self, now: float) -> List[Tuple[str, Optional[float]]]:
        """(name, age or None) of every stale input, in the order given at construction."""
        out = []
        for name, timeout in self.timeouts.items():
            age = self.age(name, now)
            if age is None or age > timeout:
                out.append((name, age))
        return out


def describe_stale(stale: List[Tuple[str, Optional[float]]]) -> str:
    """One line for a diagnostic: 'odom never received; points 0.73 s old'."""
    parts = [f"{name} never received" if age is None else f"{name} {age:.2f} s old" for name, age in stale]
    return "; ".join(parts)


def sanitize(cmd: Command, max_linear: float, max_angular: float) -> Tuple[Command, bool]:
    """The command clamped to the output limits; (STOP, False) if any component is NaN or inf."""
    if not cmd.is_finite():
        return STOP, False
    lin = max(-max_linear, min(max_linear, cmd.linear))
    ang = max(-max_angular, min(max_angular, cmd.angular))
    return Command(lin, ang), True


@dataclass
class MuxInput:
    """What the mux sees in one step."""

    adjuster: Optional[Command]            # the adjuster's command; None without a path
    goal_reached: bool = False
    override: bool = False                 # latest corrector/override
    corrector: Optional[Command] = None    # latest corrector/cmd_vel; None if none yet
    stale: List[Tuple[str, Optional[float]]] = field(default_factory=list)


def select(inp: MuxInput) -> Tuple[Command, Mode]:
    """Priority: STALE (stop) > IDLE (stop) > GOAL (stop) > OVERRIDE (corrector) > ADJUST (adjuster)."""
    if inp.stale:
        return STOP, Mode.STALE
    if inp.adjuster is None:
        return STOP, Mode.IDLE
    if inp.goal_reached:
        return STOP, Mode.GOAL
    if inp.override:
        if inp.corrector is None:
            return STOP, Mode.STALE
        return inp.corrector, Mode.OVERRIDE
    return inp.adjuster, Mode.ADJUST
