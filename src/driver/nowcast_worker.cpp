#include "lava_forecast/driver/nowcast_worker.hpp"

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <utility>

#include "lava_forecast/core/log.hpp"
#include "lava_forecast/driver/checkpoint.hpp"

namespace lava {

namespace {

/// printf into a string of any length.
std::string format(const char* fmt, ...) {
  va_list args, again;
  va_start(args, fmt);
  va_copy(again, args);
  std::string out(std::max(0, std::vsnprintf(nullptr, 0, fmt, args)), '\0');
  va_end(args);
  std::vsnprintf(out.data(), out.size() + 1, fmt, again);
  va_end(again);
  return out;
}

double secondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

NowcastWorker::NowcastWorker(std::shared_ptr<const Terrain> terrain, Scene settings, Clock clock,
                             NowcastHandlers handlers, CheckpointOptions checkpoint)
    : clock_(std::move(clock)), handlers_(std::move(handlers)), checkpoint_(std::move(checkpoint)), scene_(settings),
      nowcaster_(std::move(terrain), std::move(settings),
                 [](const std::string& line) { logMessage(LogLevel::Info, line); }) {
  settings_ = nowcaster_.forecastSettings();
}

NowcastWorker::~NowcastWorker() { stop(); }

void NowcastWorker::start() { thread_ = std::thread([this] { loop(); }); }

void NowcastWorker::stop() {
  if (stopped_) return;
  stopped_ = true;
  {
    std::lock_guard<std::mutex> lk(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  {
    std::lock_guard<std::mutex> lk(mutex_);
    if (load_) {
      load_->error = std::make_exception_ptr(InputError("the nowcast's worker stopped before the load"));
      load_->done = true;
      load_ = nullptr;
    }
  }
  load_cv_.notify_all();
  writeCheckpoint("shutdown");  // the worker has stopped: the nowcast is this thread's now
}

void NowcastWorker::push(NowcastEvent e, const std::string& reason, bool preempts) {
  {
    std::lock_guard<std::mutex> lk(mutex_);
    events_.push_back(std::move(e));
    requested_ = true;
    preemptible_ = false;
    reason_ = reason;
    if (preempts) {
      if (forecast_preemptible_) cancel_forecast_ = true;
      if (taken_goal_ && taken_goal_->preemptible) preempt_goal_ = true;
    }
  }
  cv_.notify_one();
}

bool NowcastWorker::request(const std::string& reason, bool preemptible) {
  bool busy;
  {
    std::lock_guard<std::mutex> lk(mutex_);
    preemptible_ = (requested_ ? preemptible_ : true) && preemptible;  // preemptible only if every merged one is
    requested_ = true;
    reason_ = reason;
    busy = busy_;
  }
  cv_.notify_one();
  return busy;
}

void NowcastWorker::whatIf(const VentObservation& o) {
  {
    std::lock_guard<std::mutex> lk(mutex_);
    what_if_ = o;  // the newest only: an older one still waiting is dropped
  }
  cv_.notify_one();
}

std::uint64_t NowcastWorker::runGoal(ForecastScenario scenario, bool preemptible) {
  std::uint64_t id;
  {
    std::lock_guard<std::mutex> lk(mutex_);
    id = next_goal_id_++;
    if (goal_) replaced_goals_.push_back(goal_->id);
    if (taken_goal_) cancel_goal_ = true;
    goal_ = Goal{id, std::move(scenario), preemptible};
  }
  cv_.notify_one();
  return id;
}

bool NowcastWorker::cancelGoal(std::uint64_t id) {
  std::lock_guard<std::mutex> lk(mutex_);
  if (goal_ && goal_->id == id) {
    goal_.reset();
    return true;
  }
  if (taken_goal_ && taken_goal_->id == id) cancel_goal_ = true;
  return false;
}

void NowcastWorker::setSettings(const ForecastSettings& s) {
  withForecastSettings(scene_, s);  // throws InputError naming the value
  {
    std::lock_guard<std::mutex> lk(mutex_);
    settings_ = s;
    next_settings_ = s;
  }
  if (!thread_.joinable()) {  // no worker yet: the nowcaster is this thread's
    std::lock_guard<std::mutex> lk(mutex_);
    if (next_settings_) nowcaster_.setForecastSettings(*next_settings_);
    next_settings_.reset();
  }
}

ForecastSettings NowcastWorker::settings() const {
  std::lock_guard<std::mutex> lk(mutex_);
  return settings_;
}

bool NowcastWorker::saveCheckpoint() {
  if (checkpoint_.file.empty()) return false;
  {
    std::lock_guard<std::mutex> lk(mutex_);
    save_now_ = true;
  }
  cv_.notify_one();
  return true;
}

RestoredNowcast NowcastWorker::load(const std::string& path) {
  Load l;
  l.snapshot = readCheckpoint(path);  // a missing, corrupt, truncated or foreign file: refused here by name
  if (!thread_.joinable()) {
    restore(l);
  } else {
    std::unique_lock<std::mutex> lk(mutex_);
    if (stop_) throw InputError("the nowcast's worker has stopped");
    if (load_) throw InputError("another checkpoint is being loaded");
    load_ = &l;
    cv_.notify_all();
    load_cv_.wait(lk, [&l] { return l.done; });
  }
  if (l.error) std::rethrow_exception(l.error);
  return l.restored;
}

void NowcastWorker::restore(Load& l) {
  try {
    nowcaster_.restore(l.snapshot);
    l.restored = {nowcaster_.terrain(), nowcaster_.vents(), nowcaster_.time()};
    last_checkpoint_ = std::chrono::steady_clock::now();
  } catch (...) {
    l.error = std::current_exception();  // Nowcaster::restore changes nothing when it throws
  }
}

void NowcastWorker::check(Watch watch) const {
  std::lock_guard<std::mutex> lk(mutex_);
  if (stop_) throw Stop{};
  if (watch == Watch::CatchUp) return;
  if (load_) throw Cancel{};
  if (watch == Watch::Forecast && cancel_forecast_) throw Cancel{};
  if (watch == Watch::Goal && (cancel_goal_ || preempt_goal_)) throw Cancel{};
}

NowcastProgress NowcastWorker::hook(Watch watch, std::uint64_t goal) {
  return [this, watch, goal](const Progress& p) {
    check(watch);
    if (goal && handlers_.progress) handlers_.progress(goal, p);
  };
}

void NowcastWorker::loop() {
  while (true) {
    std::deque<NowcastEvent> events;
    std::string reason;
    bool save = false, forecast = false;
    std::optional<VentObservation> what_if;
    std::optional<Goal> goal;
    std::optional<ForecastSettings> settings;
    std::vector<std::uint64_t> replaced;
    Load* load = nullptr;
    {
      std::unique_lock<std::mutex> lk(mutex_);
      cv_.wait(lk, [this] {
        return stop_ || requested_ || what_if_ || goal_ || save_now_ || load_ || !replaced_goals_.empty();
      });
      if (stop_) return;
      load = load_;
      replaced.swap(replaced_goals_);
      if (!load) {
        save = save_now_;
        save_now_ = false;
        events.swap(events_);
        reason = reason_;
        forecast = requested_;
        forecast_preemptible_ = requested_ && preemptible_;
        what_if.swap(what_if_);
        goal.swap(goal_);
        taken_goal_ = goal;
        settings.swap(next_settings_);
        requested_ = false;
        preemptible_ = true;
        cancel_forecast_ = cancel_goal_ = preempt_goal_ = false;
        busy_ = true;
      }
    }
    for (std::uint64_t id : replaced)
      if (handlers_.goal) handlers_.goal(id, nullptr, "cancelled: a newer goal replaced it");
    if (load) {
      restore(*load);
      {
        std::lock_guard<std::mutex> lk(mutex_);
        if (!load->error) {  // the restored nowcast supersedes what was queued against the old one
          events_.clear();
          requested_ = true;
          preemptible_ = false;
          reason_ = "load_state";
        }
        load->done = true;
        load_ = nullptr;
      }
      load_cv_.notify_all();
      continue;
    }
    if (settings) nowcaster_.setForecastSettings(*settings);  // checked by setSettings
    if (!save && !forecast && !what_if && !goal && events.empty()) {  // only goals were replaced
      std::lock_guard<std::mutex> lk(mutex_);
      busy_ = false;
      continue;
    }
    if (save && !forecast && !what_if && !goal && events.empty()) {
      writeCheckpoint("service");
      std::lock_guard<std::mutex> lk(mutex_);
      busy_ = false;
      continue;
    }
    std::string unsettled;  // why the cycle's goal ended without running, when it did
    try {
      if (cycle(events, reason, forecast)) {
        if (what_if) runWhatIf(*what_if);
        if (goal) runGoal(*goal);
      } else if (goal || what_if) {
        // Preempted: the what-if and the goal wait for the next cycle, which starts over with the preempting
        // event, unless newer ones took their slots.
        std::lock_guard<std::mutex> lk(mutex_);
        if (what_if && !what_if_) what_if_ = what_if;
        if (goal && cancel_goal_) unsettled = "cancelled";
        else if (goal && !goal_) goal_ = goal;
        else if (goal) unsettled = "cancelled: a newer goal replaced it";
      }
    } catch (const Stop&) {
      return;
    } catch (const std::exception& e) {
      logMessage(LogLevel::Error, std::string("forecast failed: ") + e.what());
      if (handlers_.failed) handlers_.failed(e.what());
      unsettled = std::string("the nowcast's cycle failed: ") + e.what();
    }
    if (goal && !unsettled.empty() && handlers_.goal) handlers_.goal(goal->id, nullptr, unsettled);
    if (save) writeCheckpoint("service");
    else checkpointIfDue();
    std::lock_guard<std::mutex> lk(mutex_);
    forecast_preemptible_ = false;
    taken_goal_.reset();
    busy_ = false;
  }
}

bool NowcastWorker::cycle(const std::deque<NowcastEvent>& events, const std::string& reason, bool forecast) {
  ForecastCycle c;
  c.reason = reason;
  c.started = std::chrono::steady_clock::now();
  for (const NowcastEvent& e : events) {
    try {
      nowcaster_.apply(e, hook(Watch::CatchUp));
      if (e.kind == NowcastEvent::Reset) logMessage(LogLevel::Info, "reset: vents and lava dropped");
    } catch (const InputError& err) {
      if (handlers_.rejected) handlers_.rejected(e, err.what());  // the nowcast keeps its last good state
    }
  }
  const double now = clock_();
  nowcaster_.catchUp(now, hook(Watch::CatchUp));
  if (nowcaster_.time() > now + 60.0)
    logMessage(LogLevel::Warn, format("the clock (%.3f s) is %.0f s behind the nowcast (did it jump back? a reset "
                                      "restarts the nowcast): forecasting from the nowcast's time",
                                      now, nowcaster_.time() - now));
  c.catch_up = secondsSince(c.started);
  c.nowcast_time = nowcaster_.time();
  if (!forecast) return true;
  NowcastForecast f;
  try {
    check(Watch::Forecast);
    f = nowcaster_.forecast(hook(Watch::Forecast));
  } catch (const Cancel&) {
    logMessage(LogLevel::Info, "forecast (" + reason + ") preempted: starting over with the newest input");
    return false;
  }
  if (handlers_.forecast) handlers_.forecast(f, c);
  return true;
}

void NowcastWorker::runWhatIf(const VentObservation& o) {
  NowcastForecast f;
  try {
    check(Watch::WhatIf);
    f = nowcaster_.whatIf(o, hook(Watch::WhatIf));
  } catch (const Cancel&) {
    return;  // a load replaced the nowcast it was of
  } catch (const InputError& e) {  // the terrain changed under the vent since it was checked
    if (handlers_.what_if_refused)
      handlers_.what_if_refused(o, e.what());
    else
      logMessage(LogLevel::Warn, format("what-if vent at (%.1f, %.1f) refused: ", o.vent.position.x,
                                        o.vent.position.y) + e.what());
    return;
  }
  if (handlers_.what_if) handlers_.what_if(f, o);
}

void NowcastWorker::runGoal(const Goal& g) {
  NowcastForecast f;
  try {
    check(Watch::Goal);
    f = nowcaster_.forecast(g.scenario, hook(Watch::Goal, g.id));
  } catch (const Cancel&) {
    std::string why;
    {
      std::lock_guard<std::mutex> lk(mutex_);
      if (!cancel_goal_ && !load_ && preempt_goal_) {
        if (!goal_) {  // it runs again after the preempting event
          goal_ = g;
          return;
        }
        why = "cancelled: a newer goal replaced it";
      } else {
        why = load_ ? "cancelled: the nowcast is being replaced from a checkpoint" : "cancelled";
      }
    }
    if (handlers_.goal) handlers_.goal(g.id, nullptr, why);
    return;
  } catch (const InputError& e) {
    if (handlers_.goal) handlers_.goal(g.id, nullptr, std::string("refused: ") + e.what());
    return;
  }
  if (handlers_.goal) handlers_.goal(g.id, &f, "");
}

void NowcastWorker::writeCheckpoint(const char* why) {
  if (checkpoint_.file.empty()) return;
  try {
    lava::writeCheckpoint(checkpoint_.file, nowcaster_.snapshot());
    logMessage(LogLevel::Info, format("checkpoint (%s) written to %s at nowcast time %.1f s", why,
                                      checkpoint_.file.c_str(), nowcaster_.time()));
  } catch (const InputError& e) {
    logMessage(LogLevel::Error, format("checkpoint (%s) not written: %s", why, e.what()));
  }
  last_checkpoint_ = std::chrono::steady_clock::now();
}

void NowcastWorker::checkpointIfDue() {
  if (checkpoint_.interval > 0 && secondsSince(last_checkpoint_) >= checkpoint_.interval) writeCheckpoint("interval");
}

}  // namespace lava
