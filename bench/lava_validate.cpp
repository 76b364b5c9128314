// The validation sweep: every case x level x variant, one CSV row each. A benchmark, not a test:
// it asserts nothing (the CI subset with tolerances is test/core/test_validation.cpp).
//   lava_validate [--cases 1,2,...|all] [--levels 0,1,2,3,4] [--variants green-exact-cpu,...] [--csv FILE]
//                 [--max-wall S]
// --max-wall skips the finer levels of a case and variant once one run took longer than S seconds.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "lava_forecast/backends/solver_factory.hpp"
#include "lava_forecast/core/solver.hpp"
#include "lava_forecast/validation/cases.hpp"

using namespace lava;
using namespace lava::validation;

namespace {
std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string w; std::getline(ss, w, ',');)
    if (!w.empty()) out.push_back(w);
  return out;
}
}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> ids, variants{"green-exact-cpu", "green-series-cpu", "local-cpu"};
  std::vector<int> levels;
  std::string csv_path;
  double max_wall = 1e300;
  for (int i = 1; i < argc; ++i) {
    const bool more = i + 1 < argc;
    if (!std::strcmp(argv[i], "--cases") && more) ids = split(argv[++i]);
    else if (!std::strcmp(argv[i], "--levels") && more)
      for (const std::string& w : split(argv[++i])) levels.push_back(std::atoi(w.c_str()));
    else if (!std::strcmp(argv[i], "--variants") && more) variants = split(argv[++i]);
    else if (!std::strcmp(argv[i], "--csv") && more) csv_path = argv[++i];
    else if (!std::strcmp(argv[i], "--max-wall") && more) max_wall = std::atof(argv[++i]);
    else {
      std::fprintf(stderr, "usage: %s [--cases 1,2,..|all] [--levels 0,..] [--variants green-exact-cpu,..] "
                   "[--csv FILE] [--max-wall S]\n", argv[0]);
      return 2;
    }
  }
  if (ids.size() == 1 && ids[0] == "all") ids.clear();
  if (ids.empty())
    for (const CaseInfo& c : cases()) ids.push_back(c.id);
  for (const std::string& id : ids) {
    try {
      caseInfo(id);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s\n", e.what());
      return 2;
    }
  }
  if (levels.empty())
    for (int l = 0; l < kLevels; ++l) levels.push_back(l);

  std::ofstream csv;
  if (!csv_path.empty()) {
    csv.open(csv_path);
    if (!csv) {
      std::fprintf(stderr, "cannot write %s\n", csv_path.c_str());
      return 2;
    }
  }
  const char* header =
      "case,variant,level,spacing_m,particles,steps,wall_s,front_error,profile_error,detail,title,front_metric,"
      "profile_metric";
  std::printf("%s\n", header);
  if (csv) csv << header << "\n";
  int failures = 0;
  for (const std::string& vs : variants) {
    Variant v;
    try {
      v = parseVariant(vs);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s\n", e.what());
      return 2;
    }
    if (v.backend == Backend::Cuda && !cudaAvailable()) {
      std::fprintf(stderr, "# %s skipped: no usable CUDA device\n", vs.c_str());
      continue;
    }
    for (const std::string& id : ids) {
      for (int level : levels) {
        char line[1024];
        double wall = 0;
        const CaseInfo& info = caseInfo(id);
        const std::string meta = ",\"" + info.title + "\",\"" + info.front_metric + "\",\"" + info.profile_metric + "\"";
        try {
          const CaseResult r = runCase(id, level, v);
          wall = r.wall_s;
          std::snprintf(line, sizeof line, "%s,%s,%d,%.6g,%zu,%zu,%.4g,%.5g,%.5g,\"%s\"", id.c_str(),
                        v.name().c_str(), level, r.spacing, r.particles, r.steps, r.wall_s, r.front_error,
                        r.profile_error, r.detail.c_str());
        } catch (const std::exception& e) {
          ++failures;
          std::snprintf(line, sizeof line, "%s,%s,%d,,,,,,,\"failed: %s\"", id.c_str(), v.name().c_str(), level,
                        e.what());
        }
        std::printf("%s%s\n", line, meta.c_str());
        std::fflush(stdout);
        if (csv) csv << line << meta << "\n" << std::flush;
        if (wall > max_wall) {
          std::fprintf(stderr, "# case %s %s: level %d took %.0f s > --max-wall, finer levels skipped\n", id.c_str(),
                       vs.c_str(), level, wall);
          break;
        }
      }
    }
  }
  return failures ? 1 : 0;
}
