// ESRI ASCII grids (the GDAL-free terrain reader) from arbitrary bytes, through a file as the product reads them.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "fuzz_contract.hpp"
#include "lava_forecast/core/terrain.hpp"
#include "lava_forecast/formats/ascii_grid.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/lava_fuzz_ascii_" + std::to_string(::getpid()) + ".asc";
  if (std::FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
  return lava_fuzz::expectInputErrorOnly([&] {
    lava::Grid<double> g = lava::readAsciiGrid(path);
    lava::Terrain t(std::move(g));  // the terrain's own checks (all nodata, sizes) come next in the product
    (void)t;
  });
}
