#include "lava_forecast/driver/ensemble.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <random>
#include <thread>

#ifdef _OPENMP
#include <omp.h>

#include "lava_forecast/backends/solver_factory.hpp"
#endif

namespace lava {

namespace {
constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

/// Normalised Gaussian weights of standard deviation `sigma` [cells], truncated at 3 sigma (one weight of 1 for
/// sigma 0).
std::vector<double> gaussianWeights(double sigma) {
  const int r = sigma > 0 ? static_cast<int>(std::ceil(3.0 * sigma)) : 0;
  std::vector<double> w(2 * r + 1);
  double sum = 0;
  for (int i = -r; i <= r; ++i) sum += w[i + r] = sigma > 0 ? std::exp(-0.5 * i * i / (sigma * sigma)) : 1.0;
  for (double& v : w) v /= sum;
  return w;
}

/// Value of rank ceil(p n) (1-based) of `v` in ascending order, NaN when that value is +inf. Reorders `v`
/// (a partial sort, which leaves it valid for the next rank).
float nearestRank(std::vector<float>& v, double p) {
  const std::size_t n = v.size();
  // p N a hair above a whole number, from rounding, must not take the next rank.
  const double rank = std::max(1.0, std::ceil(p * static_cast<double>(n) - 1e-9));
  const std::size_t k = std::min(n, static_cast<std::size_t>(rank));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k - 1), v.end());
  const float x = v[k - 1];
  return std::isinf(x) ? kNaNf : x;
}
}  // namespace

MemberPerturbation drawMember(const EnsembleOptions& o, const std::vector<Vent>& vents, int k) {
  MemberPerturbation m;
  m.seed = splitmix64(o.seed ^ splitmix64(static_cast<std::uint64_t>(k)));
  std::mt19937_64 rng(m.seed);
  std::normal_distribution<double> z(0.0, 1.0);
  // Draws in a fixed order, whether or not a spread is zero, so changing one spread leaves the others' draws.
  for (const Vent& v : vents) {
    const double peak = v.rate.maxRate();
    const double zq = z(rng), zx = z(rng), zy = z(rng);
    m.rate_factor.push_back(peak > 0 ? std::max(0.0, 1.0 + zq * v.rate_stddev / peak) : 1.0);
    m.vent_offset.push_back({zx * o.vent_position_stddev, zy * o.vent_position_stddev});
  }
  m.viscosity_factor = std::pow(10.0, z(rng) * o.viscosity_log10_stddev);
  m.dem_seed = rng();
  return m;
}

namespace {
/// Adds the field of correlatedNoise to `z`, cell by cell (NaN stays no data). The white noise and the smoothed
/// rows live in this thread's scratch: a thousand members' DEMs built one after another on a thread reuse it,
/// instead of each touching megabytes of fresh pages.
void addCorrelatedNoise(Grid<double>& z, double amplitude, double correlation, std::uint64_t seed) {
  const RasterGeometry& geo = z.geo;
  const std::vector<double> wx = gaussianWeights(correlation / geo.dx), wy = gaussianWeights(correlation / geo.dy);
  const int rx = static_cast<int>(wx.size() / 2), ry = static_cast<int>(wy.size() / 2);
  // White noise on the grid padded by the kernel's reach, so the field is as rough at the edges as inside.
  const int pc = geo.cols + 2 * rx, pr = geo.rows + 2 * ry;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  thread_local std::vector<double> white, rows;
  white.resize(static_cast<std::size_t>(pc) * pr);
  rows.resize(static_cast<std::size_t>(geo.cols) * pr);
  for (double& v : white) v = normal(rng);
  for (int r = 0; r < pr; ++r)
    for (int c = 0; c < geo.cols; ++c) {
      double s = 0;
      for (int i = 0; i <= 2 * rx; ++i) s += wx[i] * white[static_cast<std::size_t>(r) * pc + c + i];
      rows[static_cast<std::size_t>(r) * geo.cols + c] = s;
    }
  // A sum of independent unit normals with weights w has variance sum w^2: scale back to one sigma.
  double var_x = 0, var_y = 0;
  for (double w : wx) var_x += w * w;
  for (double w : wy) var_y += w * w;
  const double scale = amplitude / std::sqrt(var_x * var_y);
  for (int r = 0; r < geo.rows; ++r)
    for (int c = 0; c < geo.cols; ++c) {
      double s = 0;
      for (int j = 0; j <= 2 * ry; ++j) s += wy[j] * rows[static_cast<std::size_t>(r + j) * geo.cols + c];
      z.at(c, r) += scale * s;
    }
}
}  // namespace

Grid<double> correlatedNoise(const RasterGeometry& geo, double amplitude, double correlation, std::uint64_t seed) {
  Grid<double> out(geo, 0.0);
  addCorrelatedNoise(out, amplitude, correlation, seed);
  return out;
}

std::shared_ptr<const Terrain> perturbedDem(const ForecastDriver& base, const EnsembleOptions& o,
                                            const MemberPerturbation& m) {
  if (!(o.dem_noise_amplitude > 0)) return nullptr;
  const Terrain& dem = *base.dem();
  Grid<double> z = dem.elevation();
  addCorrelatedNoise(z, o.dem_noise_amplitude, o.dem_noise_correlation, m.dem_seed);
  auto t = std::make_shared<Terrain>(std::move(z));
  t->setPeriodic(dem.periodicX(), dem.periodicY());
  return t;
}

std::unique_ptr<ForecastDriver> perturbedFork(const ForecastDriver& base, const EnsembleOptions& o,
                                              const MemberPerturbation& m, const SolverMaker& make,
                                              std::shared_ptr<const Terrain> dem) {
  std::unique_ptr<ForecastDriver> d = make ? base.fork(make) : base.fork(o.backend);
  d->resetOutputs();
  if (!dem) dem = perturbedDem(base, o, m);
  if (dem) d->setTerrain(std::move(dem));
  std::vector<Vent> vents = base.scene().vents;
  for (std::size_t k = 0; k < vents.size() && k < m.rate_factor.size(); ++k) {
    const Vec2 p{vents[k].position.x + m.vent_offset[k].x, vents[k].position.y + m.vent_offset[k].y};
    if (d->terrain().valid(p.x, p.y)) vents[k].position = p;  // a vent moved off the map or onto nodata stays put
    for (auto& point : vents[k].rate.points) point.second *= m.rate_factor[k];
  }
  d->setVents(vents);
  if (m.viscosity_factor != 1.0) d->scaleViscosity(m.viscosity_factor);
  return d;
}

NamedLayers EnsembleFields::layers() const {
  return {{"inundation_probability", &inundation_probability}, {"arrival_time_p10", &arrival_p10},
          {"arrival_time_p50", &arrival_p50}, {"arrival_time_p90", &arrival_p90},
          {"thickness_mean", &thickness_mean}, {"thickness_p90", &thickness_p90}};
}

EnsembleFields summariseMembers(const std::vector<ForecastFields>& members, double threshold) {
  EnsembleFields e;
  if (members.empty()) return e;
  const RasterGeometry& geo = members.front().thickness.geo;
  for (Grid<float>* g : {&e.inundation_probability, &e.arrival_p10, &e.arrival_p50, &e.arrival_p90,
                         &e.thickness_mean, &e.thickness_p90})
    *g = Grid<float>::filledNaN(geo);
  const std::size_t n = members.size();
  const float thr = static_cast<float>(threshold);
  const std::ptrdiff_t cells = static_cast<std::ptrdiff_t>(geo.size());
  // A thousand members over a whole DEM: cells in parallel, and the ranks of the cells no member reached known
  // without ranking.
#pragma omp parallel
  {
    std::vector<float> arrival(n), thick(n);
#pragma omp for schedule(dynamic, 4096)
    for (std::ptrdiff_t i = 0; i < cells; ++i) {
      if (std::isnan(members.front().thickness.data[i])) continue;  // no data
      std::size_t wet = 0;
      double sum = 0;
      bool arrived = false, thick_anywhere = false;
      for (std::size_t k = 0; k < n; ++k) {
        const ForecastFields& f = members[k];
        wet += f.max_thickness.data[i] >= thr ? 1 : 0;
        const float a = f.arrival_time.data[i];
        arrival[k] = std::isnan(a) ? std::numeric_limits<float>::infinity() : a;
        arrived |= !std::isnan(a);
        thick[k] = f.thickness.data[i];
        thick_anywhere |= thick[k] != 0.0f;
        sum += thick[k];
      }
      e.inundation_probability.data[i] = static_cast<float>(static_cast<double>(wet) / static_cast<double>(n));
      e.thickness_mean.data[i] = static_cast<float>(sum / static_cast<double>(n));
      e.arrival_p10.data[i] = arrived ? nearestRank(arrival, 0.1) : kNaNf;
      e.arrival_p50.data[i] = arrived ? nearestRank(arrival, 0.5) : kNaNf;
      e.arrival_p90.data[i] = arrived ? nearestRank(arrival, 0.9) : kNaNf;
      e.thickness_p90.data[i] = thick_anywhere ? nearestRank(thick, 0.9) : 0.0f;
    }
  }
  return e;
}

std::vector<MemberCost> memberCosts(const ForecastDriver& base, const std::vector<MemberPerturbation>& draws,
                                    double t_end) {
  const std::vector<Vent>& vents = base.scene().vents;
  std::vector<MemberCost> costs(draws.size());
  for (std::size_t k = 0; k < draws.size(); ++k) {
    costs[k].mobility = 1.0 / draws[k].viscosity_factor;
    costs[k].volume = base.solver().residentVolume();  // every member starts with the base's lava
    for (std::size_t v = 0; v < vents.size() && v < draws[k].rate_factor.size(); ++v)
      costs[k].volume += draws[k].rate_factor[v] * vents[v].rate.volume(base.time(), t_end);
  }
  return costs;
}

EnsembleResult runEnsemble(const ForecastDriver& base, double t_end,
                           const std::function<void(int done, int total)>& progress,
                           const std::function<void(const Progress&)>& member_progress,
                           std::shared_ptr<SolverBatch> batch) {
  const EnsembleOptions& o = base.scene().ensemble;
  EnsembleResult res;
  res.seed = o.seed;
  const int n = std::max(0, o.members);
  if (n == 0) return res;
  const auto wall0 = std::chrono::steady_clock::now();
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  res.draws.resize(n);
  for (int k = 0; k < n; ++k) res.draws[k] = drawMember(o, base.scene().vents, k);
  // A member of the default scene is a few hundred particles, far too few to fill a GPU. CUDA members therefore
  // step together as one batch (one launch per kernel for all), each on a thread of its own that waits for the
  // batch; all are built before any steps. Unbatched CUDA members share the device from `threads` threads, each
  // solver on its own stream (docs/benchmarks/gpu.md, "Ensembles").
  const bool gpu = o.backend == Backend::Cuda ||
                   (o.backend == Backend::Auto && std::string(base.solver().name()) == "cuda");
  if (!batch && gpu && o.batch && n > 1) {
    const std::vector<MemberCost> costs = memberCosts(base, res.draws, t_end);
    batch = makeSolverBatch(n, base.solver().numerics(), *base.dem(), nullptr, o.gpus, &costs, o.batches_per_gpu);
  }
  if (batch && batch->members() != n)
    throw std::invalid_argument("runEnsemble: a batch of " + std::to_string(batch->members()) + " for " +
                                std::to_string(n) + " members");
  std::vector<std::unique_ptr<ForecastDriver>> built(n);
  if (batch) {
    // Every member is built before any steps. Their noisy DEMs, most of a member's cost, are built on every
    // core; the forks, which read the base's solver, one after another.
    std::vector<std::shared_ptr<const Terrain>> dems(n);
    std::atomic<int> next_dem{0};
    std::mutex dem_mu;
    std::exception_ptr dem_failure;
    auto noise = [&]() {
      try {
        for (int k; (k = next_dem.fetch_add(1)) < n;) dems[k] = perturbedDem(base, o, res.draws[k]);
      } catch (...) {
        std::lock_guard<std::mutex> lk(dem_mu);
        if (!dem_failure) dem_failure = std::current_exception();
      }
    };
    std::vector<std::thread> noisers;
    for (int t = 1; t < std::min(cores, n); ++t) noisers.emplace_back(noise);
    noise();
    for (std::thread& t : noisers) t.join();
    if (dem_failure) std::rethrow_exception(dem_failure);
    for (int k = 0; k < n; ++k)
      built[k] = perturbedFork(base, o, res.draws[k], [&batch, k](const Numerics& num, std::shared_ptr<const Terrain> t) {
        return batch->member(k, num, std::move(t));
      }, std::move(dems[k]));
  }
  const int threads = batch ? n : std::clamp(o.threads > 0 ? o.threads : cores, 1, n);
  res.batched = batch != nullptr;
  // CPU members share the cores: each member's OpenMP team gets its part, so the ensemble never oversubscribes,
  // and no more than solver.threads when the scene sets it.
  const int set = base.solver().numerics().threads;
  const int per_member = std::max(1, set > 0 ? std::min(set, cores / threads) : cores / threads);
  res.threads = threads;
  res.summaries.resize(n);
  std::vector<ForecastFields>& fields = res.members;
  fields.resize(n);
  std::atomic<int> next{0};
  int done = 0;
  std::mutex mu;  // forks read the base (a device copy on the GPU), and progress is reported in order
  std::exception_ptr failure;
  auto work = [&]() {
    for (int k; (k = next.fetch_add(1)) < n;) {
      try {
        std::unique_ptr<ForecastDriver> d = std::move(built[k]);
        if (!d) {
          std::lock_guard<std::mutex> lk(mu);
          if (failure) return;
          d = perturbedFork(base, o, res.draws[k]);
        }
#ifdef _OPENMP
        omp_set_num_threads(per_member);
#endif
        d->run(t_end, member_progress, 0.5);
        ForecastFields f = d->fields();
        fields[k].thickness = std::move(f.thickness);  // the layers the statistics read
        fields[k].max_thickness = std::move(f.max_thickness);
        fields[k].arrival_time = std::move(f.arrival_time);
        res.summaries[k] = d->summary();
        std::lock_guard<std::mutex> lk(mu);
        if (progress) progress(++done, n);
      } catch (...) {
        std::lock_guard<std::mutex> lk(mu);
        if (!failure) failure = std::current_exception();
      }
    }
  };
#ifdef _OPENMP
  const int caller_threads = omp_get_max_threads();  // work() runs on this thread too
#endif
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
#ifdef _OPENMP
  omp_set_num_threads(caller_threads);
#endif
  if (failure) std::rethrow_exception(failure);
  res.fields = summariseMembers(fields, base.scene().output.arrival_threshold);
  res.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

}  // namespace lava
