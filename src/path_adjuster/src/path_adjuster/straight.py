"""The baseline's reference: a straight path from the start to the goal, sampled every `spacing` metres."""
from __future__ import annotations

import math
from typing import List, Sequence, Tuple


def straight_path(start: Sequence[float], goal: Sequence[float], spacing: float) -> List[Tuple[float, float]]:
    """Points from start to goal (both included) no more than spacing apart (m)."""
    if not (math.isfinite(spacing) and spacing > 0):
        raise ValueError(f"straight_path spacing must be > 0 m, got {spacing}")
    (x0, y0), (x1, y1) = (float(start[0]), float(start[1])), (float(goal[0]), float(goal[1]))
    if not all(math.isfinite(v) for v in (x0, y0, x1, y1)):
        raise ValueError(f"straight_path needs finite start and goal, got {start} -> {goal}")
    n = max(1, math.ceil(math.hypot(x1 - x0, y1 - y0) / spacing))
    return [(x0 + (x1 - x0) * i / n, y0 + (y1 - y0) * i / n) for i in range(n + 1)]
