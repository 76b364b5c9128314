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
  };
  virtual MemberTotals memberTotals() const = 0;
  /// Removes member k's particles (not counted as outflow).
  virtual void dropMember(int member) = 0;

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
/// member's DEM, no data between). All members share the time step, the smallest stable one among them, so a
/// member's result differs from its run alone by time-stepping error only (docs/method.md, "Ensembles").
/// Members report `backend` as their name.
std::shared_ptr<SolverBatch> makeTiledBatch(int members, const Numerics& num, TiledSolverMaker make,
                                            const std::string& backend);

/// `members` members spread over `groups` batches in contiguous blocks (sizes differing by at most one), batch g
/// made by make(g, its size): e.g. one TiledSolver per GPU. Each batch steps on its own, with the smallest
/// stable step among its own members.
using BatchMaker = std::function<std::shared_ptr<SolverBatch>(int group, int members)>;
std::shared_ptr<SolverBatch> makeSpreadBatch(int members, int groups, const BatchMaker& make);

}  // namespace lava
