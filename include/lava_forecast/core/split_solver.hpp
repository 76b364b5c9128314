// One forecast split by space over several solvers (one per GPU for forecasts beyond one card's comfortable
// size). Each strip of x holds its own particles and, for the length of a step, ghosts of its neighbours'
// particles within one interaction radius of its edges; after every pass that neighbours read, the ghosts take
// the values their owners computed (halo.hpp), and every step limit is the minimum over all strips. So each
// particle sees the neighbourhood it sees in one solver, and the split forecast is the one-solver forecast but
// for the order of floating-point sums (docs/method.md, "One forecast over several GPUs").
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "lava_forecast/core/halo.hpp"
#include "lava_forecast/core/solver.hpp"

namespace lava {

class SplitSolver final : public Solver {
 public:
  /// Builds strip `strip`'s solver, which meets the other strips through `halo` at every step.
  using StripMaker =
      std::function<std::unique_ptr<Solver>(int strip, const Numerics&, std::shared_ptr<const Terrain>, Halo* halo)>;
  /// `strips` >= 1 solvers from `make`. Throws InputError on a terrain periodic in x (the strips cut x).
  SplitSolver(int strips, const Numerics& num, std::shared_ptr<const Terrain> terrain, const StripMaker& make);
  ~SplitSolver() override;

  const char* name() const override;
  void setTerrain(std::shared_ptr<const Terrain> terrain) override;
  void addParticles(const std::vector<Vec2>& positions, const std::vector<double>& volumes,
                    double temperature = std::numeric_limits<double>::quiet_NaN()) override;
  void setParticles(const ParticleSet& particles) override;
  /// Every strip's particles, strip after strip.
  ParticleSet particles() const override;
  std::size_t size() const override;
  double time() const override;
  void setTime(double t) override;
  /// Each strip steps on a thread of its own. A strip that fails (a device lost) stops the others; every strip
  /// then goes back to its state before this advance, and the error names the strip. Nothing is lost.
  StepStats advance(double t_target) override;
  double residentVolume() const override;
  double outflowVolume() const override;
  void setOutflowVolume(double v) override;
  std::vector<double> clearance(const std::vector<Vec2>& points, double radius) const override;
  void setStepObserver(StepObserver observer) override;

  /// How far ghosts reach past a strip's edges [m]: the widest neighbourhood any pass reads (the largest
  /// thickness support, the Green radius cap, and twice the merge spacing, since a merge partner's own nearest
  /// neighbour decides the pair).
  static double haloWidth(const Numerics& num);
  int strips() const;
  /// Particles each strip holds [count]: the load balance.
  std::vector<std::size_t> stripSizes() const;
  /// The strips' left edges [m] after the first, ascending; a strip is never narrower than twice haloWidth, so
  /// ghosts come from the two strips beside it only.
  std::vector<double> edges() const;

 protected:
  void numericsChanged() override;

 private:
  struct Exchange;
  /// Moves the strip edges to the particles' x quantiles when the largest strip holds over a fifth more than
  /// its share (`held`: each strip's particles); particles move to their new strips at the next step.
  void rebalance(const std::vector<ParticleSet>& held);
  /// Strip edges at the quantiles of the particles' x [m], each strip at least twice haloWidth wide.
  void placeEdges(std::vector<double> xs);
  std::shared_ptr<const Terrain> terrain_;
  std::unique_ptr<Exchange> ex_;
  std::vector<std::unique_ptr<Solver>> solvers_;
};

}  // namespace lava
