// Ensembles: one member without spread is the deterministic run; probabilities and percentiles are
// what they claim; a symmetric scene gives a symmetric map; the seed fixes the result; the draws and the DEM
// noise have the stated statistics.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "lava_forecast/backends/solver_factory.hpp"
#include "lava_forecast/driver/ensemble.hpp"
#include "test_worlds.hpp"

using namespace lava;
using namespace lava::testing_worlds;

namespace {

/// A cone of slope 0.2 (80 x 80 m, 2 m cells) with a vent at its summit erupting 1 m3/s for 200 s.
struct Cone {
  std::shared_ptr<Terrain> terrain = makeTerrain(40, 40, 2.0, -40.0, -40.0,
                                                 [](double x, double y) { return 50.0 - 0.2 * std::hypot(x, y); });
  Scene scene;
  Cone() {
    scene.duration = 200;
    scene.solver.backend = Backend::Cpu;
    scene.solver.particle_spacing = 2.0;
    scene.solver.reference_thickness = 0.5;
    scene.output.monitor_interval = 5;
    scene.vents.push_back({"summit", {0.0, 0.0}, RateSchedule::constant(1.0)});
  }
  /// `members` members with these spreads: rate [m3/s], log10 viscosity, vent position [m], DEM noise [m] over
  /// `dem_length` [m].
  void spread(int members, double rate, double viscosity, double position = 0, double dem = 0, double dem_length = 0) {
    scene.ensemble.members = members;
    scene.vents[0].rate_stddev = rate;
    scene.ensemble.viscosity_log10_stddev = viscosity;
    scene.ensemble.vent_position_stddev = position;
    scene.ensemble.dem_noise_amplitude = dem;
    scene.ensemble.dem_noise_correlation = dem_length;
  }
};

/// Equal, NaN included.
bool same(float a, float b) { return a == b || (std::isnan(a) && std::isnan(b)); }
bool same(const Grid<float>& a, const Grid<float>& b) {
  if (a.data.size() != b.data.size()) return false;
  for (std::size_t i = 0; i < a.data.size(); ++i)
    if (!same(a.data[i], b.data[i])) return false;
  return true;
}

std::size_t nonNaN(const Grid<float>& g) {
  std::size_t n = 0;
  for (float v : g.data) n += std::isnan(v) ? 0 : 1;
  return n;
}

}  // namespace

TEST(Ensemble, OneMemberWithoutSpreadIsTheDeterministicRun) {
  Cone w;
  w.scene.ensemble.members = 1;
  ForecastDriver base(w.terrain, w.scene);
  auto det = base.fork();
  det->run(200);
  const ForecastFields f = det->fields();
  const EnsembleResult e = runEnsemble(base, 200);
  ASSERT_EQ(e.members.size(), 1u);
  EXPECT_TRUE(same(e.members[0].thickness, f.thickness));
  EXPECT_TRUE(same(e.members[0].arrival_time, f.arrival_time));
  std::size_t wet = 0;
  for (std::size_t i = 0; i < f.thickness.data.size(); ++i) {
    const bool in = f.max_thickness.data[i] >= 0.1f;
    wet += in ? 1 : 0;
    ASSERT_EQ(e.fields.inundation_probability.data[i], in ? 1.0f : 0.0f) << i;
    ASSERT_EQ(e.fields.thickness_mean.data[i], f.thickness.data[i]) << i;
    ASSERT_EQ(e.fields.thickness_p90.data[i], f.thickness.data[i]) << i;
    for (const Grid<float>* p : {&e.fields.arrival_p10, &e.fields.arrival_p50, &e.fields.arrival_p90})
      ASSERT_TRUE(same(p->data[i], f.arrival_time.data[i])) << i;
  }
  EXPECT_GT(wet, 20u);
  EXPECT_EQ(e.summaries[0].budget.erupted, det->budget().erupted);
}

TEST(Ensemble, ProbabilitiesLieInTheUnitIntervalAndFallAsTheThresholdRises) {
  Cone w;
  w.spread(6, 0.4, 0.3, 2.0, 0.2, 6.0);
  w.scene.ensemble.seed = 7;
  ForecastDriver base(w.terrain, w.scene);
  const EnsembleResult e = runEnsemble(base, 200);
  std::vector<EnsembleFields> by_threshold;
  for (double thr : {0.02, 0.1, 0.3, 0.6}) by_threshold.push_back(summariseMembers(e.members, thr));
  std::size_t partial = 0;
  for (std::size_t i = 0; i < e.fields.inundation_probability.data.size(); ++i) {
    float last = 1.0f;
    for (const EnsembleFields& f : by_threshold) {
      const float p = f.inundation_probability.data[i];
      ASSERT_GE(p, 0.0f);
      ASSERT_LE(p, 1.0f);
      ASSERT_LE(p, last) << "cell " << i << ": a higher threshold cannot be reached more often";
      last = p;
    }
    const float p = e.fields.inundation_probability.data[i];
    partial += p > 0 && p < 1 ? 1 : 0;
  }
  EXPECT_GT(partial, 10u) << "the spreads must make the members differ (seed " << w.scene.ensemble.seed << ")";
}

TEST(Ensemble, PercentilesAreOrderedAndFiniteWhereEnoughMembersArrived) {
  Cone w;
  w.spread(10, 0.5, 0.5);
  ForecastDriver base(w.terrain, w.scene);
  const EnsembleFields f = runEnsemble(base, 200).fields;
  std::size_t finite = 0;
  for (std::size_t i = 0; i < f.inundation_probability.data.size(); ++i) {
    const float p = f.inundation_probability.data[i], a = f.arrival_p10.data[i], b = f.arrival_p50.data[i],
                c = f.arrival_p90.data[i];
    ASSERT_EQ(!std::isnan(a), p >= 0.1f - 1e-6f) << i;
    ASSERT_EQ(!std::isnan(b), p >= 0.5f - 1e-6f) << i;
    ASSERT_EQ(!std::isnan(c), p >= 0.9f - 1e-6f) << i;
    if (!std::isnan(b)) ASSERT_LE(a, b) << i;
    if (!std::isnan(c)) ASSERT_LE(b, c) << i;
    ASSERT_GE(f.thickness_p90.data[i], 0.0f);
    finite += std::isnan(c) ? 0 : 1;
  }
  EXPECT_GT(finite, 10u);
}

TEST(Ensemble, SymmetricSceneGivesASymmetricProbabilityMap) {
  // Cone, central vent, isotropic spreads (rate and viscosity: every member is itself radially symmetric). The
  // map must look the same mirrored east-west, north-south and across the diagonal, up to the particles'
  // lattice: cells differing by more than one member's share are rare. The rasters' rim follows the particles
  // (core/deposit.hpp), so rim cells show the lattice: 54 of 966 comparisons, where a lobe missing from one
  // side would differ in a quarter of them. The probability-weighted centroid stays on the vent.
  Cone w;
  w.spread(5, 0.4, 0.3);
  ForecastDriver base(w.terrain, w.scene);
  const Grid<float> p = runEnsemble(base, 200).fields.inundation_probability;
  const int n = p.geo.cols;
  std::size_t wet = 0, off = 0;
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) {
      const float v = p.at(c, r);
      wet += v > 0 ? 1 : 0;
      for (float m : {p.at(n - 1 - c, r), p.at(c, n - 1 - r), p.at(r, c)}) off += std::abs(v - m) > 0.21f ? 1 : 0;
    }
  EXPECT_GT(wet, 50u);
  EXPECT_LT(off, 3 * wet * 8 / 100) << off << " of " << 3 * wet << " mirrored comparisons differ";
  double sp = 0, sx = 0, sy = 0;
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) {
      sp += p.at(c, r);
      sx += p.at(c, r) * p.geo.cellCentreX(c);
      sy += p.at(c, r) * p.geo.cellCentreY(r);
    }
  EXPECT_LT(std::hypot(sx / sp, sy / sp), 0.5 * p.geo.dx) << "the probability map's centroid left the vent";
}

TEST(Ensemble, TheSeedFixesTheResultWhateverTheThreads) {
  Cone w;
  w.spread(4, 0.3, 0.0, 0.0, 0.3, 4.0);
  w.scene.ensemble.seed = 42;
  w.scene.ensemble.threads = 1;
  const EnsembleFields a = runEnsemble(ForecastDriver(w.terrain, w.scene), 200).fields;
  w.scene.ensemble.threads = 2;
  const EnsembleResult b = runEnsemble(ForecastDriver(w.terrain, w.scene), 200);
  EXPECT_EQ(b.threads, 2);
  for (std::size_t k = 0; k < a.layers().size(); ++k)
    EXPECT_TRUE(same(*a.layers()[k].second, *b.fields.layers()[k].second)) << a.layers()[k].first;
  w.scene.ensemble.seed = 43;
  const EnsembleFields c = runEnsemble(ForecastDriver(w.terrain, w.scene), 200).fields;
  EXPECT_NE(c.thickness_mean.data, a.thickness_mean.data) << "another seed, other members";
  EXPECT_GT(nonNaN(a.arrival_p10), 0u);
}

TEST(Ensemble, MembersRunOnTheBackendAsked) {
  // ensemble.backend: cpu members of any forecast; cuda ones where a GPU is usable, an InputError naming it where
  // none is (the CPU-only CI machine).
  Cone w;
  w.spread(2, 0.3, 0.0);
  w.scene.ensemble.backend = Backend::Cpu;
  const ForecastDriver base(w.terrain, w.scene);
  for (const ForecastSummary& s : runEnsemble(base, 50).summaries) EXPECT_EQ(s.backend, "cpu");
  w.scene.ensemble.backend = Backend::Cuda;
  const ForecastDriver gpu_members(w.terrain, w.scene);
  std::string why;
  if (cudaAvailable(&why)) {
    for (const ForecastSummary& s : runEnsemble(gpu_members, 50).summaries) EXPECT_EQ(s.backend, "cuda");
  } else {
    try {
      runEnsemble(gpu_members, 50);
      ADD_FAILURE() << "cuda members ran without a GPU";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("cuda"), std::string::npos) << e.what();
    }
  }
}

TEST(Ensemble, DrawsHaveTheStatedSpreads) {
  EnsembleOptions o;
  o.seed = 3;
  o.vent_position_stddev = 5.0;
  o.viscosity_log10_stddev = 0.2;
  std::vector<Vent> vents = {{"a", {0, 0}, RateSchedule::constant(10.0)}};
  vents[0].rate_stddev = 2.0;
  const int n = 4000;
  double sq = 0, sq2 = 0, sx2 = 0, sl = 0, sl2 = 0;
  for (int k = 0; k < n; ++k) {
    const MemberPerturbation m = drawMember(o, vents, k);
    sq += m.rate_factor[0];
    sq2 += m.rate_factor[0] * m.rate_factor[0];
    sx2 += m.vent_offset[0].x * m.vent_offset[0].x + m.vent_offset[0].y * m.vent_offset[0].y;
    const double l = std::log10(m.viscosity_factor);
    sl += l;
    sl2 += l * l;
    EXPECT_GE(m.rate_factor[0], 0.0);
  }
  EXPECT_NEAR(sq / n, 1.0, 0.01);
  EXPECT_NEAR(std::sqrt(sq2 / n - (sq / n) * (sq / n)), 0.2, 0.01) << "rate stddev / rate";
  EXPECT_NEAR(std::sqrt(sx2 / (2 * n)), 5.0, 0.2);
  EXPECT_NEAR(sl / n, 0.0, 0.01);
  EXPECT_NEAR(std::sqrt(sl2 / n), 0.2, 0.01);
  EXPECT_EQ(drawMember(o, vents, 17).seed, drawMember(o, vents, 17).seed);
  EXPECT_NE(drawMember(o, vents, 17).seed, drawMember(o, vents, 18).seed);
}

TEST(Ensemble, DemNoiseHasItsAmplitudeAndCorrelationLength) {
  // Gaussian-smoothed white noise of kernel sigma L has the covariance exp(-d^2 / (4 L^2)): 0.78 at d = L.
  RasterGeometry g;
  g.cols = g.rows = 300;
  g.dx = g.dy = 10.0;
  const double L = 50.0;
  const Grid<double> z = correlatedNoise(g, 2.0, L, 11);
  double m = 0, v = 0, c = 0;
  std::size_t nc = 0;
  for (double x : z.data) m += x;
  m /= static_cast<double>(z.data.size());
  for (double x : z.data) v += (x - m) * (x - m);
  v /= static_cast<double>(z.data.size());
  const int lag = static_cast<int>(L / g.dx);
  for (int r = 0; r < g.rows; ++r)
    for (int col = 0; col + lag < g.cols; ++col, ++nc) c += (z.at(col, r) - m) * (z.at(col + lag, r) - m);
  EXPECT_NEAR(m, 0.0, 0.2);
  EXPECT_NEAR(std::sqrt(v), 2.0, 0.15);
  EXPECT_NEAR(c / static_cast<double>(nc) / v, std::exp(-0.25), 0.06);
  const Grid<double> white = correlatedNoise(g, 1.0, 0.0, 11);
  double c1 = 0;
  for (int r = 0; r < g.rows; ++r)
    for (int col = 0; col + 1 < g.cols; ++col) c1 += white.at(col, r) * white.at(col + 1, r);
  EXPECT_NEAR(c1 / (g.rows * (g.cols - 1.0)), 0.0, 0.02) << "correlation 0: independent cells";
}

TEST(Ensemble, BadOptionsAreRefused) {
  Cone w;
  for (auto bad : std::vector<std::function<void(Scene&)>>{
           [](Scene& s) { s.ensemble.members = -1; }, [](Scene& s) { s.ensemble.vent_position_stddev = -1; },
           [](Scene& s) { s.ensemble.viscosity_log10_stddev = NAN; }, [](Scene& s) { s.ensemble.dem_noise_amplitude = -0.1; },
           [](Scene& s) { s.vents[0].rate_stddev = -2; }}) {
    Scene s = w.scene;
    bad(s);
    EXPECT_THROW(validateScene(s), InputError);
  }
}

TEST(Ensemble, PercentilesAreTheMembersNearestRanks) {
  // 37 members over a 30 x 20 DEM, made up: per cell, some members arrive (at times with ties), some never; the
  // ranks must be those of the members' sorted values, and cells no member reached must say so.
  const RasterGeometry geo = makeTerrain(30, 20, 10.0, 0.0, 0.0, [](double, double) { return 0.0; })->geometry();
  const int n = 37;
  std::vector<ForecastFields> m(n);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (ForecastFields& f : m) {
    f.thickness = Grid<float>(geo, 0.0f);
    f.max_thickness = Grid<float>(geo, 0.0f);
    f.arrival_time = Grid<float>::filledNaN(geo);
    for (std::size_t i = 0; i < geo.size(); ++i) {
      if (i % 3 == 0) continue;  // a cell no member reaches
      if (u(rng) < static_cast<float>(i % 7) / 6.0f) {  // from no member to every member
        f.arrival_time.data[i] = std::round(100.0f * u(rng)) * 10.0f;
        f.thickness.data[i] = u(rng);
        f.max_thickness.data[i] = f.thickness.data[i] + u(rng);
      }
    }
  }
  const EnsembleFields e = summariseMembers(m, 0.5);
  auto rank = [n](std::vector<float> v, double p) {
    std::sort(v.begin(), v.end());
    const float x = v[static_cast<std::size_t>(std::max(1.0, std::ceil(p * n - 1e-9))) - 1];
    return std::isinf(x) ? NAN : x;
  };
  auto same = [](float a, float b) { return a == b || (std::isnan(a) && std::isnan(b)); };
  int reached = 0;
  for (std::size_t i = 0; i < geo.size(); ++i) {
    std::vector<float> a(n), h(n);
    int wet = 0;
    for (int k = 0; k < n; ++k) {
      a[k] = std::isnan(m[k].arrival_time.data[i]) ? INFINITY : m[k].arrival_time.data[i];
      h[k] = m[k].thickness.data[i];
      wet += m[k].max_thickness.data[i] >= 0.5f;
    }
    reached += !std::isnan(e.arrival_p90.data[i]);
    EXPECT_TRUE(same(e.arrival_p10.data[i], rank(a, 0.1))) << "cell " << i;
    EXPECT_TRUE(same(e.arrival_p50.data[i], rank(a, 0.5))) << "cell " << i;
    EXPECT_TRUE(same(e.arrival_p90.data[i], rank(a, 0.9))) << "cell " << i;
    EXPECT_EQ(e.thickness_p90.data[i], rank(h, 0.9)) << "cell " << i;
    EXPECT_FLOAT_EQ(e.inundation_probability.data[i], static_cast<float>(wet) / n) << "cell " << i;
  }
  EXPECT_GT(reached, 0) << "P90 of arrival is finite where 90% arrived: the draws must give some such cells";
}
