// Nowcast checkpoints from arbitrary bytes (~load_state reads any file a user names). The first byte picks how
// the rest is read: even, as a whole file through readCheckpoint (magic, version, length, checksum); odd, as the
// payload behind a checksum that matches, through decodeCheckpointPayload, since random bytes almost never pass
// the checksum. A snapshot that decodes goes on to the product's next check, Nowcaster::restore over its own DEM.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <string_view>

#include "fuzz_contract.hpp"
#include "lava_forecast/driver/checkpoint.hpp"
#include "lava_forecast/driver/nowcaster.hpp"

namespace {

/// Settings of a small CPU nowcast, thermal where the snapshot's lava is: the restore builds a driver of them.
lava::Scene settings(const lava::NowcastSnapshot& snapshot) {
  lava::Scene s;
  s.thermal.enabled = !snapshot.driver.particles.T.empty();
  s.duration = 60.0;
  s.solver.backend = lava::Backend::Cpu;
  s.solver.threads = 1;
  return s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string_view rest(reinterpret_cast<const char*>(data) + 1, size - 1);
  return lava_fuzz::expectInputErrorOnly([&] {
    lava::NowcastSnapshot s;
    if (data[0] & 1) {
      s = lava::decodeCheckpointPayload(rest, "fuzz input");
    } else {
      static const std::string path = "/tmp/lava_fuzz_checkpoint_" + std::to_string(::getpid()) + ".bin";
      if (std::FILE* f = std::fopen(path.c_str(), "wb")) {
        std::fwrite(rest.data(), 1, rest.size(), f);
        std::fclose(f);
      }
      s = lava::readCheckpoint(path);
    }
    // The snapshot's own DEM stands for the node's (Terrain checks it as it checks any map), so that restore's
    // checks of the driver's state are reached, not only its "another DEM".
    auto terrain = std::make_shared<const lava::Terrain>(s.terrain);
    lava::Nowcaster n(terrain, settings(s));
    n.restore(s);
  });
}
