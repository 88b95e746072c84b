// Tests of the cost-map bundle reader on GeoTIFFs written here with GDAL.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include "dem_global_planner/costmap_bundle.h"

using dem_global_planner::Cell;
using dem_global_planner::CostmapBundle;
using dem_global_planner::loadCostmapBundle;

namespace
{
const char* kAeqd = "+proj=aeqd +lat_0=47.487 +lon_0=-52.8629 +x_0=0 +y_0=0 +datum=WGS84 +units=m +no_defs";

struct TiffSpec
{
  int rows = 4;
  int cols = 6;
  double gt[6] = { -3.0, 1.0, 0.0, 2.0, 0.0, -1.0 };  // xmin, res, 0, ymax, 0, -res
  std::vector<std::string> descriptions = { "elevation_m", "slope_deg", "cost" };
  std::string crs = kAeqd;
  double cost_nodata = std::numeric_limits<double>::quiet_NaN();  // NaN = no nodata value set
  std::string radius_tag;                                         // GeoTIFF tag radius_m; empty = none
};

// The band described "cost", else the last one (the bundle's order for bands without descriptions).
std::size_t costBandOf(const TiffSpec& spec)
{
  for (std::size_t b = 0; b < spec.descriptions.size(); ++b)
    if (spec.descriptions[b] == "cost")
      return b;
  return spec.descriptions.size() - 1;
}

class BundleTest : public ::testing::Test
{
protected:
  void SetUp() override
  {
    char tmpl[] = "/tmp/test_costmap_bundle_XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    GDALAllRegister();
  }
  void TearDown() override { std::system(("rm -rf '" + dir_ + "'").c_str()); }

  // Band b (0-based) holds 100*b + row*cols + col; cost is (row*cols + col)/100, NaN at (0, 0); a band
  // "filled" is 1 where (row*cols + col) % 5 == 0.
  std::string write(const TiffSpec& spec, const std::string& name = "costmap.tif")
  {
    const std::string path = dir_ + "/" + name;
    GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
    GDALDataset* ds = drv->Create(path.c_str(), spec.cols, spec.rows, static_cast<int>(spec.descriptions.size()),
                                  GDT_Float32, nullptr);
    double gt[6];
    std::copy(spec.gt, spec.gt + 6, gt);
    ds->SetGeoTransform(gt);
    if (!spec.crs.empty())
    {
      OGRSpatialReference srs;
      srs.importFromProj4(spec.crs.c_str());
      ds->SetSpatialRef(&srs);
    }
    if (!spec.radius_tag.empty())
      ds->SetMetadataItem("radius_m", spec.radius_tag.c_str());
    const std::size_t cost_band = costBandOf(spec);
    for (std::size_t b = 0; b < spec.descriptions.size(); ++b)
    {
      const bool is_filled = spec.descriptions[b] == "filled";
      std::vector<float> v(spec.rows * spec.cols);
      for (int i = 0; i < spec.rows * spec.cols; ++i)
        v[i] = b == cost_band ? i / 100.0f : is_filled ? (i % 5 == 0 ? 1.0f : 0.0f) : 100.0f * b + i;
      if (b == cost_band)
        v[0] = std::numeric_limits<float>::quiet_NaN();
      GDALRasterBand* band = ds->GetRasterBand(static_cast<int>(b) + 1);
      band->SetDescription(spec.descriptions[b].c_str());
      if (b == cost_band && !std::isnan(spec.cost_nodata))
      {
        band->SetNoDataValue(spec.cost_nodata);
        v[1] = static_cast<float>(spec.cost_nodata);
      }
      EXPECT_EQ(band->RasterIO(GF_Write, 0, 0, spec.cols, spec.rows, v.data(), spec.cols, spec.rows, GDT_Float32, 0, 0),
                CE_None);
    }
    GDALClose(ds);
    return path;
  }

  void expectError(const std::string& path, const std::string& fragment)
  {
    try
    {
      loadCostmapBundle(path);
      FAIL() << "expected std::runtime_error containing \"" << fragment << "\"";
    }
    catch (const std::runtime_error& e)
    {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  }

  std::string dir_;
};
}  // namespace

TEST_F(BundleTest, ReadsBandsAndGeoreference)
{
  write(TiffSpec());
  const CostmapBundle b = loadCostmapBundle(dir_);
  EXPECT_EQ(b.tif_path, dir_ + "/costmap.tif");
  EXPECT_EQ(b.rows, 4);
  EXPECT_EQ(b.cols, 6);
  EXPECT_DOUBLE_EQ(b.resolution_m, 1.0);
  EXPECT_DOUBLE_EQ(b.xmin, -3.0);
  EXPECT_DOUBLE_EQ(b.ymax, 2.0);
  EXPECT_DOUBLE_EQ(b.xmax(), 3.0);
  EXPECT_DOUBLE_EQ(b.ymin(), -2.0);
  ASSERT_EQ(b.cost.size(), 24u);
  EXPECT_TRUE(std::isnan(b.cost[0]));
  EXPECT_FLOAT_EQ(b.cost[23], 0.23f);
  ASSERT_EQ(b.elevation_m.size(), 24u);
  EXPECT_FLOAT_EQ(b.elevation_m[5], 5.0f);
  ASSERT_EQ(b.slope_deg.size(), 24u);
  EXPECT_FLOAT_EQ(b.slope_deg[5], 105.0f);
  EXPECT_NEAR(b.center_lat_deg, 47.487, 1e-9);
  EXPECT_NEAR(b.center_lon_deg, -52.8629, 1e-9);
  EXPECT_NE(b.crs_proj4.find("+proj=aeqd"), std::string::npos) << b.crs_proj4;
}

TEST_F(BundleTest, ReadsTheFilledBandAndTheRegionRadius)
{
  TiffSpec spec;  // a version 2 bundle: four bands, the radius tag
  spec.descriptions = { "elevation_m", "slope_deg", "cost", "filled" };
  spec.radius_tag = "1.6";
  write(spec);
  const CostmapBundle b = loadCostmapBundle(dir_);
  EXPECT_FLOAT_EQ(b.cost[23], 0.23f);
  ASSERT_EQ(b.filled.size(), 24u);
  for (int i = 0; i < 24; ++i)
    EXPECT_EQ(b.filled[i], i % 5 == 0 ? 1 : 0) << i;
  EXPECT_TRUE(b.isFilled(Cell{ 1, 4 }));  // index 10
  EXPECT_FALSE(b.isFilled(Cell{ 1, 3 }));
  EXPECT_DOUBLE_EQ(b.radius_m, 1.6);
  EXPECT_TRUE(b.insideRegion(Cell{ 1, 3 }));   // centre (0.5, 0.5)
  EXPECT_TRUE(b.insideRegion(Cell{ 0, 2 }));   // centre (-0.5, 1.5): 1.58 m
  EXPECT_FALSE(b.insideRegion(Cell{ 0, 1 }));  // centre (-1.5, 1.5): 2.12 m
}

TEST_F(BundleTest, OlderBundlesWithoutFilledBandOrRadiusStillLoad)
{
  write(TiffSpec());  // version 1: three bands, no tag
  const CostmapBundle b = loadCostmapBundle(dir_);
  EXPECT_TRUE(b.filled.empty());
  EXPECT_FALSE(b.isFilled(Cell{ 0, 0 }));
  EXPECT_DOUBLE_EQ(b.radius_m, 2.0);  // the circle inscribed in x [-3, 3], y [-2, 2]
  EXPECT_TRUE(b.insideRegion(Cell{ 1, 3 }));
  EXPECT_FALSE(b.insideRegion(Cell{ 0, 0 }));  // centre (-2.5, 1.5)
}

TEST_F(BundleTest, CellLookupFollowsNorthUpRasterOrder)
{
  write(TiffSpec());
  const CostmapBundle b = loadCostmapBundle(dir_);
  // Row 0 is the northern strip y in (1, 2]; col 0 the western strip x in [-3, -2).
  EXPECT_EQ(b.cellAt(-2.5, 1.5), (Cell{ 0, 0 }));
  EXPECT_EQ(b.cellAt(2.9, -1.9), (Cell{ 3, 5 }));
  EXPECT_EQ(b.cellAt(0.1, 0.1), (Cell{ 1, 3 }));
  EXPECT_FALSE(b.cellAt(3.1, 0.0).has_value());
  EXPECT_FALSE(b.cellAt(0.0, -2.1).has_value());
  double x = 0, y = 0;
  b.cellCentre(Cell{ 3, 5 }, x, y);
  EXPECT_DOUBLE_EQ(x, 2.5);
  EXPECT_DOUBLE_EQ(y, -1.5);
}

TEST_F(BundleTest, NodataBecomesNaNAndFileNameIsAccepted)
{
  TiffSpec spec;
  spec.cost_nodata = -9999.0;
  const std::string path = write(spec, "other.tif");
  const CostmapBundle b = loadCostmapBundle(path);
  EXPECT_TRUE(std::isnan(b.cost[1]));
  EXPECT_FLOAT_EQ(b.cost[2], 0.02f);
}

TEST_F(BundleTest, FindsCostBandByDescriptionOrFallsBackToBandThree)
{
  TiffSpec spec;
  spec.descriptions = { "slope_deg", "cost" };
  write(spec);
  EXPECT_FLOAT_EQ(loadCostmapBundle(dir_).cost[7], 0.07f);
  spec.descriptions = { "", "", "" };
  write(spec);
  const CostmapBundle b = loadCostmapBundle(dir_);
  EXPECT_FLOAT_EQ(b.cost[7], 0.07f);
  EXPECT_TRUE(b.elevation_m.empty());
}

TEST_F(BundleTest, ClearErrors)
{
  expectError(dir_, "holds no costmap.tif");
  expectError(dir_ + "/nothing.tif", "not found");

  TiffSpec rotated;
  rotated.gt[2] = 0.1;
  write(rotated);
  expectError(dir_, "rotated");

  TiffSpec non_square;
  non_square.gt[5] = -2.0;
  write(non_square);
  expectError(dir_, "non-square pixels");

  TiffSpec south_up;
  south_up.gt[5] = 1.0;
  write(south_up);
  expectError(dir_, "not north-up");

  TiffSpec geographic;
  geographic.crs = "+proj=longlat +datum=WGS84 +no_defs";
  write(geographic);
  expectError(dir_, "not in a metric projected CRS");

  TiffSpec no_crs;
  no_crs.crs = "";
  write(no_crs);
  expectError(dir_, "has no CRS");

  TiffSpec two_bands;
  two_bands.descriptions = { "elevation_m", "slope_deg" };
  write(two_bands);
  expectError(dir_, "no band described \"cost\"");
}
