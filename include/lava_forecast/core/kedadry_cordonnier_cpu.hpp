// CPU backend of the Green-kernel lava model.
//
// Kedadry Y., Cordonnier G. (2024). Fast simulation of viscous lava flow using Green's functions as a smoothing
// kernel. Eurographics 2024 Posters. Decisions on the paper's loose points are in docs/method.md.
#pragma once

#include <memory>
#include <vector>

#include "lava_forecast/core/halo.hpp"
#include "lava_forecast/core/neighbor_grid.hpp"
#include "lava_forecast/core/solver.hpp"

namespace lava {

class KedadryCordonnier2024Cpu final : public Solver {
 public:
  KedadryCordonnier2024Cpu(const Numerics& num, std::shared_ptr<const Terrain> terrain);

  const char* name() const override { return "cpu"; }
  void setTerrain(std::shared_ptr<const Terrain> terrain) override;
  void addParticles(const std::vector<Vec2>& positions, const std::vector<double>& volumes,
                    double temperature = std::numeric_limits<double>::quiet_NaN()) override;
  void setParticles(const ParticleSet& particles) override;
  ParticleSet particles() const override { return p_; }
  std::size_t size() const override { return p_.size(); }
  double time() const override { return t_; }
  void setTime(double t) override { t_ = t; }
  StepStats advance(double t_target) override;
  double residentVolume() const override { return p_.totalVolume(); }
  double outflowVolume() const override { return outflow_; }
  void setOutflowVolume(double v) override { outflow_ = v; }
  std::vector<double> clearance(const std::vector<Vec2>& points, double radius) const override;
  void setStepObserver(StepObserver observer) override { observer_ = std::move(observer); }
  /// Holds one strip of a forecast split by space (split_solver.hpp): every step meets the other strips through
  /// `halo` (null: a whole forecast). Between advances the solver holds only its own particles.
  void setHalo(Halo* halo) { halo_ = halo; }

  /// One evaluation of thickness, surface gradient and velocity at the current positions for a step of at most
  /// `horizon` [s]; returns the stable step [s]. Public so tests can check fields without moving particles.
  double computeFields(double horizon = std::numeric_limits<double>::infinity());
  const std::vector<double>& surfaceGradientX() const { return gsx_; }
  const std::vector<double>& surfaceGradientY() const { return gsy_; }
  const std::vector<double>& surface() const { return s_; }
  /// Whether the last step's loops forked OpenMP threads (docs/method.md, "Threads on the CPU").
  bool forked() const { return fork_; }

 private:
  /// computeFields with the thermal terms compiled in or out (ThermalOptions::enabled), so an isothermal scene
  /// runs no code that reads a temperature.
  template <bool kThermal>
  double fields(double horizon);
  /// Corrected gradient of the surface S, flux q0 and speed u0; the first pass of a step also sets the
  /// concentration gradient, the mobility and the capped diffusivity, and returns the diffusive step limits.
  template <bool kThermal>
  DiffusiveLimits gradients(const double* S, bool first);
  /// The backward-Euler surface S* of a step dt [s], by Jacobi sweeps (docs/method.md), into sstar_.
  void relaxSurface(double dt);
  void cool(double dt);
  /// Merges over-stacked particles in mutually nearest pairs (docs/method.md), at the positions and areas of the
  /// last computeFields; an absorbed particle keeps volume 0 until removeOutflow drops it.
  void mergeOverStacked();
  NeighborGrid::Periodicity periodicity() const;
  void removeOutflow();
  /// Split forecasts: drops the ghosts at the end of a step, keeping this strip's own particles in order.
  void keepOwn();
  /// Whether particle i's step limits count: a ghost's do not, since a ghost at the halo's outer edge misses
  /// part of its neighbourhood; its owner's count.
  bool ownsLimits(std::ptrdiff_t i) const {
    return !halo_ || (static_cast<std::size_t>(i) >= own_first_ && static_cast<std::size_t>(i) < own_last_);
  }

  std::shared_ptr<const Terrain> terrain_;
  ParticleSet p_;
  double t_ = 0.0;
  double outflow_ = 0.0;
  NeighborGrid grid_;
  std::vector<double> area_, rs_, s_, cgx_, cgy_, gsx_, gsy_, q0x_, q0y_, u0_;
  std::vector<double> mob_;  ///< thermal only: c(T_i) times the Bingham plug factor [1/(m s)]
  std::vector<double> dif_;  ///< capped lubrication diffusivity D_i [m2/s]
  std::vector<double> sstar_, da_, db_;  ///< semi-implicit surface [m] and its Jacobi iterates of S* - S [m]
  /// Each particle's neighbours within its support, as the thickness pass found them (the gradient passes and
  /// the sweeps' couplings replay them): particle i's are nbr_[nbr_thread_[i]][nbr_first_[i] ...] (count
  /// nbr_count_[i]), one buffer per thread, found with radius nbr_radius_[i] [m].
  std::vector<std::vector<std::uint32_t>> nbr_;
  std::vector<std::uint32_t> nbr_thread_, nbr_count_;
  std::vector<std::size_t> nbr_first_;
  std::vector<double> nbr_radius_;
  /// f(j, dx, dy, r2) for particle i's neighbours within radius R: the thickness pass's list where it used R
  /// (a strip's ghosts take their owners' supports after it), else a search.
  template <class F>
  void forEachWithin(std::size_t i, double R, F&& f) const;
  /// The Jacobi sweeps' matrix, one row per particle in the grid's visiting order: row i is couplings
  /// [row_[i], row_[i + 1]) of neighbours col_ with weights a_ [1/s per m of surface], and its diagonal diag_.
  std::vector<std::size_t> row_;
  std::vector<std::uint32_t> col_;
  std::vector<double> a_, diag_;
  std::vector<std::uint32_t> partner_;   ///< merging: nearest over-stacked neighbour, or kNoPartner
  std::vector<double> pdx_, pdy_;        ///< merging: position minus the partner's (minimum image) [m]
  /// The last stable step before any output time clipped it [s] (0: none yet): a semi-implicit step grows from
  /// it by at most kImplicitGrowth, so that the surface is relaxed for about the step that is then taken.
  double dt_prev_ = 0.0;
  /// Neighbour pairs the last thickness and convolution passes visited; below kMinPairsToFork the next step runs
  /// on one thread (docs/method.md, "Threads on the CPU").
  std::size_t pairs_ = 0;
  bool fork_ = true;
  StepObserver observer_;
  Halo* halo_ = nullptr;
  std::size_t own_first_ = 0, own_last_ = 0;  ///< split forecasts: this strip's own particles in p_ this step
};

}  // namespace lava
