// The nowcast's worker: one thread that owns a Nowcaster (driver/nowcaster.hpp), applies the queued events to it
// in arrival order, advances it to the clock and forks forecasts. ROS-free: the node hands it events and requests
// from its callbacks, which never wait for it (but for load()), and receives the results through handlers on the
// worker thread.
//
// The timeline: a request for a forecast is kept until the worker takes it, and a request made while a forecast
// runs starts the next one (one pending forecast at most, no backlog). A what-if vent waits in a slot of its own
// (the newest replaces an older one) and runs after the cycle's forecast; a goal (a forecast asked for with its
// own horizon, members, what-if vents and terrain edit) runs after that, one at a time. An event pushed with
// `preempts` (an accepted vent observation) cancels a running preemptible forecast (a periodic one, or a goal
// that asked for it) so that the next cycle starts over with it; a preempted goal runs again after it. A
// checkpoint is written on request, every checkpoint interval of wall time after a forecast, and when the worker
// stops. Everything the worker runs reports progress about every 0.5 s of wall time, and a cancel takes effect
// there.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "lava_forecast/driver/nowcaster.hpp"

namespace lava {

/// One cycle of the worker as its forecast handler sees it.
struct ForecastCycle {
  std::string reason;         ///< why the forecast ran ("period", "vent observation", "service", ...)
  double catch_up = 0.0;      ///< wall time of applying the cycle's events and catching up to the clock [s]
  double nowcast_time = 0.0;  ///< the nowcast's time after catching up [s]
  std::chrono::steady_clock::time_point started;  ///< when the cycle began: its latency runs from here
};

/// What the worker reports. Each handler runs on the worker thread, with no lock of the worker held; an empty
/// one is not called.
struct NowcastHandlers {
  /// A forecast of the nowcast is ready.
  std::function<void(const NowcastForecast&, const ForecastCycle&)> forecast;
  /// A what-if forecast (Nowcaster::whatIf) of vent `o` is ready.
  std::function<void(const NowcastForecast&, const VentObservation& o)> what_if;
  /// Goal `id` ended: `f` when its forecast ran to its horizon; null when it was cancelled (cancelGoal, a newer
  /// goal, load()) or refused (InputError: a what-if vent or terrain edit that cannot run), `why` saying which.
  std::function<void(std::uint64_t id, const NowcastForecast* f, const std::string& why)> goal;
  /// Goal `id`'s forecast is under way (each ensemble member, then the forecast itself).
  std::function<void(std::uint64_t id, const Progress&)> progress;
  /// The nowcast refused event `e` (Nowcaster::apply threw InputError `why`): it keeps its last good state.
  std::function<void(const NowcastEvent& e, const std::string& why)> rejected;
  /// A cycle failed with `why` (an exception other than a refused event).
  std::function<void(const std::string& why)> failed;
  /// The nowcast refused what-if vent `o` (Nowcaster::whatIf threw InputError `why`: the terrain changed under it
  /// since it was checked); empty: a warning with its position in the terrain's CRS.
  std::function<void(const VentObservation& o, const std::string& why)> what_if_refused;
};

/// Where and how often the nowcast is written (driver/checkpoint.hpp).
struct CheckpointOptions {
  std::string file;       ///< empty: no checkpoints
  double interval = 0.0;  ///< [s] of wall time between checkpoints after forecasts; <= 0: on request and at stop
};

/// The nowcast as restored from a checkpoint: what the callbacks' NowcastInputs::restore takes.
struct RestoredNowcast {
  std::shared_ptr<const Terrain> terrain;
  std::vector<VentObservation> vents;
  double time = 0.0;  ///< the nowcast's time [s]
};

class NowcastWorker {
 public:
  /// The clock the nowcast follows [s] (ROS time in the node).
  using Clock = std::function<double()>;

  /// `terrain` and `settings` as for Nowcaster. The thread starts with start().
  NowcastWorker(std::shared_ptr<const Terrain> terrain, Scene settings, Clock clock, NowcastHandlers handlers,
                CheckpointOptions checkpoint = {});
  /// Stops the worker (stop()).
  ~NowcastWorker();
  NowcastWorker(const NowcastWorker&) = delete;
  NowcastWorker& operator=(const NowcastWorker&) = delete;

  /// Starts the worker thread.
  void start();
  /// Cancels what runs (the nowcast stays as it was between two steps), joins the thread and writes the
  /// checkpoint ("shutdown"). Events and goals still queued are dropped. Idempotent.
  void stop();

  /// Queues `e` and asks for a forecast (`reason` names it in the forecast's cycle). With `preempts`, a running
  /// preemptible forecast is cancelled: the next cycle starts over with `e`.
  void push(NowcastEvent e, const std::string& reason, bool preempts = false);
  /// Asks for a forecast; true when one is running (this one starts when it ends). A `preemptible` one (a
  /// periodic forecast) gives way to a preempting event.
  bool request(const std::string& reason, bool preemptible = false);
  /// Asks for one what-if forecast of `o` (checked by NowcastInputs::checkWhatIf); a what-if still waiting is
  /// replaced.
  void whatIf(const VentObservation& o);
  /// Asks for the forecast of `scenario` (Nowcaster::forecast); returns its id for cancelGoal and the handlers.
  /// A goal still waiting or running is cancelled (reported to the goal handler). `preemptible`: a preempting
  /// event cancels it and it runs again after the event.
  std::uint64_t runGoal(ForecastScenario scenario, bool preemptible = false);
  /// Cancels goal `id`: one waiting is dropped at once (true: no report follows); one running stops at its next
  /// progress report and is reported cancelled (false, as for an unknown id).
  bool cancelGoal(std::uint64_t id);
  /// Forecasts from the next cycle on run with `s` (Nowcaster::setForecastSettings); the nowcast is kept.
  /// Throws InputError naming a value out of range, and changes nothing.
  void setSettings(const ForecastSettings& s);
  /// The settings forecasts run with (those of the last setSettings).
  ForecastSettings settings() const;
  /// Asks for a checkpoint: written when the running forecast ends, or now when the worker is idle. False
  /// without a checkpoint file.
  bool saveCheckpoint();

  /// Replaces the nowcast with the checkpoint at `path` (readCheckpoint, Nowcaster::restore): at once before
  /// start(), else on the worker, which cancels what runs (a goal is reported cancelled), drops the queued events
  /// (the restored nowcast supersedes them), restores and asks for a forecast ("load_state"); the call waits for
  /// that (up to a progress period, 0.5 s of wall time, plus the restore). Throws InputError naming the problem
  /// (a missing, corrupt, truncated or foreign file, a checkpoint of another DEM or settings); the nowcast is then
  /// unchanged.
  RestoredNowcast load(const std::string& path);

 private:
  struct Stop {};    ///< thrown by the progress hook when the worker stops
  struct Cancel {};  ///< thrown by the progress hook when what runs is cancelled
  struct Goal {
    std::uint64_t id = 0;
    ForecastScenario scenario;
    bool preemptible = false;
  };
  /// A load() waiting for the worker.
  struct Load {
    NowcastSnapshot snapshot;
    RestoredNowcast restored;
    std::exception_ptr error;
    bool done = false;
  };
  /// What a progress hook lets cancel the run it watches (besides stop(), which ends everything).
  enum class Watch { CatchUp, Forecast, WhatIf, Goal };

  void loop();
  /// Applies `events`, catches up to the clock and, with `forecast`, runs one; false when it was cancelled.
  bool cycle(const std::deque<NowcastEvent>& events, const std::string& reason, bool forecast);
  void runWhatIf(const VentObservation& o);
  void runGoal(const Goal& g);
  /// Restores `load` into the nowcast, keeping the error when it is refused (the worker's thread, or the caller's
  /// before start()).
  void restore(Load& load);
  void writeCheckpoint(const char* why);
  void checkpointIfDue();
  /// Throws Stop once stop() is called; Cancel when what `watch` runs is cancelled (a load waiting cancels every
  /// forecast; the catch-up only stops).
  void check(Watch watch) const;
  /// The progress hook of a run: check(watch), and a goal's progress to its handler.
  NowcastProgress hook(Watch watch, std::uint64_t goal = 0);

  const Clock clock_;
  const NowcastHandlers handlers_;
  const CheckpointOptions checkpoint_;

  // Shared with the callers (mutex_).
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<NowcastEvent> events_;
  bool requested_ = false, preemptible_ = true, busy_ = false, stop_ = false, save_now_ = false;
  std::string reason_;
  std::optional<VentObservation> what_if_;    ///< the newest what-if vent waiting for the worker
  std::optional<Goal> goal_;                  ///< the goal waiting for the worker
  std::vector<std::uint64_t> replaced_goals_;  ///< goals dropped from the slot by newer ones, to report
  std::uint64_t next_goal_id_ = 1;
  std::optional<ForecastSettings> next_settings_;  ///< for the next cycle
  ForecastSettings settings_;                      ///< the newest settings (setSettings)
  Scene scene_;                                    ///< the nowcast's settings, to check new ones against
  Load* load_ = nullptr;                           ///< a load() waiting for the worker
  std::condition_variable load_cv_;
  // The cycle under way: its forecast (preemptible or not) and its goal, and what cancelled them.
  bool forecast_preemptible_ = false, cancel_forecast_ = false;
  std::optional<Goal> taken_goal_;
  bool cancel_goal_ = false, preempt_goal_ = false;

  // The worker thread's (the caller's before start() and after stop()).
  Nowcaster nowcaster_;
  std::chrono::steady_clock::time_point last_checkpoint_ = std::chrono::steady_clock::now();
  std::thread thread_;
  bool stopped_ = false;
};

}  // namespace lava
