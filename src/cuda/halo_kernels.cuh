// Split forecasts (core/split_solver.hpp): the values the strips beside this one read, packed on the device for
// one copy to the host; the ghosts' values, unpacked from one copy; and the ghosts dropped before they move.
// Included only by kedadry_cordonnier_cuda.cu: the backend is one translation unit (device code without
// relocatable linking), split into headers by role.
#pragma once

#include <cuda_runtime.h>
#include <math_constants.h>

#include "step_state.cuh"

namespace lava {
namespace {

/// Up to kMax per-slot values of a pass, each word `word` of `stride` doubles per slot (the convolution's
/// float4 record is two words, moved as bits).
struct HaloFields {
  static constexpr int kMax = 6;
  double* base[kMax];
  int stride[kMax];
  int word[kMax];
  int count = 0;
  void add(double* b, int s = 1, int w = 0) {
    base[count] = b;
    stride[count] = s;
    word[count] = w;
    ++count;
  }
  void addRecord(float4* r) {  // two 8-byte words of 16-byte records
    add(reinterpret_cast<double*>(r), 2, 0);
    add(reinterpret_cast<double*>(r), 2, 1);
  }
};

/// out[f * count + s] = field f at slot pos[s].
__global__ void haloPackDevice(std::size_t count, const unsigned* pos, HaloFields f, double* out) {
  const std::size_t s = globalThread();
  if (s >= count) return;
  for (int k = 0; k < f.count; ++k) out[k * count + s] = f.base[k][static_cast<std::size_t>(pos[s]) * f.stride[k] + f.word[k]];
}

/// Field f at slot pos[g] = in[f * count + g].
__global__ void haloUnpackDevice(std::size_t count, const unsigned* pos, HaloFields f, const double* in) {
  const std::size_t g = globalThread();
  if (g >= count) return;
  for (int k = 0; k < f.count; ++k) f.base[k][static_cast<std::size_t>(pos[g]) * f.stride[k] + f.word[k]] = in[k * count + g];
}

/// Splits a strip's own particles: interior ones (Halo::Bounds) stay on the device, the rest go through the
/// host's exchange with the other strips.
__global__ void interiorFlagsDevice(std::size_t n, const double* x, double lo, double hi, unsigned char* interior,
                                    unsigned char* boundary) {
  const std::size_t i = globalThread();
  if (i >= n) return;
  const bool in = x[i] >= lo && x[i] < hi;
  interior[i] = in;
  boundary[i] = !in;
}

/// inv[order[i]] = i: the sorted position of each slot before the sort.
__global__ void inverseOrderDevice(std::size_t n, const unsigned* order, unsigned* inv) {
  const std::size_t i = globalThread();
  if (i < n) inv[order[i]] = static_cast<unsigned>(i);
}

/// Local slots, in place, to their sorted positions.
__global__ void sortedSlotsDevice(std::size_t count, const unsigned* inv, unsigned* slots) {
  const std::size_t k = globalThread();
  if (k < count) slots[k] = inv[slots[k]];
}

/// Ghosts (slots whose place before the sort, `order`, lies outside [first, last)) die without outflow: their
/// owners move them, and count what leaves the map.
__global__ void dropGhostsDevice(std::size_t n, const unsigned* order, unsigned first, unsigned last,
                                 unsigned char* alive) {
  const std::size_t i = globalThread();
  if (i < n && (order[i] < first || order[i] >= last)) alive[i] = 0;
}

/// Ghosts' step limits do not count (one at the halo's outer edge misses part of its neighbourhood): +inf.
__global__ void maskGhostLimitsDevice(std::size_t n, const unsigned* order, unsigned first, unsigned last,
                                      double* a, double* b) {
  const std::size_t i = globalThread();
  if (i >= n || (order[i] >= first && order[i] < last)) return;
  a[i] = CUDART_INF;
  if (b) b[i] = CUDART_INF;
}

}  // namespace
}  // namespace lava
