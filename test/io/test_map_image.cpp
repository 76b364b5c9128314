// The PNG map: written, readable, and showing lava pixels where the flow is and nowhere else.
#include <gtest/gtest.h>

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>
#include <utility>

#include "lava_forecast/io/map_image.hpp"
#include "../common/blob_world.hpp"
#include "test_support.hpp"

namespace {

/// A 1 km x 800 m map rising 1:10 to the east with ridges; lava 0-3 m thick within 150 m of (600, 500).
lava_test::BlobWorld blob(bool with_lava) {
  return lava_test::blobWorld(100, 80, {600, 500}, 150, with_lava ? 3.0 : 0.0, 10.0,
                              [](double x, double y) { return 500 + 0.1 * x + 20 * std::sin(y / 80); });
}

bool lavaPixel(std::uint32_t argb) {
  const int r = (argb >> 16) & 255, g = (argb >> 8) & 255, b = argb & 255;
  return r >= 120 && r > g + 40 && b < 130;  // the palette's red dominance; hillshade grey has r ~ g
}

/// Any palette colour, the palest yellow of the scale's top included: well off the hillshade's grey (b = 0.97 r).
bool colouredPixel(std::uint32_t argb) {
  const int r = (argb >> 16) & 255, b = argb & 255;
  return r - b > 30;
}

/// Lava pixels inside and outside a circle of `radius_px` around (cx, cy).
std::pair<int, int> countLava(const std::string& png, double cx, double cy, double radius_px, const lava::MapLayout& L,
                              bool (*is_lava)(std::uint32_t) = lavaPixel) {
  cairo_surface_t* s = cairo_image_surface_create_from_png(png.c_str());
  EXPECT_EQ(cairo_surface_status(s), CAIRO_STATUS_SUCCESS) << png;
  EXPECT_EQ(cairo_image_surface_get_width(s), L.width);
  EXPECT_EQ(cairo_image_surface_get_height(s), L.height);
  const unsigned char* data = cairo_image_surface_get_data(s);
  const int stride = cairo_image_surface_get_stride(s);
  int in = 0, out = 0;
  for (int y = 0; y < cairo_image_surface_get_height(s); ++y)
    for (int x = 0; x < cairo_image_surface_get_width(s); ++x) {
      const auto v = reinterpret_cast<const std::uint32_t*>(data + static_cast<std::ptrdiff_t>(y) * stride)[x];
      if (!is_lava(v)) continue;
      // The colour bar and the vent marker are lava-coloured too: count only the map area's pixels.
      const bool on_map = x >= L.x0 && x < L.px(L.x_min + L.cols * 10.0) && y >= L.y0 && y < L.py(L.y_max - L.rows * 10.0);
      if (!on_map) continue;
      (std::hypot(x - cx, y - cy) <= radius_px ? in : out)++;
    }
  cairo_surface_destroy(s);
  return {in, out};
}

}  // namespace

TEST(MapImage, ShowsLavaWhereTheFlowIsAndNowhereElse) {
  lava_test::ScratchDir dir;
  const lava_test::BlobWorld b = blob(true);
  lava::MapImageOptions o;
  o.title = "test blob, 1 h";
  o.horizon = 3600;
  o.max_map_pixels = 500;
  const std::string png = dir / "forecast.png";
  const lava::MapLayout L = lava::writeMapPng(png, *b.terrain, b.fields, {{"v1", {600, 500}, {}}}, o);
  const double r_px = 150 * L.scale;
  const auto [in, out] = countLava(png, L.px(600), L.py(500), r_px + 2, L);
  // Lava down to the 0.1 m threshold covers a disc of 145 m: pi (145 m * scale)^2 pixels, less the isochrones,
  // labels and the vent drawn over it.
  const double disc = M_PI * std::pow(145 * L.scale, 2);
  EXPECT_GT(in, 0.7 * disc) << "lava pixels inside the flow: " << in << " of about " << disc;
  EXPECT_EQ(out, 0) << "lava pixels outside the flow";
}

TEST(MapImage, NoLavaNoLavaPixelsAndBadPathsFailClearly) {
  lava_test::ScratchDir dir;
  const lava_test::BlobWorld b = blob(false);
  lava::MapImageOptions o;
  o.max_map_pixels = 400;
  const std::string png = dir / "empty.png";
  const lava::MapLayout L = lava::writeMapPng(png, *b.terrain, b.fields, {}, o);
  const auto [in, out] = countLava(png, 0, 0, 0, L);
  EXPECT_EQ(in + out, 0);
  try {
    lava::writeMapPng("/nonexistent/dir/x.png", *b.terrain, b.fields, {}, o);
    FAIL() << "an unwritable path was accepted";
  } catch (const lava::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/x.png"), std::string::npos) << e.what();
  }
}

TEST(MapImage, FramesTheFlowOnALargeMap) {
  // The same blob on a 1 km map: a 2 km frame at least, so the whole map shows; with a 300 m minimum, the frame
  // closes in on the flow (300 m across plus half of that on each side).
  lava_test::ScratchDir dir;
  const lava_test::BlobWorld b = blob(true);
  lava::MapImageOptions o;
  o.max_map_pixels = 300;
  EXPECT_EQ(lava::writeMapPng(dir / "a.png", *b.terrain, b.fields, {}, o).cols, 100);
  o.min_extent = 300;
  const lava::MapLayout L = lava::writeMapPng(dir / "b.png", *b.terrain, b.fields, {}, o);
  EXPECT_EQ(L.cols, 28 + 2 * 14);  // lava >= 0.1 m on columns 46-73 (centres within 145 m of x = 600)
  EXPECT_DOUBLE_EQ(L.x_min, 10.0 * (46 - 14));
  const auto [in, out] = countLava(dir / "b.png", L.px(600), L.py(500), 150 * L.scale + 2, L);
  EXPECT_GT(in, 0);
  EXPECT_EQ(out, 0);
}

TEST(MapImage, ProbabilityMapShowsWhereAnyShareOfMembersWent) {
  // An ensemble's layers: probability 1 within 80 m of (600, 500), falling to 0 at 150 m. Cells from 5% up are
  // drawn, on a 0-1 bar; the map is framed on them.
  lava_test::ScratchDir dir;
  const lava_test::BlobWorld b = blob(true);
  lava::EnsembleFields e;
  e.inundation_probability = lava::Grid<float>(b.terrain->geometry(), 0.0f);
  e.arrival_p50 = b.fields.arrival_time;
  const lava::RasterGeometry& g = b.terrain->geometry();
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) {
      const double d = std::hypot(g.cellCentreX(c) - 600, g.cellCentreY(r) - 500);
      e.inundation_probability.at(c, r) = static_cast<float>(std::clamp((150 - d) / 70, 0.0, 1.0));
    }
  lava::MapImageOptions o;
  o.max_map_pixels = 400;
  o.horizon = 3600;
  const std::string png = dir / "p.png";
  const lava::MapLayout L = lava::writeProbabilityPng(png, *b.terrain, e, {}, o);
  const auto [in, out] = countLava(png, L.px(600), L.py(500), 150 * L.scale + 2, L, colouredPixel);
  EXPECT_GT(in, 0.8 * M_PI * std::pow(145 * L.scale, 2)) << "pixels of probability >= 5%";
  EXPECT_EQ(out, 0);
}

TEST(MapImage, WorldFilePutsMapPointsOnTheirPixels) {
  lava_test::ScratchDir dir;
  const lava_test::BlobWorld b = blob(true);
  lava::MapImageOptions o;
  o.max_map_pixels = 300;
  o.min_extent = 300;
  const lava::MapLayout L = lava::writeMapPng(dir / "m.png", *b.terrain, b.fields, {}, o);
  std::istringstream in(lava::worldFileText(L));
  double a, d, bb, e, c, f;
  in >> a >> d >> bb >> e >> c >> f;
  ASSERT_TRUE(in) << lava::worldFileText(L);
  EXPECT_EQ(d, 0.0);
  EXPECT_EQ(bb, 0.0);
  EXPECT_DOUBLE_EQ(a, 1.0 / L.scale);
  EXPECT_DOUBLE_EQ(e, -1.0 / L.scale);
  // A world file gives the centre of pixel (0, 0): map point (x, y) is then at pixel ((x - c) / a + 0.5, ...),
  // which must be where the map draws it.
  for (const auto& [x, y] : {std::pair<double, double>{600, 500}, {L.x_min, L.y_max}, {700, 420}}) {
    EXPECT_NEAR((x - c) / a + 0.5, L.px(x), 1e-6);
    EXPECT_NEAR((y - f) / e + 0.5, L.py(y), 1e-6);
  }
}

/// Thermal forecasts: where the lava turned to rock the map draws it in basalt grey, not bare ground.
TEST(MapImage, SolidifiedLavaIsDrawnApartFromMoltenLava) {
  lava_test::ScratchDir dir;
  lava_test::BlobWorld b = blob(true);
  const lava::RasterGeometry& g = b.terrain->geometry();
  // The blob's western half has solidified: no molten lava left there, 2 m of rock instead.
  b.fields.solidified_thickness = lava::Grid<float>(g, 0.0f);
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c)
      if (g.cellCentreX(c) < 600 && b.fields.thickness.at(c, r) > 0) {
        b.fields.thickness.at(c, r) = 0.0f;
        b.fields.solidified_thickness.at(c, r) = 2.0f;
      }
  lava::MapImageOptions o;
  o.max_map_pixels = 400;
  const std::string png = dir / "t.png";
  const lava::MapLayout L = lava::writeMapPng(png, *b.terrain, b.fields, {}, o);
  auto rock = [](std::uint32_t v) {  // warm grey, well off the hillshade's neutral (b = 0.97 r)
    const int r = (v >> 16) & 255, gr = (v >> 8) & 255, bl = v & 255;
    return r < 130 && r - bl > 18 && r > gr && gr > bl;
  };
  // Rock pixels lie in the western half-disc only, and fill most of it; lava pixels in the eastern half only.
  const auto [rock_in, rock_out] = countLava(png, L.px(600), L.py(500), 150 * L.scale + 2, L, rock);
  const double half_disc = 0.5 * M_PI * std::pow(145 * L.scale, 2);
  EXPECT_GT(rock_in, 0.7 * half_disc) << "solidified lava not drawn";
  EXPECT_EQ(rock_out, 0);
  cairo_surface_t* s = cairo_image_surface_create_from_png(png.c_str());
  const unsigned char* data = cairo_image_surface_get_data(s);
  const int stride = cairo_image_surface_get_stride(s);
  int rock_east = 0, lava_west = 0;
  for (int y = static_cast<int>(L.py(640)); y < L.py(360); ++y)
    for (int x = static_cast<int>(L.px(460)); x < L.px(740); ++x) {
      const auto v = reinterpret_cast<const std::uint32_t*>(data + static_cast<std::ptrdiff_t>(y) * stride)[x];
      if (x > L.px(605) && rock(v)) ++rock_east;
      if (x < L.px(595) && lavaPixel(v)) ++lava_west;
    }
  cairo_surface_destroy(s);
  EXPECT_EQ(rock_east, 0) << "rock drawn where the lava is molten";
  EXPECT_EQ(lava_west, 0) << "molten lava drawn where it solidified";
}
