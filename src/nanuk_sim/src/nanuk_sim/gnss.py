"""GNSS degradations of the simulated receiver (ROS-free): outages and multipath, and the named presets.

The receiver of nanuk_sim.odometry.Gnss gives a fix at every slot of its rate. On top of it:
  - Outages (no fix at all: canopy, a cutting, a bridge). Scheduled by distance driven (the vehicle's true
    path length: canopy is a place), `outage_first_m` then every `outage_every_m`, each `outage_length_s`
    of sim time long; or by time, `outage_first_s` then every `outage_every_s`, each `outage_length_s`;
    plus random outages, a Poisson process of `random_outage_rate_per_h` per hour of sim time, each of a
    length uniform in [random_outage_min_s, random_outage_max_s]. Overlapping outages merge.
  - Multipath (a reflected signal: the receiver reports a fix with its usual accuracy, but biased): a
    Poisson process of `multipath_rate_per_h` per hour of sim time; each episode adds a constant bias of
    `multipath_bias_m` in a uniformly random direction to every fix for a duration uniform in
    [multipath_min_s, multipath_max_s]. The receiver does not know: its fix says the usual sigma. The
    localiser's Mahalanobis gate (nanuk_sim.odometry.Localiser) is what rejects such fixes.
During an outage the receiver's own error process still advances (the fix is computed and discarded), so
the odometry's noise draws are the same with and without outages: a run with outages differs from the same
seed without them only by the missing fixes.

Everything is drawn from the trial seed, in seed-sequence streams of its own (outages, multipath), never
from the odometry / GNSS noise stream: with every rate and schedule at 0 (the default) no draw is made and
the fix stream is exactly what it was before these existed.

Presets (`~gnss/preset`, GnssParams.preset): named sets of GnssParams and LocaliserParams values
(GNSS_PRESETS). A preset value replaces a field only where the field still has its dataclass default, so an
explicit parameter beside the preset wins.
"""
from __future__ import annotations

import dataclasses
import logging
import math

import numpy as np

LOG = logging.getLogger(__name__)

OUTAGE_STREAM = 0x0D1      # seed-sequence streams (odometry.ODOMETRY_STREAM is 0x0D0)
MULTIPATH_STREAM = 0x0D2
HOUR = 3600.0

# The outage model of long missions (issue 20): canopy or a cutting every 300 m of route, the first 100 m in,
# 60 s without a fix each (48 m at 0.8 m/s); besides, 4 random outages per hour of 5-30 s; multipath 12
# episodes per hour, 4 m of bias for 2-8 s each; the localiser gates fixes at chi-square 2 dof 13.8
# (99.9 %), allowing for a 3 % odometry scale error over what it dead-reckoned since its last fix, and
# takes the fix again after 15 s of rejecting every one.
GNSS_PRESETS: dict[str, dict[str, dict[str, float]]] = {
    "outage": {
        "gnss": dict(outage_first_m=100.0, outage_every_m=300.0, outage_length_s=60.0,
                     random_outage_rate_per_h=4.0, random_outage_min_s=5.0, random_outage_max_s=30.0,
                     multipath_rate_per_h=12.0, multipath_bias_m=4.0, multipath_min_s=2.0, multipath_max_s=8.0),
        "localiser": dict(gate_chi2=13.8, gate_scale_std=0.03, gate_max_rejected_s=15.0),
    },
}


def apply_preset(name: str, gnss, localiser) -> tuple:
    """(gnss, localiser) params with preset `name`'s values where a field has its default; '' = unchanged."""
    if not name:
        return gnss, localiser
    if name not in GNSS_PRESETS:
        raise ValueError(f"gnss/preset must be '' (none) or one of {sorted(GNSS_PRESETS)}, got {name!r}")
    out = []
    for params, values in ((gnss, GNSS_PRESETS[name]["gnss"]), (localiser, GNSS_PRESETS[name]["localiser"])):
        defaults = {f.name: f.default for f in dataclasses.fields(params)}
        changes = {k: v for k, v in values.items() if getattr(params, k) == defaults[k]}
        out.append(dataclasses.replace(params, **changes))
    return tuple(out)


def outage_model(gnss) -> str:
    """One line stating the outage and multipath model of these GnssParams (for logs and reports)."""
    p = gnss
    parts = []
    if p.outage_every_m > 0:
        parts.append(f"{p.outage_length_s:g} s every {p.outage_every_m:g} m from {p.outage_first_m:g} m")
    if p.outage_every_s > 0:
        parts.append(f"{p.outage_length_s:g} s every {p.outage_every_s:g} s from {p.outage_first_s:g} s")
    if p.random_outage_rate_per_h > 0:
        parts.append(f"random {p.random_outage_rate_per_h:g}/h of {p.random_outage_min_s:g}-{p.random_outage_max_s:g} s")
    if p.multipath_rate_per_h > 0:
        parts.append(f"multipath {p.multipath_rate_per_h:g}/h, {p.multipath_bias_m:g} m for "
                     f"{p.multipath_min_s:g}-{p.multipath_max_s:g} s")
    return "; ".join(parts) if parts else "no outages, no multipath"


class Degradations:
    """Outage and multipath state of one trial, advanced with the fix slots (monotonic sim time)."""

    def __init__(self, p, seed: int, t0: float) -> None:
        self.p = p
        self.t0 = t0
        self.outage_rng = np.random.default_rng([int(seed), OUTAGE_STREAM])
        self.multipath_rng = np.random.default_rng([int(seed), MULTIPATH_STREAM])
        self.outage_until = -math.inf       # sim time the current outage ends (s)
        self.next_distance_outage = p.outage_first_m if p.outage_every_m > 0 else math.inf   # m driven
        self.next_time_outage = t0 + p.outage_first_s if p.outage_every_s > 0 else math.inf  # s
        self.next_random_outage = self._after(self.outage_rng, t0, p.random_outage_rate_per_h)
        self.next_multipath = self._after(self.multipath_rng, t0, p.multipath_rate_per_h)
        self.multipath_until = -math.inf
        self.bias = (0.0, 0.0)              # current multipath bias (m, map)
        self.outages: list[tuple[float, float]] = []     # (start, end) sim s of every outage begun
        self.episodes: list[tuple[float, float]] = []    # (start, end) sim s of every multipath episode begun

    @staticmethod
    def _after(rng: np.random.Generator, t: float, rate_per_h: float) -> float:
        return t + float(rng.exponential(HOUR / rate_per_h)) if rate_per_h > 0 else math.inf

    def _start_outage(self, t: float, length: float) -> None:
        if t < self.outage_until:              # overlapping: extend
            self.outage_until = max(self.outage_until, t + length)
            self.outages[-1] = (self.outages[-1][0], self.outage_until)
        else:
            self.outage_until = t + length
            self.outages.append((t, self.outage_until))

    def step(self, t: float, distance_m: float) -> None:
        """Advance to the fix slot at sim time t (s), the vehicle having driven distance_m (m) since the start."""
        p = self.p
        while distance_m >= self.next_distance_outage:
            self._start_outage(t, p.outage_length_s)
            self.next_distance_outage += p.outage_every_m
        while t >= self.next_time_outage:
            self._start_outage(self.next_time_outage, p.outage_length_s)
            self.next_time_outage += p.outage_every_s
        while t >= self.next_random_outage:
            length = float(self.outage_rng.uniform(p.random_outage_min_s, p.random_outage_max_s))
            self._start_outage(self.next_random_outage, length)
            self.next_random_outage = self._after(self.outage_rng, self.next_random_outage, p.random_outage_rate_per_h)
        while t >= self.next_multipath:
            length = float(self.multipath_rng.uniform(p.multipath_min_s, p.multipath_max_s))
            angle = float(self.multipath_rng.uniform(-math.pi, math.pi))
            self.bias = (p.multipath_bias_m * math.cos(angle), p.multipath_bias_m * math.sin(angle))
            self.multipath_until = self.next_multipath + length
            self.episodes.append((self.next_multipath, self.multipath_until))
            self.next_multipath = self._after(self.multipath_rng, self.next_multipath, p.multipath_rate_per_h)
        self.t = t

    def in_outage(self, t: float) -> bool:
        return t < self.outage_until

    def multipath(self, t: float) -> tuple[float, float]:
        """The multipath bias (m, map) of a fix at t: zero outside an episode."""
        return self.bias if t < self.multipath_until else (0.0, 0.0)


class Wgs84:
    """map x, y (m) -> WGS84 latitude, longitude (deg) through the map frame's CRS (nanuk_sim.geotiff)."""

    def __init__(self, crs: str) -> None:
        from pyproj import Transformer   # imported here: the simulator's core runs without it
        self.crs = crs
        self.tf = Transformer.from_crs(crs, "EPSG:4326", always_xy=True)

    def __call__(self, x: float, y: float) -> tuple[float, float]:
        lon, lat = self.tf.transform(x, y)
        return float(lat), float(lon)
