#include "lava_forecast/io/dem_provenance.hpp"

#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>

#include <cpl_conv.h>

#include "lava_forecast/formats/sha256.hpp"
#include "gdal_session.hpp"

namespace lava {

int epsgCode(const std::string& crs) {
  gdal::QuietErrors errors;
  std::unique_ptr<OGRSpatialReference> srs;
  try {
    srs = gdal::spatialRef(crs);
  } catch (const InputError&) {
    return 0;
  }
  if (!srs) return 0;
  // The CRS's own code only: a projected CRS without one is not its base geographic CRS.
  const char* name = srs->GetAuthorityName(nullptr);
  const char* code_text = srs->GetAuthorityCode(nullptr);
  if (name && code_text && EQUAL(name, "EPSG")) return std::atoi(code_text);
  // A WKT without authority nodes (an ESRI .prj, some GeoTIFF keys): ask PROJ for the one EPSG CRS it matches.
  int matches = 0;
  int* confidence = nullptr;
  OGRSpatialReferenceH* found = srs->FindMatches(nullptr, &matches, &confidence);
  int code = 0;
  if (found && matches > 0 && confidence[0] >= 90) {
    OGRSpatialReference* best = OGRSpatialReference::FromHandle(found[0]);
    const char* best_name = best->GetAuthorityName(nullptr);
    const char* c = best->GetAuthorityCode(nullptr);
    if (best_name && c && EQUAL(best_name, "EPSG")) code = std::atoi(c);
  }
  OSRFreeSRSArray(found);
  CPLFree(confidence);
  return code;
}

std::string crsWkt(const std::string& crs) {
  gdal::QuietErrors errors;
  std::unique_ptr<OGRSpatialReference> srs;
  try {
    srs = gdal::spatialRef(crs);
  } catch (const InputError&) {
    return "";
  }
  if (!srs) return "";
  const char* options[] = {"FORMAT=WKT2_2019", nullptr};
  char* wkt = nullptr;
  if (srs->exportToWkt(&wkt, options) != OGRERR_NONE || !wkt) {
    CPLFree(wkt);
    return "";
  }
  std::string out(wkt);
  CPLFree(wkt);
  return out;
}

namespace {

/// sha256File, remembered while the file keeps its size and time: the node names the same DEM file in every
/// forecast, and a DEM of gigabytes should be read once, not once per forecast.
std::string fileChecksum(const std::string& path) {
  struct Known {
    std::uintmax_t size;
    std::filesystem::file_time_type time;
    std::string sha256;
  };
  static std::mutex mutex;
  static std::map<std::string, Known> known;
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  const auto time = std::filesystem::last_write_time(path, ec);
  if (ec) return "";
  {
    std::lock_guard<std::mutex> lk(mutex);
    const auto it = known.find(path);
    if (it != known.end() && it->second.size == size && it->second.time == time) return it->second.sha256;
  }
  std::string h = sha256File(path);
  std::lock_guard<std::mutex> lk(mutex);
  known[path] = {size, time, h};
  return h;
}

}  // namespace

void describeDem(const Terrain& terrain, const std::string& dem_file, Provenance& p) {
  p.grid = terrain.geometry();
  p.grid.crs.clear();  // said once, in dem_crs_wkt
  p.dem_file = dem_file;
  p.dem_file_sha256 = dem_file.empty() ? "" : fileChecksum(dem_file);
  p.terrain_sha256 = terrainSha256(terrain.elevation());
  p.dem_epsg = epsgCode(terrain.geometry().crs);
  p.dem_crs_wkt = crsWkt(terrain.geometry().crs);
}

}  // namespace lava
