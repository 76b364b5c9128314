// Host-side particle state, structure of arrays. The CUDA backend mirrors it with d_ arrays.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

namespace lava {

/// Depth-averaged lava particles. A particle carries a volume, which changes only when it absorbs another
/// (merging of over-stacked particles, docs/method.md); its thickness is recomputed from its neighbours every
/// step, so the area it covers is volume / thickness.
struct ParticleSet {
  std::vector<double> x, y;    ///< position [m]
  std::vector<double> volume;  ///< lava volume [m3]; grows only by merging
  std::vector<double> h;       ///< thickness at the last step [m]
  std::vector<double> ux, uy;  ///< depth-averaged velocity at the last step [m/s]
  std::vector<double> support; ///< thickness-kernel support radius R_i [m]; 0 = not yet set (nominal)
  std::vector<double> T;       ///< temperature [K]; empty when the scene is isothermal (ThermalOptions)

  /// Every field, in the order above (T last: empty when isothermal), for copying whole sets field by field.
  static constexpr int kFields = 8;
  std::array<std::vector<double>*, kFields> fields() { return {&x, &y, &volume, &h, &ux, &uy, &support, &T}; }
  std::array<const std::vector<double>*, kFields> fields() const {
    return {&x, &y, &volume, &h, &ux, &uy, &support, &T};
  }

  std::size_t size() const { return x.size(); }
  void resize(std::size_t n) {
    x.resize(n); y.resize(n); volume.resize(n); h.resize(n); ux.resize(n); uy.resize(n); support.resize(n);
    if (!T.empty()) T.resize(n);
  }
  void push(double px, double py, double v) {
    x.push_back(px); y.push_back(py); volume.push_back(v); h.push_back(0.0); ux.push_back(0.0); uy.push_back(0.0);
    support.push_back(0.0);
  }
  /// Appends particle i of `from`, every field (the temperature where `from` carries one).
  void append(const ParticleSet& from, std::size_t i) {
    push(from.x[i], from.y[i], from.volume[i]);
    h.back() = from.h[i]; ux.back() = from.ux[i]; uy.back() = from.uy[i]; support.back() = from.support[i];
    if (!from.T.empty()) T.push_back(from.T[i]);
  }
  double totalVolume() const {
    double s = 0.0;
    for (double v : volume) s += v;
    return s;
  }
};

}  // namespace lava
