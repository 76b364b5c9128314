// Checks after every CUDA call and launch, the solver's device scope, and the device buffer.
// Included only by kedadry_cordonnier_cuda.cu: the backend is one translation unit (device code without
// relocatable linking), split into headers by role.
#pragma once

#include <cuda_runtime.h>

#include <algorithm>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "lava_forecast/core/green_kernel.hpp"
#include "lava_forecast/core/neighbor_grid.hpp"
#include "lava_forecast/core/sph_kernel.hpp"

#define LAVA_CUDA_CHECK(expr)                                                                                    \
  do {                                                                                                           \
    const cudaError_t lava_err_ = (expr);                                                                        \
    if (lava_err_ != cudaSuccess)                                                                                \
      throw std::runtime_error(std::string(__FILE__) + ":" + std::to_string(__LINE__) + ": " #expr ": " +        \
                               cudaGetErrorName(lava_err_) + " (" + cudaGetErrorString(lava_err_) + ")");        \
  } while (0)
/// After every kernel launch: configuration errors at once; LAVA_CUDA_SYNC_CHECK=1 builds also synchronise.
#ifdef LAVA_CUDA_SYNC_CHECK
#define LAVA_CUDA_LAUNCH_CHECK()                 \
  do {                                           \
    LAVA_CUDA_CHECK(cudaGetLastError());         \
    LAVA_CUDA_CHECK(cudaDeviceSynchronize());    \
  } while (0)
#else
#define LAVA_CUDA_LAUNCH_CHECK() LAVA_CUDA_CHECK(cudaGetLastError())
#endif

namespace lava {
namespace {

/// Makes `device` current for a scope and restores the caller's: every public call of a solver runs on the
/// solver's own GPU, whichever thread makes it (ensemble members spread over GPUs, core/solver_batch.hpp).
class DeviceScope {
 public:
  explicit DeviceScope(int device) {
    LAVA_CUDA_CHECK(cudaGetDevice(&caller_));
    if (caller_ == device) caller_ = -1;
    else LAVA_CUDA_CHECK(cudaSetDevice(device));
  }
  ~DeviceScope() {
    if (caller_ >= 0) cudaSetDevice(caller_);
  }
  DeviceScope(const DeviceScope&) = delete;
  DeviceScope& operator=(const DeviceScope&) = delete;

 private:
  int caller_ = -1;
};

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMinNeighbours = 7;  // as the CPU
constexpr int kBlock = 128;

inline unsigned blocksFor(std::size_t n) { return static_cast<unsigned>((n + kBlock - 1) / kBlock); }


/// Every device buffer of a solver, so that what depends on their addresses (the captured CUDA graph bakes them
/// into its launches) is derived from one list that a new buffer joins where it is declared.
class BufferRegistry {
 public:
  void add(const void* const* slot) { slots_.push_back(slot); }
  /// The buffers' current device addresses, in declaration order.
  std::vector<const void*> addresses() const {
    std::vector<const void*> a;
    a.reserve(slots_.size());
    for (const void* const* s : slots_) a.push_back(*s);
    return a;
  }

 private:
  std::vector<const void* const*> slots_;
};

/// A device array that grows on demand; declared with the solver's registry (`DBuf<double> d_x{&buffers}`), or
/// without one for a temporary no graph sees.
template <class T>
struct DBuf {
  T* p = nullptr;
  std::size_t cap = 0;
  explicit DBuf(BufferRegistry* r = nullptr) {
    if (r) r->add(reinterpret_cast<const void* const*>(&p));
  }
  DBuf(const DBuf&) = delete;
  DBuf& operator=(const DBuf&) = delete;
  ~DBuf() {
    if (p) cudaFree(p);
  }
  /// Grows to at least n elements; keeps the first `keep` elements (copied in order on `stream`; the free of the
  /// old buffer waits for the copy).
  void reserve(std::size_t n, cudaStream_t stream, std::size_t keep = 0) {
    if (n <= cap) return;
    const std::size_t nc = std::max<std::size_t>(n, cap + cap / 2);
    T* q = nullptr;
    LAVA_CUDA_CHECK(cudaMalloc(&q, nc * sizeof(T)));
    if (p && keep)
      LAVA_CUDA_CHECK(cudaMemcpyAsync(q, p, std::min(keep, cap) * sizeof(T), cudaMemcpyDeviceToDevice, stream));
    if (p) cudaFree(p);
    p = q;
    cap = nc;
  }
  void swap(DBuf& o) {
    std::swap(p, o.p);
    std::swap(cap, o.cap);
  }
};

}  // namespace
}  // namespace lava
