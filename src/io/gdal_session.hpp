// Internal to lava_io: what its GDAL/OGR readers and writers share. Drivers registered once, GDAL's messages
// turned into our errors instead of stderr, datasets closed by ownership, and a grid's CRS parsed once.
#pragma once

#include <memory>
#include <mutex>
#include <string>

#include <cpl_error.h>
#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include "lava_forecast/core/types.hpp"

namespace lava::gdal {

inline void ensureRegistered() {
  static std::once_flag once;
  std::call_once(once, [] { GDALAllRegister(); });
}

/// Silences GDAL's stderr printing while alive (its message goes into our InputError) and starts from a clean
/// error state. GDAL's handler stack and last error are per thread.
class QuietErrors {
 public:
  QuietErrors() {
    CPLPushErrorHandler(CPLQuietErrorHandler);
    CPLErrorReset();
  }
  ~QuietErrors() { CPLPopErrorHandler(); }
  QuietErrors(const QuietErrors&) = delete;
  QuietErrors& operator=(const QuietErrors&) = delete;
  static bool failed() { return CPLGetLastErrorType() >= CE_Failure; }
  static std::string message() {
    const char* m = CPLGetLastErrorMsg();
    return m && *m ? m : "unknown GDAL error";
  }
};

struct DatasetCloser {
  void operator()(GDALDataset* ds) const { GDALClose(GDALDataset::ToHandle(ds)); }
};
using DatasetPtr = std::unique_ptr<GDALDataset, DatasetCloser>;

/// The driver named `name` in this GDAL build, or null.
inline GDALDriver* driver(const char* name) {
  ensureRegistered();
  return GetGDALDriverManager()->GetDriverByName(name);
}

/// The CRS of a grid ("" = none: null). Traditional GIS axis order (x = easting or longitude). Throws InputError
/// when the text is not a CRS.
inline std::unique_ptr<OGRSpatialReference> spatialRef(const std::string& crs) {
  if (crs.empty()) return nullptr;
  auto srs = std::make_unique<OGRSpatialReference>();
  if (srs->SetFromUserInput(crs.c_str(), OGRSpatialReference::SET_FROM_USER_INPUT_LIMITATIONS_get()) != OGRERR_NONE)
    throw InputError("invalid CRS '" + crs.substr(0, 80) + "'");
  srs->SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  return srs;
}

/// WGS 84 in longitude, latitude order: the CRS of KML.
inline std::unique_ptr<OGRSpatialReference> wgs84() {
  auto srs = std::make_unique<OGRSpatialReference>();
  srs->SetWellKnownGeogCS("WGS84");
  srs->SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  return srs;
}

}  // namespace lava::gdal
