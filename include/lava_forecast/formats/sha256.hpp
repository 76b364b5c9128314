// SHA-256 (FIPS 180-4) for the provenance of forecast products: which DEM a forecast ran on. Self-contained, so
// that the formats build without OpenSSL or GDAL.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace lava {

class Sha256 {
 public:
  Sha256();
  void update(const void* data, std::size_t size);
  /// The digest as 64 lower-case hex digits; the object is spent afterwards.
  std::string hex();

 private:
  void block(const std::uint8_t* p);
  std::uint32_t h_[8];
  std::uint8_t buf_[64];
  std::size_t used_ = 0;
  std::uint64_t bytes_ = 0;
};

/// SHA-256 of a file's bytes as hex; empty when the file cannot be read.
std::string sha256File(const std::string& path);

}  // namespace lava
