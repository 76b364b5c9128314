#include <ctime>

#include "lava_forecast/io/gis_vectors.hpp"
#include "gdal_session.hpp"
#include "qgis_styles.hpp"
#include "vector_writer.hpp"

namespace lava {
namespace {

/// The table QGIS reads and writes layer styles in (its column names and types, as QGIS creates it).
void writeStyles(GDALDataset& ds, const std::vector<gis::FeatureLayer>& layers, const std::string& path) {
  const auto fail = [&] { throw InputError("cannot write the styles of '" + path + "': " + gdal::QuietErrors::message()); };
  OGRLayer* t = ds.CreateLayer("layer_styles", nullptr, wkbNone, nullptr);
  if (!t) fail();
  const std::pair<const char*, OGRFieldType> columns[] = {
      {"f_table_catalog", OFTString}, {"f_table_schema", OFTString}, {"f_table_name", OFTString},
      {"f_geometry_column", OFTString}, {"styleName", OFTString}, {"styleQML", OFTString}, {"styleSLD", OFTString},
      {"useAsDefault", OFTInteger}, {"description", OFTString}, {"owner", OFTString}, {"ui", OFTString},
      {"update_time", OFTDateTime}};
  for (const auto& [name, type] : columns) {
    OGRFieldDefn def(name, type);
    if (std::string(name) == "useAsDefault") def.SetSubType(OFSTBoolean);
    if (t->CreateField(&def) != OGRERR_NONE) fail();
  }
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  for (const gis::FeatureLayer& l : layers) {
    const gis::LayerStyle s = gis::layerStyle(l.name);
    if (s.qml.empty()) continue;
    OGRFeature f(t->GetLayerDefn());
    f.SetField("f_table_catalog", "");
    f.SetField("f_table_schema", "");
    f.SetField("f_table_name", l.name.c_str());
    f.SetField("f_geometry_column", "geom");
    f.SetField("styleName", s.name.c_str());
    f.SetField("styleQML", s.qml.c_str());
    f.SetField("styleSLD", s.sld.c_str());
    f.SetField("useAsDefault", 1);
    f.SetField("description", "lava_forecast's default style");
    f.SetField("owner", "");
    f.SetField("ui", "");
    f.SetField("update_time", utc.tm_year + 1900, utc.tm_mon + 1, utc.tm_mday, utc.tm_hour, utc.tm_min,
               static_cast<float>(utc.tm_sec), 100);
    if (t->CreateFeature(&f) != OGRERR_NONE) fail();
  }
}

}  // namespace

bool geoPackageAvailable() { return gdal::driver("GPKG") != nullptr; }

void writeGeoPackage(const std::string& path, const ForecastVectors& v) {
  gdal::QuietErrors errors;
  const auto fail = [&](const std::string& why) { throw InputError("cannot write GeoPackage '" + path + "': " + why); };
  GDALDriver* drv = gdal::driver("GPKG");
  if (!drv) fail("this GDAL build has no GPKG driver");
  std::unique_ptr<OGRSpatialReference> srs;
  try {
    srs = gdal::spatialRef(v.grid.crs);
  } catch (const InputError& e) {
    fail(e.what());
  }
  const std::vector<gis::FeatureLayer> layers = gis::featureLayers(v);
  VSIUnlink(path.c_str());  // GPKG's Create refuses an existing file
  gdal::DatasetPtr ds(drv->Create(path.c_str(), 0, 0, 0, GDT_Unknown, nullptr));
  if (!ds) fail(gdal::QuietErrors::message());
  ds->StartTransaction();  // one commit: SQLite writes a transaction per feature otherwise
  gis::LayerTarget target;
  target.srs = srs.get();
  for (const gis::FeatureLayer& l : layers) gis::writeLayer(*ds, l, target, path);
  writeStyles(*ds, layers, path);
  if (ds->CommitTransaction() != OGRERR_NONE) fail(gdal::QuietErrors::message());
  ds.reset();
  if (gdal::QuietErrors::failed()) fail(gdal::QuietErrors::message());
}

}  // namespace lava
