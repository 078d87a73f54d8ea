// Inverse kinematics of the arm-gantry chain: KDL's Levenberg-Marquardt solver (ChainIkSolverPos_LMA),
// position only (rotation weights 0) or the full pose, results wrapped and clamped into the limits
// and re-solved; the position IK restarts from random seeds inside the limits until a collision-free
// solution within the tolerance, each seed tried as it is and gantry-first (the prismatic axes moved
// to cover the end-effector offset).
#ifndef AGSIM_PLANNING_IK_H
#define AGSIM_PLANNING_IK_H

#include "agsim_planning/motion.h"

#include <Eigen/Core>
#include <kdl/frames.hpp>

#include <memory>
#include <random>
#include <string>

namespace KDL
{
class ChainIkSolverPos_LMA;
}

namespace agsim_planning
{
struct IkResult
{
  bool success = false;
  std::string message;
  Config q;
  double error = 0.0;  // m
  int attempts = 0;
};

/// q with the prismatic (gantry) joints moved to cover the end-effector offset to `target` (least
/// squares over the prismatic Jacobian columns), inside their limits: a seed the arm barely leaves.
Config gantryFirstSeed(const RobotModel& m, const Config& q, const Eigen::Vector3d& target);

class IkSolver
{
public:
  IkSolver(std::shared_ptr<const RobotModel> model, std::shared_ptr<CollisionChecker> checker);
  ~IkSolver();

  /// Position-only IK: the seed first, then random restarts inside the limits, until a collision-free
  /// solution within tolerance or the deadline (steady clock, seconds from now) or maxAttempts().
  IkResult solvePosition(const Eigen::Vector3d& position, const Config& seed, double timeout, std::mt19937& rng);
  /// One LMA solve from `seed` (position only, or the full pose within 1e-3 rad): true if the result is
  /// inside the limits and within tolerance(); *err is the position error (m).
  bool solve(const KDL::Frame& target, bool position_only, const Config& seed, Config& out, double* err);

  void setMaxAttempts(int n) { max_attempts_ = n; }
  void setTolerance(double t) { tolerance_ = t; }
  double tolerance() const { return tolerance_; }

private:
  std::shared_ptr<const RobotModel> model_;
  std::shared_ptr<CollisionChecker> checker_;
  int max_attempts_ = 200;
  double tolerance_ = 1e-4;
  std::unique_ptr<KDL::ChainIkSolverPos_LMA> position_, pose_;  // not thread-safe: one caller
};

}  // namespace agsim_planning
#endif
