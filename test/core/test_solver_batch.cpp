// The ensemble batch's coordination (core/solver_batch.hpp) on the CPU: a TiledSolver stand-in over the
// CPU backend, so that what the GPU batch relies on (rounds, release, leaving, failures, tiles) runs in CI.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <future>
#include <stdexcept>
#include <thread>

#include "lava_forecast/core/kedadry_cordonnier_cpu.hpp"
#include "lava_forecast/driver/ensemble.hpp"
#include "test_worlds.hpp"

using namespace lava;
using namespace lava::testing_worlds;

namespace {

/// The CPU backend over the tiled terrain. It has no per-member grid and no per-member mobility, so the tests
/// use the local velocity model (support a few spacings, well inside the gap between tiles) and no viscosity
/// spread. Member totals come from the particles.
class CpuTiles final : public TiledSolver {
 public:
  CpuTiles(const Numerics& num, std::shared_ptr<const Terrain> t, int fail_after)
      : TiledSolver(num), cpu_(num, std::move(t)), fail_after_(fail_after) {}
  const char* name() const override { return "cpu-tiles"; }
  void setTerrain(std::shared_ptr<const Terrain> t) override { cpu_.setTerrain(std::move(t)); }
  void addParticles(const std::vector<Vec2>& p, const std::vector<double>& v, double T) override {
    cpu_.addParticles(p, v, T);
  }
  void setParticles(const ParticleSet& p) override { cpu_.setParticles(p); }
  ParticleSet particles() const override { return cpu_.particles(); }
  std::size_t size() const override { return cpu_.size(); }
  double time() const override { return cpu_.time(); }
  void setTime(double t) override { cpu_.setTime(t); }
  StepStats advance(double t) override {
    if (fail_after_ >= 0 && rounds_++ >= fail_after_) throw std::runtime_error("injected solver failure");
    const double before = cpu_.outflowVolume();
    const ParticleSet p = cpu_.particles();
    const StepStats s = cpu_.advance(t);
    // Outflow by member: the particles that disappeared (a step never creates any).
    const ParticleSet q = cpu_.particles();
    std::vector<double> left(out_.size(), 0.0);
    for (std::size_t i = 0; i < p.size(); ++i) left[member(p.x[i])] += p.volume[i];
    for (std::size_t i = 0; i < q.size(); ++i) left[member(q.x[i])] -= q.volume[i];
    double sum = 0.0;
    for (std::size_t k = 0; k < out_.size(); ++k) {
      out_[k] += left[k];
      sum += left[k];
    }
    EXPECT_NEAR(sum, cpu_.outflowVolume() - before, 1e-9);
    return s;
  }
  double residentVolume() const override { return cpu_.residentVolume(); }
  double outflowVolume() const override { return cpu_.outflowVolume(); }
  void setOutflowVolume(double v) override { cpu_.setOutflowVolume(v); }
  std::vector<double> clearance(const std::vector<Vec2>& p, double r) const override { return cpu_.clearance(p, r); }

  void setMembers(int members, double x0, double stride) override {
    members_ = members;
    x0_ = x0;
    stride_ = stride;
    out_.assign(members, 0.0);
  }
  void setMemberMobility(const std::vector<double>& f) override {
    for (double v : f) EXPECT_EQ(v, 1.0) << "this stand-in has one mobility";
  }
  MemberTotals memberTotals() const override {
    MemberTotals t;
    t.count.assign(members_, 0);
    t.resident.assign(members_, 0.0);
    t.outflow = out_;
    const ParticleSet p = cpu_.particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
      ++t.count[member(p.x[i])];
      t.resident[member(p.x[i])] += p.volume[i];
    }
    return t;
  }
  void dropMember(int k) override {
    const ParticleSet p = cpu_.particles();
    ParticleSet keep;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (member(p.x[i]) != k) keep.append(p, i);
    cpu_.setParticles(keep);
  }

 private:
  std::size_t member(double x) const {
    return static_cast<std::size_t>(std::clamp(static_cast<int>(std::floor((x - x0_) / stride_)), 0, members_ - 1));
  }
  KedadryCordonnier2024Cpu cpu_;
  int fail_after_, rounds_ = 0, members_ = 1;
  double x0_ = 0, stride_ = 1;
  std::vector<double> out_;
};

/// The summit cone for 100 s (test_worlds.hpp), the local model, one OpenMP thread a member. The batch runs
/// rounds that release only some of the members.
Scene coneScene(int members) {
  Scene s = spreadConeScene(Backend::Cpu, members, 100);
  s.solver.velocity = VelocityModel::Local;
  s.solver.threads = 1;
  return s;
}

std::shared_ptr<SolverBatch> cpuBatch(const ForecastDriver& base, int fail_after = -1) {
  return makeTiledBatch(base.scene().ensemble.members, base.solver().numerics(),
                        [fail_after](const Numerics& n, std::shared_ptr<const Terrain> t) {
                          return std::make_unique<CpuTiles>(n, std::move(t), fail_after);
                        }, "cpu-tiles");
}

/// runEnsemble under a watchdog: a batch that deadlocks fails the test instead of hanging the suite.
EnsembleResult runWithin(const ForecastDriver& base, std::shared_ptr<SolverBatch> batch, double seconds = 120) {
  auto f = std::async(std::launch::async, [&]() { return runEnsemble(base, base.scene().duration, {}, {}, batch); });
  if (f.wait_for(std::chrono::duration<double>(seconds)) != std::future_status::ready) {
    ADD_FAILURE() << "the batch did not finish within " << seconds << " s (deadlock?)";
    std::fflush(nullptr);
    std::_Exit(1);  // its threads cannot be joined
  }
  return f.get();
}

}  // namespace

TEST(SolverBatch, MembersSteppedTogetherAgreeWithMembersRunAlone) {
  // The batch steps every member with the smallest stable step of any, so a member may differ from its run
  // alone by time-stepping error, which this test measures as the change from halving the member's own step
  // (cfl and diffusion number). On this cone that change is 10-17% of the max-thickness field in L1 (the
  // particle arrangement is sensitive); a member fed by another's vent or flowing on another's DEM would be
  // off by about 100%.
  const auto terrain = summitCone();
  Scene s = coneScene(5);
  s.solver.cfl = s.solver.diffusion_number = 0.05;
  const ForecastDriver base(terrain, s);
  s.solver.cfl = s.solver.diffusion_number = 0.025;
  const ForecastDriver fine(terrain, s);
  const EnsembleResult alone = runWithin(base, nullptr), alone_fine = runWithin(fine, nullptr);
  const EnsembleResult batch = runWithin(base, cpuBatch(base));
  ASSERT_FALSE(alone.batched);
  ASSERT_TRUE(batch.batched);
  EXPECT_EQ(batch.threads, 5);
  std::size_t most_steps = 0;
  for (const ForecastSummary& m : alone.summaries) most_steps = std::max(most_steps, m.steps);
  for (int k = 0; k < 5; ++k) {
    const ForecastSummary &a = alone.summaries[k], &b = batch.summaries[k];
    EXPECT_STREQ(b.backend.c_str(), "cpu-tiles");
    EXPECT_NEAR(b.budget.erupted, a.budget.erupted, 1e-9 * a.budget.erupted) << "member " << k;
    EXPECT_NEAR(b.budget.resident, a.budget.resident, 1e-9 * a.budget.erupted) << "member " << k;
    EXPECT_LT(b.budget.relativeError(), 1e-12) << "member " << k;
    EXPECT_GE(b.steps, most_steps) << "member " << k << ": the shared step is the smallest of any member's";
    const double step_error = relativeL1(alone.members[k].max_thickness, alone_fine.members[k].max_thickness);
    EXPECT_LT(relativeL1(alone.members[k].max_thickness, batch.members[k].max_thickness), 2.0 * step_error + 0.02)
        << "member " << k << "; halving its own step changes it by " << step_error;
    EXPECT_NEAR(b.inundated_area, a.inundated_area, 0.1 * a.inundated_area) << "member " << k;
  }
}

TEST(SolverBatch, OneMemberBatchIsTheMemberAlone) {
  // One member: the batch steps it with its own step, so it is the member's run to the bit.
  const auto terrain = summitCone();
  const ForecastDriver base(terrain, coneScene(1));
  const EnsembleResult alone = runWithin(base, nullptr);
  const EnsembleResult batch = runWithin(base, cpuBatch(base));
  ASSERT_TRUE(batch.batched);
  EXPECT_EQ(alone.summaries[0].steps, batch.summaries[0].steps);
  EXPECT_EQ(alone.members[0].thickness.data, batch.members[0].thickness.data);
}

TEST(SolverBatch, OneSolidifyingMemberBatchIsTheMemberAlone) {
  // Thermal lava that turns to rock: at each sample the member replaces its set by the fluid part and its bed by
  // one with the rock on it, both between rounds, so both wait for the next round. A one-member batch must still
  // be the member's run to the bit.
  auto terrain = makeTerrain(40, 40, 2.0, 0.0, 0.0, [](double, double) { return 0.0; });
  Scene s = solidifyingScene(Backend::Cpu);
  s.duration = 900;
  s.solver.threads = 1;
  s.ensemble.members = 1;
  const ForecastDriver base(terrain, s);
  const EnsembleResult alone = runWithin(base, nullptr);
  const EnsembleResult batch = runWithin(base, cpuBatch(base));
  ASSERT_TRUE(batch.batched);
  const ForecastSummary &a = alone.summaries[0], &b = batch.summaries[0];
  EXPECT_GT(a.budget.solidified, 0.3 * a.budget.erupted) << "the scene must solidify";
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.budget.solidified, b.budget.solidified);
  EXPECT_EQ(a.budget.resident, b.budget.resident);
  EXPECT_LT(b.budget.relativeError(), 1e-12);
  EXPECT_EQ(alone.members[0].thickness.data, batch.members[0].thickness.data);
  EXPECT_EQ(alone.members[0].max_thickness.data, batch.members[0].max_thickness.data);
}

TEST(SolverBatch, SpreadBatchDealsMembersInBlocks) {
  // Five members over two batches: blocks of 3 and 2. Each batch steps on its own, so members spread one to a
  // batch are each the member alone, to the bit (as OneMemberBatchIsTheMemberAlone).
  const auto terrain = summitCone();
  const ForecastDriver base(terrain, coneScene(5));
  std::vector<int> sizes;
  auto maker = [&](int group, int size) {
    EXPECT_EQ(group, static_cast<int>(sizes.size()));
    sizes.push_back(size);
    return makeTiledBatch(size, base.solver().numerics(), [](const Numerics& n, std::shared_ptr<const Terrain> t) {
      return std::make_unique<CpuTiles>(n, std::move(t), -1);
    }, "cpu-tiles");
  };
  EXPECT_EQ(makeSpreadBatch(5, 2, maker)->members(), 5);
  EXPECT_EQ(sizes, (std::vector<int>{3, 2}));
  EXPECT_THROW(makeSpreadBatch(2, 3, maker), std::invalid_argument);
  sizes.clear();
  const EnsembleResult alone = runWithin(base, nullptr), spread = runWithin(base, makeSpreadBatch(5, 5, maker));
  ASSERT_TRUE(spread.batched);
  EXPECT_EQ(sizes, (std::vector<int>{1, 1, 1, 1, 1}));
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(alone.summaries[k].steps, spread.summaries[k].steps) << "member " << k;
    EXPECT_EQ(alone.members[k].thickness.data, spread.members[k].thickness.data) << "member " << k;
  }
}

TEST(SolverBatch, SpreadBatchTakesAnyAssignment) {
  // Members dealt out of order (as dealMembersByCost deals them): one member a batch, in a shuffled order, gives
  // each member its run alone; two batches of interleaved members keep every member's volume.
  const auto terrain = summitCone();
  const ForecastDriver base(terrain, coneScene(5));
  std::vector<int> sizes;
  auto maker = [&](int, int size) {
    sizes.push_back(size);
    return makeTiledBatch(size, base.solver().numerics(), [](const Numerics& n, std::shared_ptr<const Terrain> t) {
      return std::make_unique<CpuTiles>(n, std::move(t), -1);
    }, "cpu-tiles");
  };
  const EnsembleResult alone = runWithin(base, nullptr);
  const EnsembleResult shuffled = runWithin(base, makeSpreadBatch(std::vector<int>{3, 0, 4, 1, 2}, maker));
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(alone.summaries[k].steps, shuffled.summaries[k].steps) << "member " << k;
    EXPECT_EQ(alone.members[k].thickness.data, shuffled.members[k].thickness.data) << "member " << k;
  }
  sizes.clear();
  const EnsembleResult interleaved = runWithin(base, makeSpreadBatch(std::vector<int>{0, 1, 0, 1, 0}, maker));
  EXPECT_EQ(sizes, (std::vector<int>{3, 2}));
  for (int k = 0; k < 5; ++k)
    EXPECT_NEAR(interleaved.summaries[k].budget.erupted, alone.summaries[k].budget.erupted,
                1e-9 * alone.summaries[k].budget.erupted) << "member " << k;
  EXPECT_THROW(makeSpreadBatch(std::vector<int>{0, 2}, maker), std::invalid_argument);  // batch 1 would be empty
  EXPECT_THROW(makeSpreadBatch(std::vector<int>{0, -1}, maker), std::invalid_argument);
}

/// The costliest batch of a dealing: its largest mobility times its volume.
double costliestBatch(const std::vector<MemberCost>& cost, const std::vector<int>& group, int groups) {
  std::vector<double> mob(groups, 0.0), vol(groups, 0.0);
  for (std::size_t k = 0; k < cost.size(); ++k) {
    mob[group[k]] = std::max(mob[group[k]], cost[k].mobility);
    vol[group[k]] += cost[k].volume;
  }
  double worst = 0.0;
  for (int g = 0; g < groups; ++g) {
    EXPECT_GT(vol[g], 0.0) << "batch " << g << " is empty";
    worst = std::max(worst, mob[g] * vol[g]);
  }
  return worst;
}

TEST(SolverBatch, MembersAreDealtByCostNotByCount) {
  // Equal members: blocks as even as the count allows.
  const std::vector<int> even = dealMembersByCost(std::vector<MemberCost>(6), 3);
  EXPECT_EQ(even, (std::vector<int>{0, 0, 1, 1, 2, 2}));
  // One member ten times as mobile as four others: stepping any of them at its pace costs more than running it
  // on a batch of its own, so it gets one; blocks by count would cost 10 x 2 against 10 x 1.
  const std::vector<MemberCost> fast{{1, 1}, {1, 1}, {10, 1}, {1, 1}, {1, 1}};
  const std::vector<int> g = dealMembersByCost(fast, 2);
  for (int k = 0; k < 5; ++k)
    if (k != 2) EXPECT_NE(g[k], g[2]) << "member " << k << " steps at the fast member's pace";
  EXPECT_DOUBLE_EQ(costliestBatch(fast, g, 2), 10.0);
  // Random ensembles: never costlier than blocks by count, and no worse than the best of every contiguous cut of
  // the members sorted by mobility (exhaustive for 2 batches).
  std::uint64_t state = 7;
  auto uniform = [&state] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) * 0x1.0p-53;
  };
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 2 + trial % 17;
    std::vector<MemberCost> cost(n);
    for (MemberCost& c : cost) c = {std::pow(10.0, uniform() * 2.0 - 1.0), 0.5 + uniform()};
    const int groups = 1 + trial % std::min(n, 4);
    const std::vector<int> dealt = dealMembersByCost(cost, groups);
    std::vector<int> blocks(n);
    for (int k = 0, b = 0; b < groups; ++b)
      for (int i = 0; i < n / groups + (b < n % groups ? 1 : 0); ++i) blocks[k++] = b;
    EXPECT_LE(costliestBatch(cost, dealt, groups), costliestBatch(cost, blocks, groups) * (1 + 1e-9)) << trial;
    if (groups != 2) continue;
    std::vector<int> order(n);
    for (int k = 0; k < n; ++k) order[k] = k;
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return cost[a].mobility < cost[b].mobility; });
    double best = 1e300;
    for (int cut = 1; cut < n; ++cut) {
      std::vector<int> two(n);
      for (int i = 0; i < n; ++i) two[order[i]] = i < cut ? 0 : 1;
      best = std::min(best, costliestBatch(cost, two, 2));
    }
    EXPECT_LE(costliestBatch(cost, dealt, 2), best * (1 + 1e-9)) << trial;
  }
  EXPECT_THROW(dealMembersByCost(fast, 6), std::invalid_argument);
  EXPECT_THROW(dealMembersByCost({{0, 1}, {1, 1}}, 1), std::invalid_argument);
}

TEST(SolverBatch, ASolverFailureReachesEveryMemberAndNothingHangs) {
  const auto terrain = summitCone();
  const ForecastDriver base(terrain, coneScene(4));
  try {
    runWithin(base, cpuBatch(base, 3));
    FAIL() << "the injected failure was lost";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "injected solver failure");
  }
}

TEST(SolverBatch, AMemberThatLeavesIsNotWaitedFor) {
  const auto terrain = summitCone();
  const ForecastDriver base(terrain, coneScene(3));
  auto batch = cpuBatch(base);
  const EnsembleOptions& o = base.scene().ensemble;
  auto maker = [&batch](int k) {
    return [&batch, k](const Numerics& n, std::shared_ptr<const Terrain> t) { return batch->member(k, n, t); };
  };
  std::vector<std::unique_ptr<ForecastDriver>> d;
  for (int k = 0; k < 3; ++k) d.push_back(perturbedFork(base, o, drawMember(o, base.scene().vents, k), maker(k)));
  auto f = std::async(std::launch::async, [&]() {
    std::thread t1([&]() { d[1]->run(50); }), t2([&]() { d[2]->run(50); });
    d[0]->run(20);
    d[0].reset();  // member 0 leaves half way
    t1.join();
    t2.join();
  });
  if (f.wait_for(std::chrono::seconds(60)) != std::future_status::ready) {
    ADD_FAILURE() << "the batch waited for a member that had gone";
    std::fflush(nullptr);
    std::_Exit(1);
  }
  EXPECT_DOUBLE_EQ(d[1]->time(), 50.0);
  EXPECT_DOUBLE_EQ(d[2]->time(), 50.0);
  EXPECT_LT(d[1]->budget().relativeError(), 1e-12);
}

TEST(SolverBatch, ReleasesBetweenRoundsReachTheDeviceOnceAndReadBackAtOnce) {
  // The coordinator queues what members release or replace between rounds and answers particles(), size() and
  // clearance() from its host copy: every particle must be seen at once, and reach the tiled solver exactly once.
  const auto terrain = summitCone();
  const ForecastDriver base(terrain, coneScene(2));
  const CpuTiles* tiles = nullptr;
  auto batch = makeTiledBatch(2, base.solver().numerics(), [&tiles](const Numerics& n, std::shared_ptr<const Terrain> t) {
    auto s = std::make_unique<CpuTiles>(n, std::move(t), -1);
    tiles = s.get();
    return s;
  }, "cpu-tiles");
  std::vector<std::unique_ptr<Solver>> m;
  for (int k = 0; k < 2; ++k) m.push_back(batch->member(k, base.solver().numerics(), terrain));
  m[0]->addParticles({{0.0, 0.0}}, {1.0}, NAN);
  auto round = [&](double t) {
    std::thread other([&]() { m[1]->advance(t); });
    m[0]->advance(t);
    other.join();
  };
  round(1.0);
  ASSERT_NE(tiles, nullptr);
  ASSERT_EQ(tiles->size(), 1u);
  const std::size_t before = m[0]->particles().size();  // the host copy, now current
  m[0]->addParticles({{4.0, 0.0}, {-4.0, 0.0}}, {0.5, 0.5}, NAN);
  m[1]->addParticles({{0.0, 4.0}}, {0.25}, NAN);
  EXPECT_EQ(m[0]->size(), before + 2);
  EXPECT_EQ(m[0]->particles().size(), before + 2) << "released particles read back before the next round";
  EXPECT_EQ(m[1]->particles().size(), 1u);
  const std::vector<double> c = m[0]->clearance({{4.0, 0.0}, {0.0, 4.0}}, 3.0);
  EXPECT_EQ(c[0], 0.0) << "a particle released since the round is cleared against";
  EXPECT_TRUE(std::isinf(c[1])) << "member 1's particle is not member 0's";
  EXPECT_EQ(tiles->size(), 1u) << "queued until the device needs its set";
  // Member 1 replaces its set, and releases on top of it, while member 0's releases still wait: each reads back
  // its own at once, and everything reaches the solver once, at the next round.
  ParticleSet p1;
  p1.push(0.0, -4.0, 0.75);
  m[1]->setParticles(p1);
  m[1]->addParticles({{0.0, -6.0}}, {0.125}, NAN);
  ASSERT_EQ(m[1]->size(), 2u);
  const ParticleSet q1 = m[1]->particles();
  EXPECT_EQ(q1.y, (std::vector<double>{-4.0, -6.0})) << "the replaced set, then what was released since";
  EXPECT_DOUBLE_EQ(m[1]->residentVolume(), 0.875);
  EXPECT_EQ(m[0]->size(), before + 2) << "another member's replacement leaves this one's set alone";
  EXPECT_EQ(tiles->size(), 1u) << "a replaced set waits for the round too";
  round(2.0);
  EXPECT_EQ(tiles->size(), m[0]->size() + m[1]->size());
  EXPECT_NEAR(tiles->residentVolume() + tiles->outflowVolume(), 2.875, 1e-12) << "each particle reached it once";
  EXPECT_NEAR(m[0]->residentVolume() + m[0]->outflowVolume(), 2.0, 1e-12);
  EXPECT_NEAR(m[1]->residentVolume() + m[1]->outflowVolume(), 0.875, 1e-12);
}

TEST(SolverBatch, ReleasesKeepTheirTemperatures) {
  // Thermal: member 0 releases at 1400 K, at the eruption's temperature (NaN) and at 1400 K again, member 1 at
  // 1300 K. Each reads its own back at once with those temperatures, and after the round (a millisecond, too short
  // to cool them by a kelvin) the solver holds each particle once, at its temperature.
  const auto terrain = summitCone();
  const ForecastDriver base(terrain, coneScene(2));
  const Numerics num = thermalNumerics(base.solver().numerics());
  const double te = num.thermal.eruption_temperature;
  ASSERT_GT(std::abs(te - 1400.0), 10.0);
  const CpuTiles* tiles = nullptr;
  auto batch = makeTiledBatch(2, num, [&tiles](const Numerics& n, std::shared_ptr<const Terrain> t) {
    auto s = std::make_unique<CpuTiles>(n, std::move(t), -1);
    tiles = s.get();
    return s;
  }, "cpu-tiles");
  std::vector<std::unique_ptr<Solver>> m;
  for (int k = 0; k < 2; ++k) m.push_back(batch->member(k, num, terrain));
  auto round = [&](double t) {
    std::thread other([&]() { m[1]->advance(t); });
    m[0]->advance(t);
    other.join();
  };
  m[0]->addParticles({{0.0, 0.0}}, {1.0}, NAN);
  round(1.0);
  m[0]->addParticles({{4.0, 0.0}}, {0.5}, 1400.0);
  m[0]->addParticles({{-4.0, 0.0}}, {0.5}, NAN);
  m[0]->addParticles({{0.0, 4.0}}, {0.5}, 1400.0);
  m[1]->addParticles({{0.0, -4.0}}, {0.25}, 1300.0);
  const ParticleSet p0 = m[0]->particles();
  ASSERT_EQ(p0.T.size(), 4u);
  EXPECT_EQ(std::vector<double>(p0.T.begin() + 1, p0.T.end()), (std::vector<double>{1400.0, te, 1400.0}));
  EXPECT_EQ(m[1]->particles().T, (std::vector<double>{1300.0}));
  round(1.001);
  ASSERT_EQ(tiles->size(), 5u);
  auto near = [](const ParticleSet& p, double T) {
    return std::count_if(p.T.begin(), p.T.end(), [T](double x) { return std::abs(x - T) < 1.0; });
  };
  const ParticleSet q0 = m[0]->particles(), q1 = m[1]->particles();
  EXPECT_EQ(near(q0, 1400.0), 2);
  EXPECT_EQ(near(q0, te), 2);
  EXPECT_EQ(near(q1, 1300.0), 1);
  EXPECT_EQ(q1.size(), 1u);
}
