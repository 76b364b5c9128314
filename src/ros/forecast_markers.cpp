#include "forecast_markers.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "lava_forecast/core/colour_map.hpp"
#include "lava_forecast/core/contours.hpp"
#include "lava_forecast/core/raster_mesh.hpp"

namespace lava {
namespace rosviz {

namespace {

using visualization_msgs::Marker;
using visualization_msgs::MarkerArray;

constexpr double kLift = 2.0;  // [m] lines and labels above the surface, so the mesh does not hide them

std_msgs::ColorRGBA rgba(double r, double g, double b, double a = 1.0) {
  std_msgs::ColorRGBA c;
  c.r = static_cast<float>(r);
  c.g = static_cast<float>(g);
  c.b = static_cast<float>(b);
  c.a = static_cast<float>(a);
  return c;
}
std_msgs::ColorRGBA rgba(const Rgb& c) { return rgba(c.r / 255.0, c.g / 255.0, c.b / 255.0); }

geometry_msgs::Point point(double x, double y, double z) {
  geometry_msgs::Point p;
  p.x = x;
  p.y = y;
  p.z = z;
  return p;
}

Marker base(const std::string& frame, const ros::Time& stamp, const std::string& ns, int id, int type) {
  Marker m;
  m.header.frame_id = frame;
  m.header.stamp = stamp;
  m.ns = ns;
  m.id = id;
  m.type = type;
  m.action = Marker::ADD;
  m.pose.orientation.w = 1.0;
  m.scale.x = m.scale.y = m.scale.z = 1.0;
  m.color = rgba(1, 1, 1);
  return m;
}

Marker text(const std::string& frame, const ros::Time& stamp, const std::string& ns, int id, double x, double y,
            double z, double height, const std::string& s) {
  Marker m = base(frame, stamp, ns, id, Marker::TEXT_VIEW_FACING);
  m.pose.position = point(x, y, z);
  m.scale.x = m.scale.y = 0.0;
  m.scale.z = height;
  m.text = s;
  return m;
}

Marker deleteAll() {
  Marker m;
  m.action = Marker::DELETEALL;
  return m;
}

/// Triangles as rviz wants them: three points per triangle, a colour per point.
template <class Colour>
Marker meshMarker(const TriangleMesh& mesh, Marker m, Colour&& colour) {
  m.points.reserve(mesh.triangles.size());
  m.colors.reserve(mesh.triangles.size());
  for (std::uint32_t k : mesh.triangles) {
    const TriangleMesh::Vertex& v = mesh.vertices[k];
    m.points.push_back(point(v.x, v.y, v.z));
    m.colors.push_back(colour(v.value));
  }
  return m;
}

/// Elevation of the displayed surface (bed + thickness) at (x, y), for lines and labels.
double surfaceAt(const Terrain& t, const Grid<float>& h, double x, double y) {
  if (!t.valid(x, y)) return t.maxElevation();
  const RasterGeometry& g = h.geo;
  const int c = std::clamp(g.colOf(x), 0, g.cols - 1), r = std::clamp(g.rowOf(y), 0, g.rows - 1);
  const double hv = h.at(c, r);
  return t.height(x, y) + (std::isfinite(hv) ? hv : 0.0);
}

/// Isolines of `grid` at `level` as one LINE_LIST (segment pairs) draped over the lava surface; the label goes at
/// the middle of the longest line.
void addIsoline(MarkerArray& out, const ForecastView& v, const Grid<float>& grid, double level, const Grid<float>& h,
                const std::string& ns, int id, double width, const std_msgs::ColorRGBA& colour, const std::string& label) {
  const std::vector<Polyline> lines = isolines(grid, level);
  if (lines.empty()) return;
  Marker m = base(v.frame, v.stamp, ns, id, Marker::LINE_LIST);
  m.scale.x = width;
  m.color = colour;
  for (const Polyline& l : lines) {
    for (std::size_t k = 1; k < l.points.size(); ++k)
      for (const Vec2& p : {l.points[k - 1], l.points[k]})
        m.points.push_back(point(p.x, p.y, surfaceAt(*v.terrain, h, p.x, p.y) + kLift));
  }
  out.markers.push_back(m);
  if (label.empty()) return;
  const Vec2 p = labelPoint(lines);
  out.markers.push_back(text(v.frame, v.stamp, ns + "_labels", id, p.x, p.y,
                             surfaceAt(*v.terrain, h, p.x, p.y) + 3 * kLift, 4 * width, label));
}

/// A vertical colour bar east of the lava (where a view of the flow shows it), with its scale in metres; sized
/// by the flow's extent, at least 1 km.
void addLegend(MarkerArray& out, const ForecastView& v, const TriangleMesh& lava, double h_top) {
  double x_max = -1e300, y_min = 1e300, y_max = -1e300, x_min = 1e300;
  for (const TriangleMesh::Vertex& p : lava.vertices)
    if (p.value >= v.threshold) {
      x_min = std::min(x_min, p.x), x_max = std::max(x_max, p.x);
      y_min = std::min(y_min, p.y), y_max = std::max(y_max, p.y);
    }
  if (x_max < x_min) return;
  const double extent = std::max({x_max - x_min, y_max - y_min, 1000.0});
  const double w = 0.04 * extent, hgt = 0.5 * extent;
  const double x0 = x_max + 0.15 * extent, y0 = 0.5 * (y_min + y_max) - 0.5 * hgt;
  const double z = v.terrain->maxElevation() + 10.0;
  Marker bar = base(v.frame, v.stamp, "legend", 0, Marker::TRIANGLE_LIST);
  constexpr int kSteps = 24;
  for (int k = 0; k < kSteps; ++k) {
    const double ya = y0 + hgt * k / kSteps, yb = y0 + hgt * (k + 1) / kSteps;
    const std_msgs::ColorRGBA c = rgba(thicknessColour(h_top * (k + 0.5) / kSteps, h_top));
    for (const auto& p : {point(x0, ya, z), point(x0 + w, ya, z), point(x0 + w, yb, z), point(x0, ya, z),
                          point(x0 + w, yb, z), point(x0, yb, z)}) {
      bar.points.push_back(p);
      bar.colors.push_back(c);
    }
  }
  out.markers.push_back(bar);
  const double th = w;  // text height [m]: about 9 px in the shipped view of a 1 km flow
  char buf[48];
  for (int k = 0; k <= 2; ++k) {
    std::snprintf(buf, sizeof buf, "%g m", h_top * k / 2);
    out.markers.push_back(text(v.frame, v.stamp, "legend", 1 + k, x0 - 1.5 * w, y0 + hgt * k / 2, z, th, buf));
  }
  out.markers.push_back(text(v.frame, v.stamp, "legend", 4, x0 + 0.5 * w, y0 + hgt + 0.6 * w, z, th, "lava thickness"));
}

/// Every marker's points (lists) or position (single shapes) moved into the map frame.
MarkerArray inMapFrame(MarkerArray a, const MapFrame& map) {
  for (Marker& m : a.markers) {
    if (m.action == Marker::DELETEALL) continue;
    if (m.points.empty()) {
      m.pose.position.x -= map.origin.x;
      m.pose.position.y -= map.origin.y;
    }
    for (geometry_msgs::Point& p : m.points) {
      p.x -= map.origin.x;
      p.y -= map.origin.y;
    }
  }
  return a;
}

}  // namespace

MarkerArray terrainMarkers(const Terrain& t, const std::string& frame, const ros::Time& stamp, const MapFrame& map,
                           std::size_t max_vertices) {
  MarkerArray out;
  out.markers.push_back(deleteAll());
  const TriangleMesh mesh = terrainMesh(t, max_vertices);
  Marker m = base(frame, stamp, "terrain", 0, Marker::TRIANGLE_LIST);
  out.markers.push_back(meshMarker(mesh, m, [](double shade) {
    const double g = 0.12 + 0.75 * (std::isfinite(shade) ? shade : 0.5);
    return rgba(g, g, 0.97 * g);
  }));
  return inMapFrame(std::move(out), map);
}

MarkerArray forecastMarkers(const ForecastView& v) {
  MarkerArray out;
  out.markers.push_back(deleteAll());
  const Terrain& t = *v.terrain;
  const ForecastFields& f = *v.fields;
  const double dx = t.geometry().dx;

  const double h_top = thicknessScaleTop(f.thickness);
  const TriangleMesh lava = lavaSurfaceMesh(t, f.thickness, v.threshold, kLavaVertices);
  if (lava.triangleCount() > 0)
    out.markers.push_back(meshMarker(lava, base(v.frame, v.stamp, "lava_surface", 0, Marker::TRIANGLE_LIST),
                                     [h_top](double h) { return rgba(thicknessColour(h, h_top)); }));
  addLegend(out, v, lava, h_top);

  int id = 0;
  for (const VentLabel& vent : v.vents) {
    const double z = t.valid(vent.position.x, vent.position.y) ? surfaceAt(t, f.thickness, vent.position.x, vent.position.y)
                                                               : t.maxElevation();
    Marker s = base(v.frame, v.stamp, "vents", id, Marker::SPHERE);
    s.pose.position = point(vent.position.x, vent.position.y, z + kLift);
    s.scale.x = s.scale.y = s.scale.z = 3.0 * dx;
    s.color = rgba(1.0, 0.25, 0.0);
    out.markers.push_back(s);
    char buf[96];
    std::snprintf(buf, sizeof buf, "%s: %g m3/s", vent.id.c_str(), vent.rate);
    out.markers.push_back(text(v.frame, v.stamp, "vent_labels", id, vent.position.x, vent.position.y,
                               z + 3 * dx + kLift, 2.0 * dx, buf));
    ++id;
  }

  id = 0;
  for (double level : roundLevels(v.horizon, kMaxIsochrones))
    addIsoline(out, v, f.arrival_time, level, f.thickness, "isochrones", id++, 0.4 * dx, rgba(0.55, 0.85, 1.0, 0.9),
               isochroneLabel(level));
  // The front at the horizon: where the thickness crosses the inundation threshold.
  addIsoline(out, v, f.thickness, v.threshold, f.thickness, "front", 0, 0.8 * dx, rgba(1.0, 1.0, 0.3), "");
  return inMapFrame(std::move(out), v.map);
}

}  // namespace rosviz
}  // namespace lava
