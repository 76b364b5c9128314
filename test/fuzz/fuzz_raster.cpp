// Any raster format GDAL opens (GeoTIFF first of all), from arbitrary bytes held in GDAL's /vsimem/ file system.
#include <cpl_vsi.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_contract.hpp"
#include "lava_forecast/io/gdal_raster.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = "/vsimem/lava_fuzz.tif";
  VSILFILE* f = VSIFileFromMemBuffer(path.c_str(), const_cast<GByte*>(data), size, FALSE);
  if (f) VSIFCloseL(f);
  const int rc = lava_fuzz::expectInputErrorOnly([&] { lava::loadTerrain(path); });
  VSIUnlink(path.c_str());
  return rc;
}
