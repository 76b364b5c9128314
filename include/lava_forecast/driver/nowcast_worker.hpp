// The nowcast's worker: one thread that owns a Nowcaster (driver/nowcaster.hpp), applies the queued events to it
// in arrival order, advances it to the clock and forks forecasts. ROS-free: the node hands it events and requests
// from its callbacks, which never wait for it, and receives the results through handlers on the worker thread.
//
// The timeline: a request for a forecast is kept until the worker takes it, and a request made while a forecast
// runs starts the next one (one pending forecast at most, no backlog). A what-if vent waits in a slot of its own
// (the newest replaces an older one) and runs after the cycle's forecast. A checkpoint is written on request,
// every checkpoint interval of wall time after a forecast, and when the worker stops.
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "lava_forecast/driver/nowcaster.hpp"

namespace lava {

/// One cycle of the worker as its forecast handler sees it.
struct ForecastCycle {
  std::string reason;       ///< why the forecast ran ("period", "vent observation", "service", ...)
  double catch_up = 0.0;    ///< wall time of applying the cycle's events and catching up to the clock [s]
  double nowcast_time = 0.0;  ///< the nowcast's time after catching up [s]
  std::chrono::steady_clock::time_point started;  ///< when the cycle began: its latency runs from here
};

/// What the worker reports. Each handler runs on the worker thread; an empty one is not called.
struct NowcastHandlers {
  /// A forecast of the nowcast is ready.
  std::function<void(const NowcastForecast&, const ForecastCycle&)> forecast;
  /// A what-if forecast (Nowcaster::whatIf) of vent `o` is ready.
  std::function<void(const NowcastForecast&, const VentObservation& o)> what_if;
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
  /// checkpoint ("shutdown"). Events still queued are dropped. Idempotent.
  void stop();

  /// Queues `e` and asks for a forecast (`reason` names it in the forecast's cycle).
  void push(NowcastEvent e, const std::string& reason);
  /// Asks for a forecast; true when one is running (this one starts when it ends).
  bool request(const std::string& reason);
  /// Asks for one what-if forecast of `o` (checked by NowcastInputs::checkWhatIf); a what-if still waiting is
  /// replaced.
  void whatIf(const VentObservation& o);
  /// Asks for a checkpoint: written when the running forecast ends, or now when the worker is idle. False
  /// without a checkpoint file.
  bool saveCheckpoint();

  /// Before start(): the nowcast of the checkpoint at `path` (readCheckpoint, Nowcaster::restore). Throws
  /// InputError naming the problem; the nowcast is then unchanged.
  RestoredNowcast restore(const std::string& path);

 private:
  struct Cancelled {};
  void loop();
  /// Applies `events`, catches up to the clock and, with `forecast`, runs one.
  void cycle(const std::deque<NowcastEvent>& events, const std::string& reason, bool forecast);
  void runWhatIf(const VentObservation& o);
  void writeCheckpoint(const char* why);
  void checkpointIfDue();
  /// The progress hook of everything the worker runs: throws Cancelled once stop() is called.
  NowcastProgress cancelHook();

  const Clock clock_;
  const NowcastHandlers handlers_;
  const CheckpointOptions checkpoint_;

  // Shared with the callers (mutex_).
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<NowcastEvent> events_;
  bool requested_ = false, busy_ = false, stop_ = false, save_now_ = false;
  std::string reason_;
  std::optional<VentObservation> what_if_;  ///< the newest what-if vent waiting for the worker

  // The worker thread's (the caller's before start() and after stop()).
  Nowcaster nowcaster_;
  std::chrono::steady_clock::time_point last_checkpoint_ = std::chrono::steady_clock::now();
  std::thread thread_;
  bool stopped_ = false;
};

}  // namespace lava
