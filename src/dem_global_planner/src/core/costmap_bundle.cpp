#include "dem_global_planner/costmap_bundle.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <sys/stat.h>

#include <cpl_conv.h>
#include <cpl_error.h>
#include <gdal_priv.h>
#include <ogr_spatialref.h>

namespace dem_global_planner
{
namespace
{
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

[[noreturn]] void fail(const std::string& file, const std::string& problem)
{
  throw std::runtime_error("cost-map bundle " + file + ": " + problem);
}

bool isDirectory(const std::string& path)
{
  struct stat st;
  return stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

bool exists(const std::string& path)
{
  struct stat st;
  return stat(path.c_str(), &st) == 0;
}

struct DatasetCloser
{
  void operator()(GDALDataset* d) const { GDALClose(d); }
};
using DatasetPtr = std::unique_ptr<GDALDataset, DatasetCloser>;

// 1-based band index whose description is `name`, 0 when none.
int findBand(GDALDataset& ds, const std::string& name)
{
  for (int i = 1; i <= ds.GetRasterCount(); ++i)
    if (name == ds.GetRasterBand(i)->GetDescription())
      return i;
  return 0;
}

// Reads band `index` as float32, replacing the band's nodata value by NaN.
std::vector<float> readBand(GDALDataset& ds, int index, const std::string& file)
{
  GDALRasterBand* band = ds.GetRasterBand(index);
  const int cols = ds.GetRasterXSize(), rows = ds.GetRasterYSize();
  std::vector<float> data(static_cast<std::size_t>(rows) * cols);
  if (band->RasterIO(GF_Read, 0, 0, cols, rows, data.data(), cols, rows, GDT_Float32, 0, 0) != CE_None)
    fail(file, std::string("reading band ") + std::to_string(index) + " failed: " + CPLGetLastErrorMsg());
  int has_nodata = 0;
  const double nodata = band->GetNoDataValue(&has_nodata);
  if (has_nodata && std::isfinite(nodata))
  {
    const float nd = static_cast<float>(nodata);
    for (float& v : data)
      if (v == nd)
        v = std::numeric_limits<float>::quiet_NaN();
  }
  return data;
}

// Region radius from the tag radius_m written by preprocess_dem; else the circle inscribed in the raster.
double regionRadius(GDALDataset& ds, const CostmapBundle& b)
{
  const char* tag = ds.GetMetadataItem("radius_m");
  if (tag != nullptr)
  {
    char* end = nullptr;
    const double r = std::strtod(tag, &end);
    if (end != tag && std::isfinite(r) && r > 0.0)
      return r;
  }
  return std::min(std::min(-b.xmin, b.xmax()), std::min(-b.ymin(), b.ymax));
}

void readGeoreference(GDALDataset& ds, const std::string& file, CostmapBundle& b)
{
  double gt[6];
  if (ds.GetGeoTransform(gt) != CE_None)
    fail(file, "has no geotransform; write it with a north-up transform (xmin, res, 0, ymax, 0, -res)");
  if (gt[2] != 0.0 || gt[4] != 0.0)
    fail(file, "has a rotated geotransform (terms " + std::to_string(gt[2]) + ", " + std::to_string(gt[4]) +
                   "); the planner needs a north-up raster");
  if (!(gt[1] > 0.0) || !(gt[5] < 0.0))
    fail(file, "is not north-up (pixel width " + std::to_string(gt[1]) + ", height " + std::to_string(gt[5]) +
                   "); expected width > 0 and height < 0");
  if (std::abs(gt[1] + gt[5]) > 1e-9 * gt[1])
    fail(file, "has non-square pixels (" + std::to_string(gt[1]) + " x " + std::to_string(-gt[5]) +
                   " m); resample to square cells");
  b.resolution_m = gt[1];
  b.xmin = gt[0];
  b.ymax = gt[3];

  const OGRSpatialReference* srs = ds.GetSpatialRef();
  if (srs == nullptr)
    fail(file, "has no CRS; expected the local azimuthal equidistant CRS of the region");
  if (!srs->IsProjected() || std::abs(srs->GetLinearUnits() - 1.0) > 1e-12)
    fail(file,
         "is not in a metric projected CRS (x, y in metres); preprocess_dem writes the region's "
         "azimuthal equidistant CRS");
  char* proj4 = nullptr;
  if (srs->exportToProj4(&proj4) == OGRERR_NONE && proj4 != nullptr)
    b.crs_proj4 = proj4;
  CPLFree(proj4);
  OGRErr err = OGRERR_NONE;
  b.center_lat_deg = srs->GetProjParm(SRS_PP_LATITUDE_OF_CENTER, kNaN, &err);
  if (err != OGRERR_NONE || std::isnan(b.center_lat_deg))
    b.center_lat_deg = srs->GetProjParm(SRS_PP_LATITUDE_OF_ORIGIN, kNaN);
  b.center_lon_deg = srs->GetProjParm(SRS_PP_LONGITUDE_OF_CENTER, kNaN, &err);
  if (err != OGRERR_NONE || std::isnan(b.center_lon_deg))
    b.center_lon_deg = srs->GetProjParm(SRS_PP_CENTRAL_MERIDIAN, kNaN);
}
}  // namespace

std::optional<Cell> CostmapBundle::cellAt(double x, double y) const
{
  const double c = std::floor((x - xmin) / resolution_m);
  const double r = std::floor((ymax - y) / resolution_m);
  if (!(c >= 0 && c < cols && r >= 0 && r < rows))
    return std::nullopt;
  return Cell{ static_cast<int>(r), static_cast<int>(c) };
}

void CostmapBundle::cellCentre(Cell c, double& x, double& y) const
{
  x = xmin + (c.col + 0.5) * resolution_m;
  y = ymax - (c.row + 0.5) * resolution_m;
}

bool CostmapBundle::insideRegion(Cell c) const
{
  double x, y;
  cellCentre(c, x, y);
  return std::hypot(x, y) <= radius_m;
}

CostmapBundle loadCostmapBundle(const std::string& path)
{
  const std::string file = isDirectory(path) ? path + "/costmap.tif" : path;
  if (!exists(file))
    fail(file, isDirectory(path) ? "not found: the directory holds no costmap.tif (make one with "
                                   "preprocess_dem --out DIR)"
                                 : "not found: give the bundle directory written by preprocess_dem");
  GDALAllRegister();
  DatasetPtr ds(static_cast<GDALDataset*>(
      GDALOpenEx(file.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, nullptr, nullptr, nullptr)));
  if (!ds)
    fail(file, std::string("GDAL cannot open it as a raster: ") + CPLGetLastErrorMsg());

  CostmapBundle b;
  b.tif_path = file;
  b.rows = ds->GetRasterYSize();
  b.cols = ds->GetRasterXSize();
  readGeoreference(*ds, file, b);

  int cost_band = findBand(*ds, "cost");
  if (cost_band == 0 && ds->GetRasterCount() >= 3)
    cost_band = 3;  // bands without descriptions: the bundle's order elevation_m, slope_deg, cost
  if (cost_band == 0)
    fail(file, "has no band described \"cost\" and fewer than 3 bands (" + std::to_string(ds->GetRasterCount()) +
                   "); expected bands elevation_m, slope_deg, cost");
  b.cost = readBand(*ds, cost_band, file);
  if (const int e = findBand(*ds, "elevation_m"))
    b.elevation_m = readBand(*ds, e, file);
  if (const int s = findBand(*ds, "slope_deg"))
    b.slope_deg = readBand(*ds, s, file);
  if (const int f = findBand(*ds, "filled"))
  {
    const std::vector<float> filled = readBand(*ds, f, file);
    b.filled.resize(filled.size());
    for (std::size_t i = 0; i < filled.size(); ++i)
      b.filled[i] = std::isfinite(filled[i]) && filled[i] != 0.0f;
  }
  b.radius_m = regionRadius(*ds, b);
  for (float v : b.cost)
    if (std::isfinite(v) && v < 0.0f)
      fail(file, "cost band holds a negative value (" + std::to_string(v) + "); costs must be in [0, 1]");
  return b;
}

}  // namespace dem_global_planner
