#include "lava_forecast/io/map_image.hpp"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "lava_forecast/core/colour_map.hpp"
#include "lava_forecast/core/contours.hpp"

namespace lava {

double MapLayout::px(double x) const { return x0 + (x - x_min) * scale; }
double MapLayout::py(double y) const { return y0 + (y_max - y) * scale; }

std::string worldFileText(const MapLayout& L) {
  // Pixel (i, j) spans map x in [x_min + (i - x0) / scale, ...]: its centre is half a pixel further.
  char buf[256];
  std::snprintf(buf, sizeof buf, "%.17g\n0\n0\n%.17g\n%.17g\n%.17g\n", 1.0 / L.scale, -1.0 / L.scale,
                L.x_min + (0.5 - L.x0) / L.scale, L.y_max - (0.5 - L.y0) / L.scale);
  return buf;
}

namespace {

constexpr int kMargin = 50, kPanel = 150, kTitle = 40;  // [px]

struct CairoSurface {
  cairo_surface_t* s;
  explicit CairoSurface(cairo_surface_t* p) : s(p) {}
  CairoSurface(CairoSurface&& o) noexcept : s(o.s) { o.s = nullptr; }
  CairoSurface(const CairoSurface&) = delete;
  ~CairoSurface() {
    if (s) cairo_surface_destroy(s);
  }
};
struct CairoContext {
  cairo_t* c;
  explicit CairoContext(cairo_t* p) : c(p) {}
  CairoContext(const CairoContext&) = delete;
  ~CairoContext() { cairo_destroy(c); }
};

void label(cairo_t* c, double x, double y, const std::string& s, double size, bool halo = true) {
  cairo_select_font_face(c, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(c, size);
  cairo_move_to(c, x, y);
  cairo_text_path(c, s.c_str());
  if (halo) {  // legible on dark and light ground alike
    cairo_set_source_rgba(c, 1, 1, 1, 0.85);
    cairo_set_line_width(c, 3);
    cairo_stroke_preserve(c);
  }
  cairo_set_source_rgb(c, 0.05, 0.05, 0.05);
  cairo_fill(c);
}

/// Solidified lava: a warm basalt grey, apart from the hillshade's neutral greys, so that it reads as rock, not
/// ground.
constexpr double kRockR = 92, kRockG = 72, kRockB = 64;

/// Whether a forecast's solidified layer exists (thermal) and is on the grid `g`.
bool hasRock(const ForecastFields& f, const RasterGeometry& g) {
  return f.solidified_thickness.data.size() == g.size() && f.solidified_thickness.geo.sameGrid(g);
}

/// Terrain, solidified lava (`rock`, may be null) and lava of the cells shown, one pixel per cell, into an image
/// the map then scales (cairo does the resampling).
CairoSurface cellImage(const Terrain& t, const Grid<float>& h, const Grid<float>* rock, double threshold, double h_top,
                       const MapLayout& L) {
  CairoSurface img{cairo_image_surface_create(CAIRO_FORMAT_RGB24, L.cols, L.rows)};
  cairo_surface_flush(img.s);
  unsigned char* data = cairo_image_surface_get_data(img.s);
  const int stride = cairo_image_surface_get_stride(img.s);
  for (int r = L.r0; r < L.r0 + L.rows; ++r) {
    auto* row = reinterpret_cast<std::uint32_t*>(data + static_cast<std::ptrdiff_t>(r - L.r0) * stride) - L.c0;
    for (int c = L.c0; c < L.c0 + L.cols; ++c) {
      const double shade = hillshade(t.elevation(), c, r);
      double R, G, B;
      if (std::isnan(shade)) {
        R = G = B = 235;  // no data: pale, unshaded
      } else {
        R = G = 40 + 190 * shade;
        B = 0.97 * R;
      }
      const double hv = h.at(c, r);
      if (rock && !(hv >= threshold) && rock->at(c, r) >= threshold) {  // rock under a trace of the relief
        const double k = 0.8 + 0.4 * (std::isnan(shade) ? 0.5 : shade);
        R = kRockR * k;
        G = kRockG * k;
        B = kRockB * k;
      }
      if (std::isfinite(hv) && hv >= threshold) {  // lava over a trace of the relief
        const Rgb lc = thicknessColour(hv, h_top);
        const double k = 0.85 + 0.3 * (std::isnan(shade) ? 0.5 : shade - 0.5);
        R = std::min(255.0, lc.r * k);
        G = std::min(255.0, lc.g * k);
        B = std::min(255.0, lc.b * k);
      }
      row[c] = (static_cast<std::uint32_t>(R) << 16) | (static_cast<std::uint32_t>(G) << 8) | static_cast<std::uint32_t>(B);
    }
  }
  cairo_surface_mark_dirty(img.s);
  return img;
}

void colourBar(cairo_t* c, double x, double y, double w, double hgt, double h_top, const MapImageOptions& o) {
  cairo_pattern_t* p = cairo_pattern_create_linear(0, y + hgt, 0, y);
  for (int k = 0; k <= 10; ++k) {
    const Rgb rgb = thicknessColour(h_top * k / 10, h_top);
    cairo_pattern_add_color_stop_rgb(p, k / 10.0, rgb.r / 255.0, rgb.g / 255.0, rgb.b / 255.0);
  }
  cairo_rectangle(c, x, y, w, hgt);
  cairo_set_source(c, p);
  cairo_fill_preserve(c);
  cairo_pattern_destroy(p);
  cairo_set_source_rgb(c, 0.1, 0.1, 0.1);
  cairo_set_line_width(c, 1);
  cairo_stroke(c);
  char buf[32];
  for (int k = 0; k <= 4; ++k) {
    std::snprintf(buf, sizeof buf, "%g%s%s", h_top * k / 4, o.scale_unit.empty() ? "" : " ", o.scale_unit.c_str());
    label(c, x + w + 6, y + hgt - hgt * k / 4 + 4, buf, 12, false);
  }
  label(c, x - 4, y - 12, o.scale_title, 13, false);
}

void scaleBar(cairo_t* c, const MapLayout& L, double map_width_m, double y) {
  const double target = 0.25 * map_width_m;
  double len = std::pow(10.0, std::floor(std::log10(target)));
  for (double m : {5.0, 2.0})
    if (len * m <= target) {
      len *= m;
      break;
    }
  const double x = L.x0 + 10, w = len * L.scale;
  cairo_set_source_rgb(c, 0.05, 0.05, 0.05);
  cairo_rectangle(c, x, y, w, 6);
  cairo_fill(c);
  char buf[32];
  if (len >= 1000) std::snprintf(buf, sizeof buf, "%g km", len / 1000);
  else std::snprintf(buf, sizeof buf, "%g m", len);
  label(c, x, y + 22, buf, 13, false);
}

void northArrow(cairo_t* c, double x, double y) {
  cairo_move_to(c, x, y);
  cairo_line_to(c, x + 10, y + 30);
  cairo_line_to(c, x, y + 22);
  cairo_line_to(c, x - 10, y + 30);
  cairo_close_path(c);
  cairo_set_source_rgb(c, 0.05, 0.05, 0.05);
  cairo_fill(c);
  label(c, x - 6, y + 48, "N", 16, false);
}

/// The cells to show: the lava and the vents with `margin` of their extent around them, at least `min_extent`
/// across, clipped to the grid; the whole grid for a negative margin or nothing to frame.
void frame(const RasterGeometry& g, const Grid<float>& h, const Grid<float>* rock, double threshold,
           const std::vector<Vent>& vents, double margin, double min_extent, MapLayout& L) {
  L.c0 = 0, L.r0 = 0, L.cols = g.cols, L.rows = g.rows;
  if (margin < 0) return;
  int c0 = g.cols, c1 = -1, r0 = g.rows, r1 = -1;
  auto add = [&](int c, int r) { c0 = std::min(c0, c); c1 = std::max(c1, c); r0 = std::min(r0, r); r1 = std::max(r1, r); };
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c)
      if (h.at(c, r) >= threshold || (rock && rock->at(c, r) >= threshold)) add(c, r);
  for (const Vent& v : vents)
    if (g.contains(v.position.x, v.position.y)) add(g.colOf(v.position.x), g.rowOf(v.position.y));
  if (c1 < 0) return;
  auto widen = [&](int& lo, int& hi, int n, double cell) {
    const int pad = static_cast<int>(std::ceil(std::max(margin * (hi - lo + 1), 0.5 * (min_extent / cell - (hi - lo + 1)))));
    lo = std::max(0, lo - pad);
    hi = std::min(n - 1, hi + pad);
  };
  widen(c0, c1, g.cols, g.dx);
  widen(r0, r1, g.rows, g.dy);
  L.c0 = c0, L.r0 = r0, L.cols = c1 - c0 + 1, L.rows = r1 - r0 + 1;
}

}  // namespace

MapLayout writeMapPng(const std::string& path, const Terrain& t, const ForecastFields& f, const std::vector<Vent>& vents,
                      const MapImageOptions& o) {
  const RasterGeometry& g = t.geometry();
  if (!f.thickness.geo.sameGrid(g) || !f.arrival_time.geo.sameGrid(g))
    throw InputError("map image: the forecast's rasters are not on the terrain's grid");
  const double h_top = o.scale_top > 0 ? o.scale_top : thicknessScaleTop(f.thickness);

  const Grid<float>* rock = hasRock(f, g) ? &f.solidified_thickness : nullptr;
  MapLayout L;
  frame(g, f.thickness, rock, o.threshold, vents, o.crop_margin, o.min_extent, L);
  const double wm = L.cols * g.dx, hm = L.rows * g.dy;
  L.scale = o.max_map_pixels / std::max(wm, hm);
  L.x_min = g.x_min + L.c0 * g.dx;
  L.y_max = g.y_max - L.r0 * g.dy;
  L.x0 = kMargin;
  L.y0 = kMargin + kTitle;
  const int map_w = static_cast<int>(std::ceil(wm * L.scale)), map_h = static_cast<int>(std::ceil(hm * L.scale));
  L.width = kMargin + map_w + kPanel + kMargin;
  L.height = kMargin + kTitle + map_h + 2 * kMargin;

  CairoSurface out{cairo_image_surface_create(CAIRO_FORMAT_RGB24, L.width, L.height)};
  CairoContext cc{cairo_create(out.s)};
  cairo_t* c = cc.c;
  cairo_set_source_rgb(c, 1, 1, 1);
  cairo_paint(c);

  // Cells, scaled onto the map area.
  CairoSurface cells = cellImage(t, f.thickness, rock, o.threshold, h_top, L);
  cairo_save(c);  // everything on the map stays inside its frame
  cairo_rectangle(c, L.x0, L.y0, map_w, map_h);
  cairo_clip(c);
  cairo_save(c);
  cairo_translate(c, L.x0, L.y0);
  cairo_scale(c, g.dx * L.scale, g.dy * L.scale);
  cairo_set_source_surface(c, cells.s, 0, 0);
  cairo_pattern_set_filter(cairo_get_source(c), CAIRO_FILTER_GOOD);
  cairo_paint(c);
  cairo_restore(c);

  // Isochrones, labelled on their longest line.
  cairo_set_line_join(c, CAIRO_LINE_JOIN_ROUND);
  std::vector<std::pair<double, double>> placed;  // labels closer than 40 px to an earlier one are left out
  for (double level : roundLevels(o.horizon, kMaxIsochrones)) {
    const std::vector<Polyline> lines = isolines(f.arrival_time, level);
    if (lines.empty()) continue;
    for (const Polyline& l : lines) {
      for (std::size_t k = 0; k < l.points.size(); ++k)
        (k ? cairo_line_to : cairo_move_to)(c, L.px(l.points[k].x), L.py(l.points[k].y));
    }
    cairo_set_source_rgb(c, 0.1, 0.25, 0.6);
    cairo_set_line_width(c, 1.6);
    cairo_stroke(c);
    const Vec2 p = labelPoint(lines);
    const double lx = L.px(p.x) + 3, ly = L.py(p.y) - 3;
    if (std::none_of(placed.begin(), placed.end(), [&](const auto& q) { return std::hypot(q.first - lx, q.second - ly) < 40; })) {
      label(c, lx, ly, isochroneLabel(level), 12);
      placed.emplace_back(lx, ly);
    }
  }

  // Vents.
  for (const Vent& v : vents) {
    const double x = L.px(v.position.x), y = L.py(v.position.y);
    cairo_arc(c, x, y, 6, 0, 2 * M_PI);
    cairo_set_source_rgb(c, 1, 0.25, 0);
    cairo_fill_preserve(c);
    cairo_set_source_rgb(c, 0, 0, 0);
    cairo_set_line_width(c, 1.5);
    cairo_stroke(c);
    label(c, x + 9, y - 8, v.id, 13);
  }
  cairo_restore(c);

  // Frame, title, colour bar, scale bar, north arrow.
  cairo_rectangle(c, L.x0, L.y0, map_w, map_h);
  cairo_set_source_rgb(c, 0.1, 0.1, 0.1);
  cairo_set_line_width(c, 1);
  cairo_stroke(c);
  if (!o.title.empty()) label(c, L.x0, kMargin + 10, o.title, 18, false);
  const double panel_x = L.x0 + map_w + 30, bar_h = std::min(300.0, 0.6 * map_h);
  colourBar(c, panel_x, L.y0 + 40, 22, bar_h, h_top, o);
  double below_bar = L.y0 + bar_h + 90;
  if (rock) {  // the legend of the solidified lava, between the bar and the arrow
    cairo_rectangle(c, panel_x, L.y0 + bar_h + 60, 22, 14);
    cairo_set_source_rgb(c, kRockR / 255, kRockG / 255, kRockB / 255);
    cairo_fill_preserve(c);
    cairo_set_source_rgb(c, 0.1, 0.1, 0.1);
    cairo_set_line_width(c, 1);
    cairo_stroke(c);
    label(c, panel_x + 28, L.y0 + bar_h + 72, "solidified", 12, false);
    below_bar += 40;
  }
  northArrow(c, panel_x + 11, below_bar);
  scaleBar(c, L, wm, L.y0 + map_h + 18);

  cairo_surface_flush(out.s);
  if (cairo_surface_write_to_png(out.s, path.c_str()) != CAIRO_STATUS_SUCCESS)
    throw InputError("cannot write the map image '" + path + "'");
  return L;
}

MapLayout writeProbabilityPng(const std::string& path, const Terrain& t, const EnsembleFields& e,
                              const std::vector<Vent>& vents, MapImageOptions o) {
  ForecastFields f;
  f.thickness = e.inundation_probability;  // the map reads the thickness and arrival layers only
  f.arrival_time = e.arrival_p50;
  o.threshold = 0.05;
  o.scale_top = 1.0;
  o.scale_title = "inundation probability";
  o.scale_unit.clear();
  return writeMapPng(path, t, f, vents, o);
}

}  // namespace lava
