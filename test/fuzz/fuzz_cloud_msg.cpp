// sensor_msgs/PointCloud2 from arbitrary bytes through ROS deserialisation, then what the node does with it: its
// x, y, z fields decoded (offsets, datatypes, byte order, point and row steps) and moved by a rotating transform,
// gridded onto the map's cells by their medians (core/cloud_grid.hpp) and patched into the map.
#include <cstddef>
#include <cstdint>

#include <sensor_msgs/PointCloud2.h>

#include "fuzz_contract.hpp"
#include "lava_forecast/core/cloud_grid.hpp"
#include "lava_forecast/core/terrain_update.hpp"
#include "ros_conversions.hpp"
#include "ros_msg_world.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const lava::Terrain world = lava_fuzz::fuzzWorld();
  sensor_msgs::PointCloud2 m;
  // Fields in sensor_msgs/PointCloud2.msg order; fields and data are the arrays. A PointField takes 13 bytes at
  // least (an empty name's length, offset, datatype, count).
  const auto bounded = [](ros::serialization::IStream& s) {
    std_msgs::Header h;
    std::uint32_t height = 0, width = 0, n_fields = 0;
    ros::serialization::deserialize(s, h);
    ros::serialization::deserialize(s, height);
    ros::serialization::deserialize(s, width);
    ros::serialization::deserialize(s, n_fields);
    if (n_fields > s.getLength() / 13) return false;
    std::vector<sensor_msgs::PointField> fields(n_fields);
    for (auto& f : fields) ros::serialization::deserialize(s, f);
    std::uint8_t big_endian = 0;
    std::uint32_t point_step = 0, row_step = 0, n_data = 0;
    ros::serialization::deserialize(s, big_endian);
    ros::serialization::deserialize(s, point_step);
    ros::serialization::deserialize(s, row_step);
    ros::serialization::deserialize(s, n_data);
    return n_data <= s.getLength();
  };
  if (!lava_fuzz::deserialize(data, size, m, bounded)) return 0;
  return lava_fuzz::expectInputErrorOnly([&] {
    tf2::Quaternion q;
    q.setRPY(0.0, 0.0, 0.3);
    const tf2::Transform to_map(q, tf2::Vector3(100.0, 100.0, 400.0));
    const lava::CloudGrid g =
        lava::gridCloud(lava::rosconv::cloudPointsFromMsg(m, to_map), world.geometry(), lava::CloudGridOptions{2});
    lava::terrainAfter(world, g.grid, lava::MapRole::Patch);
  });
}
