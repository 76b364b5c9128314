#include "lava_forecast/io/forecast_archive.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <system_error>

#include "lava_forecast/core/types.hpp"
#include "lava_forecast/formats/utc_time.hpp"

namespace lava {

namespace fs = std::filesystem;

namespace {

/// "2026-12-17T14-05-00Z" or that with "_N" (N >= 2): the start and the index of forecasts of the same second.
bool parseFolder(const std::string& name, std::string* start, long* index) {
  static const char* kPattern = "dddd-dd-ddTdd-dd-ddZ";
  const std::size_t n = std::char_traits<char>::length(kPattern);
  if (name.size() < n) return false;
  for (std::size_t i = 0; i < n; ++i) {
    const char p = kPattern[i], c = name[i];
    if (p == 'd' ? !std::isdigit(static_cast<unsigned char>(c)) : c != p) return false;
  }
  long k = 1;
  if (name.size() > n) {
    if (name[n] != '_' || name.size() == n + 1 || name.size() > n + 9) return false;
    for (std::size_t i = n + 1; i < name.size(); ++i)
      if (!std::isdigit(static_cast<unsigned char>(name[i]))) return false;
    k = std::stol(name.substr(n + 1));
    if (k < 2) return false;
  }
  *start = name.substr(0, n);
  *index = k;
  return true;
}

[[noreturn]] void fail(const fs::path& p, const std::string& what, const std::error_code& ec) {
  throw InputError("forecast archive: cannot " + what + " '" + p.string() + "': " + ec.message());
}

}  // namespace

std::vector<std::string> archivedForecasts(const std::string& root) {
  struct Entry {
    std::string start;
    long index;
    std::string name;
  };
  std::vector<Entry> found;
  std::error_code ec;
  for (fs::directory_iterator it(root, ec), end; !ec && it != end; it.increment(ec)) {
    Entry e;
    e.name = it->path().filename().string();
    if (it->is_symlink(ec) || !it->is_directory(ec) || !parseFolder(e.name, &e.start, &e.index)) continue;
    found.push_back(e);
  }
  std::sort(found.begin(), found.end(),
            [](const Entry& a, const Entry& b) { return a.start != b.start ? a.start < b.start : a.index < b.index; });
  std::vector<std::string> out;
  for (const Entry& e : found) out.push_back(e.name);
  return out;
}

std::string archiveForecast(const std::string& root_name, double start_unix, int keep,
                            const std::function<void(const std::string& dir)>& write) {
  const fs::path root(root_name);
  std::error_code ec;
  fs::create_directories(root, ec);
  if (ec) fail(root, "create", ec);

  const std::string base = folderUtc(start_unix);
  const fs::path staging = root / ("." + base + ".partial-" + std::to_string(::getpid()));
  fs::remove_all(staging, ec);  // left by a writer that died
  if (!fs::create_directory(staging, ec) || ec) fail(staging, "create", ec);
  try {
    write(staging.string());
  } catch (...) {
    fs::remove_all(staging, ec);
    throw;
  }

  std::string name = base;
  for (int k = 2; fs::exists(root / name, ec) || fs::is_symlink(root / name, ec); ++k)
    name = base + "_" + std::to_string(k);
  const fs::path folder = root / name;
  fs::rename(staging, folder, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove_all(staging, ignored);
    fail(folder, "create", ec);
  }

  // rename(2) replaces the old link in one step: `latest` always names a whole forecast.
  const fs::path link = root / "latest", tmp_link = root / (".latest-" + std::to_string(::getpid()));
  fs::remove(tmp_link, ec);
  fs::create_directory_symlink(name, tmp_link, ec);
  if (ec) fail(tmp_link, "create the link", ec);
  fs::rename(tmp_link, link, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp_link, ignored);
    fail(link, "update the link", ec);
  }

  if (keep > 0) {
    std::vector<std::string> all = archivedForecasts(root.string());
    std::size_t excess = all.size() > static_cast<std::size_t>(keep) ? all.size() - keep : 0;
    for (std::size_t i = 0; i < all.size() && excess > 0; ++i) {
      if (all[i] == name) continue;  // a forecast from an earlier time than those kept (the clock went back)
      fs::remove_all(root / all[i], ec);
      if (ec) fail(root / all[i], "remove", ec);
      --excess;
    }
  }
  return folder.string();
}

}  // namespace lava
