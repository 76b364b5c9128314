// Forecast times as text (formats/utc_time.hpp) and the DEM checksum (formats/sha256.hpp).
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "lava_forecast/core/types.hpp"
#include "lava_forecast/formats/sha256.hpp"
#include "lava_forecast/formats/utc_time.hpp"

using namespace lava;

namespace {
constexpr double k20261217_1405 = 1797516300.0;  // date -u -d 2026-12-17T14:05:00Z +%s
}

TEST(UtcTime, FormatsAKnownInstant) {
  EXPECT_EQ(isoUtc(k20261217_1405), "2026-12-17T14:05:00Z");
  EXPECT_EQ(folderUtc(k20261217_1405), "2026-12-17T14-05-00Z");
  EXPECT_EQ(displayUtc(k20261217_1405), "2026-12-17 14:05 UTC");
  EXPECT_EQ(displayUtc(k20261217_1405 + 30.7), "2026-12-17 14:05:30 UTC");  // rounded down, like isoUtc
  EXPECT_EQ(isoUtc(0), "1970-01-01T00:00:00Z");
  EXPECT_EQ(isoUtc(1000), "1970-01-01T00:16:40Z");
  EXPECT_EQ(isoUtc(951782400), "2000-02-29T00:00:00Z");  // a leap day of a century leap year
  EXPECT_EQ(isoUtc(-1), "1969-12-31T23:59:59Z");
}

TEST(UtcTime, TitlesSayTheStartInUtcAndTheHorizon) {
  EXPECT_EQ(forecastTimeText(k20261217_1405, 1800), "2026-12-17 14:05 UTC + 30 min");
  EXPECT_EQ(forecastTimeText(k20261217_1405, 21600), "2026-12-17 14:05 UTC + 6 h");
  EXPECT_EQ(spanText(45), "45 s");
  EXPECT_EQ(spanText(5400), "1 h 30 min");
  EXPECT_EQ(spanText(5 * 86400), "5 d");
  EXPECT_EQ(spanText(2 * 86400 + 3 * 3600), "2 d 3 h");
}

TEST(UtcTime, ParsesWhatItWritesAndRefusesTheRest) {
  EXPECT_EQ(parseIsoUtc("2026-12-17T14:05:00Z"), k20261217_1405);
  EXPECT_EQ(parseIsoUtc("2026-12-17 14:05Z"), k20261217_1405);
  EXPECT_EQ(parseIsoUtc("2026-12-17T14:05:00+00:00"), k20261217_1405);
  EXPECT_EQ(parseIsoUtc(isoUtc(951782400)), 951782400);
  for (const char* bad : {"2026-12-17T14:05:00", "2026-12-17T14:05:00+01:00", "2026-02-29T00:00:00Z",
                          "2026-13-01T00:00:00Z", "2026-12-17T24:00:00Z", "yesterday", ""}) {
    try {
      parseIsoUtc(bad);
      ADD_FAILURE() << "'" << bad << "' parsed";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("UTC time"), std::string::npos) << e.what();
    }
  }
}

TEST(Sha256, KnownDigests) {
  auto digest = [](const std::string& s) {
    Sha256 h;
    h.update(s.data(), s.size());
    return h.hex();
  };
  EXPECT_EQ(digest(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(digest("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  // Two blocks, the padding spilling into the second.
  EXPECT_EQ(digest("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  Sha256 pieces;  // the same text fed in pieces that straddle a block
  const std::string a(100, 'a');
  pieces.update(a.data(), 63);
  pieces.update(a.data() + 63, 37);
  EXPECT_EQ(pieces.hex(), digest(a));
  const std::string path = ::testing::TempDir() + "/lava_sha256_abc.txt";
  std::ofstream(path, std::ios::binary) << "abc";
  EXPECT_EQ(sha256File(path), digest("abc"));
  EXPECT_EQ(sha256File(path + ".missing"), "");
}
