// The contract every decoder of outside data keeps under fuzzing: it returns, or throws
// lava::InputError naming the problem. Anything else (another exception, a crash, a sanitizer report, a hang) is
// a bug. Each target is a libFuzzer entry point; replay_main.cpp runs the same entry point over the seed corpus
// in the ordinary build, so ./scripts/test replays it without clang.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <exception>

#include "lava_forecast/core/types.hpp"

namespace lava_fuzz {

template <class F>
int expectInputErrorOnly(F&& decode) {
  try {
    decode();
  } catch (const lava::InputError&) {
    // the decoder said what was wrong: fine
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz contract broken: %s (not an InputError)\n", e.what());
    std::abort();
  }
  return 0;
}

}  // namespace lava_fuzz
