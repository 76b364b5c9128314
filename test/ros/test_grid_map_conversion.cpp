// src/ros/grid_map_conversion.hpp against a type with grid_map_msgs/GridMap's fields (grid_map_msgs/msg/GridMap.msg
// and GridMapInfo.msg, as gencpp writes them): an elevation map as grid_map_ros's toMessage fills it lands on the
// cells grid_map gives it.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include <geometry_msgs/Pose.h>
#include <std_msgs/Float32MultiArray.h>
#include <std_msgs/Header.h>

#include "grid_map_conversion.hpp"

namespace {

/// grid_map_msgs/GridMapInfo.
struct GridMapInfo {
  std_msgs::Header header;
  double resolution = 0.0;
  double length_x = 0.0;
  double length_y = 0.0;
  geometry_msgs::Pose pose;
};
/// grid_map_msgs/GridMap.
struct GridMap {
  GridMapInfo info;
  std::vector<std::string> layers;
  std::vector<std::string> basic_layers;
  std::vector<std_msgs::Float32MultiArray> data;
  std::uint16_t outer_start_index = 0;
  std::uint16_t inner_start_index = 0;
};

}  // namespace

TEST(GridMapConversion, AnElevationMappingMessageLandsOnItsCells) {
  // 3 cells along x, 2 along y, 0.1 m, centred on (4, -2), as grid_map_ros's toMessage writes it: column-major,
  // identity orientation, the buffer scrolled by one row.
  GridMap m;
  m.info.header.frame_id = "odom";
  m.info.resolution = 0.1;
  m.info.length_x = 0.3;
  m.info.length_y = 0.2;
  m.info.pose.position.x = 4.0;
  m.info.pose.position.y = -2.0;
  m.info.pose.orientation.w = 1.0;
  m.layers = {"elevation", "variance"};
  m.basic_layers = {"elevation"};
  std_msgs::Float32MultiArray a;
  a.layout.dim.resize(2);
  a.layout.dim[0].label = "column_index";
  a.layout.dim[0].size = 2;
  a.layout.dim[0].stride = 6;
  a.layout.dim[1].label = "row_index";
  a.layout.dim[1].size = 3;
  a.layout.dim[1].stride = 3;
  a.data = {0, 1, 2, 3, 4, 5};  // buffer (i, j) at j * 3 + i
  m.data = {a, a};
  m.outer_start_index = 1;

  const lava::GridMapFields f = lava::rosconv::gridMapFieldsFromMsg(m);
  EXPECT_EQ(f.layers.size(), 2u);
  ASSERT_EQ(f.data.size(), 2u);
  EXPECT_EQ(f.data[0].dims[0].label, "column_index");
  EXPECT_EQ(f.outer_start_index, 1);
  const lava::Grid<double> g = lava::gridFromGridMap(f, "elevation", 1000.0, 2000.0, 100.0);
  ASSERT_EQ(g.geo.cols, 3);
  ASSERT_EQ(g.geo.rows, 2);
  EXPECT_NEAR(g.geo.x_min, 1003.85, 1e-9);
  EXPECT_NEAR(g.geo.y_max, 1998.1, 1e-9);
  // The top-left (north-east) cell is buffer row 1, column 0; west of it buffer row 2, then row 0.
  EXPECT_DOUBLE_EQ(g.at(2, 0), 101.0);
  EXPECT_DOUBLE_EQ(g.at(1, 0), 102.0);
  EXPECT_DOUBLE_EQ(g.at(0, 0), 100.0);
  EXPECT_DOUBLE_EQ(g.at(2, 1), 104.0);  // south: buffer column 1
  m.info.pose.orientation.z = 0.2;
  EXPECT_THROW(lava::gridFromGridMap(lava::rosconv::gridMapFieldsFromMsg(m), "elevation"), lava::InputError);
}
