#include "lava_forecast/core/log.hpp"

#include <iostream>
#include <mutex>
#include <utility>

namespace lava {

namespace {
std::mutex& sinkMutex() {
  static std::mutex m;
  return m;
}
LogSink& sink() {
  static LogSink s;
  return s;
}
}  // namespace

void setLogSink(LogSink s) {
  std::lock_guard<std::mutex> lock(sinkMutex());
  sink() = std::move(s);
}

void logMessage(LogLevel level, const std::string& message) {
  std::lock_guard<std::mutex> lock(sinkMutex());  // one message at a time, whatever the sink
  if (sink()) {
    sink()(level, message);
    return;
  }
  std::cerr << "lava_forecast: " << message << "\n";
}

}  // namespace lava
