"""WGS84 <-> map georeference of a mission (ROS-free).

The map frame of a cost-map bundle is its CRS: azimuthal equidistant centred on the region (x east, y north,
metres; dem_global_planner/region.py aeqd_proj4). With a bundle the conversion is the bundle's own
(dem_global_planner.bundle.Bundle.wgs84_to_map / map_to_wgs84). Without one (procedural simulator terrains,
a map_server map), an origin (lat, lon) given as parameters places map (0, 0) there with the same projection.
"""
from __future__ import annotations

import logging
from pathlib import Path
from typing import Optional, Tuple

from pyproj import Transformer

LOG = logging.getLogger(__name__)


def aeqd_proj4(lat0: float, lon0: float) -> str:
    """The bundles' local frame (dem_global_planner Region.aeqd_proj4) centred on (lat0, lon0)."""
    return (f"+proj=aeqd +lat_0={float(lat0)!r} +lon_0={float(lon0)!r} "
            "+x_0=0 +y_0=0 +datum=WGS84 +units=m +no_defs")


class Georef:
    """map metres <-> WGS84 degrees through one projected CRS."""

    def __init__(self, crs: str, source: str):
        self.crs = crs
        self.source = source    # what the georeference came from, for logs and the track files
        self._to_wgs84 = Transformer.from_crs(crs, "EPSG:4326", always_xy=True)
        self._from_wgs84 = Transformer.from_crs("EPSG:4326", crs, always_xy=True)

    @classmethod
    def from_origin(cls, lat0: float, lon0: float) -> "Georef":
        if not (-90.0 <= lat0 <= 90.0 and -180.0 <= lon0 <= 180.0):
            raise ValueError(f"origin lat {lat0}, lon {lon0} is not a WGS84 position (degrees)")
        return cls(aeqd_proj4(lat0, lon0), f"origin lat {lat0}, lon {lon0} (azimuthal equidistant)")

    @classmethod
    def from_bundle(cls, directory: str | Path) -> "Georef":
        """The CRS of a cost-map bundle, read by dem_global_planner's own loader (DemError if it is not one)."""
        from dem_global_planner.bundle import load_bundle

        b = load_bundle(directory)
        return cls(b.crs, f"bundle {Path(directory).absolute()}")

    def to_map(self, lat: float, lon: float) -> Tuple[float, float]:
        x, y = self._from_wgs84.transform(lon, lat)
        return float(x), float(y)

    def to_wgs84(self, x: float, y: float) -> Tuple[float, float]:
        lon, lat = self._to_wgs84.transform(x, y)
        return float(lat), float(lon)


def make_georef(bundle: str, origin_lat: Optional[float], origin_lon: Optional[float]) -> Optional[Georef]:
    """The bundle's georeference when a bundle is given, else the origin's when both are given, else None."""
    if bundle:
        if origin_lat is not None or origin_lon is not None:
            LOG.warning("both a bundle and an origin lat/lon are set: the bundle's georeference is used")
        return Georef.from_bundle(bundle)
    if origin_lat is not None and origin_lon is not None:
        return Georef.from_origin(origin_lat, origin_lon)
    if (origin_lat is None) != (origin_lon is None):
        raise ValueError("set both ~origin_lat and ~origin_lon (degrees), or neither")
    return None
