// Ensemble members stepped together as one TiledSolver over a terrain of side-by-side tiles (solver_batch.hpp).
//
// Each member is driven by a ForecastDriver on a thread of its own, and sees a Solver of its own (MemberSolver).
// The Coordinator holds the one TiledSolver. A member's advance(t) waits until every member still alive is
// waiting in advance(); the last to arrive steps the batch to the earliest time asked for and wakes the others.
// Members whose time has come return; the rest wait for the next round. Between rounds every member is at the
// batch's time, so adding particles, reading them, or a new terrain never race a step.
// Before the first round, members hold their particles on the host (a fork sets them); the first round builds
// the tiled terrain and uploads every member at once.
// Between rounds a thousand members each release lava and sample their thickness, in parallel: each round leaves a
// host copy of the batch's particles sorted by member, which members read without a lock, and what a member
// releases or replaces waits in its own state until the next round sends it all to the solver at once.
#include "lava_forecast/core/solver_batch.hpp"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace lava {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Release temperatures [K] that go in one addParticles call (NaN: the eruption's).
bool sameTemperature(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

/// What a member's viscosity does to its mobility, against the batch's numerics: isothermal rho g / (3 mu), or
/// the thermal law at the eruption temperature (a member scales mu by a constant factor at every temperature).
double mobilityOf(const Numerics& n) {
  if (n.thermal.enabled) return 1.0 / n.thermal.viscosity.viscosity(n.thermal.eruption_temperature);
  return n.lava.mobility();
}

class Coordinator {
 public:
  Coordinator(int members, const Numerics& num, TiledSolverMaker make, std::string backend)
      : num_(num), make_(std::move(make)), backend_(std::move(backend)), m_(static_cast<std::size_t>(members)),
        gates_(static_cast<std::size_t>(members)) {}
  const std::string& backendName() const { return backend_; }

  void join(int k, const Numerics& num, std::shared_ptr<const Terrain> terrain) {
    std::lock_guard<std::mutex> lk(mu_);
    Member& m = at(k);
    if (m.joined) throw std::logic_error("SolverBatch: member " + std::to_string(k) + " joined twice");
    if (started_) throw std::logic_error("SolverBatch: member " + std::to_string(k) + " joined after the first step");
    m.joined = true;
    ++joined_;
    m.num = num;
    m.terrain = std::move(terrain);
  }
  void leave(int k) {
    std::lock_guard<std::mutex> lk(mu_);
    Member& m = at(k);
    m.left = true;
    ++left_;
    m.replaced = false;
    m.adds.clear();
    if (started_ && !failure_) {
      try {
        big_->dropMember(k);
      } catch (...) {
        fail(std::current_exception());
      }
    }
    if (!failure_ && arrived_ > 0 && arrived_ == expected()) runRounds();
  }

  // Between rounds a member's calls below touch only its own Member and the host copy of the last round, which
  // only a round writes, and a round runs only while every member is waiting: so they take no lock.
  void setTerrain(int k, std::shared_ptr<const Terrain> t) {
    Member& m = at(k);
    m.terrain = std::move(t);
    m.terrain_changed = started_;
  }
  void setNumerics(int k, const Numerics& num) {
    Member& m = at(k);
    m.num = num;
    m.mobility_changed = started_;
  }

  void addParticles(int k, const std::vector<Vec2>& pos, const std::vector<double>& vol, double temperature) {
    Member& m = at(k);
    const std::size_t add = std::min(pos.size(), vol.size());
    if (!started_) {
      for (std::size_t i = 0; i < add; ++i) pushRelease(m.pending, pos[i], vol[i], temperature);
      return;
    }
    if (m.adds.empty() || !sameTemperature(m.adds.back().temperature, temperature))
      m.adds.push_back({{}, {}, temperature});
    Adds& a = m.adds.back();
    a.pos.insert(a.pos.end(), pos.begin(), pos.begin() + static_cast<std::ptrdiff_t>(add));
    a.vol.insert(a.vol.end(), vol.begin(), vol.begin() + static_cast<std::ptrdiff_t>(add));
  }
  void setParticles(int k, const ParticleSet& ps) {
    Member& m = at(k);
    if (!started_) {
      m.pending = ps;
      return;
    }
    m.replacement = ps;
    if (num_.thermal.enabled && m.replacement.T.empty())
      m.replacement.T.assign(ps.size(), num_.thermal.eruption_temperature);
    m.replaced = true;
    m.adds.clear();
  }
  ParticleSet particles(int k) const {
    const Member& m = at(k);
    if (!started_) return m.pending;
    ParticleSet out;
    if (m.replaced) {
      out = m.replacement;
    } else {
      const std::size_t a = first_[k], b = first_[k + 1];
      out.resize(b - a);
      if (!view_.T.empty()) out.T.resize(b - a);
      const auto to = out.fields();
      const auto from = view_.fields();
      for (int f = 0; f < ParticleSet::kFields; ++f)
        if (!from[f]->empty()) std::copy(from[f]->begin() + a, from[f]->begin() + b, to[f]->begin());
    }
    for (const Adds& a : m.adds)
      for (std::size_t i = 0; i < a.pos.size(); ++i) pushRelease(out, a.pos[i], a.vol[i], a.temperature);
    return out;
  }
  std::size_t size(int k) const {
    const Member& m = at(k);
    if (!started_) return m.pending.size();
    std::size_t n = m.replaced ? m.replacement.size() : first_[k + 1] - first_[k];
    for (const Adds& a : m.adds) n += a.pos.size();
    return n;
  }
  double residentVolume(int k) const {
    const Member& m = at(k);
    if (!started_) return m.pending.totalVolume();
    double v = m.replaced ? m.replacement.totalVolume() : totals_.resident[k];
    for (const Adds& a : m.adds)
      for (double x : a.vol) v += x;
    return v;
  }
  double outflowVolume(int k) const { return at(k).outflow + (started_ ? totals_.outflow[k] : 0.0); }
  void setOutflowVolume(int k, double v) { at(k).outflow = v - (started_ ? totals_.outflow[k] : 0.0); }
  double time(int k) const { return started_ ? now_ : at(k).t; }
  void setTime(int k, double t) {
    if (!started_) at(k).t = t;
    else if (t != now_) throw std::logic_error("SolverBatch: a member's time is the batch's once it has stepped");
  }
  /// As Solver::clearance, over the member's own particles on the host: a vent's few sites against its few hundred
  /// particles cost less than a device query, and a thousand members' queries would each wait for the device.
  std::vector<double> clearance(int k, const std::vector<Vec2>& points, double radius) const {
    const double r2max = radius * radius;
    std::vector<double> best(points.size(), kInf);  // squared
    auto near = [&](double x, double y) {
      for (std::size_t q = 0; q < points.size(); ++q) {
        const double dx = points[q].x - x, dy = points[q].y - y;
        const double r2 = dx * dx + dy * dy;
        if (r2 < r2max) best[q] = std::min(best[q], r2);
      }
    };
    const Member& m = at(k);
    // The member's particles: its run of the round's copy, or the set that replaces it, or before the first round
    // the set it holds.
    const bool view = started_ && !m.replaced;
    const ParticleSet& own = view ? view_ : started_ ? m.replacement : m.pending;
    const std::size_t first = view ? first_[k] : 0, last = view ? first_[k + 1] : own.size();
    for (std::size_t i = first; i < last; ++i) near(own.x[i], own.y[i]);
    for (const Adds& add : m.adds)
      for (const Vec2& p : add.pos) near(p.x, p.y);
    for (double& d : best) d = std::sqrt(d);
    return best;
  }

  StepStats advance(int k, double t_target) {
    Member& me = at(k);
    Gate& g = gates_[static_cast<std::size_t>(k)];
    {
      std::unique_lock<std::mutex> lk(mu_);
      if (failure_) {
        releaseAll();
        std::rethrow_exception(failure_);
      }
      me.stats = StepStats{};
      me.stats.dt_min = kInf;
      me.target = t_target;
      if (!(now() < t_target)) return StepStats{};
      me.waiting = true;
      ++arrived_;
      {
        std::lock_guard<std::mutex> gl(g.mu);
        g.open = g.failed = false;
      }
      if (arrived_ == expected()) runRounds();
    }
    std::unique_lock<std::mutex> gl(g.mu);
    g.cv.wait(gl, [&g]() { return g.open; });
    // failure_ is set once, before any gate opens on it, and never again: it reads safely here.
    if (g.failed) std::rethrow_exception(failure_);
    StepStats s = me.stats;
    if (s.dt_min == kInf) s.dt_min = 0.0;
    return s;
  }

 private:
  struct Adds {
    std::vector<Vec2> pos;  // on the member's own map
    std::vector<double> vol;
    double temperature;
  };
  struct Member {
    bool joined = false, left = false, waiting = false;
    double target = 0.0;
    Numerics num;
    std::shared_ptr<const Terrain> terrain;
    bool terrain_changed = false, mobility_changed = false;  // since the last round
    ParticleSet pending;  // before the first round
    double t = 0.0;       // before the first round
    double outflow = 0.0; // what the member had before, plus what it was set to since
    StepStats stats;      // of the rounds since its advance() began
    // Since the last round, for the next one: a set that replaces the member's, and its releases after it.
    bool replaced = false;
    ParticleSet replacement;  // on the member's own map
    std::vector<Adds> adds;
  };
  /// Where a waiting member sleeps: each its own, so that a round wakes a thousand members without their
  /// queueing on one lock.
  struct Gate {
    std::mutex mu;
    std::condition_variable cv;
    bool open = false, failed = false;
  };

  Member& at(int k) {
    if (k < 0 || k >= static_cast<int>(m_.size())) throw std::out_of_range("SolverBatch: no member " + std::to_string(k));
    return m_[static_cast<std::size_t>(k)];
  }
  const Member& at(int k) const { return const_cast<Coordinator*>(this)->at(k); }
  double now() const {
    if (started_) return now_;
    double t = kInf;  // before the first round every member is at its own (equal) time
    for (const Member& m : m_)
      if (m.joined && !m.left) t = std::min(t, m.t);
    return t;
  }
  /// The members a round waits for: before the first round every member, joined or not; after it, those that
  /// joined and have not left.
  int expected() const { return (started_ ? joined_ : static_cast<int>(m_.size())) - left_; }
  double offset(int k) const { return k * stride_; }
  int memberOf(double x) const {
    const int m = static_cast<int>(std::floor((x - x0_) / stride_));
    return std::clamp(m, 0, static_cast<int>(m_.size()) - 1);
  }
  std::vector<double> factors() const {
    const double base = mobilityOf(num_);
    std::vector<double> f(m_.size(), 1.0);
    for (std::size_t k = 0; k < m_.size(); ++k)
      if (m_[k].joined) f[k] = mobilityOf(m_[k].num) / base;
    return f;
  }
  /// A released particle as the solver starts one: no thickness, speed or support yet, and in thermal scenes at
  /// temperature T [K] (NaN: the eruption's).
  void pushRelease(ParticleSet& to, Vec2 p, double volume, double T) const {
    to.push(p.x, p.y, volume);
    if (num_.thermal.enabled) to.T.push_back(std::isnan(T) ? num_.thermal.eruption_temperature : T);
  }
  void appendShifted(ParticleSet& to, const ParticleSet& from, int k) const {
    for (std::size_t i = 0; i < from.size(); ++i) {
      to.append(from, i);
      to.x.back() += offset(k);
      if (num_.thermal.enabled && from.T.empty()) to.T.push_back(num_.thermal.eruption_temperature);
    }
  }

  /// One wide terrain: member k's DEM in columns [k (cols + gap), k (cols + gap) + cols), no data between.
  std::shared_ptr<const Terrain> tiledTerrain() const {
    const RasterGeometry& g = first().terrain->geometry();
    RasterGeometry wide = g;
    wide.cols = static_cast<int>(m_.size()) * (g.cols + gap_cells_) - gap_cells_;
    for (std::size_t k = 0; k < m_.size(); ++k)
      if (m_[k].terrain && !m_[k].terrain->geometry().sameGrid(g))
        throw InputError("ensemble batch: member " + std::to_string(k) + "'s terrain is on another grid");
    // Row by row, each member's row and the gap after it, in one pass over the wide grid: a thousand members'
    // tiles are a gigabyte, and a grid filled first and copied into after would be written twice.
    const double nodata = std::numeric_limits<double>::quiet_NaN();
    Grid<double> z;
    z.geo = wide;
    z.data.reserve(wide.size());
    for (int r = 0; r < g.rows; ++r)
      for (std::size_t k = 0; k < m_.size(); ++k) {
        if (k > 0) z.data.insert(z.data.end(), static_cast<std::size_t>(gap_cells_), nodata);
        if (!m_[k].terrain) {
          z.data.insert(z.data.end(), static_cast<std::size_t>(g.cols), nodata);
          continue;
        }
        const auto row = m_[k].terrain->elevation().data.begin() + static_cast<std::ptrdiff_t>(r) * g.cols;
        z.data.insert(z.data.end(), row, row + g.cols);
      }
    return std::make_shared<const Terrain>(std::move(z));
  }
  const Member& first() const {
    for (const Member& m : m_)
      if (m.joined) return m;
    throw std::logic_error("SolverBatch: no member joined");
  }

  void start() {
    const Member& f = first();
    const RasterGeometry& g = f.terrain->geometry();
    // The gap only has to stop particles walking into the next tile (they die on its no data): neighbour grids
    // never cross members, and clearance queries look at the member's own particles.
    gap_cells_ = static_cast<int>(std::ceil(4.0 * num_.spacing / g.dx)) + 2;
    stride_ = (g.cols + gap_cells_) * g.dx;
    x0_ = g.x_min;
    for (const Member& m : m_)
      if (m.joined && !m.left && m.t != f.t) throw std::logic_error("SolverBatch: members start at different times");
    big_ = make_(num_, tiledTerrain());
    big_->setMembers(static_cast<int>(m_.size()), x0_, stride_);
    big_->setMemberMobility(factors());
    ParticleSet all;
    for (std::size_t k = 0; k < m_.size(); ++k)
      if (m_[k].joined && !m_[k].left) appendShifted(all, m_[k].pending, static_cast<int>(k));
    big_->setParticles(all);
    big_->setTime(f.t);
    for (Member& m : m_) m.pending = ParticleSet();
    started_ = true;
  }

  /// What the members changed since the last round, onto the solver: replaced sets, then the releases in one
  /// call per run of equal temperatures, new terrains and mobilities.
  void applyMemberChanges() {
    bool replaced = false, terrain = false, mobility = false;
    for (const Member& m : m_) {
      replaced |= m.replaced;
      terrain |= m.terrain_changed;
      mobility |= m.mobility_changed;
    }
    if (replaced) {
      const ParticleSet all = big_->particles();
      ParticleSet next;
      for (std::size_t i = 0; i < all.size(); ++i)
        if (!m_[static_cast<std::size_t>(memberOf(all.x[i]))].replaced) next.append(all, i);
      for (std::size_t k = 0; k < m_.size(); ++k) {
        Member& m = m_[k];
        if (!m.replaced) continue;
        appendShifted(next, m.replacement, static_cast<int>(k));
        m.replacement = ParticleSet();
        m.replaced = false;
      }
      big_->setParticles(next);
    }
    std::vector<Adds> runs;
    for (std::size_t k = 0; k < m_.size(); ++k) {
      for (const Adds& a : m_[k].adds) {
        if (runs.empty() || !sameTemperature(runs.back().temperature, a.temperature))
          runs.push_back({{}, {}, a.temperature});
        for (const Vec2& p : a.pos) runs.back().pos.push_back({p.x + offset(static_cast<int>(k)), p.y});
        runs.back().vol.insert(runs.back().vol.end(), a.vol.begin(), a.vol.end());
      }
      m_[k].adds.clear();
    }
    for (const Adds& r : runs) big_->addParticles(r.pos, r.vol, r.temperature);
    if (terrain) big_->setTerrain(tiledTerrain());
    if (mobility) big_->setMemberMobility(factors());
    for (Member& m : m_) m.terrain_changed = m.mobility_changed = false;
  }

  /// The host copy the members read until the next round: the solver's particles sorted by member (member k's in
  /// [first_[k], first_[k + 1]), on its own map), and the members' totals. Its storage is reused round after round.
  void refreshView() {
    big_->copyParticles(all_);
    totals_ = big_->memberTotals();
    now_ = big_->time();
    const std::size_t n = all_.size(), members = m_.size();
    owner_.resize(n);
    first_.assign(members + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      owner_[i] = memberOf(all_.x[i]);
      ++first_[static_cast<std::size_t>(owner_[i]) + 1];
    }
    for (std::size_t k = 0; k < members; ++k) first_[k + 1] += first_[k];
    slot_.assign(first_.begin(), first_.end() - 1);
    view_.resize(n);
    view_.T.resize(all_.T.empty() ? 0 : n);
    const auto to = view_.fields();
    const auto from = std::as_const(all_).fields();
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t j = slot_[static_cast<std::size_t>(owner_[i])]++;
      for (int f = 0; f < ParticleSet::kFields; ++f)
        if (!from[f]->empty()) (*to[f])[j] = (*from[f])[i];
      view_.x[j] -= offset(owner_[i]);
    }
  }

  /// Steps the batch to the earliest time a member waits for. Called with the lock held, every member waiting.
  void round() {
    try {
      if (!started_) start();
      else applyMemberChanges();
      double t1 = kInf;
      for (const Member& m : m_)
        if (m.joined && !m.left) t1 = std::min(t1, m.target);
      const StepStats s = big_->advance(t1);
      refreshView();
      const bool own = totals_.steps.size() == m_.size();
      for (std::size_t k = 0; k < m_.size(); ++k) {
        Member& m = m_[k];
        if (!m.waiting) continue;
        const StepStats& mine = own ? totals_.steps[k] : s;
        m.stats.steps += mine.steps;
        if (mine.steps > 0 && mine.dt_max > 0) {
          m.stats.dt_min = std::min(m.stats.dt_min, mine.dt_min);
          m.stats.dt_max = std::max(m.stats.dt_max, mine.dt_max);
        }
      }
    } catch (...) {
      fail(std::current_exception());
    }
  }
  /// Rounds until some member's time has come, then wakes those members. The lock is held, every member waiting.
  void runRounds() {
    for (bool woke = false; !woke;) {
      round();
      if (failure_) return;
      for (std::size_t k = 0; k < m_.size(); ++k)
        if (m_[k].waiting && !(now_ < m_[k].target)) {
          wake(k, false);
          woke = true;
        }
    }
  }
  void wake(std::size_t k, bool failed) {
    m_[k].waiting = false;
    --arrived_;
    Gate& g = gates_[k];
    {
      std::lock_guard<std::mutex> gl(g.mu);
      g.open = true;
      g.failed = failed;
    }
    g.cv.notify_one();
  }
  void releaseAll() {
    for (std::size_t k = 0; k < m_.size(); ++k)
      if (m_[k].waiting) wake(k, true);
  }
  void fail(std::exception_ptr e) {
    if (!failure_) failure_ = std::move(e);
    releaseAll();
  }

  std::mutex mu_;  // the members' arrivals and departures, and the rounds they start
  Numerics num_;
  TiledSolverMaker make_;
  std::string backend_;
  std::vector<Member> m_;
  std::vector<Gate> gates_;
  int joined_ = 0, left_ = 0, arrived_ = 0;
  std::unique_ptr<TiledSolver> big_;
  bool started_ = false;
  std::exception_ptr failure_;
  int gap_cells_ = 0;
  double stride_ = 0.0, x0_ = 0.0;
  // The last round's host copy (refreshView).
  double now_ = 0.0;
  TiledSolver::MemberTotals totals_;
  ParticleSet all_, view_;
  std::vector<int> owner_;
  std::vector<std::size_t> first_, slot_;
};

/// What member k's ForecastDriver sees: a Solver whose every call goes to the coordinator.
class MemberSolver final : public Solver {
 public:
  MemberSolver(std::shared_ptr<Coordinator> c, int k, const Numerics& num, std::shared_ptr<const Terrain> terrain)
      : Solver(num), c_(std::move(c)), k_(k), name_(c_->backendName()) {
    c_->join(k_, num, std::move(terrain));
  }
  ~MemberSolver() override { c_->leave(k_); }

  const char* name() const override { return name_.c_str(); }
  void setTerrain(std::shared_ptr<const Terrain> t) override { c_->setTerrain(k_, std::move(t)); }
  void addParticles(const std::vector<Vec2>& pos, const std::vector<double>& vol, double temperature) override {
    c_->addParticles(k_, pos, vol, temperature);
  }
  void setParticles(const ParticleSet& p) override { c_->setParticles(k_, p); }
  ParticleSet particles() const override { return c_->particles(k_); }
  std::size_t size() const override { return c_->size(k_); }
  double time() const override { return c_->time(k_); }
  void setTime(double t) override { c_->setTime(k_, t); }
  StepStats advance(double t_target) override { return c_->advance(k_, t_target); }
  double residentVolume() const override { return c_->residentVolume(k_); }
  double outflowVolume() const override { return c_->outflowVolume(k_); }
  void setOutflowVolume(double v) override { c_->setOutflowVolume(k_, v); }
  std::vector<double> clearance(const std::vector<Vec2>& points, double radius) const override {
    return c_->clearance(k_, points, radius);
  }

 protected:
  void numericsChanged() override { c_->setNumerics(k_, num_); }

 private:
  std::shared_ptr<Coordinator> c_;
  int k_;
  std::string name_;
};

class TiledBatch final : public SolverBatch {
 public:
  TiledBatch(int members, const Numerics& num, TiledSolverMaker make, std::string backend)
      : c_(std::make_shared<Coordinator>(members, num, std::move(make), std::move(backend))), n_(members) {}
  std::unique_ptr<Solver> member(int k, const Numerics& num, std::shared_ptr<const Terrain> terrain) override {
    return std::make_unique<MemberSolver>(c_, k, num, std::move(terrain));
  }
  int members() const override { return n_; }

 private:
  std::shared_ptr<Coordinator> c_;
  int n_;
};

}  // namespace

std::shared_ptr<SolverBatch> makeTiledBatch(int members, const Numerics& num, TiledSolverMaker make,
                                            const std::string& backend) {
  if (members < 1) throw std::invalid_argument("makeTiledBatch: members >= 1");
  return std::make_shared<TiledBatch>(members, num, std::move(make), backend);
}

}  // namespace lava
