// The particle state's device buffers, one set per side of the gather.
// Included only by kedadry_cordonnier_cuda.cu: the backend is one translation unit (device code without
// relocatable linking), split into headers by role.
#pragma once

#include <cuda_runtime.h>

#include "cuda_check.cuh"
#include "step_state.cuh"

namespace lava {
namespace {

struct ParticleBuffers {
  DBuf<double> x, y, vol, h, ux, uy, rs, T;
  DBuf<unsigned char> alive;
  explicit ParticleBuffers(BufferRegistry* r) : x(r), y(r), vol(r), h(r), ux(r), uy(r), rs(r), T(r), alive(r) {}
  /// T is allocated only for thermal scenes.
  void reserve(std::size_t n, std::size_t keep, bool thermal, cudaStream_t s) {
    x.reserve(n, s, keep); y.reserve(n, s, keep); vol.reserve(n, s, keep); h.reserve(n, s, keep);
    ux.reserve(n, s, keep); uy.reserve(n, s, keep); rs.reserve(n, s, keep); alive.reserve(n, s, keep);
    if (thermal) T.reserve(n, s, keep);
  }
  Arrays arrays() { return {x.p, y.p, vol.p, h.p, ux.p, uy.p, rs.p, alive.p, T.p}; }
  void swap(ParticleBuffers& o) {
    x.swap(o.x); y.swap(o.y); vol.swap(o.vol); h.swap(o.h); ux.swap(o.ux); uy.swap(o.uy); rs.swap(o.rs);
    T.swap(o.T); alive.swap(o.alive);
  }
};

unsigned bitsFor(unsigned v) {
  unsigned b = 1;
  while (b < 32 && (1ull << b) <= v) ++b;
  return b;
}

}  // namespace
}  // namespace lava
