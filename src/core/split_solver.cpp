#include "lava_forecast/core/split_solver.hpp"

#include <algorithm>
#include <condition_variable>
#include <exception>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "lava_forecast/core/types.hpp"

namespace lava {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// Rebalance once the largest strip holds this much more than its share [-].
constexpr double kImbalance = 1.2;

/// Thrown in the strips that wait on one that failed.
struct StripAborted {};

/// A reusable barrier for the strips' threads that one failing strip breaks for all (they wait passively).
class Meeting {
 public:
  explicit Meeting(int count) : count_(count) {}
  void arrive() {
    std::unique_lock<std::mutex> lock(m_);
    if (broken_) throw StripAborted{};
    const unsigned long gen = gen_;
    if (++waiting_ == count_) {
      waiting_ = 0;
      ++gen_;
      cv_.notify_all();
      return;
    }
    cv_.wait(lock, [&] { return gen_ != gen || broken_; });
    if (broken_) throw StripAborted{};
  }
  /// Whole again, once no strip is stepping (a new particle set after a failure).
  void repair() {
    std::lock_guard<std::mutex> lock(m_);
    broken_ = false;
    waiting_ = 0;
  }
  void breakAll() {
    std::lock_guard<std::mutex> lock(m_);
    broken_ = true;
    cv_.notify_all();
  }

 private:
  std::mutex m_;
  std::condition_variable cv_;
  const int count_;
  int waiting_ = 0;
  unsigned long gen_ = 0;
  bool broken_ = false;
};

}  // namespace

/// What the strips publish to each other during a step, and the meeting point between the phases.
struct SplitSolver::Exchange {
  struct Strip;
  /// Strip k's side of the exchange: the Halo its solver calls.
  class StripHalo final : public Halo {
   public:
    StripHalo(Exchange& ex, int k) : ex_(ex), k_(k) {}
    void beginStep(ParticleSet& p, std::size_t& first, std::size_t& last) override {
      ex_.beginStep(k_, p, first, last);
      const Strip& me = ex_.strip[k_];
      send_.clear();
      for (const auto& band : me.band)
        for (std::uint32_t i : band) send_.push_back(static_cast<std::uint32_t>(first + i));
      ghosts_.clear();
      for (std::size_t g = 0; g < first; ++g) ghosts_.push_back(static_cast<std::uint32_t>(g));
      for (std::size_t g = last; g < p.size(); ++g) ghosts_.push_back(static_cast<std::uint32_t>(g));
    }
    void exchangePacked(int fields, const double* send, double* recv) override {
      ex_.exchange(k_, fields, send, recv);
    }
    double min(double v) override { return ex_.min(k_, v); }
    Bounds bounds() const override { return {ex_.edge[k_], ex_.edge[k_ + 1], ex_.width}; }

   private:
    Exchange& ex_;
    const int k_;
  };
  struct Strip {
    std::vector<ParticleSet> to;        ///< [K] particles leaving for each strip this step (to[k]: staying)
    ParticleSet own;                    ///< its own particles this step, in the global order
    std::vector<std::uint32_t> band[2]; ///< own particles within the halo width of its left and right edge
    std::size_t first = 0;              ///< slot of its first own particle in its local arrays (its left ghosts)
    const double* send = nullptr;       ///< its packed values of the exchange under way
    double value = kInf;                ///< its operand of the minimum under way
    std::size_t sends() const { return band[0].size() + band[1].size(); }
    std::unique_ptr<StripHalo> halo;
  };

  Exchange(int k, double w) : K(k), width(w), meeting(k), strip(static_cast<std::size_t>(k)) {
    for (int s = 0; s < K; ++s) {
      strip[s].to.resize(static_cast<std::size_t>(K));
      strip[s].halo = std::make_unique<StripHalo>(*this, s);
    }
    edge.assign(static_cast<std::size_t>(K) + 1, kInf);  // until the first rebalance, strip 0 holds everything
    edge[0] = -kInf;
  }

  /// The strip whose [edge[s], edge[s+1]) holds x.
  int stripOf(double x) const {
    return static_cast<int>(std::upper_bound(edge.begin() + 1, edge.end() - 1, x) - (edge.begin() + 1));
  }

  void beginStep(int k, ParticleSet& p, std::size_t& first, std::size_t& last) {
    Strip& me = strip[k];
    for (ParticleSet& t : me.to) t = ParticleSet{};
    for (std::size_t i = 0; i < p.size(); ++i) me.to[stripOf(p.x[i])].append(p, i);
    meeting.arrive();
    // Migrants from every strip, in strip order: the global order stays strip 0's, then strip 1's, ...
    me.own = ParticleSet{};
    for (int s = 0; s < K; ++s) {
      const ParticleSet& in = strip[s].to[k];
      for (std::size_t i = 0; i < in.size(); ++i) me.own.append(in, i);
    }
    me.band[0].clear();
    me.band[1].clear();
    for (std::size_t i = 0; i < me.own.size(); ++i) {
      const double x = me.own.x[i];
      if (k > 0 && x < edge[k] + width) me.band[0].push_back(static_cast<std::uint32_t>(i));
      if (k + 1 < K && x >= edge[k + 1] - width) me.band[1].push_back(static_cast<std::uint32_t>(i));
    }
    meeting.arrive();
    me.first = k > 0 ? strip[k - 1].band[1].size() : 0;
    ParticleSet local;
    if (k > 0)
      for (std::uint32_t i : strip[k - 1].band[1]) local.append(strip[k - 1].own, i);
    for (std::size_t i = 0; i < me.own.size(); ++i) local.append(me.own, i);
    if (k + 1 < K)
      for (std::uint32_t i : strip[k + 1].band[0]) local.append(strip[k + 1].own, i);
    first = me.first;
    last = me.first + me.own.size();
    p = std::move(local);
    // The neighbours' `first` is read in exchanges; every strip has set its own before the next meeting.
  }

  /// Strip k's ghosts take their owners' values: the left ones are the left strip's right band, sent after its
  /// left band; the right ones are the right strip's left band.
  void exchange(int k, int fields, const double* send, double* recv) {
    Strip& me = strip[k];
    me.send = send;
    meeting.arrive();
    const std::size_t left_ghosts = me.first, right_ghosts = k + 1 < K ? strip[k + 1].band[0].size() : 0;
    const std::size_t ghosts = left_ghosts + right_ghosts;
    for (int f = 0; f < fields; ++f) {
      if (k > 0) {
        const Strip& left = strip[k - 1];
        const double* from = left.send + f * left.sends() + left.band[0].size();
        std::copy(from, from + left_ghosts, recv + f * ghosts);
      }
      if (right_ghosts > 0) {
        const Strip& right = strip[k + 1];
        const double* from = right.send + f * right.sends();
        std::copy(from, from + right_ghosts, recv + f * ghosts + left_ghosts);
      }
    }
    meeting.arrive();  // no strip writes its send buffer again before every ghost is read
  }

  double min(int k, double v) {
    strip[k].value = v;
    meeting.arrive();
    double m = kInf;
    for (const Strip& s : strip) m = std::min(m, s.value);
    meeting.arrive();
    return m;
  }

  const int K;
  const double width;
  std::vector<double> edge;  ///< [K + 1] strip s holds [edge[s], edge[s + 1]) [m]
  Meeting meeting;
  std::vector<Strip> strip;
};

double SplitSolver::haloWidth(const Numerics& num) {
  double w = num.max_support;
  if (num.velocity == VelocityModel::Green) w = std::max(w, num.max_green_radius);
  w = std::max(w, 2.0 * num.merge_spacing);
  return w * (1.0 + 1e-9);  // a neighbour exactly at the radius is in
}

SplitSolver::SplitSolver(int strips, const Numerics& num, std::shared_ptr<const Terrain> terrain,
                         const StripMaker& make)
    : Solver(num), terrain_(terrain) {
  if (strips < 1) throw InputError("a split forecast needs at least one strip, not " + std::to_string(strips));
  if (strips > 1 && terrain->periodicX())
    throw InputError("a forecast cannot be split into strips of x on a terrain that wraps around in x");
  ex_ = std::make_unique<Exchange>(strips, haloWidth(num));
  for (int k = 0; k < strips; ++k) solvers_.push_back(make(k, num, terrain, ex_->strip[k].halo.get()));
}

SplitSolver::~SplitSolver() = default;

const char* SplitSolver::name() const { return solvers_.front()->name(); }
int SplitSolver::strips() const { return ex_->K; }

void SplitSolver::setTerrain(std::shared_ptr<const Terrain> terrain) {
  terrain_ = terrain;
  for (auto& s : solvers_) s->setTerrain(terrain);
}

void SplitSolver::addParticles(const std::vector<Vec2>& positions, const std::vector<double>& volumes,
                               double temperature) {
  std::vector<std::vector<Vec2>> pos(solvers_.size());
  std::vector<std::vector<double>> vol(solvers_.size());
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const int k = ex_->stripOf(positions[i].x);
    pos[k].push_back(positions[i]);
    vol[k].push_back(volumes[i]);
  }
  for (std::size_t k = 0; k < solvers_.size(); ++k)
    if (!pos[k].empty()) solvers_[k]->addParticles(pos[k], vol[k], temperature);
}

void SplitSolver::setParticles(const ParticleSet& particles) {
  placeEdges(particles.x);
  std::vector<ParticleSet> parts(solvers_.size());
  for (std::size_t i = 0; i < particles.size(); ++i) parts[ex_->stripOf(particles.x[i])].append(particles, i);
  for (std::size_t k = 0; k < solvers_.size(); ++k) solvers_[k]->setParticles(parts[k]);
}

ParticleSet SplitSolver::particles() const {
  ParticleSet all;
  for (const auto& s : solvers_) {
    const ParticleSet p = s->particles();
    for (std::size_t i = 0; i < p.size(); ++i) all.append(p, i);
  }
  return all;
}

std::size_t SplitSolver::size() const {
  std::size_t n = 0;
  for (const auto& s : solvers_) n += s->size();
  return n;
}

std::vector<std::size_t> SplitSolver::stripSizes() const {
  std::vector<std::size_t> n;
  for (const auto& s : solvers_) n.push_back(s->size());
  return n;
}

std::vector<double> SplitSolver::edges() const { return {ex_->edge.begin() + 1, ex_->edge.end() - 1}; }

double SplitSolver::time() const { return solvers_.front()->time(); }
void SplitSolver::setTime(double t) {
  for (auto& s : solvers_) s->setTime(t);
}

void SplitSolver::rebalance(const std::vector<ParticleSet>& held) {
  std::size_t total = 0, largest = 0;
  for (const ParticleSet& p : held) {
    total += p.size();
    largest = std::max(largest, p.size());
  }
  if (static_cast<double>(largest) * ex_->K <= kImbalance * static_cast<double>(total)) return;
  std::vector<double> xs;
  xs.reserve(total);
  for (const ParticleSet& p : held) xs.insert(xs.end(), p.x.begin(), p.x.end());
  placeEdges(std::move(xs));
}

void SplitSolver::placeEdges(std::vector<double> xs) {
  if (xs.empty()) return;
  std::sort(xs.begin(), xs.end());
  const std::size_t K = static_cast<std::size_t>(ex_->K);
  const double min_width = 2.0 * ex_->width;
  for (std::size_t k = 1; k < K; ++k) {
    double e = xs[xs.size() * k / K];
    if (k > 1) e = std::max(e, ex_->edge[k - 1] + min_width);
    ex_->edge[k] = e;
  }
}

StepStats SplitSolver::advance(double t_target) {
  const int K = ex_->K;
  // The last good state, for a strip that fails half way (its device lost): every strip goes back to it. Its
  // copy of the particles also places the edges.
  struct Saved {
    ParticleSet particles;
    double time, outflow;
  };
  std::vector<Saved> saved;
  std::vector<ParticleSet> held;
  for (const auto& s : solvers_) held.push_back(s->particles());
  rebalance(held);
  for (std::size_t k = 0; k < solvers_.size(); ++k)
    saved.push_back({std::move(held[k]), solvers_[k]->time(), solvers_[k]->outflowVolume()});
  std::vector<StepStats> stats(static_cast<std::size_t>(K));
  std::vector<std::exception_ptr> error(static_cast<std::size_t>(K));
  std::vector<std::thread> threads;
  for (int k = 0; k < K; ++k)
    threads.emplace_back([&, k] {
      try {
        stats[k] = solvers_[k]->advance(t_target);
      } catch (const StripAborted&) {
      } catch (...) {
        error[k] = std::current_exception();
        ex_->meeting.breakAll();
      }
    });
  for (auto& t : threads) t.join();
  for (int k = 0; k < K; ++k) {
    if (!error[k]) continue;
    std::string what = "unknown error";
    try {
      std::rethrow_exception(error[k]);
    } catch (const std::exception& e) {
      what = e.what();
    } catch (...) {
    }
    ex_->meeting.repair();
    for (int s = 0; s < K; ++s) {
      solvers_[s]->setParticles(saved[s].particles);
      solvers_[s]->setTime(saved[s].time);
      solvers_[s]->setOutflowVolume(saved[s].outflow);
    }
    throw std::runtime_error("split forecast: strip " + std::to_string(k + 1) + " of " + std::to_string(K) + " (" +
                             name() + ") failed at t = " + std::to_string(time()) + " s or after: " + what +
                             "; the forecast is back at its state before this advance");
  }
  StepStats all = stats.front();  // every strip took the same steps; the extremes of those that held lava
  for (const StepStats& st : stats) {
    if (st.dt_max <= 0) continue;
    all.dt_min = all.dt_max > 0 ? std::min(all.dt_min, st.dt_min) : st.dt_min;
    all.dt_max = std::max(all.dt_max, st.dt_max);
  }
  return all;
}

double SplitSolver::residentVolume() const {
  double v = 0.0;
  for (const auto& s : solvers_) v += s->residentVolume();
  return v;
}

double SplitSolver::outflowVolume() const {
  double v = 0.0;
  for (const auto& s : solvers_) v += s->outflowVolume();
  return v;
}

void SplitSolver::setOutflowVolume(double v) {
  for (auto& s : solvers_) s->setOutflowVolume(0.0);
  solvers_.front()->setOutflowVolume(v);
}

std::vector<double> SplitSolver::clearance(const std::vector<Vec2>& points, double radius) const {
  std::vector<double> d(points.size(), kInf);
  for (const auto& s : solvers_) {
    const std::vector<double> ds = s->clearance(points, radius);
    for (std::size_t i = 0; i < d.size(); ++i) d[i] = std::min(d[i], ds[i]);
  }
  return d;
}

void SplitSolver::setStepObserver(StepObserver observer) {
  if (observer) throw std::logic_error("split forecast: its strips step on threads of their own, with no step observer");
}

void SplitSolver::numericsChanged() {
  for (auto& s : solvers_) {
    s->setLava(num_.lava);
    s->setViscosityModel(num_.thermal.viscosity);
  }
}

}  // namespace lava
