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
    : clock_(std::move(clock)), handlers_(std::move(handlers)), checkpoint_(std::move(checkpoint)),
      nowcaster_(std::move(terrain), std::move(settings),
                 [](const std::string& line) { logMessage(LogLevel::Info, line); }) {}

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
  writeCheckpoint("shutdown");  // the worker has stopped: the nowcast is this thread's now
}

void NowcastWorker::push(NowcastEvent e, const std::string& reason) {
  {
    std::lock_guard<std::mutex> lk(mutex_);
    events_.push_back(std::move(e));
    requested_ = true;
    reason_ = reason;
  }
  cv_.notify_one();
}

bool NowcastWorker::request(const std::string& reason) {
  bool busy;
  {
    std::lock_guard<std::mutex> lk(mutex_);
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

bool NowcastWorker::saveCheckpoint() {
  if (checkpoint_.file.empty()) return false;
  {
    std::lock_guard<std::mutex> lk(mutex_);
    save_now_ = true;
  }
  cv_.notify_one();
  return true;
}

RestoredNowcast NowcastWorker::restore(const std::string& path) {
  nowcaster_.restore(readCheckpoint(path));
  last_checkpoint_ = std::chrono::steady_clock::now();
  return {nowcaster_.terrain(), nowcaster_.vents(), nowcaster_.time()};
}

NowcastProgress NowcastWorker::cancelHook() {
  return [this](const Progress&) {
    std::lock_guard<std::mutex> lk(mutex_);
    if (stop_) throw Cancelled{};
  };
}

void NowcastWorker::loop() {
  while (true) {
    std::deque<NowcastEvent> events;
    std::string reason;
    bool save = false, forecast = false;
    std::optional<VentObservation> what_if;
    {
      std::unique_lock<std::mutex> lk(mutex_);
      cv_.wait(lk, [this] { return stop_ || requested_ || what_if_ || save_now_; });
      if (stop_) return;
      save = save_now_;
      save_now_ = false;
      if (save && !requested_ && !what_if_) {
        lk.unlock();
        writeCheckpoint("service");
        continue;
      }
      events.swap(events_);
      reason = reason_;
      forecast = requested_;
      what_if.swap(what_if_);
      requested_ = false;
      busy_ = true;
    }
    try {
      cycle(events, reason, forecast);
      if (what_if) runWhatIf(*what_if);
    } catch (const Cancelled&) {
      return;
    } catch (const std::exception& e) {
      logMessage(LogLevel::Error, std::string("forecast failed: ") + e.what());
      if (handlers_.failed) handlers_.failed(e.what());
    }
    if (save) writeCheckpoint("service");
    else checkpointIfDue();
    std::lock_guard<std::mutex> lk(mutex_);
    busy_ = false;
  }
}

void NowcastWorker::cycle(const std::deque<NowcastEvent>& events, const std::string& reason, bool forecast) {
  ForecastCycle c;
  c.reason = reason;
  c.started = std::chrono::steady_clock::now();
  for (const NowcastEvent& e : events) {
    try {
      nowcaster_.apply(e, cancelHook());
      if (e.kind == NowcastEvent::Reset) logMessage(LogLevel::Info, "reset: vents and lava dropped");
    } catch (const InputError& err) {
      if (handlers_.rejected) handlers_.rejected(e, err.what());  // the nowcast keeps its last good state
    }
  }
  const double now = clock_();
  nowcaster_.catchUp(now, cancelHook());
  if (nowcaster_.time() > now + 60.0)
    logMessage(LogLevel::Warn, format("the clock (%.3f s) is %.0f s behind the nowcast (did it jump back? a reset "
                                      "restarts the nowcast): forecasting from the nowcast's time",
                                      now, nowcaster_.time() - now));
  c.catch_up = secondsSince(c.started);
  c.nowcast_time = nowcaster_.time();
  if (!forecast) return;
  const NowcastForecast f = nowcaster_.forecast(cancelHook());
  if (handlers_.forecast) handlers_.forecast(f, c);
}

void NowcastWorker::runWhatIf(const VentObservation& o) {
  NowcastForecast f;
  try {
    f = nowcaster_.whatIf(o, cancelHook());
  } catch (const InputError& e) {  // the terrain changed under the vent since it was checked
    if (handlers_.what_if_refused)
      handlers_.what_if_refused(o, e.what());
    else
      logMessage(LogLevel::Warn, format("what-if vent at (%.1f, %.1f) refused: %s", o.vent.position.x,
                                        o.vent.position.y, e.what()));
    return;
  }
  if (handlers_.what_if) handlers_.what_if(f, o);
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
