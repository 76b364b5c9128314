// What the io layer's GDAL callers share: driver registration, GDAL's error state turned into our messages, and
// datasets closed by RAII. Private to src/io.
#pragma once

#include <memory>
#include <mutex>
#include <string>

#include <cpl_error.h>
#include <gdal_priv.h>

namespace lava::gdal {

inline void ensureRegistered() {
  static std::once_flag once;
  std::call_once(once, [] { GDALAllRegister(); });
}

/// Silences GDAL's stderr printing while we call it (its message goes into our InputError instead) and
/// starts from a clean error state. GDAL's handler stack and last error are per thread.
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

}  // namespace lava::gdal
