#include "lava_forecast/io/cog_raster.hpp"

#include <limits>

#include <cpl_string.h>

#include "gdal_session.hpp"

namespace lava {

bool cogDriverAvailable() { return gdal::driver("COG") != nullptr; }

void writeCog(const std::string& path, const Grid<float>& g, const BandInfo& band, const MetadataItems& metadata) {
  gdal::QuietErrors errors;
  const auto fail = [&](const std::string& why) { throw InputError("cannot write COG '" + path + "': " + why); };
  const RasterGeometry& geo = g.geo;
  if (geo.cols <= 0 || geo.rows <= 0 || g.data.size() != geo.size()) fail("the grid is empty or its data does not match its size");
  GDALDriver* cog = gdal::driver("COG");
  GDALDriver* mem = gdal::driver("MEM");
  if (!cog) fail("this GDAL build has no COG driver");
  if (!mem) fail("this GDAL build has no MEM driver");
  std::unique_ptr<OGRSpatialReference> srs;
  try {
    srs = gdal::spatialRef(geo.crs);
  } catch (const InputError& e) {
    fail(e.what());
  }

  // The COG driver only copies: the layer is staged in memory with everything the file should say.
  gdal::DatasetPtr src(mem->Create("", geo.cols, geo.rows, 1, GDT_Float32, nullptr));
  if (!src) fail(gdal::QuietErrors::message());
  double gt[6] = {geo.x_min, geo.dx, 0.0, geo.y_max, 0.0, -geo.dy};
  src->SetGeoTransform(gt);
  if (srs) src->SetSpatialRef(srs.get());
  for (const auto& [k, v] : metadata) src->SetMetadataItem(k.c_str(), v.c_str());
  GDALRasterBand* b = src->GetRasterBand(1);
  b->SetNoDataValue(std::numeric_limits<double>::quiet_NaN());
  b->SetDescription(band.description.c_str());
  b->SetUnitType(band.unit.c_str());
  for (const auto& [k, v] : band.metadata) b->SetMetadataItem(k.c_str(), v.c_str());
  if (b->RasterIO(GF_Write, 0, 0, geo.cols, geo.rows, const_cast<float*>(g.data.data()), geo.cols, geo.rows,
                  GDT_Float32, 0, 0, nullptr) != CE_None)
    fail(gdal::QuietErrors::message());

  CPLStringList opts;
  opts.SetNameValue("COMPRESS", "DEFLATE");
  opts.SetNameValue("PREDICTOR", "YES");  // the floating-point predictor for Float32: smooth fields shrink well
  opts.SetNameValue("BLOCKSIZE", "256");  // a DEM of a few hundred cells a side still gets an overview
  opts.SetNameValue("OVERVIEWS", "IGNORE_EXISTING");
  opts.SetNameValue("RESAMPLING", "AVERAGE");
  opts.SetNameValue("BIGTIFF", "IF_SAFER");
  gdal::DatasetPtr out(cog->CreateCopy(path.c_str(), src.get(), FALSE, opts.List(), nullptr, nullptr));
  if (!out) fail(gdal::QuietErrors::message());
  out.reset();
  if (gdal::QuietErrors::failed()) fail(gdal::QuietErrors::message());
}

}  // namespace lava
