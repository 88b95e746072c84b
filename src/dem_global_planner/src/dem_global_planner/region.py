"""Region of interest of the paper (section III.A.1) and the local metric frame centred on it."""
from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import DemError

# Paper's metres per degree of latitude, m_phi (section III.A.1).
M_PER_DEG = 111320.0

# Paper's default region: St. John's, NL.
DEFAULT_CENTER_LAT = 47.4870
DEFAULT_CENTER_LON = -52.8629
DEFAULT_RADIUS_M = 1000.0


@dataclass(frozen=True)
class RegionLimits:
    """Geographic limits of the ROI in degrees (WGS84)."""

    lat_min: float
    lat_max: float
    lon_min: float
    lon_max: float


@dataclass(frozen=True)
class Region:
    """A circular region: centre in degrees (WGS84), radius in metres."""

    center_lat: float
    center_lon: float
    radius_m: float

    def __post_init__(self) -> None:
        if not -90.0 < self.center_lat < 90.0:
            raise DemError(f"centre latitude {self.center_lat} is outside (-90, 90) degrees")
        if not -180.0 <= self.center_lon <= 180.0:
            raise DemError(f"centre longitude {self.center_lon} is outside [-180, 180] degrees")
        if not (math.isfinite(self.radius_m) and self.radius_m > 0.0):
            raise DemError(f"radius must be a positive number of metres, got {self.radius_m}")

    def limits(self) -> RegionLimits:
        """The paper's limits: d_phi = r / m_phi, d_lambda = r / (m_phi cos phi_c) (section III.A.1)."""
        d_lat = self.radius_m / M_PER_DEG
        d_lon = self.radius_m / (M_PER_DEG * math.cos(math.radians(self.center_lat)))
        return RegionLimits(self.center_lat - d_lat, self.center_lat + d_lat,
                            self.center_lon - d_lon, self.center_lon + d_lon)

    def aeqd_proj4(self) -> str:
        """PROJ string of the local frame: azimuthal equidistant centred on the region (x east, y north, m)."""
        return (f"+proj=aeqd +lat_0={self.center_lat!r} +lon_0={self.center_lon!r} "
                "+x_0=0 +y_0=0 +datum=WGS84 +units=m +no_defs")


def parse_lat_lon(text: str) -> tuple[float, float]:
    """Parse 'LAT,LON' in degrees; raises ValueError with a clear message."""
    parts = text.split(",")
    if len(parts) != 2:
        raise ValueError(f"expected LAT,LON in degrees (e.g. 47.4870,-52.8629), got {text!r}")
    try:
        lat, lon = float(parts[0]), float(parts[1])
    except ValueError:
        raise ValueError(f"expected LAT,LON as two numbers in degrees, got {text!r}") from None
    if not (-90.0 < lat < 90.0 and -180.0 <= lon <= 180.0):
        raise ValueError(f"LAT,LON {text!r} out of range (lat in (-90, 90), lon in [-180, 180])")
    return lat, lon
