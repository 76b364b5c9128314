// The nowcast's worker (driver/nowcast_worker.hpp) on a fake clock: events applied in arrival order, one pending
// forecast at most, a what-if beside a forecast, a refused what-if, a stop that cancels a running forecast,
// checkpoints on request, goals (their scenario, cancel, preemption by a vent), live settings that keep the
// nowcast, loading checkpoints.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "lava_forecast/driver/nowcast_worker.hpp"
#include "test_worlds.hpp"

using namespace lava;
using namespace lava::testing_worlds;

namespace {

std::shared_ptr<const Terrain> incline() {
  return makeTerrain(40, 20, 5.0, 0.0, 0.0, [](double x, double) { return 0.2 * x; });
}

/// A fast nowcast: CPU, one thread, 5 m particles, 30 s forecasts.
Scene settings(double horizon = 30.0) {
  Scene s;
  s.duration = horizon;
  s.lava.viscosity = 100.0;
  s.solver.backend = Backend::Cpu;
  s.solver.threads = 1;
  s.solver.particle_spacing = 5.0;
  return s;
}

VentObservation obs(const std::string& id, double t, double rate, Vec2 at = {150.0, 50.0}) {
  VentObservation o;
  o.time = t;
  o.vent.id = id;
  o.vent.position = at;
  o.vent.rate = RateSchedule::constant(rate);
  return o;
}

NowcastEvent ventEvent(NowcastInputs& in, const VentObservation& o) {
  NowcastEvent e;
  in.observe(o, &e);
  return e;
}

/// What the handlers received, with waits on wall time.
struct Record {
  std::mutex mu;
  std::condition_variable cv;
  std::vector<std::string> reasons;           ///< of each forecast, in order
  std::vector<std::vector<Vent>> vents;       ///< each forecast's vents
  std::vector<double> starts;                 ///< each forecast's start [s]
  std::vector<std::string> what_ifs, rejected, what_ifs_refused;
  std::function<void()> in_forecast;          ///< runs inside the forecast handler (a test blocks it there)

  NowcastHandlers handlers() {
    NowcastHandlers h;
    h.forecast = [this](const NowcastForecast& f, const ForecastCycle& c) {
      if (in_forecast) in_forecast();
      std::lock_guard<std::mutex> lk(mu);
      reasons.push_back(c.reason);
      vents.push_back(f.vents);
      starts.push_back(f.start);
      cv.notify_all();
    };
    h.what_if = [this](const NowcastForecast& f, const VentObservation& o) {
      std::lock_guard<std::mutex> lk(mu);
      what_ifs.push_back(o.vent.id + " with " + std::to_string(f.vents.size()) + " vents");
      cv.notify_all();
    };
    h.rejected = [this](const NowcastEvent& e, const std::string& why) {
      std::lock_guard<std::mutex> lk(mu);
      rejected.push_back(std::string(e.input()) + ": " + why);
      cv.notify_all();
    };
    h.what_if_refused = [this](const VentObservation& o, const std::string& why) {
      std::lock_guard<std::mutex> lk(mu);
      what_ifs_refused.push_back(o.vent.id + ": " + why);
      cv.notify_all();
    };
    return h;
  }
  /// Waits up to 20 s until `done` holds (under the lock).
  bool waitFor(const std::function<bool()>& done) {
    std::unique_lock<std::mutex> lk(mu);
    return cv.wait_for(lk, std::chrono::seconds(20), done);
  }
};

/// A gate the worker waits at until the test opens it.
struct Gate {
  std::mutex mu;
  std::condition_variable cv;
  bool entered = false, open = false;
  void pass() {
    std::unique_lock<std::mutex> lk(mu);
    entered = true;
    cv.notify_all();
    cv.wait(lk, [this] { return open; });
  }
  bool waitEntered() {
    std::unique_lock<std::mutex> lk(mu);
    return cv.wait_for(lk, std::chrono::seconds(20), [this] { return entered; });
  }
  void release() {
    std::lock_guard<std::mutex> lk(mu);
    open = true;
    cv.notify_all();
  }
};

std::string tempPath(const char* name) {
  return (std::filesystem::temp_directory_path() / (std::string("lava_worker_") + name)).string();
}

}  // namespace

TEST(NowcastWorker, EventsApplyInArrivalOrderAtTheClock) {
  std::atomic<double> now{100.0};
  Record rec;
  NowcastInputs in(incline(), settings());
  NowcastWorker w(in.terrain(), settings(), [&] { return now.load(); }, rec.handlers());
  // Queued before the thread starts: the first cycle takes all three, in order.
  w.push(ventEvent(in, obs("a", 100.0, 2.0)), "a");
  w.push(ventEvent(in, obs("b", 100.0, 1.0, {120.0, 50.0})), "b");
  w.push(ventEvent(in, obs("a", 100.0, 4.0)), "a again");
  now = 110.0;
  w.start();
  ASSERT_TRUE(rec.waitFor([&] { return rec.reasons.size() == 1; }));
  EXPECT_EQ(rec.reasons[0], "a again");  // the newest request names the cycle
  EXPECT_DOUBLE_EQ(rec.starts[0], 110.0);  // caught up to the clock
  ASSERT_EQ(rec.vents[0].size(), 2u);
  for (const Vent& v : rec.vents[0]) EXPECT_DOUBLE_EQ(v.rate.maxRate(), v.id == "a" ? 4.0 : 1.0) << v.id;
}

TEST(NowcastWorker, ARefusedEventIsReportedAndTheNextOnesApply) {
  Record rec;
  NowcastInputs in(incline(), settings());
  NowcastWorker w(in.terrain(), settings(), [] { return 10.0; }, rec.handlers());
  NowcastEvent off{NowcastEvent::Vents, 10.0, {obs("x", 10.0, 1.0, {-500.0, 50.0})}, nullptr};  // off the map
  w.push(off, "off");
  w.push(ventEvent(in, obs("a", 10.0, 2.0)), "a");
  w.start();
  ASSERT_TRUE(rec.waitFor([&] { return rec.reasons.size() == 1; }));
  ASSERT_EQ(rec.rejected.size(), 1u);
  EXPECT_EQ(rec.rejected[0].rfind("vent: ", 0), 0u) << rec.rejected[0];
  ASSERT_EQ(rec.vents[0].size(), 1u);
  EXPECT_EQ(rec.vents[0][0].id, "a");
}

TEST(NowcastWorker, RequestsDuringAForecastStartOneMore) {
  Record rec;
  Gate gate;
  std::atomic<int> calls{0};
  rec.in_forecast = [&] {
    if (calls++ == 0) gate.pass();  // the first forecast is held until the requests are made
  };
  NowcastInputs in(incline(), settings());
  NowcastWorker w(in.terrain(), settings(), [] { return 10.0; }, rec.handlers());
  w.start();
  EXPECT_FALSE(w.request("first"));
  ASSERT_TRUE(gate.waitEntered());
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(w.request("busy " + std::to_string(i)));  // one is running
  gate.release();
  ASSERT_TRUE(rec.waitFor([&] { return rec.reasons.size() == 2; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  std::lock_guard<std::mutex> lk(rec.mu);
  ASSERT_EQ(rec.reasons.size(), 2u);  // one pending forecast, no backlog
  EXPECT_EQ(rec.reasons[1], "busy 4");
}

TEST(NowcastWorker, AWhatIfRunsBesideTheForecastAndLeavesTheNowcast) {
  Record rec;
  Gate gate;
  std::atomic<int> calls{0};
  rec.in_forecast = [&] {
    if (calls++ == 0) gate.pass();
  };
  NowcastInputs in(incline(), settings());
  NowcastWorker w(in.terrain(), settings(), [] { return 10.0; }, rec.handlers());
  w.push(ventEvent(in, obs("a", 10.0, 2.0)), "a");
  w.start();
  ASSERT_TRUE(gate.waitEntered());
  w.whatIf(obs("older", 10.0, 5.0, {100.0, 30.0}));
  w.whatIf(obs("what_if", 10.0, 5.0, {100.0, 50.0}));  // replaces the older one
  w.request("after");
  gate.release();
  ASSERT_TRUE(rec.waitFor([&] { return rec.what_ifs.size() == 1 && rec.reasons.size() == 2; }));
  std::lock_guard<std::mutex> lk(rec.mu);
  ASSERT_EQ(rec.what_ifs.size(), 1u);
  EXPECT_EQ(rec.what_ifs[0], "what_if with 2 vents");
  ASSERT_EQ(rec.vents[1].size(), 1u);  // the forecast of the same cycle: the observed vent alone
  EXPECT_EQ(rec.vents[1][0].id, "a");
}

TEST(NowcastWorker, AWhatIfTheNowcastRefusesGoesToItsHandler) {
  Record rec;
  NowcastInputs in(incline(), settings());
  NowcastWorker w(in.terrain(), settings(), [] { return 10.0; }, rec.handlers());
  w.start();
  w.whatIf(obs("off", 10.0, 5.0, {1000.0, 50.0}));  // the terrain ends at x = 200 m
  ASSERT_TRUE(rec.waitFor([&] { return !rec.what_ifs_refused.empty(); }));
  std::lock_guard<std::mutex> lk(rec.mu);
  EXPECT_TRUE(rec.what_ifs.empty());
  EXPECT_EQ(rec.what_ifs_refused[0].rfind("off: ", 0), 0u) << rec.what_ifs_refused[0];
}

TEST(NowcastWorker, StopCancelsARunningForecastWithinASecond) {
  Record rec;
  std::atomic<bool> ran{false};
  rec.in_forecast = [&] { ran = true; };
  NowcastInputs in(incline(), settings());
  // A day of lava: far longer than the test.
  NowcastWorker w(in.terrain(), settings(86400.0), [] { return 10.0; }, rec.handlers());
  w.push(ventEvent(in, obs("a", 10.0, 2.0)), "a");
  w.start();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto t0 = std::chrono::steady_clock::now();
  w.stop();
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
  EXPECT_FALSE(ran);
}

TEST(NowcastWorker, CheckpointsOnRequestAndRestores) {
  const std::string path = tempPath("request.ckpt");
  std::filesystem::remove(path);
  {
    NowcastWorker none(incline(), settings(), [] { return 0.0; }, {});
    EXPECT_FALSE(none.saveCheckpoint());  // no file: refused
  }
  Record rec;
  NowcastInputs in(incline(), settings());
  std::atomic<double> now{50.0};
  {
    NowcastWorker w(in.terrain(), settings(), [&] { return now.load(); }, rec.handlers(), {path, 0.0});
    w.push(ventEvent(in, obs("a", 10.0, 2.0)), "a");
    w.start();
    ASSERT_TRUE(rec.waitFor([&] { return rec.reasons.size() == 1; }));
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    EXPECT_FALSE(std::filesystem::exists(path));  // interval 0: none after a forecast
    ASSERT_TRUE(w.saveCheckpoint());  // the worker is idle: written now
    for (int i = 0; i < 500 && !std::filesystem::exists(path); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    ASSERT_TRUE(std::filesystem::exists(path));
    now = 80.0;  // stop() writes the checkpoint again, at the nowcast's time (50 s: nothing ran since)
  }
  NowcastWorker again(incline(), settings(), [] { return 60.0; }, {});
  const RestoredNowcast r = again.load(path);
  EXPECT_DOUBLE_EQ(r.time, 50.0);
  ASSERT_EQ(r.vents.size(), 1u);
  EXPECT_EQ(r.vents[0].vent.id, "a");
  std::filesystem::remove(path);
}

namespace {

/// Goal reports, with waits on wall time.
struct Goals {
  std::mutex mu;
  std::condition_variable cv;
  std::map<std::uint64_t, std::string> ended;  ///< id -> "" (succeeded) or why not
  std::map<std::uint64_t, double> horizon, erupted;
  std::map<std::uint64_t, std::size_t> vents, progress;
  void attach(NowcastHandlers& h) {
    h.goal = [this](std::uint64_t id, const NowcastForecast* f, const std::string& why) {
      std::lock_guard<std::mutex> lk(mu);
      ended[id] = why;
      if (f) {
        horizon[id] = f->horizon;
        erupted[id] = f->summary.budget.erupted;
        vents[id] = f->vents.size();
      }
      cv.notify_all();
    };
    h.progress = [this](std::uint64_t id, const Progress&) {
      std::lock_guard<std::mutex> lk(mu);
      ++progress[id];
    };
  }
  bool waitEnded(std::uint64_t id, double seconds = 20.0) {
    std::unique_lock<std::mutex> lk(mu);
    return cv.wait_for(lk, std::chrono::duration<double>(seconds), [&] { return ended.count(id) > 0; });
  }
  /// Goal `id`'s report so far, copied under the lock.
  struct Report {
    std::string ended;
    double horizon = 0, erupted = 0;
    std::size_t vents = 0, progress = 0;
  };
  Report of(std::uint64_t id) {
    std::lock_guard<std::mutex> lk(mu);
    return {ended[id], horizon[id], erupted[id], vents[id], progress[id]};
  }
};

/// A started worker whose nowcast holds vent 'a' at 2 m3/s from t = 10 s, reporting forecasts and goals.
struct GoalRig {
  Record rec;
  Goals goals;
  NowcastInputs in{incline(), settings()};
  std::unique_ptr<NowcastWorker> w;  // last: stops before what its handlers write to
  GoalRig() {
    NowcastHandlers h = rec.handlers();
    goals.attach(h);
    w = std::make_unique<NowcastWorker>(in.terrain(), settings(), [] { return 10.0; }, h);
    w->push(ventEvent(in, obs("a", 10.0, 2.0)), "a");
    w->start();
  }
};

}  // namespace

TEST(NowcastWorker, AGoalRunsItsScenarioAndLeavesTheNowcast) {
  GoalRig r;
  ASSERT_TRUE(r.rec.waitFor([&] { return r.rec.reasons.size() == 1; }));
  ForecastScenario s;
  s.horizon = 60.0;
  s.extra = {obs("x", 0.0, 3.0, {100.0, 50.0})};
  const std::uint64_t id = r.w->runGoal(s);
  ASSERT_TRUE(r.goals.waitEnded(id));
  const Goals::Report g = r.goals.of(id);
  EXPECT_EQ(g.ended, "");
  EXPECT_DOUBLE_EQ(g.horizon, 60.0);
  EXPECT_EQ(g.vents, 2u);
  EXPECT_NEAR(g.erupted, (2.0 + 3.0) * 60.0, 1e-6);
  EXPECT_GE(g.progress, 1u);  // at least the report at the end of the run
  // A what-if vent with an observed vent's id is refused by name.
  s.extra = {obs("a", 0.0, 3.0)};
  const std::uint64_t bad = r.w->runGoal(s);
  ASSERT_TRUE(r.goals.waitEnded(bad));
  const std::string why = r.goals.of(bad).ended;
  EXPECT_NE(why.find("'a' is an observed vent's"), std::string::npos) << why;
}

TEST(NowcastWorker, ACancelledGoalStopsWithinASecond) {
  GoalRig r;
  ForecastScenario day;
  day.horizon = 86400.0;
  const std::uint64_t running = r.w->runGoal(day);
  const std::uint64_t waiting = r.w->runGoal(day);  // replaces the first: reported cancelled
  ASSERT_TRUE(r.goals.waitEnded(running));
  const std::string first = r.goals.of(running).ended;
  EXPECT_EQ(first.rfind("cancelled", 0), 0u) << first;
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the second is under way
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(r.w->cancelGoal(waiting));  // running: it reports
  ASSERT_TRUE(r.goals.waitEnded(waiting, 1.0));
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
  EXPECT_EQ(r.goals.of(waiting).ended, "cancelled");
}

TEST(NowcastWorker, AVentPreemptsAPeriodicForecastButNotAGoal) {
  GoalRig r;
  Record& rec = r.rec;
  NowcastWorker& w = *r.w;
  ASSERT_TRUE(rec.waitFor([&] { return rec.reasons.size() == 1; }));
  ForecastSettings s0 = w.settings(), day = s0;
  day.horizon = 86400.0;  // a periodic forecast of a day: it runs until preempted
  w.setSettings(day);
  w.request("period", true);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  w.setSettings(s0);  // the forecast that starts over is a quick one again
  const auto t0 = std::chrono::steady_clock::now();
  w.push(ventEvent(r.in, obs("a", 10.0, 4.0)), "vent observation", true);
  ASSERT_TRUE(rec.waitFor([&] { return rec.reasons.size() == 2; }));
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 2.0);
  {
    std::lock_guard<std::mutex> lk(rec.mu);
    EXPECT_EQ(rec.reasons[1], "vent observation");  // the periodic one was never reported
    EXPECT_DOUBLE_EQ(rec.vents[1][0].rate.maxRate(), 4.0);
  }
  // A goal that did not ask to be preemptible runs on through a vent; one that did starts over with it.
  ForecastScenario s;
  s.horizon = 20.0;
  const std::uint64_t kept = w.runGoal(s, false);
  w.push(ventEvent(r.in, obs("a", 10.0, 5.0)), "vent observation", true);
  ASSERT_TRUE(r.goals.waitEnded(kept));
  EXPECT_EQ(r.goals.of(kept).ended, "");
  const std::uint64_t redone = w.runGoal(s, true);
  w.push(ventEvent(r.in, obs("a", 10.0, 6.0)), "vent observation", true);
  ASSERT_TRUE(r.goals.waitEnded(redone));
  EXPECT_EQ(r.goals.of(redone).ended, "");
  // Erupting 6 m3/s over its 20 s, as the vent asked, whichever the run that ended it.
  EXPECT_NEAR(r.goals.of(redone).erupted, 6.0 * 20.0, 1e-6);
}

TEST(NowcastWorker, NewSettingsChangeTheNextForecastAndKeepTheNowcast) {
  Record rec;
  std::vector<double> horizons, erupted;
  NowcastHandlers h = rec.handlers();
  const auto forecast = h.forecast;
  h.forecast = [&](const NowcastForecast& f, const ForecastCycle& c) {
    {
      std::lock_guard<std::mutex> lk(rec.mu);
      horizons.push_back(f.horizon);
      erupted.push_back(f.summary.budget.erupted);
    }
    forecast(f, c);
  };
  NowcastInputs in(incline(), settings());
  std::atomic<double> now{10.0};
  NowcastWorker w(in.terrain(), settings(), [&] { return now.load(); }, h);
  w.push(ventEvent(in, obs("a", 10.0, 2.0)), "a");
  now = 40.0;  // 30 s of lava in the nowcast
  w.start();
  ASSERT_TRUE(rec.waitFor([&] { return rec.reasons.size() == 1; }));
  ForecastSettings s = w.settings();
  s.horizon = 90.0;
  s.particle_spacing = 2.0;  // only for a nowcast built later: this one keeps its particles
  w.setSettings(s);
  EXPECT_DOUBLE_EQ(w.settings().horizon, 90.0);
  s.arrival_threshold = -1.0;
  EXPECT_THROW(w.setSettings(s), InputError);  // refused, the previous settings stay
  EXPECT_DOUBLE_EQ(w.settings().arrival_threshold, 0.1);
  w.request("after");
  ASSERT_TRUE(rec.waitFor([&] { return rec.reasons.size() == 2; }));
  std::lock_guard<std::mutex> lk(rec.mu);
  EXPECT_DOUBLE_EQ(horizons[0], 30.0);
  EXPECT_DOUBLE_EQ(horizons[1], 90.0);
  // The nowcast's 30 s of lava are in both: it was not rebuilt.
  EXPECT_NEAR(erupted[0], 2.0 * (30 + 30), 1e-6);
  EXPECT_NEAR(erupted[1], 2.0 * (30 + 90), 1e-6);
}

TEST(NowcastWorker, LoadRestoresACheckpointAndRefusesATruncatedOneByName) {
  const std::string path = tempPath("load.ckpt"), cut = tempPath("load_truncated.ckpt");
  NowcastInputs in(incline(), settings());
  {
    Record first;
    NowcastWorker w(in.terrain(), settings(), [] { return 70.0; }, first.handlers(), {path, 0.0});
    w.push(ventEvent(in, obs("a", 10.0, 2.0)), "a");
    w.start();
    ASSERT_TRUE(first.waitFor([&] { return first.reasons.size() == 1; }));
  }  // stop() writes the checkpoint: 60 s into the eruption
  {
    std::ifstream f(path, std::ios::binary);
    const std::string all((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    ASSERT_GT(all.size(), 100u);
    std::ofstream(cut, std::ios::binary) << all.substr(0, all.size() / 2);
  }
  Record rec;
  NowcastWorker w(incline(), settings(), [] { return 100.0; }, rec.handlers());
  w.start();
  try {
    w.load(cut);
    ADD_FAILURE() << "a truncated checkpoint was loaded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(cut), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
  const RestoredNowcast r = w.load(path);  // while the worker runs: on its thread, then a forecast
  ASSERT_EQ(r.vents.size(), 1u);
  EXPECT_DOUBLE_EQ(r.time, 70.0);
  ASSERT_TRUE(rec.waitFor([&] { return rec.reasons.size() == 1; }));
  EXPECT_EQ(rec.reasons[0], "load_state");
  EXPECT_DOUBLE_EQ(rec.starts[0], 100.0);
  std::filesystem::remove(path);
  std::filesystem::remove(cut);
}
