// What one strip of a forecast split by space (split_solver.hpp) sees of the strips beside it. A backend that
// can hold a strip calls it at fixed points of its step; every strip calls the same sequence, so each call is a
// meeting point of all strips.
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <vector>

#include "lava_forecast/core/particles.hpp"

namespace lava {

class Halo {
 public:
  virtual ~Halo() = default;
  /// This step's strip [lo, hi) [m] and the halo width [m]: particles with lo + width <= x < hi - width are
  /// interior, seen by no other strip. Read at the start of a step, before beginStep.
  struct Bounds {
    double lo, hi, width;
  };
  virtual Bounds bounds() const = 0;
  /// At the start of a step, with the strip's own particles in `p` (it may gain or lose some to the strips
  /// beside it): `p` becomes its own particles with, around them, copies (ghosts) of the neighbouring strips'
  /// particles within one interaction radius [m] of its edges, lower strips' first, so that the local order is
  /// the global one. Its own particles are [first, last); the ghosts are the slots before and after them.
  /// A backend may keep its interior particles (bounds()) out of `p`: no other strip sees them, and they go
  /// between its left ghosts and the rest of its own particles.
  virtual void beginStep(ParticleSet& p, std::size_t& first, std::size_t& last) = 0;
  /// The step's local slots whose values the strips beside it read, in the order exchangePacked sends them.
  const std::vector<std::uint32_t>& sendSlots() const { return send_; }
  /// The step's ghost slots, ascending, in the order exchangePacked receives them.
  const std::vector<std::uint32_t>& ghostSlots() const { return ghosts_; }
  /// After a pass that neighbours read: `fields` values of each send slot go out (send[f * sends + s]) and each
  /// ghost receives what its owner's pass wrote (recv[f * ghosts + g]), so the next pass sees every neighbour as
  /// the strip that owns it computed it. Device backends pack and unpack on the device.
  virtual void exchangePacked(int fields, const double* send, double* recv) = 0;
  /// exchangePacked for fields held in host arrays indexed by local slot.
  void exchange(std::initializer_list<double*> fields);
  /// The minimum of `v` over all strips (the step limits, so that every strip takes the same step).
  virtual double min(double v) = 0;

 protected:
  std::vector<std::uint32_t> send_, ghosts_;  ///< set by beginStep
  std::vector<double> packed_send_, packed_recv_;
};

}  // namespace lava
