#include "vector_writer.hpp"

#include "gdal_session.hpp"

namespace lava::gis {

void writeLayer(GDALDataset& ds, const FeatureLayer& layer, const LayerTarget& target, const std::string& path) {
  const auto fail = [&](const std::string& why) {
    throw InputError("cannot write layer '" + layer.name + "' of '" + path + "': " + why);
  };
  OGRLayer* out = ds.CreateLayer(layer.name.c_str(), target.srs, layer.type, nullptr);
  if (!out) fail(gdal::QuietErrors::message());
  if (target.kml) {
    // The fields LIBKML and KML turn into a placemark's name and balloon text.
    for (const char* f : {"Name", "Description"}) {
      OGRFieldDefn def(f, OFTString);
      if (out->CreateField(&def) != OGRERR_NONE) fail(gdal::QuietErrors::message());
    }
  }
  for (const FieldDef& f : layer.fields) {
    OGRFieldDefn def(f.name.c_str(), f.type);
    if (out->CreateField(&def) != OGRERR_NONE) fail(gdal::QuietErrors::message());
  }
  for (const Feature& f : layer.features) {
    OGRFeature feature(out->GetLayerDefn());
    if (target.kml) {
      feature.SetField("Name", f.name.c_str());
      feature.SetField("Description", f.description.c_str());
      if (!f.style.empty()) feature.SetStyleString(f.style.c_str());
    }
    for (std::size_t k = 0; k < layer.fields.size(); ++k) {
      const char* name = layer.fields[k].name.c_str();
      const FieldValue& v = f.values[k];
      if (const auto* i = std::get_if<long long>(&v)) feature.SetField(name, static_cast<GIntBig>(*i));
      else if (const auto* d = std::get_if<double>(&v)) feature.SetField(name, *d);
      else if (const auto* s = std::get_if<std::string>(&v)) feature.SetField(name, s->c_str());
      else feature.SetFieldNull(feature.GetFieldIndex(name));
    }
    std::unique_ptr<OGRGeometry> g(f.geometry->clone());
    if (target.to_srs && g->transform(target.to_srs) != OGRERR_NONE) fail("cannot transform a geometry to WGS 84");
    feature.SetGeometryDirectly(g.release());
    if (out->CreateFeature(&feature) != OGRERR_NONE) fail(gdal::QuietErrors::message());
  }
}

}  // namespace lava::gis
