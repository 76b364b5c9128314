// GPU tests skip, saying why, where no CUDA device is usable (the CPU-only CI machine), so the suite runs anywhere.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "lava_forecast/backends/solver_factory.hpp"
#include "lava_forecast/core/solver.hpp"

#define REQUIRE_GPU()                                                          \
  do {                                                                         \
    std::string why;                                                           \
    if (!lava::cudaAvailable(&why)) GTEST_SKIP() << "no usable GPU: " << why;  \
  } while (0)
