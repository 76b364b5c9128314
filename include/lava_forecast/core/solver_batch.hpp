// Ensemble members stepped together by one solver: one particle set, one launch per kernel for all
// members on the GPU. ROS-free and backend-agnostic: the backend supplies a TiledSolver.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "lava_forecast/core/solver.hpp"

namespace lava {

/// A solver that can hold several members side by side: member k's map is tile 0's shifted by k * stride in x,
/// and each member has its own neighbour grid and mobility (the CUDA backend).
class TiledSolver : public Solver {
 public:
  /// `members` members, tile 0's left edge at x0 [m], tiles stride [m] apart. Resets the member outflows.
  virtual void setMembers(int members, double x0, double stride) = 0;
  /// Member k's mobility is the scene's times factor[k] (a perturbed viscosity), one factor per member.
  virtual void setMemberMobility(const std::vector<double>& factor) = 0;
  struct MemberTotals {
    std::vector<std::size_t> count;  ///< live particles
    std::vector<double> resident;    ///< [m3], summed in no fixed order
    std::vector<double> outflow;     ///< [m3] since setMembers
    std::vector<StepStats> steps;    ///< each member's steps in the last advance(); empty: each took the batch's
  };
  virtual MemberTotals memberTotals() const = 0;
  /// Removes member k's particles (not counted as outflow).
  virtual void dropMember(int member) = 0;
  /// particles() into `out`, reusing its storage: a batch reads its whole set every round.
  virtual void copyParticles(ParticleSet& out) const { out = particles(); }

 protected:
  using Solver::Solver;
};

using TiledSolverMaker = std::function<std::unique_ptr<TiledSolver>(const Numerics&, std::shared_ptr<const Terrain>)>;

/// Solvers of ensemble members that step together. Each member's solver is driven from a thread of its own: its
/// advance() returns once every member still alive has asked for a time and the batch has reached this
/// member's. Members join before the first advance, with the batch's numerics but for the viscosity, on
/// terrains of one grid.
class SolverBatch {
 public:
  virtual ~SolverBatch() = default;
  virtual std::unique_ptr<Solver> member(int k, const Numerics& num, std::shared_ptr<const Terrain> terrain) = 0;
  virtual int members() const = 0;
};

/// A batch of `members` members over one TiledSolver that `make` builds on a terrain of side-by-side tiles (each
/// member's DEM, no data between). A solver that steps each member with its own stable step (the CUDA backend;
/// MemberTotals::steps) gives each member its run alone but for the rounding of sums in another order; one that
/// steps all with the smallest stable step among them gives it within time-stepping error (docs/method.md,
/// "Ensembles"). Members report `backend` as their name.
std::shared_ptr<SolverBatch> makeTiledBatch(int members, const Numerics& num, TiledSolverMaker make,
                                            const std::string& backend);

/// `members` members spread over `groups` batches in contiguous blocks (sizes differing by at most one), batch g
/// made by make(g, its size): e.g. one TiledSolver per GPU. Each batch steps on its own, with the smallest
/// stable step among its own members.
using BatchMaker = std::function<std::shared_ptr<SolverBatch>(int group, int members)>;
std::shared_ptr<SolverBatch> makeSpreadBatch(int members, int groups, const BatchMaker& make);
/// Member k in batch group[k] (every group from 0 to the largest one holding a member), in ascending k within it.
std::shared_ptr<SolverBatch> makeSpreadBatch(const std::vector<int>& group, const BatchMaker& make);

/// What a member is expected to cost, relative to the other members of its ensemble.
struct MemberCost {
  double mobility = 1.0;  ///< its mobility over the scene's [-]: stable steps are inversely proportional to it
  double volume = 1.0;    ///< the lava it erupts over the forecast [m3]: its particle count is proportional to it
};

/// The batch of each member when `groups` batches step on their own (e.g. one per GPU): a batch takes as many
/// steps as its most mobile member needs, each costing its members' particles, so its cost is the largest
/// mobility in it times the sum of its volumes. Members are sorted by mobility and cut into `groups` runs that
/// minimise the costliest batch (so slow members do not step at a fast one's pace and no GPU waits for another
/// much longer); equal costs give blocks of ceil(members / groups) members, the last ones smaller, which is as
/// costly as blocks of equal size. 1 <= groups <= members.
std::vector<int> dealMembersByCost(const std::vector<MemberCost>& cost, int groups);

}  // namespace lava
