#include "lava_forecast/io/gdal_raster.hpp"

#include <cmath>
#include <limits>
#include <memory>
#include <utility>

#include <cpl_string.h>
#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include "gdal_session.hpp"
#include "lava_forecast/core/types.hpp"

namespace lava {
namespace {

using gdal::DatasetPtr;
using GdalErrors = gdal::QuietErrors;

[[noreturn]] void fail(const std::string& what, const std::string& path, const std::string& why) {
  throw InputError(what + " '" + path + "': " + why);
}

}  // namespace

Grid<double> readRaster(const std::string& path, std::string* elevation_unit) {
  gdal::ensureRegistered();
  GdalErrors errors;
  const char* what = "cannot read raster";
  // VERBOSE_ERROR: a file no driver recognises says so, instead of failing without a message.
  DatasetPtr ds(GDALDataset::FromHandle(GDALOpenEx(
      path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY | GDAL_OF_VERBOSE_ERROR, nullptr, nullptr, nullptr)));
  if (!ds) fail(what, path, GdalErrors::message());
  if (ds->GetRasterCount() < 1) fail(what, path, "the file holds no raster band");

  double gt[6];
  if (ds->GetGeoTransform(gt) != CE_None) fail(what, path, "no georeferencing (geotransform)");
  if (gt[2] != 0.0 || gt[4] != 0.0) fail(what, path, "rotated rasters are not supported (geotransform rotation terms are non-zero)");
  if (!(gt[1] > 0.0)) fail(what, path, "columns must run west to east (geotransform pixel width must be positive)");
  if (gt[5] == 0.0 || !std::isfinite(gt[5])) fail(what, path, "the geotransform pixel height is zero");
  const bool south_up = gt[5] > 0.0;

  RasterGeometry geo;
  geo.cols = ds->GetRasterXSize();
  geo.rows = ds->GetRasterYSize();
  geo.dx = gt[1];
  geo.dy = std::abs(gt[5]);
  geo.x_min = gt[0];
  geo.y_max = south_up ? gt[3] + geo.rows * geo.dy : gt[3];
  const char* wkt = ds->GetProjectionRef();
  geo.crs = wkt ? wkt : "";
  if (geo.cols <= 0 || geo.rows <= 0) fail(what, path, "the raster is empty");

  GDALRasterBand* band = ds->GetRasterBand(1);
  if (elevation_unit) {
    const char* unit = band->GetUnitType();
    *elevation_unit = unit ? unit : "";
  }
  Grid<double> g(geo, 0.0);
  if (band->RasterIO(GF_Read, 0, 0, geo.cols, geo.rows, g.data.data(), geo.cols, geo.rows, GDT_Float64, 0, 0,
                     nullptr) != CE_None)
    fail(what, path, GdalErrors::message());

  const double nan = std::numeric_limits<double>::quiet_NaN();
  // The mask band covers nodata values, alpha and per-dataset masks alike; the explicit nodata comparison
  // below only matters to drivers whose mask disagrees with their nodata value.
  if (!(band->GetMaskFlags() & GMF_ALL_VALID)) {
    std::vector<GByte> mask(geo.size());
    GDALRasterBand* mb = band->GetMaskBand();
    if (!mb || mb->RasterIO(GF_Read, 0, 0, geo.cols, geo.rows, mask.data(), geo.cols, geo.rows, GDT_Byte, 0, 0,
                            nullptr) != CE_None)
      fail(what, path, "cannot read the nodata mask: " + GdalErrors::message());
    for (std::size_t i = 0; i < mask.size(); ++i)
      if (mask[i] == 0) g.data[i] = nan;
  }
  int has_nodata = 0;
  const double nodata = band->GetNoDataValue(&has_nodata);
  int has_scale = 0, has_offset = 0;
  double scale = band->GetScale(&has_scale), offset = band->GetOffset(&has_offset);
  if (!has_scale) scale = 1.0;
  if (!has_offset) offset = 0.0;
  for (double& v : g.data) {
    if ((has_nodata && v == nodata) || !std::isfinite(v))
      v = nan;
    else
      v = v * scale + offset;
  }

  if (south_up) {
    for (int r = 0; r < geo.rows / 2; ++r)
      for (int c = 0; c < geo.cols; ++c) std::swap(g.at(c, r), g.at(c, geo.rows - 1 - r));
  }
  return g;
}

Terrain loadTerrain(const std::string& path) { return Terrain(readRaster(path)); }

void writeGeoTiff(const std::string& path, const Grid<float>& g) {
  gdal::ensureRegistered();
  GdalErrors errors;
  const char* what = "cannot write GeoTIFF";
  const RasterGeometry& geo = g.geo;
  if (geo.cols <= 0 || geo.rows <= 0 || g.data.size() != geo.size())
    fail(what, path, "the grid is empty or its data does not match its size");

  // Parsed before creating the file so that a bad CRS leaves nothing behind.
  OGRSpatialReference srs;
  if (!geo.crs.empty()) {
    if (srs.SetFromUserInput(geo.crs.c_str(), OGRSpatialReference::SET_FROM_USER_INPUT_LIMITATIONS_get()) !=
        OGRERR_NONE)
      fail(what, path, "invalid CRS '" + geo.crs.substr(0, 80) + "': " + GdalErrors::message());
    srs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  }

  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  if (!drv) fail(what, path, "this GDAL has no GTiff driver");
  CPLStringList opts;
  opts.SetNameValue("COMPRESS", "DEFLATE");
  opts.SetNameValue("PREDICTOR", "3");  // floating-point predictor: smooth fields compress much better
  opts.SetNameValue("TILED", "YES");
  opts.SetNameValue("BIGTIFF", "IF_SAFER");
  DatasetPtr ds(drv->Create(path.c_str(), geo.cols, geo.rows, 1, GDT_Float32, opts.List()));
  if (!ds) fail(what, path, GdalErrors::message());

  double gt[6] = {geo.x_min, geo.dx, 0.0, geo.y_max, 0.0, -geo.dy};
  if (ds->SetGeoTransform(gt) != CE_None) fail(what, path, GdalErrors::message());
  if (!geo.crs.empty() && ds->SetSpatialRef(&srs) != CE_None) fail(what, path, GdalErrors::message());
  GDALRasterBand* band = ds->GetRasterBand(1);
  if (band->SetNoDataValue(std::numeric_limits<double>::quiet_NaN()) != CE_None)
    fail(what, path, GdalErrors::message());
  if (band->RasterIO(GF_Write, 0, 0, geo.cols, geo.rows, const_cast<float*>(g.data.data()), geo.cols, geo.rows,
                     GDT_Float32, 0, 0, nullptr) != CE_None)
    fail(what, path, GdalErrors::message());
  // Compression and the final write happen on close; GDAL 3.6's GDALClose reports only via the error state.
  ds.reset();
  if (GdalErrors::failed()) fail(what, path, GdalErrors::message());
}

}  // namespace lava
