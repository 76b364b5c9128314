// Where the library's messages go. The core prints nothing itself: it hands each message to one sink, which a
// front end sets (the node: rosconsole; the CLI: stderr under its own prefix). The default sink writes
// "lava_forecast: <message>" to stderr.
#pragma once

#include <functional>
#include <string>

namespace lava {

enum class LogLevel { Info, Warn, Error };

using LogSink = std::function<void(LogLevel, const std::string&)>;

/// Replaces the sink for every later message (an empty one restores the default). Thread-safe. The sink runs
/// under the lock that keeps messages whole, so it must not call logMessage or setLogSink itself.
void setLogSink(LogSink sink);

/// Hands `message` (one line, no trailing newline) to the sink. Thread-safe: ensemble members log from their own
/// threads, one message at a time.
void logMessage(LogLevel level, const std::string& message);

}  // namespace lava
