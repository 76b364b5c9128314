// lava_forecast/VentObservation from arbitrary bytes through ROS deserialisation, then the node's checks: the
// reading itself, then the vent on the map (frame_id taken as the map frame: tf lookups are not fuzzed).
#include <cstddef>
#include <cstdint>

#include <lava_forecast/VentObservation.h>

#include "fuzz_contract.hpp"
#include "lava_forecast/core/scene.hpp"
#include "ros_conversions.hpp"
#include "ros_msg_world.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const lava::Terrain world = lava_fuzz::fuzzWorld();
  lava_forecast::VentObservation m;
  if (!lava_fuzz::deserialize(data, size, m, [](ros::serialization::IStream&) { return true; })) return 0;  // no arrays
  return lava_fuzz::expectInputErrorOnly([&] {
    const lava::rosconv::VentReading v = lava::rosconv::ventFromMsg(m, tf2::Transform::getIdentity());
    if (!v.active) return;
    lava::Scene s;
    s.vents = {{v.id, {v.x, v.y}, lava::RateSchedule::constant(v.rate)}};
    lava::validateVents(s, world);
  });
}
