// Checkpoints (driver/checkpoint.hpp): a nowcast written to a file and read back goes on exactly as the one that
// never stopped; a file that is not a checkpoint, a corrupt or truncated one, and one of another DEM or other
// settings are refused by name.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "lava_forecast/driver/checkpoint.hpp"
#include "lava_forecast/driver/nowcaster.hpp"
#include "test_worlds.hpp"

using namespace lava;
using namespace lava::testing_worlds;

namespace {

std::shared_ptr<const Terrain> incline() {
  return makeTerrain(40, 20, 5.0, 0.0, 0.0, [](double x, double) { return 0.2 * x; });
}

Scene settings(bool thermal = false) {
  Scene s;
  s.duration = 30.0;
  s.lava.viscosity = 100.0;
  s.solver.backend = Backend::Cpu;
  s.solver.threads = 1;
  s.solver.particle_spacing = 5.0;
  s.thermal.enabled = thermal;
  return s;
}

/// A nowcast 120 s into a 2 m3/s eruption on the incline.
std::unique_ptr<Nowcaster> erupting(bool thermal = false) {
  auto n = std::make_unique<Nowcaster>(incline(), settings(thermal));
  NowcastInputs in(incline(), settings(thermal));
  VentObservation o;
  o.time = 10.0;
  o.vent.id = "a";
  o.vent.position = {150.0, 50.0};
  o.vent.rate = RateSchedule::constant(2.0);
  NowcastEvent e;
  in.observe(o, &e);
  n->apply(e);
  n->catchUp(120.0);
  return n;
}

std::string tempPath(const char* name) {
  return (std::filesystem::temp_directory_path() / (std::string("lava_checkpoint_") + name)).string();
}

std::string refusal(const std::string& path, Nowcaster& into) {
  try {
    into.restore(readCheckpoint(path));
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Checkpoint, ARestoredNowcastGoesOnAsIfItNeverStopped) {
  const std::unique_ptr<Nowcaster> own_a = erupting();
  Nowcaster& a = *own_a;
  const std::string path = tempPath("roundtrip");
  writeCheckpoint(path, a.snapshot());
  Nowcaster b(incline(), settings());
  b.restore(readCheckpoint(path));
  EXPECT_EQ(b.time(), a.time());
  EXPECT_EQ(b.vents().size(), 1u);
  a.catchUp(240.0);
  b.catchUp(240.0);
  expectSameParticles(a.driver().particles(), b.driver().particles());
  const VolumeBudget ba = a.driver().budget(), bb = b.driver().budget();
  EXPECT_EQ(ba.erupted, bb.erupted);
  EXPECT_EQ(ba.resident, bb.resident);
  EXPECT_GT(ba.resident, 0.0) << "the test must carry lava across the restart";
  const ForecastFields fa = a.forecast().fields, fb = b.forecast().fields;
  for (std::size_t i = 0; i < fa.thickness.data.size(); ++i)
    ASSERT_EQ(fa.thickness.data[i], fb.thickness.data[i]) << "cell " << i;
  std::remove(path.c_str());
}

TEST(Checkpoint, ThermalLavaKeepsItsTemperature) {
  const std::unique_ptr<Nowcaster> own_a = erupting(true);
  Nowcaster& a = *own_a;
  const std::string path = tempPath("thermal");
  writeCheckpoint(path, a.snapshot());
  Nowcaster b(incline(), settings(true));
  b.restore(readCheckpoint(path));
  a.catchUp(180.0);
  b.catchUp(180.0);
  const ParticleSet pa = a.driver().particles(), pb = b.driver().particles();
  ASSERT_EQ(pa.T.size(), pb.T.size());
  ASSERT_FALSE(pa.T.empty());
  for (std::size_t i = 0; i < pa.T.size(); ++i) ASSERT_EQ(pa.T[i], pb.T[i]) << "particle " << i;
  // The same file into isothermal settings is refused, and the nowcast it was to replace is untouched.
  Nowcaster iso(incline(), settings(false));
  const std::string why = refusal(path, iso);
  EXPECT_NE(why.find("temperature"), std::string::npos) << why;
  EXPECT_EQ(iso.vents().size(), 0u);
  std::remove(path.c_str());
}

TEST(Checkpoint, CorruptForeignOrTruncatedFilesAreRefusedByName) {
  const std::string path = tempPath("bad");
  Nowcaster into(incline(), settings());
  EXPECT_NE(refusal(tempPath("missing"), into).find("cannot open"), std::string::npos);

  std::ofstream(path) << "# a YAML scene, not a checkpoint\n";
  EXPECT_NE(refusal(path, into).find("is not a lava_forecast checkpoint"), std::string::npos);

  writeCheckpoint(path, erupting()->snapshot());
  std::string bytes;
  {
    std::ifstream f(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  }
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x40;
  std::ofstream(path, std::ios::binary) << flipped;
  EXPECT_NE(refusal(path, into).find("corrupt"), std::string::npos) << refusal(path, into);

  std::ofstream(path, std::ios::binary) << bytes.substr(0, bytes.size() - 100);
  EXPECT_NE(refusal(path, into).find("truncated"), std::string::npos) << refusal(path, into);

  std::string other = bytes;
  other[sizeof("lava_forecast nowcast checkpoint\n") - 1] = 9;  // the version's low byte
  std::ofstream(path, std::ios::binary) << other;
  EXPECT_NE(refusal(path, into).find("format version 9"), std::string::npos) << refusal(path, into);
  EXPECT_FALSE(into.pristine() && into.vents().size() > 0);
  EXPECT_EQ(into.vents().size(), 0u) << "a refused checkpoint changes nothing";
  std::remove(path.c_str());
}

TEST(Checkpoint, ACheckpointOfAnotherDemIsRefused) {
  const std::string path = tempPath("other_dem");
  writeCheckpoint(path, erupting()->snapshot());
  Nowcaster elsewhere(makeTerrain(40, 20, 5.0, 1000.0, 0.0, [](double x, double) { return 0.2 * x; }), settings());
  EXPECT_NE(refusal(path, elsewhere).find("another DEM"), std::string::npos) << refusal(path, elsewhere);
  std::remove(path.c_str());
}
