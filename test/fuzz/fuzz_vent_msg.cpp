// lava_forecast/VentObservation from arbitrary bytes through ROS deserialisation, then the node's checks: the
// conversion, then the nowcast's inputs (the observation itself, the vent on the map; frame_id taken as the map
// frame: tf lookups are not fuzzed; a geographic position is refused, the world naming no CRS).
#include <cstddef>
#include <cstdint>
#include <memory>

#include <lava_forecast/VentObservation.h>

#include "fuzz_contract.hpp"
#include "lava_forecast/driver/nowcaster.hpp"
#include "ros_conversions.hpp"
#include "ros_msg_world.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const auto world = std::make_shared<const lava::Terrain>(lava_fuzz::fuzzWorld());
  lava_forecast::VentObservation m;
  if (!lava_fuzz::deserialize(data, size, m, [](ros::serialization::IStream&) { return true; })) return 0;  // no arrays
  return lava_fuzz::expectInputErrorOnly([&] {
    lava::Scene settings;
    settings.duration = 600.0;
    lava::NowcastInputs inputs(world, settings);
    lava::NowcastEvent e;
    inputs.observe(lava::rosconv::ventFromMsg(m, tf2::Transform::getIdentity(), 0.0), &e);
  });
}
