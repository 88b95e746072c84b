"""Planar polylines (ROS-free): arc lengths, projection of points onto a path, signed cross-track error.

The one implementation of path geometry for the controller (path_adjuster), the simulator's terrain
sources (nanuk_sim) and the evaluation's metrics (nanuk_evaluation).

Conventions (REP-103): x forward / east, y left / north, angles in radians, counter-clockwise positive.
The signed cross-track error e_y is positive when the path lies to the LEFT of the robot (measured
against the path's direction), so a positive e_y asks for a positive (left) turn. For the paper's
straight path along y = 0 heading +x, e_y = -y.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

import numpy as np

REPEAT_TOLERANCE_M = 1e-9   # consecutive points closer than this (m) are one point


def segment_lengths(points: np.ndarray) -> np.ndarray:
    """Lengths (m) of the n - 1 segments of an [n, 2] polyline."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    return np.hypot(*np.diff(p, axis=0).T)


def arc_lengths(points: np.ndarray) -> np.ndarray:
    """Arc length (m) of each vertex of an [n, 2] polyline from its first vertex (0 first)."""
    return np.concatenate([[0.0], np.cumsum(segment_lengths(points))])


def drop_repeated_points(points: np.ndarray) -> np.ndarray:
    """The [n, 2] polyline without consecutive points closer than REPEAT_TOLERANCE_M (the first is kept)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    return p[np.concatenate([[True], segment_lengths(p) > REPEAT_TOLERANCE_M])] if len(p) else p


@dataclass(frozen=True)
class Projection:
    """Where a point projects onto a polyline."""

    cross_track: float   # signed cross-track error e_y, positive = path to the robot's left (m)
    distance: float      # unsigned distance from the point to the path (m)
    progress: float      # along-track arc length of the projected point from the path start (m)
    segment: int         # index of the segment holding the projected point
    point: Tuple[float, float]      # the projected (nearest) point on the path (m)
    tangent: Tuple[float, float]    # unit direction of the path at the projected point


class Polyline:
    """An ordered 2-D path of at least one point; consecutive duplicate points are dropped."""

    def __init__(self, points: Sequence[Sequence[float]]):
        pts = np.asarray(points, dtype=float).reshape(-1, 2) if len(points) else np.zeros((0, 2))
        if pts.shape[0] == 0:
            raise ValueError("Polyline needs at least one point; got an empty path")
        if not np.all(np.isfinite(pts)):
            raise ValueError("Polyline points must be finite; the path holds NaN or inf coordinates")
        self.points = drop_repeated_points(pts)
        self._seg = np.diff(self.points, axis=0)
        self._seg_len = segment_lengths(self.points)
        self._cum = np.concatenate([[0.0], np.cumsum(self._seg_len)])
        # summed over the points as given, repeated ones included: numpy's pairwise sum groups the terms
        # by position, so this is the same float as the length of the raw path (the metrics' figure)
        self._length = float(np.sum(segment_lengths(pts)))

    @property
    def length(self) -> float:
        """Total arc length (m): the sum of the segment lengths."""
        return self._length

    @property
    def end(self) -> Tuple[float, float]:
        """The last point of the path (the goal) (m)."""
        return float(self.points[-1, 0]), float(self.points[-1, 1])

    @property
    def segment_count(self) -> int:
        return len(self._seg)

    def point_at(self, s: float) -> Tuple[float, float]:
        """The point at arc length s, clamped to [0, length] (m)."""
        if self.segment_count == 0:
            return self.end
        s = min(max(s, 0.0), self.length)
        i = int(np.clip(np.searchsorted(self._cum, s, side="right") - 1, 0, self.segment_count - 1))
        t = (s - self._cum[i]) / self._seg_len[i]
        p = self.points[i] + t * self._seg[i]
        return float(p[0]), float(p[1])

    def project(self, x: float, y: float, s_min: Optional[float] = None,
                s_max: Optional[float] = None) -> Projection:
        """Nearest point of the path to (x, y), over all segments, projection clamped to each segment.

        s_min / s_max (m) restrict the search to the segments overlapping that arc-length window
        (the tracker uses it so a path that folds back does not steal the projection); when the
        window holds no segment the whole path is searched.
        """
        p = np.array([x, y], dtype=float)
        if self.segment_count == 0:
            q = self.points[0]
            d = float(np.linalg.norm(p - q))
            # a one-point path has no direction: no cross-track error, only the heading term acts
            return Projection(0.0, d, 0.0, 0, (float(q[0]), float(q[1])), (1.0, 0.0))
        a = self.points[:-1]
        rel = p - a
        t = np.clip(np.einsum("ij,ij->i", rel, self._seg) / self._seg_len ** 2, 0.0, 1.0)
        nearest = a + t[:, None] * self._seg
        dist = np.linalg.norm(p - nearest, axis=1)
        candidates = self._window(s_min, s_max)
        i = int(candidates[np.argmin(dist[candidates])])
        return self._make_projection(p, i, float(t[i]), nearest[i], float(dist[i]))

    def project_points(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Many points at once: the distance (m) of each [k, 2] point to the nearest segment, and the arc
        length (m from the first vertex) of that nearest point; the first nearest segment wins a tie."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        if self.segment_count == 0:
            return np.hypot(*(pts - self.points[0]).T), np.zeros(len(pts))
        len2 = np.maximum(self._seg_len ** 2, 1e-18)
        best = np.full(len(pts), np.inf)
        arc = np.zeros(len(pts))
        for i in range(self.segment_count):   # loop over segments (few), vectorised over points (many)
            a, ab = self.points[i], self._seg[i]
            u = np.clip(((pts - a) @ ab) / len2[i], 0.0, 1.0)
            d = np.hypot(*(pts - (a + u[:, None] * ab)).T)
            closer = d < best
            best = np.where(closer, d, best)
            arc = np.where(closer, self._cum[i] + u * self._seg_len[i], arc)
        return best, arc

    def distances(self, points: np.ndarray) -> np.ndarray:
        """Distance (m) of each [k, 2] point to the nearest segment."""
        return self.project_points(points)[0]

    def _window(self, s_min: Optional[float], s_max: Optional[float]) -> np.ndarray:
        lo = -math.inf if s_min is None else s_min
        hi = math.inf if s_max is None else s_max
        idx = np.nonzero((self._cum[1:] >= lo) & (self._cum[:-1] <= hi))[0]
        return idx if idx.size else np.arange(self.segment_count)

    def _make_projection(self, p: np.ndarray, i: int, t: float, q: np.ndarray,
                         dist: float) -> Projection:
        tangent = self._seg[i] / self._seg_len[i]
        direction = self._corner_direction(i, t, tangent)
        rel = p - q
        cross = direction[0] * rel[1] - direction[1] * rel[0]   # > 0: robot left of the path
        sign = -1.0 if cross > 0 else 1.0
        e_y = 0.0 if dist == 0.0 else sign * dist
        progress = float(self._cum[i] + t * self._seg_len[i])
        return Projection(e_y, dist, progress, i, (float(q[0]), float(q[1])),
                          (float(tangent[0]), float(tangent[1])))

    def _corner_direction(self, i: int, t: float, tangent: np.ndarray) -> np.ndarray:
        """Direction used for the side test: at an inner vertex, the bisector of both segments.

        A point whose nearest path point is a vertex lies in the corner's wedge, where the side
        relative to either segment alone can be wrong; the mean direction of the two segments
        gives the side of the path as a whole.
        """
        if t >= 1.0 and i + 1 < self.segment_count:
            other = self._seg[i + 1] / self._seg_len[i + 1]
        elif t <= 0.0 and i > 0:
            other = self._seg[i - 1] / self._seg_len[i - 1]
        else:
            return tangent
        bisector = tangent + other
        norm = float(np.linalg.norm(bisector))
        return tangent if norm < 1e-9 else bisector / norm
