// The forecast archive (io/forecast_archive.hpp): a folder per forecast named by its UTC start, `latest` pointing
// at the newest, the N newest kept, nothing left behind by a failed write.
#include <gtest/gtest.h>

#include <stdexcept>

#include "lava_forecast/core/types.hpp"
#include "lava_forecast/io/forecast_archive.hpp"
#include "test_support.hpp"

using namespace lava_test;

namespace {

constexpr double kStart = 1797516300.0;  // 2026-12-17T14:05:00Z

/// Archives a forecast whose one file says `text`.
std::string put(const ScratchDir& dir, double start, int keep, const std::string& text) {
  return lava::archiveForecast(dir.path().string(), start, keep,
                               [&](const std::string& d) { std::ofstream(d + "/summary.json") << text; });
}

std::string latest(const ScratchDir& dir) { return readText((dir.path() / "latest" / "summary.json").string()); }

}  // namespace

TEST(ForecastArchive, EachForecastInAFolderNamedByItsUtcStart) {
  ScratchDir dir;
  const std::string folder = put(dir, kStart + 0.75, 0, "first");
  EXPECT_EQ(fs::path(folder).filename(), "2026-12-17T14-05-00Z");
  EXPECT_EQ(readText(folder + "/summary.json"), "first");
  ASSERT_TRUE(fs::is_symlink(dir.path() / "latest"));
  EXPECT_EQ(fs::read_symlink(dir.path() / "latest"), "2026-12-17T14-05-00Z") << "relative: the archive can move";
  EXPECT_EQ(latest(dir), "first");

  put(dir, kStart + 600, 0, "second");
  EXPECT_EQ(latest(dir), "second");
  EXPECT_EQ(lava::archivedForecasts(dir.path().string()),
            (std::vector<std::string>{"2026-12-17T14-05-00Z", "2026-12-17T14-15-00Z"}));
  // Nothing else is left in the archive: no staging folder, no temporary link.
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) entries += e.path().filename().string()[0] == '.';
  EXPECT_EQ(entries, 0);
}

TEST(ForecastArchive, ForecastsOfTheSameSecondKeepEachTheirOwnFolder) {
  ScratchDir dir;
  put(dir, kStart, 0, "a");
  const std::string b = put(dir, kStart, 0, "b");
  EXPECT_EQ(fs::path(b).filename(), "2026-12-17T14-05-00Z_2");
  for (int k = 3; k <= 11; ++k) put(dir, kStart, 0, std::to_string(k));
  EXPECT_EQ(latest(dir), "11");
  const std::vector<std::string> all = lava::archivedForecasts(dir.path().string());
  ASSERT_EQ(all.size(), 11u);
  EXPECT_EQ(all.back(), "2026-12-17T14-05-00Z_11") << "sorted by index, not as text (_11 after _2)";
}

TEST(ForecastArchive, KeepsTheNewestNAndNeverTheOneJustWritten) {
  ScratchDir dir;
  std::ofstream(dir / "notes.txt") << "mine";  // a user's file: left alone
  fs::create_directory(dir.path() / "2020-01-01");
  for (int k = 0; k < 5; ++k) put(dir, kStart + 60.0 * k, 3, "f" + std::to_string(k));
  EXPECT_EQ(lava::archivedForecasts(dir.path().string()),
            (std::vector<std::string>{"2026-12-17T14-07-00Z", "2026-12-17T14-08-00Z", "2026-12-17T14-09-00Z"}));
  EXPECT_TRUE(fs::exists(dir / "notes.txt"));
  EXPECT_TRUE(fs::exists(dir.path() / "2020-01-01"));
  // The clock went back: the new forecast sorts first, yet it is kept and is `latest`; the oldest other goes.
  put(dir, kStart - 3600, 3, "back");
  EXPECT_EQ(latest(dir), "back");
  EXPECT_EQ(lava::archivedForecasts(dir.path().string()),
            (std::vector<std::string>{"2026-12-17T13-05-00Z", "2026-12-17T14-08-00Z", "2026-12-17T14-09-00Z"}));
}

TEST(ForecastArchive, AFailedWriteLeavesTheArchiveAsItWas) {
  ScratchDir dir;
  put(dir, kStart, 0, "good");
  EXPECT_THROW(lava::archiveForecast(dir.path().string(), kStart + 60, 0,
                                     [](const std::string& d) {
                                       std::ofstream(d + "/half.tif") << "x";
                                       throw std::runtime_error("disk full");
                                     }),
               std::runtime_error);
  EXPECT_EQ(lava::archivedForecasts(dir.path().string()), (std::vector<std::string>{"2026-12-17T14-05-00Z"}));
  EXPECT_EQ(latest(dir), "good");
  int hidden = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) hidden += e.path().filename().string()[0] == '.';
  EXPECT_EQ(hidden, 0) << "the staging folder was left behind";
}

TEST(ForecastArchive, AnUnwritableRootIsAnInputErrorNamingIt) {
  ScratchDir dir;
  std::ofstream(dir / "file") << "not a folder";
  try {
    put(dir, kStart, 0, "x");  // fine: the root is the scratch folder
    lava::archiveForecast(dir / "file", kStart, 0, [](const std::string&) {});
    FAIL() << "a file was taken as the archive's folder";
  } catch (const lava::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("file"), std::string::npos) << e.what();
  }
}
