// Bounds on every planning request, checked by the ROS-free core before any work starts (the node is a
// thin adapter). Each refusal is a message naming the field and the bound. The same figures are
// documented next to the service definitions (agsim_msgs/srv/*.srv). With them no single request can
// make the planner node allocate more than kMemoryBoundBytes or run a check longer than kMaxCheckTime.
#ifndef AGSIM_PLANNING_REQUEST_LIMITS_H
#define AGSIM_PLANNING_REQUEST_LIMITS_H

#include "agsim_motion/collision_checker.h"

#include <Eigen/Core>

#include <cstddef>
#include <string>
#include <vector>

namespace agsim_planning
{
struct PlanOptions;
struct CartesianOptions;

namespace limits
{
constexpr double kMaxPlanningTime = 600.0;         // s, allowed_planning_time (0 -> node default)
constexpr double kMinResolution = 1e-4;            // m, check_trajectory resolution (0 -> scene default)
constexpr double kMaxResolution = 1.0;             // m
// obstacles: the collision world's bounds (agsim_motion/collision_checker.h)
using agsim_motion::limits::kMaxObstacleDistance;
using agsim_motion::limits::kMaxObstacles;
using agsim_motion::limits::kMaxObstacleSize;
using agsim_motion::limits::kMinObstacleSize;
constexpr double kMinEefStep = 1e-4;               // m, plan_cartesian_path eef_step (0 -> 0.01)
constexpr double kMaxEefStep = 10.0;               // m
constexpr std::size_t kMaxWaypoints = 10000;       // plan_cartesian_path waypoints
constexpr std::size_t kMaxCartesianTargets = 100000;  // path length / eef_step
constexpr std::size_t kMaxTrajectoryPoints = 100000;  // check_trajectory trajectory.points
constexpr double kMaxDenseSamples = 2e6;           // robot states one dense check may test
constexpr double kMaxCheckTime = 30.0;             // s (wall clock) of one dense check
constexpr double kMaxCoordinate = 1000.0;          // m, |goal position|, |waypoint|
constexpr std::size_t kMemoryBoundBytes = std::size_t(1) << 30;  // 1 GiB: peak the worst accepted request needs
}  // namespace limits

/// Empty if the options are within the bounds (time, scaling factors, planner name), else the reason.
std::string checkPlanOptions(const PlanOptions& o);
/// check_trajectory's resolution: 0 (scene default) or within [kMinResolution, kMaxResolution].
std::string checkResolution(double resolution);
/// set_obstacles: count, names, sizes (kMinObstacleSize .. kMaxObstacleSize), finite poses.
using agsim_motion::checkObstacles;
using agsim_motion::ShapeType;
using agsim_motion::WorldObstacle;
/// plan_cartesian_path: waypoint count and coordinates, eef_step, jump_threshold, and the number of
/// interpolated targets from the start end-effector position (<= kMaxCartesianTargets).
std::string checkCartesianRequest(const Eigen::Vector3d& start_ee, const std::vector<Eigen::Vector3d>& waypoints,
                                  const CartesianOptions& co);
/// A point (goal position) with finite coordinates within kMaxCoordinate.
std::string checkPoint(const Eigen::Vector3d& p, const std::string& field);
/// Number of samples ceil(bound / resolution) without integer overflow: +inf if not finite.
double sampleCount(double bound, double resolution);
/// "field = value" formatting shared by the refusals.
std::string fmtBound(double v);

}  // namespace agsim_planning
#endif
