// The message of the InputError that `f` throws, or "" when it throws none: for tests that a refusal names the
// problem.
#pragma once

#include <functional>
#include <string>

#include "lava_forecast/core/types.hpp"

namespace lava::testing_worlds {

inline std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace lava::testing_worlds
