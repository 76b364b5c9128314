#include "lava_forecast/core/types.hpp"

namespace lava {

const char* toString(Backend b) {
  switch (b) {
    case Backend::Auto: return "auto";
    case Backend::Cpu: return "cpu";
    case Backend::Cuda: return "cuda";
  }
  return "?";
}
const char* toString(VelocityModel v) { return v == VelocityModel::Green ? "green" : "local"; }
const char* toString(KernelKind k) { return k == KernelKind::Exact ? "exact" : "series"; }

}  // namespace lava
