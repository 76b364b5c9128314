// src/ros/ros_conversions: sensor_msgs/PointCloud2 decoding (field offsets, FLOAT32 and FLOAT64, both byte orders,
// point_step and row_step padding, organised clouds, is_dense), the transform into the map frame, and the decoded
// cloud of a known surface gridded onto a DEM (core/cloud_grid.hpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <sensor_msgs/PointField.h>

#include "lava_forecast/core/cloud_grid.hpp"
#include "lava_forecast/core/types.hpp"
#include "ros_conversions.hpp"
#include "../common/raster_geometry.hpp"

namespace {

namespace rc = lava::rosconv;
using sensor_msgs::PointField;

struct Field {
  std::string name;
  std::uint32_t offset;
  std::uint8_t datatype;
};

/// A cloud of `width` x `height` points with these fields, `point_step` and `row_step` bytes (0: packed), in the
/// given byte order; values are written by put().
struct CloudBuilder {
  sensor_msgs::PointCloud2 m;

  CloudBuilder(const std::vector<Field>& fields, std::uint32_t point_step, std::uint32_t width, std::uint32_t height,
               bool big_endian, std::uint32_t row_step = 0) {
    m.header.frame_id = "sensor";
    for (const Field& f : fields) {
      PointField p;
      p.name = f.name;
      p.offset = f.offset;
      p.datatype = f.datatype;
      p.count = 1;
      m.fields.push_back(p);
    }
    m.point_step = point_step;
    m.width = width;
    m.height = height;
    m.row_step = row_step ? row_step : width * point_step;
    m.is_bigendian = big_endian;
    m.is_dense = false;
    m.data.assign(static_cast<std::size_t>(m.row_step) * height, 0xAB);  // padding is garbage, never read
  }

  void put(std::uint32_t col, std::uint32_t row, const std::string& name, double v) {
    const auto it = std::find_if(m.fields.begin(), m.fields.end(), [&](const PointField& f) { return f.name == name; });
    ASSERT_NE(it, m.fields.end());
    unsigned char b[8];
    std::size_t n;
    if (it->datatype == PointField::FLOAT64) {
      n = 8;
      std::memcpy(b, &v, 8);
    } else {
      n = 4;
      const float f = static_cast<float>(v);
      std::memcpy(b, &f, 4);
    }
    const std::uint16_t one = 1;
    unsigned char first;
    std::memcpy(&first, &one, 1);
    const bool host_big = first == 0;
    if (static_cast<bool>(m.is_bigendian) != host_big) std::reverse(b, b + n);
    std::memcpy(m.data.data() + static_cast<std::size_t>(row) * m.row_step + col * m.point_step + it->offset, b, n);
  }
  void putXyz(std::uint32_t col, std::uint32_t row, double x, double y, double z) {
    put(col, row, "x", x);
    put(col, row, "y", y);
    put(col, row, "z", z);
  }
};

std::string errorOf(const sensor_msgs::PointCloud2& m) {
  try {
    rc::cloudPointsFromMsg(m, tf2::Transform::getIdentity());
  } catch (const lava::InputError& e) {
    return e.what();
  }
  return "";
}

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace

TEST(CloudConversions, Float32LittleEndianOrganisedCloudWithPadding) {
  // x, y, intensity, z at offsets 0, 4, 8, 16 of a 32-byte point; 3 x 2 points, rows padded to 100 bytes.
  CloudBuilder b({{"x", 0, PointField::FLOAT32}, {"y", 4, PointField::FLOAT32},
                  {"intensity", 8, PointField::FLOAT32}, {"z", 16, PointField::FLOAT32}},
                 32, 3, 2, false, 100);
  for (std::uint32_t r = 0; r < 2; ++r)
    for (std::uint32_t c = 0; c < 3; ++c) {
      b.putXyz(c, r, c + 0.25, 10.0 * r + 0.5, 100.0 + c + 10 * r);
      b.put(c, r, "intensity", 7.0);
    }
  b.put(1, 1, "x", std::numeric_limits<double>::quiet_NaN());  // no return: kept, for the gridder to skip
  const std::vector<lava::CloudPoint> p = rc::cloudPointsFromMsg(b.m, tf2::Transform::getIdentity());
  ASSERT_EQ(p.size(), 6u);
  EXPECT_DOUBLE_EQ(p[0].x, 0.25);
  EXPECT_DOUBLE_EQ(p[2].x, 2.25);
  EXPECT_DOUBLE_EQ(p[3].y, 10.5);  // the second row starts at row_step, not at 3 * point_step
  EXPECT_DOUBLE_EQ(p[5].z, 112.0);
  EXPECT_TRUE(std::isnan(p[4].x));
}

TEST(CloudConversions, Float64BigEndianKeepsUtmPrecisionAndTfMovesEveryPoint) {
  CloudBuilder b({{"z", 0, PointField::FLOAT64}, {"y", 8, PointField::FLOAT64}, {"x", 16, PointField::FLOAT64}}, 24,
                 2, 1, true);
  b.putXyz(0, 0, 562650.123, 5116370.456, 1872.5);
  b.putXyz(1, 0, 562651.0, 5116371.0, 1873.0);
  const std::vector<lava::CloudPoint> p = rc::cloudPointsFromMsg(b.m, tf2::Transform::getIdentity());
  ASSERT_EQ(p.size(), 2u);
  EXPECT_DOUBLE_EQ(p[0].x, 562650.123);  // double all the way: millimetres in UTM
  EXPECT_DOUBLE_EQ(p[0].y, 5116370.456);
  EXPECT_DOUBLE_EQ(p[0].z, 1872.5);

  // A float32 cloud in a local frame, rotated 90 degrees about z and lifted 5 m: tf applies in double.
  CloudBuilder l({{"x", 0, PointField::FLOAT32}, {"y", 4, PointField::FLOAT32}, {"z", 8, PointField::FLOAT32}}, 12,
                 1, 1, false);
  l.putXyz(0, 0, 10.0, 0.0, 2.0);
  tf2::Quaternion q;
  q.setRPY(0.0, 0.0, M_PI / 2);
  const tf2::Transform to_map(q, tf2::Vector3(562000.0, 5116000.0, 5.0));
  const std::vector<lava::CloudPoint> m = rc::cloudPointsFromMsg(l.m, to_map);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_NEAR(m[0].x, 562000.0, 1e-9);
  EXPECT_NEAR(m[0].y, 5116010.0, 1e-9);
  EXPECT_NEAR(m[0].z, 7.0, 1e-9);
}

TEST(CloudConversions, MalformedCloudsAreRefusedByName) {
  const std::vector<Field> xyz = {{"x", 0, PointField::FLOAT32}, {"y", 4, PointField::FLOAT32},
                                  {"z", 8, PointField::FLOAT32}};
  EXPECT_TRUE(rc::cloudPointsFromMsg(CloudBuilder(xyz, 12, 0, 1, false).m, tf2::Transform::getIdentity()).empty());

  CloudBuilder no_z({{"x", 0, PointField::FLOAT32}, {"y", 4, PointField::FLOAT32}}, 12, 4, 1, false);
  EXPECT_TRUE(has(errorOf(no_z.m), "no field 'z' (its fields: x, y)")) << errorOf(no_z.m);

  CloudBuilder ints({{"x", 0, PointField::INT32}, {"y", 4, PointField::FLOAT32}, {"z", 8, PointField::FLOAT32}}, 12,
                    4, 1, false);
  EXPECT_TRUE(has(errorOf(ints.m), "field 'x' is of datatype 5")) << errorOf(ints.m);

  CloudBuilder multi(xyz, 12, 4, 1, false);
  multi.m.fields[1].count = 3;
  EXPECT_TRUE(has(errorOf(multi.m), "field 'y' holds 3 values a point")) << errorOf(multi.m);

  CloudBuilder overrun({{"x", 0, PointField::FLOAT32}, {"y", 4, PointField::FLOAT32}, {"z", 8, PointField::FLOAT64}},
                       12, 4, 1, false);
  EXPECT_TRUE(has(errorOf(overrun.m), "field 'z' at offset 8 overruns its point_step of 12")) << errorOf(overrun.m);

  CloudBuilder short_rows(xyz, 12, 4, 2, false);
  short_rows.m.row_step = 40;
  EXPECT_TRUE(has(errorOf(short_rows.m), "row_step (40 bytes) is less than width * point_step"))
      << errorOf(short_rows.m);

  CloudBuilder truncated(xyz, 12, 4, 2, false);
  truncated.m.data.resize(90);
  EXPECT_TRUE(has(errorOf(truncated.m), "data holds 90 bytes, 2 rows of 4 points need 96")) << errorOf(truncated.m);

  // Sizes that overflow 32 bits are caught, not wrapped.
  CloudBuilder huge(xyz, 12, 1, 1, false);
  huge.m.width = 0x40000000u;
  huge.m.height = 0x10u;
  huge.m.row_step = 0xC0000000u;
  EXPECT_FALSE(errorOf(huge.m).empty());
}

TEST(CloudConversions, ADecodedConeCloudGridsToTheCone) {
  // A DEM of 20 x 20 cells of 10 m; a cloud of 9 points a cell of a cone, in a sensor frame 500 m east and 50 m
  // up (float32 coordinates of a few hundred metres), with a NaN point and an outlier in every cell.
  const lava::RasterGeometry dem = lava_test::geo(20, 20, 562000.0, 5116200.0, 10.0);
  const auto cone = [](double x, double y) { return 2000.0 - 0.5 * std::hypot(x - 562100.0, y - 5116100.0); };
  const tf2::Transform to_map(tf2::Quaternion::getIdentity(), tf2::Vector3(562500.0, 5116000.0, 50.0));
  const std::uint32_t per = 11;
  CloudBuilder b({{"x", 0, PointField::FLOAT32}, {"y", 4, PointField::FLOAT32}, {"z", 8, PointField::FLOAT32}}, 16,
                 per * 400, 1, false);
  std::uint32_t i = 0;
  for (int r = 0; r < 20; ++r)
    for (int c = 0; c < 20; ++c)
      for (std::uint32_t k = 0; k < per; ++k, ++i) {
        const double x = dem.x_min + (c + (k % 3 + 0.5) / 3.0) * dem.dx;
        const double y = dem.y_max - (r + (k / 3 % 3 + 0.5) / 3.0) * dem.dy;
        double z = cone(x, y);
        if (k == 9) z += 25.0;  // a tree
        b.putXyz(i, 0, x - 562500.0, y - 5116000.0, k == 10 ? NAN : z - 50.0);
      }
  const lava::CloudGrid g = lava::gridCloud(rc::cloudPointsFromMsg(b.m, to_map), dem, lava::CloudGridOptions{3});
  EXPECT_EQ(g.points, per * 400);
  EXPECT_EQ(g.finite, 10u * 400);
  EXPECT_EQ(g.cells, 400u);
  ASSERT_TRUE(g.grid.geo.sameGrid(dem));
  for (int r = 0; r < 20; ++r)
    for (int c = 0; c < 20; ++c)
      EXPECT_NEAR(g.grid.at(c, r), cone(dem.cellCentreX(c), dem.cellCentreY(r)), 1.3) << c << ", " << r;

  // The same cloud with every coordinate NaN: refused by name.
  CloudBuilder n({{"x", 0, PointField::FLOAT32}, {"y", 4, PointField::FLOAT32}, {"z", 8, PointField::FLOAT32}}, 12,
                 50, 1, false);
  for (std::uint32_t k = 0; k < 50; ++k) n.putXyz(k, 0, NAN, NAN, NAN);
  try {
    lava::gridCloud(rc::cloudPointsFromMsg(n.m, to_map), dem, lava::CloudGridOptions{});
    ADD_FAILURE() << "a NaN cloud was gridded";
  } catch (const lava::InputError& e) {
    EXPECT_TRUE(has(e.what(), "50 points are all NaN or infinite")) << e.what();
  }
}
