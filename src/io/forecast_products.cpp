#include "lava_forecast/io/forecast_products.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "lava_forecast/core/types.hpp"
#include "lava_forecast/io/gdal_raster.hpp"

namespace lava {

namespace fs = std::filesystem;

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
}  // namespace

std::vector<std::string> writeForecastProducts(const std::string& dir_name, const ForecastProducts& p) {
  const fs::path dir(dir_name);
  std::vector<std::string> written;
  const auto layers = [&](const NamedLayers& named) {
    for (const auto& [name, grid] : named) {
      const std::string file = std::string(name) + ".tif";
      replaceFile(dir, file, [&](const std::string& path) { writeGeoTiff(path, *grid); });
      written.push_back(file);
    }
  };
  layers(p.fields->layers());
  if (p.ensemble) layers(p.ensemble->fields.layers());
  replaceFile(dir, "forecast.png",
              [&](const std::string& path) { writeMapPng(path, *p.terrain, *p.fields, p.vents, p.map); });
  written.push_back("forecast.png");
  if (p.ensemble) {
    MapImageOptions map = p.map;
    if (!p.probability_title.empty()) map.title = p.probability_title;
    replaceFile(dir, "inundation_probability.png", [&](const std::string& path) {
      writeProbabilityPng(path, *p.terrain, p.ensemble->fields, p.vents, map);
    });
    written.push_back("inundation_probability.png");
  }
  replaceFile(dir, "summary.json", [&](const std::string& path) {
    std::ofstream out(path, std::ios::binary);
    out << p.summary_json;
    out.close();
    if (!out) throw InputError("cannot write '" + path + "': " + std::strerror(errno));
  });
  written.push_back("summary.json");
  return written;
}

}  // namespace lava
