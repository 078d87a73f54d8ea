// Cartesian paths (as MoveIt's computeCartesianPath with position-only waypoints): targets every
// eef_step along the polyline start end-effector -> waypoints, the orientation fixed to the start's,
// a 6-D IK solve per target seeded gantry-first from the previous solution, each step state- and
// motion-checked at the dense resolution; stops at the first failure or joint jump (max_joint_step,
// and MoveIt's relative jump_threshold).
#ifndef AGSIM_PLANNING_CARTESIAN_PATH_H
#define AGSIM_PLANNING_CARTESIAN_PATH_H

#include "agsim_planning/ik.h"
#include "agsim_planning/motion_validator.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace agsim_planning
{
struct CartesianOptions
{
  double eef_step = 0.01;        // m between interpolated end-effector targets
  double jump_threshold = 0.0;   // MoveIt semantics: a step longer than this x the mean step fails; 0 off
  double max_joint_step = 0.5;   // largest change of one joint between consecutive targets (m or rad)
  // each target is met within the IK tolerance (Planner::ikTolerance, 0.1 mm) and 1e-3 rad
};

struct CartesianPath
{
  std::vector<Config> path;  // the start, then one configuration per target reached
  double fraction = 0.0;     // achieved share of the polyline length
  double length = 0.0;       // m, polyline length start -> waypoints
  std::size_t targets = 0;   // interpolated targets
  std::string stop;          // why it stopped short (empty: every target reached)
};

/// The request must have been checked (checkCartesianRequest): the target count is bounded there.
/// `deadline` on the steady clock; `planning_time` (s) only words the time-out.
CartesianPath computeCartesianPath(IkSolver& ik, const MotionValidator& motion, const Config& start,
                                   const std::vector<Eigen::Vector3d>& waypoints, const CartesianOptions& co,
                                   double dense_resolution, double deadline, double planning_time);

}  // namespace agsim_planning
#endif
