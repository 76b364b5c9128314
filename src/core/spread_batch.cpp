// Ensemble members spread over several batches (e.g. one TiledSolver per GPU), and the dealing of members to
// batches by what they cost (solver_batch.hpp).
#include "lava_forecast/core/solver_batch.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace lava {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Member k of a spread batch is member slot[k] of batch group[k].
class SpreadBatch final : public SolverBatch {
 public:
  SpreadBatch(const std::vector<int>& group, const BatchMaker& make) : group_(group), slot_(group.size()) {
    const int groups = group.empty() ? 0 : *std::max_element(group.begin(), group.end()) + 1;
    std::vector<int> size(groups, 0);
    for (std::size_t k = 0; k < group.size(); ++k) {
      if (group[k] < 0) throw std::invalid_argument("makeSpreadBatch: member " + std::to_string(k) + " has no batch");
      slot_[k] = size[group[k]]++;
    }
    for (int g = 0; g < groups; ++g) {
      if (size[g] == 0) throw std::invalid_argument("makeSpreadBatch: batch " + std::to_string(g) + " has no member");
      groups_.push_back(make(g, size[g]));
      if (!groups_.back() || groups_.back()->members() != size[g])
        throw std::invalid_argument("makeSpreadBatch: batch " + std::to_string(g) + " must hold " +
                                    std::to_string(size[g]));
    }
  }
  std::unique_ptr<Solver> member(int k, const Numerics& num, std::shared_ptr<const Terrain> terrain) override {
    if (k < 0 || k >= members()) throw std::out_of_range("SpreadBatch: no member " + std::to_string(k));
    return groups_[group_[k]]->member(slot_[k], num, std::move(terrain));
  }
  int members() const override { return static_cast<int>(group_.size()); }

 private:
  std::vector<int> group_, slot_;
  std::vector<std::shared_ptr<SolverBatch>> groups_;
};

/// Runs of `order` (members by ascending mobility) whose batch cost stays within `limit`: the first member of
/// each run after the first, or nothing when more than `groups` runs would be needed.
std::vector<std::size_t> runsWithin(const std::vector<MemberCost>& cost, const std::vector<int>& order, double limit,
                                    int groups) {
  std::vector<std::size_t> starts;
  double volume = 0.0;
  for (std::size_t i = 0; i < order.size(); ++i) {
    const MemberCost& c = cost[order[i]];
    if (i > 0 && c.mobility * (volume + c.volume) > limit) {
      if (static_cast<int>(starts.size()) + 1 >= groups) return {0};
      starts.push_back(i);
      volume = 0.0;
    }
    volume += c.volume;
  }
  return starts;
}

}  // namespace

std::vector<int> dealMembersByCost(const std::vector<MemberCost>& cost, int groups) {
  const int n = static_cast<int>(cost.size());
  if (groups < 1 || groups > n) throw std::invalid_argument("dealMembersByCost: 1 <= groups <= members");
  for (const MemberCost& c : cost)
    if (!(c.mobility > 0) || !(c.volume >= 0) || !std::isfinite(c.mobility * c.volume))
      throw std::invalid_argument("dealMembersByCost: mobilities must be > 0 and volumes >= 0, both finite");
  std::vector<int> order(n);
  for (int k = 0; k < n; ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return cost[a].mobility < cost[b].mobility; });
  // Bisect the costliest batch's cost: a run grows while its cost stays within the limit, and a limit is feasible
  // when `groups` runs cover every member. A member's cost alone is the least any limit can be.
  double lo = 0.0, hi = 0.0, total = 0.0;
  for (const MemberCost& c : cost) {
    lo = std::max(lo, c.mobility * c.volume);
    total += c.volume;
  }
  hi = std::max(lo, cost[order.back()].mobility * total);
  std::vector<std::size_t> starts;  // one run, whose cost is hi

  for (int it = 0; it < 100 && hi - lo > 1e-12 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    std::vector<std::size_t> s = runsWithin(cost, order, mid, groups);
    if (s.size() == 1 && s[0] == 0) lo = mid;
    else {
      hi = mid;
      starts = std::move(s);
    }
  }
  // Fewer runs than batches: halve the costliest run that has two members, until every batch has one. Halving
  // never makes a run costlier, so the costliest batch stays within the limit.
  std::vector<double> before(order.size() + 1, 0.0);  // volume of the members before each place in `order`
  for (std::size_t i = 0; i < order.size(); ++i) before[i + 1] = before[i] + cost[order[i]].volume;
  auto runCost = [&](std::size_t a, std::size_t b) { return cost[order[b - 1]].mobility * (before[b] - before[a]); };
  std::vector<std::size_t> bounds{0};
  bounds.insert(bounds.end(), starts.begin(), starts.end());
  bounds.push_back(order.size());
  while (static_cast<int>(bounds.size()) - 1 < groups) {
    std::size_t worst = 0;
    double worst_cost = -1.0;
    for (std::size_t r = 0; r + 1 < bounds.size(); ++r)
      if (bounds[r + 1] - bounds[r] >= 2 && runCost(bounds[r], bounds[r + 1]) > worst_cost) {
        worst = r;
        worst_cost = runCost(bounds[r], bounds[r + 1]);
      }
    // The cut that balances the halves best (costs of its two sides as even as they come).
    std::size_t best = bounds[worst] + 1;
    double best_cost = kInf;
    for (std::size_t c = bounds[worst] + 1; c < bounds[worst + 1]; ++c) {
      const double m = std::max(runCost(bounds[worst], c), runCost(c, bounds[worst + 1]));
      if (m < best_cost) {
        best_cost = m;
        best = c;
      }
    }
    bounds.insert(bounds.begin() + static_cast<std::ptrdiff_t>(worst) + 1, best);
  }
  std::vector<int> group(n);
  for (std::size_t r = 0; r + 1 < bounds.size(); ++r)
    for (std::size_t i = bounds[r]; i < bounds[r + 1]; ++i) group[order[i]] = static_cast<int>(r);
  return group;
}

std::shared_ptr<SolverBatch> makeSpreadBatch(int members, int groups, const BatchMaker& make) {
  if (members < 1 || groups < 1 || groups > members)
    throw std::invalid_argument("makeSpreadBatch: 1 <= groups <= members");
  if (groups == 1) return make(0, members);
  std::vector<int> group(members);
  for (int g = 0, k = 0; g < groups; ++g)
    for (int i = 0; i < members / groups + (g < members % groups ? 1 : 0); ++i) group[k++] = g;
  return std::make_shared<SpreadBatch>(group, make);
}

std::shared_ptr<SolverBatch> makeSpreadBatch(const std::vector<int>& group, const BatchMaker& make) {
  if (group.empty()) throw std::invalid_argument("makeSpreadBatch: no members");
  return std::make_shared<SpreadBatch>(group, make);
}

}  // namespace lava
