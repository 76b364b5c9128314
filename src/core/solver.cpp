#include "lava_forecast/core/solver.hpp"

#include <stdexcept>
#include <string>

namespace lava {

void Solver::setStepObserver(StepObserver observer) {
  if (observer) throw std::logic_error(std::string(name()) + " backend: no step observer (its state stays on the device)");
}

}  // namespace lava
