// A history of forecasts on disk: each forecast in its own folder named by its UTC start
// (2026-12-17T14-05-00Z), a `latest` link to the newest, and a limit on how many folders are kept. The node's
// ~output_dir and lava_sim --archive write this way.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace lava {

/// Writes one forecast into `root` (created if missing): `write(dir)` fills an empty staging folder
/// (root/.NAME.partial), which is then renamed to root/NAME, NAME = folderUtc(start_unix) (NAME_2, NAME_3, ... when
/// a forecast of the same second is already there). root/latest, a relative symbolic link, is then pointed at it
/// by renaming a new link over it, so that a reader following `latest` sees a whole forecast, the previous or the
/// new. Last, forecast folders beyond the `keep` newest (by name, i.e. by start time; keep <= 0: all) are removed,
/// never the one just written. Returns the forecast's folder. When `write` throws, the staging folder is removed
/// and the exception passes on; the archive is as it was. Throws InputError naming the path when the archive
/// cannot be written.
std::string archiveForecast(const std::string& root, double start_unix, int keep,
                            const std::function<void(const std::string& dir)>& write);

/// The forecast folders in `root`, oldest first (the names archiveForecast gives; anything else is left alone).
std::vector<std::string> archivedForecasts(const std::string& root);

}  // namespace lava
