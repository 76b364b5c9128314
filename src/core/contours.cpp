#include "lava_forecast/core/contours.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <unordered_map>
#include <utility>

namespace lava {

double Polyline::length() const {
  double l = 0;
  for (std::size_t i = 1; i < points.size(); ++i) l += std::hypot(points[i].x - points[i - 1].x, points[i].y - points[i - 1].y);
  return l;
}

namespace {

// An edge between two neighbouring cell centres: (c, r) to (c+1, r) when horizontal, to (c, r+1) when vertical.
// Both squares that share an edge compute its crossing from the same two values, so chained points match exactly.
struct EdgeKey {
  static std::int64_t make(int c, int r, bool vertical, int cols) {
    return 2 * (static_cast<std::int64_t>(r) * cols + c) + (vertical ? 1 : 0);
  }
};

Vec2 crossing(const Grid<float>& g, std::int64_t key, double level) {
  const int cols = g.geo.cols;
  const bool vertical = key & 1;
  const std::int64_t node = key >> 1;
  const int c = static_cast<int>(node % cols), r = static_cast<int>(node / cols);
  const int c2 = vertical ? c : c + 1, r2 = vertical ? r + 1 : r;
  const double v1 = g.at(c, r), v2 = g.at(c2, r2);
  const double t = v2 != v1 ? (level - v1) / (v2 - v1) : 0.5;
  const double x1 = g.geo.cellCentreX(c), y1 = g.geo.cellCentreY(r);
  return {x1 + t * (g.geo.cellCentreX(c2) - x1), y1 + t * (g.geo.cellCentreY(r2) - y1)};
}

}  // namespace

std::vector<Polyline> isolines(const Grid<float>& g, double level) {
  const int cols = g.geo.cols, rows = g.geo.rows;
  std::vector<std::pair<std::int64_t, std::int64_t>> seg;
  for (int r = 0; r + 1 < rows; ++r)
    for (int c = 0; c + 1 < cols; ++c) {
      // Corners clockwise from the north-west: a (c, r), b (c+1, r), d (c+1, r+1), e (c, r+1).
      const double v[4] = {g.at(c, r), g.at(c + 1, r), g.at(c + 1, r + 1), g.at(c, r + 1)};
      if (std::isnan(v[0]) || std::isnan(v[1]) || std::isnan(v[2]) || std::isnan(v[3])) continue;
      bool in[4];
      for (int k = 0; k < 4; ++k) in[k] = v[k] >= level;
      // Sides in the same order: north (a-b), east (b-d), south (e-d), west (a-e); side k joins corners k, k+1.
      const std::array<std::int64_t, 4> side = {EdgeKey::make(c, r, false, cols), EdgeKey::make(c + 1, r, true, cols),
                                                EdgeKey::make(c, r + 1, false, cols), EdgeKey::make(c, r, true, cols)};
      int crossed[4], n = 0;
      for (int k = 0; k < 4; ++k)
        if (in[k] != in[(k + 1) % 4]) crossed[n++] = k;
      if (n == 2) {
        seg.emplace_back(side[crossed[0]], side[crossed[1]]);
      } else if (n == 4) {
        // Saddle: when the centre is inside, the inside corners join through it and the lines cut off the
        // outside corners; otherwise they cut off the inside ones. Corner k is cut off by sides k-1 and k.
        const bool centre_in = 0.25 * (v[0] + v[1] + v[2] + v[3]) >= level;
        for (int k = 0; k < 4; ++k)
          if (in[k] != centre_in) seg.emplace_back(side[(k + 3) % 4], side[k]);
      }
    }

  // Chain segments through shared edges (an edge belongs to at most two segments).
  std::unordered_map<std::int64_t, std::array<int, 2>> at;
  at.reserve(2 * seg.size());
  for (int s = 0; s < static_cast<int>(seg.size()); ++s)
    for (std::int64_t e : {seg[s].first, seg[s].second}) {
      auto it = at.emplace(e, std::array<int, 2>{-1, -1}).first;
      (it->second[0] < 0 ? it->second[0] : it->second[1]) = s;
    }
  std::vector<char> used(seg.size(), 0);
  auto other = [&](std::int64_t e, int s) {
    const std::array<int, 2>& a = at[e];
    const int o = a[0] == s ? a[1] : a[0];
    return o >= 0 && !used[o] ? o : -1;
  };
  // Walks from segment s through its end `e`, appending edges until the chain stops or closes.
  auto walk = [&](int s, std::int64_t e, std::vector<std::int64_t>& out) {
    for (int next = other(e, s); next >= 0; next = other(e, s)) {
      used[next] = 1;
      e = seg[next].first == e ? seg[next].second : seg[next].first;
      out.push_back(e);
      s = next;
    }
  };
  std::vector<Polyline> lines;
  for (int s = 0; s < static_cast<int>(seg.size()); ++s) {
    if (used[s]) continue;
    used[s] = 1;
    std::vector<std::int64_t> fwd{seg[s].second}, back;
    walk(s, seg[s].second, fwd);
    if (fwd.back() != seg[s].first) walk(s, seg[s].first, back);  // an open line: extend the other way too
    Polyline p;
    for (auto it = back.rbegin(); it != back.rend(); ++it) p.points.push_back(crossing(g, *it, level));
    p.points.push_back(crossing(g, seg[s].first, level));
    for (std::int64_t e : fwd) p.points.push_back(crossing(g, e, level));
    lines.push_back(std::move(p));
  }
  return lines;
}

Vec2 labelPoint(const std::vector<Polyline>& lines) {
  std::size_t best = 0;
  double best_len = -1;
  for (std::size_t k = 0; k < lines.size(); ++k) {
    const double len = lines[k].length();
    if (len > best_len) best = k, best_len = len;
  }
  const std::vector<Vec2>& p = lines[best].points;
  return p[p.size() / 2];
}

std::string isochroneLabel(double t) {
  char buf[32];
  if (t >= 3600 && std::fmod(t, 3600) == 0) std::snprintf(buf, sizeof buf, "%g h", t / 3600);
  else if (t >= 60) std::snprintf(buf, sizeof buf, "%g min", t / 60);
  else std::snprintf(buf, sizeof buf, "%g s", t);
  return buf;
}

std::vector<double> roundLevels(double t_max, int max_levels) {
  std::vector<double> out;
  if (!(t_max > 0) || max_levels < 1) return out;
  // Clock-friendly steps [s]: 1-30 s, 1-30 min, 1-12 h, then whole days.
  static const double kSteps[] = {1, 2, 5, 10, 15, 30, 60, 120, 300, 600, 900, 1800, 3600, 7200, 10800, 21600, 43200};
  double step = 0;
  for (double s : kSteps)
    if (step == 0 && t_max / s <= max_levels) step = s;
  for (double days = 1; step == 0; days *= 2)
    if (t_max / (days * 86400) <= max_levels) step = days * 86400;
  for (double t = step; t <= t_max * (1 + 1e-12); t += step) out.push_back(t);
  return out;
}

}  // namespace lava
