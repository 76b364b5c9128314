// The one interface every backend implements; backends/solver_factory.hpp chooses one.
#pragma once

#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "lava_forecast/core/numerics.hpp"
#include "lava_forecast/core/particles.hpp"
#include "lava_forecast/core/raster.hpp"
#include "lava_forecast/core/scene.hpp"
#include "lava_forecast/core/terrain.hpp"

namespace lava {

struct StepStats {
  std::size_t steps = 0;
  double dt_min = 0.0;  ///< smallest step taken [s]
  double dt_max = 0.0;  ///< largest step taken [s]
};

/// What a step observer sees after every step, on the host (tests and debugging: Solver::setStepObserver).
struct StepView {
  double t = 0.0;   ///< time after the step [s]
  double dt = 0.0;  ///< the step's length [s]
  double dt_stable = 0.0;  ///< the controller's stable step, before the last step of advance() is fitted [s]
  const ParticleSet* particles = nullptr;  ///< after the move and the outflow; h, u are the step's fields
  /// Fastest 0-th order lubrication speed D_i/h_i |grad S_i| of the step's fields [m/s]: no velocity may exceed it.
  double max_lubrication_speed = 0.0;
  double resident = 0.0;  ///< [m3]
  double outflow = 0.0;   ///< [m3]
  double total_before = 0.0;  ///< resident + outflow before the step [m3]: a step creates and loses nothing
};
using StepObserver = std::function<void(const StepView&)>;

/// A particle solver of the Kedadry & Cordonnier (2024) model. It owns the particles and the outflow count;
/// vents, schedules and output layers belong to the ForecastDriver.
class Solver {
 public:
  virtual ~Solver() = default;
  virtual const char* name() const = 0;

  /// Replaces the bed. Particles that now stand on no data or off the map become outflow at the next step.
  virtual void setTerrain(std::shared_ptr<const Terrain> terrain) = 0;
  /// New lava at `temperature` [K] (thermal scenes; NaN: ThermalOptions::eruption_temperature).
  virtual void addParticles(const std::vector<Vec2>& positions, const std::vector<double>& volumes,
                            double temperature = std::numeric_limits<double>::quiet_NaN()) = 0;
  virtual void setParticles(const ParticleSet& particles) = 0;
  /// Copies the state to the host (for outputs; not called per step).
  virtual ParticleSet particles() const = 0;
  virtual std::size_t size() const = 0;

  virtual double time() const = 0;  ///< [s]
  virtual void setTime(double t) = 0;
  /// Steps adaptively from time() to exactly t_target.
  virtual StepStats advance(double t_target) = 0;

  virtual double residentVolume() const = 0;  ///< sum of particle volumes [m3]
  virtual double outflowVolume() const = 0;   ///< volume removed at map edges and nodata since creation [m3]
  virtual void setOutflowVolume(double v) = 0;

  /// Distance [m] from each query point to its nearest particle; +inf when none lies within `radius`.
  virtual std::vector<double> clearance(const std::vector<Vec2>& points, double radius) const = 0;

  const Numerics& numerics() const { return num_; }
  /// Changes the lava from the next step on (a viscosity that rises as the flow cools or degasses, or a
  /// revised observation); particles keep their positions and volumes.
  void setLava(const LavaProperties& lava) {
    num_.lava = lava;
    numericsChanged();
  }
  /// Thermal scenes: replaces the viscosity law from the next step on (an ensemble member's scaled viscosity).
  void setViscosityModel(const rheology::ViscosityModel& v) {
    num_.thermal.viscosity = v;
    numericsChanged();
  }
  /// Calls `observer` after every step (an empty one stops). Backends that keep the state on a device throw
  /// std::logic_error: a per-step copy is what they exist to avoid.
  virtual void setStepObserver(StepObserver observer);

 protected:
  explicit Solver(const Numerics& num) : num_(num) {}
  /// num_ changed: backends that copied it (to a device) copy it again.
  virtual void numericsChanged() {}
  Numerics num_;
};

using SolverMaker = std::function<std::unique_ptr<Solver>(const Numerics&, std::shared_ptr<const Terrain>)>;

}  // namespace lava
