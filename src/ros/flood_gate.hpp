// The flood guard of one input topic.
#pragma once

#include <algorithm>
#include <chrono>

namespace lava::rosnode {

/// A token bucket on wall time (sim time may stand still): at most `rate` messages a second on average with bursts
/// of `rate`. rate <= 0 admits everything.
class FloodGate {
 public:
  explicit FloodGate(double rate = 0.0) : rate_(rate), tokens_(rate), last_(std::chrono::steady_clock::now()) {}
  double rate() const { return rate_; }
  bool admit() {
    if (rate_ <= 0) return true;
    const auto now = std::chrono::steady_clock::now();
    tokens_ = std::min(rate_, tokens_ + rate_ * std::chrono::duration<double>(now - last_).count());
    last_ = now;
    if (tokens_ < 1.0) return false;
    tokens_ -= 1.0;
    return true;
  }

 private:
  double rate_, tokens_;
  std::chrono::steady_clock::time_point last_;
};

}  // namespace lava::rosnode
