#include <cstdint>
#include <thread>

#include <cpl_vsi.h>

#include "lava_forecast/io/gis_vectors.hpp"
#include "gdal_session.hpp"
#include "vector_writer.hpp"

namespace lava {
namespace {

/// LIBKML writes styles; the older KML driver the geometry and fields only.
GDALDriver* kmlDriver() {
  if (GDALDriver* d = gdal::driver("LIBKML")) return d;
  return gdal::driver("KML");
}

}  // namespace

std::string kmlExtension() { return kmlDriver() ? "kmz" : ""; }

void writeKml(const std::string& path, const ForecastVectors& v) {
  gdal::QuietErrors errors;
  const auto fail = [&](const std::string& why) { throw InputError("cannot write KML '" + path + "': " + why); };
  GDALDriver* drv = kmlDriver();
  if (!drv) fail("this GDAL build has neither the LIBKML nor the KML driver");
  if (v.grid.crs.empty()) fail("the DEM has no CRS, so nothing can be placed in WGS 84");
  std::unique_ptr<OGRSpatialReference> src, wgs84 = gdal::wgs84();
  try {
    src = gdal::spatialRef(v.grid.crs);
  } catch (const InputError& e) {
    fail(e.what());
  }
  std::unique_ptr<OGRCoordinateTransformation> ct(OGRCreateCoordinateTransformation(src.get(), wgs84.get()));
  if (!ct) fail("no transformation from the DEM's CRS to WGS 84: " + gdal::QuietErrors::message());
  const std::vector<gis::FeatureLayer> layers = gis::featureLayers(v);

  // One KML document, a folder per layer; a .kmz zips it as doc.kml. (LIBKML's own KMZ puts each layer in a file
  // of its own behind network links, which ground-control stations do not follow.)
  const bool kmz = path.size() > 4 && path.compare(path.size() - 4, 4, ".kmz") == 0;
  const std::string kml = kmz ? "/vsimem/lava_forecast_" +
                                    std::to_string(std::hash<std::thread::id>()(std::this_thread::get_id())) + ".kml"
                              : path;
  VSIUnlink(kml.c_str());
  gdal::DatasetPtr ds(drv->Create(kml.c_str(), 0, 0, 0, GDT_Unknown, nullptr));
  if (!ds) fail(gdal::QuietErrors::message());
  gis::LayerTarget target;
  target.srs = wgs84.get();
  target.to_srs = ct.get();
  target.kml = true;
  for (const gis::FeatureLayer& l : layers) gis::writeLayer(*ds, l, target, path);
  ds.reset();
  if (gdal::QuietErrors::failed()) fail(gdal::QuietErrors::message());
  if (!kmz) return;

  vsi_l_offset size = 0;
  GByte* text = VSIGetMemFileBuffer(kml.c_str(), &size, FALSE);
  VSIUnlink(path.c_str());
  VSILFILE* zip = text ? VSIFOpenL(("/vsizip/" + path + "/doc.kml").c_str(), "wb") : nullptr;
  const bool ok = zip && VSIFWriteL(text, 1, static_cast<size_t>(size), zip) == size;
  const bool closed = zip && VSIFCloseL(zip) == 0;
  VSIUnlink(kml.c_str());
  if (!ok || !closed) fail("cannot zip the KML: " + gdal::QuietErrors::message());
}

}  // namespace lava
