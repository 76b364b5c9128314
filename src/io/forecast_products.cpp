#include "lava_forecast/io/forecast_products.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>

#include "lava_forecast/core/log.hpp"
#include "lava_forecast/core/types.hpp"
#include "lava_forecast/driver/flow_footprint.hpp"
#include "lava_forecast/formats/summary_json.hpp"
#include "lava_forecast/formats/utc_time.hpp"
#include "lava_forecast/io/cog_raster.hpp"
#include "lava_forecast/io/dem_provenance.hpp"
#include "lava_forecast/io/gdal_raster.hpp"
#include "lava_forecast/io/gis_vectors.hpp"
#include "lava_forecast/io/map_image.hpp"
#include "product_bands.hpp"

#ifndef LAVA_VERSION
#define LAVA_VERSION "unknown"
#endif

namespace lava {

namespace fs = std::filesystem;

std::string packageVersion() { return LAVA_VERSION; }

namespace {

/// Writes `name` in `dir` through `write(path)` at a hidden temporary path, then renames it into place.
template <class Write>
void replaceFile(const fs::path& dir, const std::string& name, Write&& write) {
  const fs::path ext = fs::path(name).extension();
  const fs::path tmp = dir / ("." + fs::path(name).stem().string() + ".tmp" + ext.string());
  write(tmp.string());
  std::error_code ec;
  fs::rename(tmp, dir / name, ec);
  if (ec) throw InputError("cannot write '" + (dir / name).string() + "': " + ec.message());
}

void writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw InputError("cannot write '" + path + "': " + std::strerror(errno));
}

std::string xmlEscaped(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '&') out += "&amp;";
    else if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else out += c;
  }
  return out;
}

class Writer {
 public:
  Writer(const fs::path& dir, const ForecastProducts& p) : dir_(dir), p_(p) {}

  void skip(const std::string& file, const std::string& why) {
    report.skipped.push_back(file + ": " + why);
    logMessage(LogLevel::Warn, "forecast products: " + file + " skipped: " + why);
  }

  void layers(const NamedLayers& named) {
    const ProductTimes times{p_.start_unix, p_.horizon, p_.threshold};
    const bool cog = cogDriverAvailable();
    if (!cog && !warned_cog_) {
      warned_cog_ = true;
      logMessage(LogLevel::Warn, "forecast products: this GDAL build has no COG driver: the layers are plain "
                                 "GeoTIFFs, without overviews or band descriptions");
    }
    for (const auto& [name, grid] : named) {
      const std::string file = std::string(name) + ".tif";
      replaceFile(dir_, file, [&](const std::string& path) {
        if (cog) writeCog(path, *grid, productBand(name, times), productMetadata(name, times, packageVersion()));
        else writeGeoTiff(path, *grid);
      });
      report.written.push_back(file);
    }
  }

  /// A map and its sidecars: the world file, and the CRS that the world file cannot hold.
  void map(const std::string& file, const std::function<MapLayout(const std::string&)>& draw) {
    MapLayout layout;
    replaceFile(dir_, file, [&](const std::string& path) { layout = draw(path); });
    report.written.push_back(file);
    const std::string stem = fs::path(file).stem().string();
    replaceFile(dir_, stem + ".pgw", [&](const std::string& path) { writeText(path, worldFileText(layout)); });
    report.written.push_back(stem + ".pgw");
    const std::string wkt = crsWkt(p_.terrain->geometry().crs);
    if (wkt.empty()) return skip(file + ".aux.xml", "the DEM has no CRS: the world file places the map, in no CRS");
    replaceFile(dir_, file + ".aux.xml", [&](const std::string& path) {
      writeText(path, "<PAMDataset>\n  <SRS dataAxisToSRSAxisMapping=\"1,2\">" + xmlEscaped(wkt) +
                          "</SRS>\n</PAMDataset>\n");
    });
    report.written.push_back(file + ".aux.xml");
  }

  void vectors(const ForecastVectors& v) {
    if (!geoPackageAvailable()) {
      skip("forecast.gpkg", "this GDAL build has no GPKG driver");
    } else {
      if (v.grid.crs.empty())
        logMessage(LogLevel::Warn, "forecast products: the DEM has no CRS: forecast.gpkg's layers have none either");
      replaceFile(dir_, "forecast.gpkg", [&](const std::string& path) { writeGeoPackage(path, v); });
      report.written.push_back("forecast.gpkg");
    }
    const std::string ext = kmlExtension();
    if (ext.empty()) return skip("forecast.kmz", "this GDAL build has neither the LIBKML nor the KML driver");
    const std::string file = "forecast." + ext;
    if (v.grid.crs.empty()) return skip(file, "the DEM has no CRS, so nothing can be placed in WGS 84");
    replaceFile(dir_, file, [&](const std::string& path) { writeKml(path, v); });
    report.written.push_back(file);
  }

  void summary(const std::string& json) {
    replaceFile(dir_, "summary.json", [&](const std::string& path) { writeText(path, json); });
    report.written.push_back("summary.json");
  }

  ProductReport report;

 private:
  fs::path dir_;
  const ForecastProducts& p_;
  bool warned_cog_ = false;
};

}  // namespace

ProductReport writeForecastProducts(const std::string& dir_name, const ForecastProducts& p) {
  Writer w(fs::path(dir_name), p);
  const std::string when = forecastTimeText(p.start_unix, p.horizon);

  w.layers(p.fields->layers());
  if (p.ensemble) w.layers(p.ensemble->fields.layers());

  MapImageOptions map;
  map.threshold = p.threshold;
  map.horizon = p.horizon;
  map.max_map_pixels = p.max_map_pixels;
  map.title = p.label + ", " + when + ": lava thickness" +
              (p.fields->solidified_thickness.data.empty() ? "" : ", solidified lava") + ", isochrones of arrival";
  w.map("forecast.png",
        [&](const std::string& path) { return writeMapPng(path, *p.terrain, *p.fields, p.vents, map); });
  if (p.ensemble) {
    map.title = p.label + ", " + when + ": probability of inundation (" +
                std::to_string(p.ensemble->draws.size()) + " members), isochrones of median arrival";
    w.map("inundation_probability.png", [&](const std::string& path) {
      return writeProbabilityPng(path, *p.terrain, p.ensemble->fields, p.vents, map);
    });
  }

  ForecastVectors v = forecastVectors(*p.fields, p.ensemble, p.vents, p.threshold, p.start_unix, p.horizon);
  v.grid.crs = p.terrain->geometry().crs;
  w.vectors(v);

  Provenance prov;
  prov.version = packageVersion();
  prov.start_unix = p.start_unix;
  prov.horizon = p.horizon;
  prov.vents = p.vents;
  prov.footprint = footprintAreas(footprintMasks(*p.fields, p.threshold), p.threshold);
  describeDem(*p.terrain, p.dem_file, prov);
  std::string json = summaryJson(*p.summary, p.ensemble, p.resolution, &prov);
  if (!p.summary_head.empty()) json.insert(json.find('{') + 1, "\n" + p.summary_head + ",");
  w.summary(json);
  return w.report;
}

}  // namespace lava
