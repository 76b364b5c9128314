#include "lava_forecast/core/halo.hpp"

namespace lava {

void Halo::exchange(std::initializer_list<double*> fields) {
  const std::size_t nf = fields.size(), ns = send_.size(), ng = ghosts_.size();
  packed_send_.resize(nf * ns);
  packed_recv_.resize(nf * ng);
  std::size_t f = 0;
  for (const double* a : fields) {
    for (std::size_t s = 0; s < ns; ++s) packed_send_[f * ns + s] = a[send_[s]];
    ++f;
  }
  exchangePacked(static_cast<int>(nf), packed_send_.data(), packed_recv_.data());
  f = 0;
  for (double* a : fields) {
    for (std::size_t g = 0; g < ng; ++g) a[ghosts_[g]] = packed_recv_[f * ng + g];
    ++f;
  }
}

}  // namespace lava
