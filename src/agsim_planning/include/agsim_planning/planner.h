// ROS-free motion planning for the arm-gantry: the requests (joint goal, end-effector position,
// Cartesian path, dense check of a trajectory) over the parts, one file a concept as in OMPL:
//   state_space.h             joint space, seeded sampler, end-effector projection
//   state_validity_checker.h  limits + collision (the one StateValidityChecker of the space)
//   motion_validator.h        dense motion check of a segment
//   dense_check.h             bounded dense re-check of a path or a trajectory
//   planner_allocator.h       planner name -> allocator
//   planning_context.h        SimpleSetup rounds: plan, simplify, re-check
//   ik.h                      position / pose IK (KDL LMA, restarts)
//   cartesian_path.h          Cartesian paths through position waypoints
// The result is time-parameterised (time_parameterization.h).
#ifndef AGSIM_PLANNING_PLANNER_H
#define AGSIM_PLANNING_PLANNER_H

#include "agsim_planning/cartesian_path.h"
#include "agsim_planning/motion.h"
#include "agsim_planning/dense_check.h"
#include "agsim_planning/ik.h"
#include "agsim_planning/planner_allocator.h"
#include "agsim_planning/planning_context.h"
#include "agsim_planning/time_parameterization.h"

#include <Eigen/Core>

#include <memory>
#include <random>
#include <string>
#include <vector>

namespace agsim_planning
{
struct PlanResult
{
  bool success = false;
  std::string message;
  std::vector<Config> path;  // geometric path (waypoints) that the trajectory follows
  Trajectory trajectory;
  double planning_time = 0.0;      // s, wall time of the request
  double joint_path_length = 0.0;  // sum of joint-space Euclidean segment lengths
  double ee_path_length = 0.0;     // end-effector path length (m), sampled densely
  double fraction = 0.0;           // Cartesian paths: fraction of the path achieved
  Config goal;                     // the goal configuration (IK result for position goals)
  double goal_position_error = 0.0;  // m, |FK(goal) - target| for position goals
  int ik_attempts = 0;
  std::vector<Eigen::Vector3d> ee_path;  // end-effector positions along the trajectory
};

class Planner
{
public:
  Planner(std::shared_ptr<const RobotModel> model, std::shared_ptr<CollisionChecker> checker);

  PlanResult planToJointGoal(const Config& start, const Config& goal, const PlanOptions& options);
  PlanResult planToPosition(const Config& start, const Eigen::Vector3d& position, const PlanOptions& options);
  PlanResult planCartesianPath(const Config& start, const std::vector<Eigen::Vector3d>& waypoints,
                               const CartesianOptions& cartesian, const PlanOptions& options);

  /// Position-only IK (IkSolver::solvePosition).
  IkResult solvePositionIk(const Eigen::Vector3d& position, const Config& seed, double timeout, std::mt19937& rng);

  /// Dense re-check of a polyline: every segment sampled so that no point of the robot moves more than
  /// denseResolution() between samples. On failure (or when the check cannot run) writes the reason.
  bool checkPathDense(const std::vector<Config>& path, std::string* why = nullptr, double resolution = 0.0);
  /// The same with its bounds reported (dense_check.h); resolution 0 is denseResolution().
  DenseCheck denseCheck(const std::vector<Config>& path, double resolution, double deadline);
  /// check_trajectory (dense_check.h); resolution 0 is denseResolution().
  DenseCheck checkTrajectory(const std::vector<std::string>& joint_names, const std::vector<Config>& points,
                             double resolution, double timeout);
  /// Half the smallest obstacle extent (tank wall thickness, extra obstacles), at most plan resolution / 2.
  double denseResolution() const { return context_->denseResolution(); }
  /// Cartesian resolution (m) of the motion checks while planning.
  void setPlanResolution(double r) { context_->setPlanResolution(r); }
  double planResolution() const { return context_->planResolution(); }
  void setIkMaxAttempts(int n) { ik_->setMaxAttempts(n); }
  void setIkTolerance(double t) { ik_->setTolerance(t); }
  double ikTolerance() const { return ik_->tolerance(); }

  /// The planner names a request can give (planner_allocator.h).
  static const std::vector<std::string>& plannerNames() { return agsim_planning::plannerNames(); }
  bool motionValid(const Config& a, const Config& b, double resolution)
  {
    return context_->motionValidator().checkMotion(a, b, resolution);
  }
  bool stateValid(const Config& q, Contact* c = nullptr) { return context_->validity().isValid(q, c); }

  std::shared_ptr<const RobotModel> model() const { return model_; }
  std::shared_ptr<CollisionChecker> checker() const { return checker_; }
  const PlanningContext& context() const { return *context_; }
  IkSolver& ik() { return *ik_; }

private:
  std::string validateCommon(const Config& start, const PlanOptions& options);
  void finish(PlanResult& result, const PlanOptions& options, double t0);

  std::shared_ptr<const RobotModel> model_;
  std::shared_ptr<CollisionChecker> checker_;
  std::shared_ptr<PlanningContext> context_;
  std::shared_ptr<IkSolver> ik_;  // not thread-safe: one caller
};

}  // namespace agsim_planning
#endif
