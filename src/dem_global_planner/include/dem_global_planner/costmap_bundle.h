// Reader of the cost-map bundle written by preprocess_dem (ROS-free, GDAL C++ API).
//
// Bundle = DIR/costmap.tif: GeoTIFF, float32 bands described "elevation_m", "slope_deg", "cost" and, since
// bundle version 2, "filled" (1 = elevation interpolated over DEM voids; absent in older bundles), in the
// local azimuthal-equidistant CRS centred on the region (x east, y north, metres = the `map` frame), a
// north-up geotransform (xmin, res, 0, ymax, 0, -res) with square pixels; cost in [0, 1], non-finite (or
// the band's nodata value) = not traversable. The GeoTIFF tag radius_m (metres) gives the region circle
// centred on the map origin; without it the circle inscribed in the raster is assumed. DIR/costmap.yaml
// (the sidecar) is not needed here.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "dem_global_planner/astar.h"

namespace dem_global_planner
{
struct CostmapBundle
{
  std::string tif_path;            ///< the GeoTIFF that was read
  int rows = 0;                    ///< raster rows (row 0 = north)
  int cols = 0;                    ///< raster columns (col 0 = west)
  double resolution_m = 0.0;       ///< cell side, metres
  double xmin = 0.0;               ///< west edge of the raster, map metres
  double ymax = 0.0;               ///< north edge of the raster, map metres
  std::vector<float> cost;         ///< rows*cols, raster order; NaN = not traversable
  std::vector<float> elevation_m;  ///< rows*cols elevation, metres; empty when the band is absent
  std::vector<float> slope_deg;    ///< rows*cols slope, degrees; empty when the band is absent
  std::vector<uint8_t> filled;     ///< rows*cols, 1 = elevation interpolated over DEM voids; empty when absent
  double radius_m = 0.0;           ///< region circle radius around the map origin, metres
  std::string crs_proj4;           ///< the CRS as a PROJ string
  double center_lat_deg;           ///< region centre latitude from the CRS, degrees (NaN if unknown)
  double center_lon_deg;           ///< region centre longitude from the CRS, degrees (NaN if unknown)

  double xmax() const { return xmin + cols * resolution_m; }  ///< east edge, map metres
  double ymin() const { return ymax - rows * resolution_m; }  ///< south edge, map metres
  CostGrid grid() const { return CostGrid{ cost.data(), rows, cols }; }
  /// The cell holding map point (x, y) metres; nullopt outside the raster.
  std::optional<Cell> cellAt(double x, double y) const;
  /// Map coordinates (x, y) of a cell centre, metres.
  void cellCentre(Cell c, double& x, double& y) const;
  /// True when the cell centre lies in the region circle (where the DEM was read); outside it is unknown.
  bool insideRegion(Cell c) const;
  /// True when the cell was interpolated over a DEM void.
  bool isFilled(Cell c) const { return !filled.empty() && filled[static_cast<std::size_t>(c.row) * cols + c.col]; }
};

/// Reads DIR/costmap.tif (or the .tif itself when `path` names a file). Throws std::runtime_error naming
/// the file and the problem: missing or unreadable file, no cost band, rotated or non-square pixels,
/// south-up rows, a geographic (degree) CRS.
CostmapBundle loadCostmapBundle(const std::string& path);

}  // namespace dem_global_planner
