// lava_forecast/TerrainMap from arbitrary bytes through ROS deserialisation, then what the node does with it:
// the elevation checks, its CRS and vertical datum against the map's (any crs string is parsed), patch or
// replacement of the current map, and the active vent kept on the new map.
#include <cstddef>
#include <cstdint>

#include <lava_forecast/TerrainMap.h>

#include "fuzz_contract.hpp"
#include "lava_forecast/core/scene.hpp"
#include "lava_forecast/core/terrain_update.hpp"
#include "lava_forecast/io/map_georef.hpp"
#include "ros_conversions.hpp"
#include "ros_msg_world.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const lava::Terrain world = lava_fuzz::fuzzWorld();
  lava_forecast::TerrainMap m;
  // Fields in msg/TerrainMap.msg order; elevation is the only numeric array.
  const auto bounded = [](ros::serialization::IStream& s) {
    std_msgs::Header h;
    nav_msgs::MapMetaData info;
    std::uint32_t n = 0;
    ros::serialization::deserialize(s, h);
    ros::serialization::deserialize(s, info);
    ros::serialization::deserialize(s, n);
    return n <= s.getLength() / sizeof(float);
  };
  if (!lava_fuzz::deserialize(data, size, m, bounded)) return 0;
  return lava_fuzz::expectInputErrorOnly([&] {
    lava::TerrainCrsOptions crs_options;  // the world names no CRS: maps without one are taken as in it
    crs_options.assume_dem_crs = true;
    crs_options.vertical_datum = "NAVD88";
    const lava::PlacedMap placed =
        lava::placeMap(lava::rosconv::incomingMapFromMsg(m), world.geometry(), crs_options);
    const lava::TerrainUpdate u = lava::terrainAfter(world, placed.grid, placed.role);
    lava::Scene s;
    s.vents = {{"crater", {160.0, 160.0}, lava::RateSchedule::constant(1.0)}};
    lava::validateVents(s, *u.terrain);
  });
}
