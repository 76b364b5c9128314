// ESRI ASCII grid reader and writer (core, no GDAL).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include <unistd.h>

#include "lava_forecast/core/types.hpp"
#include "lava_forecast/formats/ascii_grid.hpp"

namespace fs = std::filesystem;
using lava::Grid;
using lava::InputError;
using lava::RasterGeometry;

namespace {

/// A fresh folder per test, removed afterwards.
class AsciiGridTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) /
           ("lava_ascii_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string file(const std::string& name, const std::string& text) const {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
  /// The message of the InputError that reading `text` raises; fails the test when none is raised.
  std::string readError(const std::string& text) {
    const std::string p = file("bad.asc", text);
    try {
      lava::readAsciiGrid(p);
    } catch (const InputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(p), std::string::npos) << "message does not name the file: " << msg;
      return msg;
    }
    ADD_FAILURE() << "no InputError for:\n" << text;
    return {};
  }

  fs::path dir_;
};

const std::string kHeader = "ncols 3\nnrows 2\nxllcorner 100\nyllcorner 200\ncellsize 10\n";

TEST_F(AsciiGridTest, RoundTripKeepsGeometryValuesAndNoData) {
  RasterGeometry geo;
  geo.cols = 4;
  geo.rows = 3;
  geo.x_min = 557955.5;
  geo.y_max = 5121855.25;
  geo.dx = geo.dy = 30.0;
  Grid<float> g(geo);
  for (int r = 0; r < geo.rows; ++r)
    for (int c = 0; c < geo.cols; ++c) g.at(c, r) = 1000.0f + 0.1f * static_cast<float>(c) - 7.3f * r;
  g.at(1, 2) = std::numeric_limits<float>::quiet_NaN();
  g.at(3, 0) = std::numeric_limits<float>::infinity();  // not representable either: nodata too
  g.geo.crs = "PROJCS[\"test\"]";

  const std::string p = (dir_ / "rt.asc").string();
  lava::writeAsciiGrid(p, g);
  const Grid<double> back = lava::readAsciiGrid(p);

  EXPECT_TRUE(back.geo.sameGrid(geo));
  EXPECT_EQ(back.geo.crs, g.geo.crs);
  ASSERT_EQ(back.data.size(), g.data.size());
  for (int r = 0; r < geo.rows; ++r)
    for (int c = 0; c < geo.cols; ++c) {
      if ((c == 1 && r == 2) || (c == 3 && r == 0))
        EXPECT_TRUE(std::isnan(back.at(c, r))) << c << "," << r;
      else
        EXPECT_EQ(static_cast<float>(back.at(c, r)), g.at(c, r)) << c << "," << r;
    }
}

TEST_F(AsciiGridTest, DoubleRoundTripIsExactAndNonSquareCellsUseDxDy) {
  RasterGeometry geo;
  geo.cols = 2;
  geo.rows = 2;
  geo.x_min = 0.1;
  geo.y_max = 0.7;
  geo.dx = 0.3;
  geo.dy = 0.2;
  Grid<double> g(geo);
  g.data = {1.0 / 3.0, 2e-300, -1234.5678901234567, 0.1};
  const std::string p = (dir_ / "d.asc").string();
  lava::writeAsciiGrid(p, g);
  const Grid<double> back = lava::readAsciiGrid(p);
  EXPECT_EQ(back.geo.dx, 0.3);
  EXPECT_EQ(back.geo.dy, 0.2);
  EXPECT_EQ(back.geo.x_min, 0.1);
  EXPECT_NEAR(back.geo.y_max, 0.7, 1e-15);
  EXPECT_EQ(back.data, g.data);
  EXPECT_TRUE(back.geo.crs.empty());
}

TEST_F(AsciiGridTest, CentreRegisteredHeaderCaseInsensitiveKeysAndWrappedValues) {
  const std::string p = file("c.asc",
                             "NCOLS 3\r\nNRows 2\r\nXLLCENTER 105\r\nyllCenter 205\r\nCellSize 10\r\n"
                             "nodata_value -1\r\n1 2\n3 4 -1\n\n 6\n");
  const Grid<double> g = lava::readAsciiGrid(p);
  EXPECT_EQ(g.geo.cols, 3);
  EXPECT_EQ(g.geo.rows, 2);
  EXPECT_DOUBLE_EQ(g.geo.x_min, 100.0);
  EXPECT_DOUBLE_EQ(g.geo.yMin(), 200.0);
  EXPECT_DOUBLE_EQ(g.geo.y_max, 220.0);
  EXPECT_EQ(g.at(0, 0), 1.0);
  EXPECT_EQ(g.at(2, 0), 3.0);
  EXPECT_EQ(g.at(0, 1), 4.0);
  EXPECT_TRUE(std::isnan(g.at(1, 1)));
  EXPECT_EQ(g.at(2, 1), 6.0);
}

TEST_F(AsciiGridTest, CornerHeaderWithoutNoData) {
  const Grid<double> g = lava::readAsciiGrid(file("k.asc", kHeader + "1 2 3\n4 5 -9999\n"));
  EXPECT_DOUBLE_EQ(g.geo.x_min, 100.0);
  EXPECT_DOUBLE_EQ(g.geo.y_max, 220.0);
  EXPECT_EQ(g.at(2, 1), -9999.0);  // no NODATA_value line: a plain number
}

TEST_F(AsciiGridTest, ReadsCrsFromSiblingPrj) {
  const std::string p = file("dem.asc", kHeader + "1 2 3 4 5 6\n");
  file("dem.prj", "PROJCS[\"NAD_1927_UTM_Zone_10N\"]\n");
  EXPECT_EQ(lava::readAsciiGrid(p).geo.crs, "PROJCS[\"NAD_1927_UTM_Zone_10N\"]");
}

TEST_F(AsciiGridTest, MissingFile) {
  const std::string p = (dir_ / "nope.asc").string();
  try {
    lava::readAsciiGrid(p);
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not found"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

TEST_F(AsciiGridTest, MalformedFilesNameTheProblem) {
  struct Case {
    const char* name;
    std::string text;
    const char* expect;
  };
  const Case cases[] = {
      {"missing ncols", "nrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n", "missing 'ncols'"},
      {"missing cellsize", "ncols 1\nnrows 2\nxllcorner 0\nyllcorner 0\n1 2\n", "missing 'cellsize'"},
      {"missing yll", "ncols 1\nnrows 2\nxllcorner 0\ncellsize 1\n1 2\n", "missing 'yllcorner' or 'yllcenter'"},
      {"unknown key", "ncols 1\nnrows 2\nfoo 3\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n", "unknown key 'foo'"},
      {"non-numeric header", "ncols abc\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n", "numeric value"},
      {"fractional ncols", "ncols 1.5\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n", "positive integer"},
      {"zero nrows", "ncols 1\nnrows 0\nxllcorner 0\nyllcorner 0\ncellsize 1\n", "positive integer"},
      {"negative cell", "ncols 1\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize -1\n1 2\n", "cell size must be positive"},
      {"duplicate key", "ncols 1\nncols 1\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n", "duplicate key"},
      {"corner and centre", "ncols 1\nnrows 2\nxllcorner 0\nxllcenter 0\nyllcorner 0\ncellsize 1\n1 2\n",
       "both xllcorner and xllcenter"},
      {"too few", kHeader + "1 2 3\n4 5\n", "too few values: expected 6 (3 x 2), found 5"},
      {"too many", kHeader + "1 2 3\n4 5 6\n7 8\n", "too many values: expected 6 (3 x 2), found 8"},
      {"header only", kHeader, "too few values"},
      {"non-numeric value", kHeader + "1 2 3\n4 x5 6\n", "non-numeric value 'x5' at row 1, column 1"},
      {"trailing garbage", kHeader + "1 2 3\n4 5 6abc\n", "non-numeric value '6abc'"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string msg = readError(c.text);
    EXPECT_NE(msg.find(c.expect), std::string::npos) << "expected '" << c.expect << "' in: " << msg;
  }
}

TEST_F(AsciiGridTest, WriteToMissingFolderThrows) {
  Grid<float> g(RasterGeometry{2, 2, 0.0, 2.0, 1.0, 1.0, ""});
  EXPECT_THROW(lava::writeAsciiGrid((dir_ / "no" / "such" / "x.asc").string(), g), InputError);
}

TEST_F(AsciiGridTest, ReadsBundledCrop) {
  const std::string p =
      std::string(LAVA_SOURCE_DIR) + "/data/mount_st_helens_1980_30m/mount_st_helens_30m_crop_nodata_free.asc";
  const Grid<double> g = lava::readAsciiGrid(p);
  EXPECT_EQ(g.geo.cols, 317);
  EXPECT_EQ(g.geo.rows, 459);
  EXPECT_EQ(g.geo.dx, 30.0);
  EXPECT_EQ(g.geo.x_min, 557955.0);
  EXPECT_EQ(g.geo.y_max, 5121855.0);
  EXPECT_NE(g.geo.crs.find("UTM_Zone_10N"), std::string::npos);
  double lo = 1e9, hi = -1e9;
  for (double v : g.data) {
    ASSERT_TRUE(std::isfinite(v));
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  EXPECT_EQ(lo, 694.0);
  EXPECT_EQ(hi, 2543.0);
}

}  // namespace
