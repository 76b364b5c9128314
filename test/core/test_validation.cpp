// The CI subset of the validation suite: each analytic case once, at a coarse level, on the CPU with
// the product's default variant, against tolerances measured by the full sweep (docs/benchmarks/accuracy.md)
// with a margin. The full sweep (all levels and variants) is the benchmark bench/lava_validate.
#include <gtest/gtest.h>

#include "lava_forecast/validation/cases.hpp"

using namespace lava;
using namespace lava::validation;

namespace {
struct Golden {
  std::string id;
  int level;
  double front_tol, profile_tol;  // measured at this level (scripts/accuracy, 2-core CPU), times about 2
};
std::ostream& operator<<(std::ostream& o, const Golden& g) { return o << "case " << g.id << " level " << g.level; }

class ValidationSubset : public ::testing::TestWithParam<Golden> {};
INSTANTIATE_TEST_SUITE_P(Cases, ValidationSubset,
                         ::testing::Values(Golden{"1", 0, 0.01, 0.03},   // measured 0.42%, 1.41%
                                           Golden{"2", 0, 0.015, 0.04},  // 0.68%, 1.99%
                                           Golden{"3", 1, 0.03, 0.09},   // 1.46%, 4.53%
                                           Golden{"4", 0, 0.005, 0.015}, // 0.05%, 0.53%
                                           Golden{"5", 1, 0.01, 0.035},  // 0.51%, 1.76%
                                           Golden{"6a", 2, 0.03, 0.03},  // 1.35%, 1.38%
                                           Golden{"7", 1, 0.005, 0.015}),// 0.06%, 0.72%
                         [](const auto& info) { return "case_" + info.param.id; });
}  // namespace

TEST_P(ValidationSubset, ErrorsWithinMeasuredTolerance) {
  const Golden g = GetParam();
  const CaseResult r = runCase(g.id, g.level, Variant{});
  EXPECT_LT(r.front_error, g.front_tol) << caseInfo(g.id).front_metric << "; " << r.detail;
  EXPECT_LT(r.profile_error, g.profile_tol) << caseInfo(g.id).profile_metric << "; " << r.detail;
  EXPECT_GT(r.steps, 0u);
}

TEST(ValidationSubset, RelaxationSeparatesGreenFromLocal) {
  // kappa h0 = 1 (docs/physics.md C6): the Green model decays 1.4x slower than the local one. With its kernel
  // resolved (full support) the Green model is within a few per cent; the local model is off by tens of per cent.
  Variant green, local;
  green.kernel_cap = Variant::kFullKernel;
  local.velocity = VelocityModel::Local;
  const CaseResult g = runCase("6b", 2, green), l = runCase("6b", 2, local);
  EXPECT_LT(g.front_error, 0.03) << g.detail;  // measured 1.37%
  EXPECT_GT(l.front_error, 0.25) << l.detail;  // measured 41%
}

TEST(ValidationSubset, GreenKernelResolvesRelaxationAtDefaultCap) {
  // kappa h0 = 2 at the default level: the kernel is resolved and the lava 6-7 particle spacings thick. The
  // default cap (10 R_s, docs/method.md: Truncation) leaves the kernel whole there; the old default of 3 R_s
  // cut it and the decay rate drifted toward the local model's.
  Variant capped;
  capped.kernel_cap = 3;
  const CaseResult d = runCase("6c", 2, Variant{}), c = runCase("6c", 2, capped);
  EXPECT_LT(d.front_error, 0.03) << d.detail;  // measured 1.22%
  EXPECT_GT(c.front_error, 0.4) << c.detail;   // measured 77%
}

TEST(ValidationSubset, VariantNamesRoundTrip) {
  for (const char* s : {"green-exact-cpu", "green-series-cpu", "green-exact-full-cuda", "local-cpu",
                        "green-exact-full-dt0.25-cpu", "local-dt0.5-cuda", "green-exact-cap8-cpu"})
    EXPECT_EQ(parseVariant(s).name(), s);
  EXPECT_DOUBLE_EQ(parseVariant("local-dt0.5-cpu").step_scale, 0.5);
  EXPECT_DOUBLE_EQ(parseVariant("green-exact-cap8-cpu").kernel_cap, 8.0);
  EXPECT_THROW(parseVariant("green-exact-cap0.5-cpu"), std::invalid_argument);
  EXPECT_THROW(parseVariant("local-cap8-cpu"), std::invalid_argument);
  EXPECT_THROW(parseVariant("local-dt2-cpu"), std::invalid_argument);
  EXPECT_THROW(parseVariant("local-series-cpu"), std::invalid_argument);
  EXPECT_THROW(parseVariant("fast"), std::invalid_argument);
  EXPECT_THROW(runCase("8", 0, Variant{}), std::invalid_argument);
  EXPECT_THROW(runCase("1", kMaxLevel + 1, Variant{}), std::invalid_argument);
}
