#include "agsim_planning/request_limits.h"

#include "agsim_planning/planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace agsim_planning
{
std::string fmtBound(double v)
{
  std::ostringstream ss;
  ss.precision(4);
  ss << v;
  return ss.str();
}

double sampleCount(double bound, double resolution)
{
  if (!(resolution > 0.0) || !std::isfinite(bound) || !std::isfinite(resolution))
    return std::numeric_limits<double>::infinity();
  return std::max(1.0, std::ceil(bound / resolution));
}

std::string checkPlanOptions(const PlanOptions& o)
{
  if (!std::isfinite(o.planning_time) || o.planning_time <= 0.0)
    return "allowed_planning_time must be finite and > 0 (got " + fmtBound(o.planning_time) + ")";
  if (o.planning_time > limits::kMaxPlanningTime)
    return "allowed_planning_time must be at most " + fmtBound(limits::kMaxPlanningTime) + " s (got " +
           fmtBound(o.planning_time) + ")";
  if (!(o.velocity_scaling > 0.0 && o.velocity_scaling <= 1.0))
    return "max_velocity_scaling_factor must be in (0, 1] (got " + fmtBound(o.velocity_scaling) + ")";
  if (!(o.acceleration_scaling > 0.0 && o.acceleration_scaling <= 1.0))
    return "max_acceleration_scaling_factor must be in (0, 1] (got " + fmtBound(o.acceleration_scaling) + ")";
  return checkPlannerName(o.planner);
}

std::string checkResolution(double r)
{
  if (r == 0.0)
    return std::string();
  if (!std::isfinite(r) || r < limits::kMinResolution || r > limits::kMaxResolution)
    return "resolution must be 0 (the scene's default) or within [" + fmtBound(limits::kMinResolution) + ", " +
           fmtBound(limits::kMaxResolution) + "] m (got " + fmtBound(r) + ")";
  return std::string();
}

std::string checkPoint(const Eigen::Vector3d& p, const std::string& field)
{
  std::ostringstream ss;
  ss.precision(4);
  if (!p.allFinite())
    ss << field << " is not finite (" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  else if (p.cwiseAbs().maxCoeff() > limits::kMaxCoordinate)
    ss << field << " must be within " << limits::kMaxCoordinate << " m per coordinate (got (" << p.x() << ", "
       << p.y() << ", " << p.z() << "))";
  return ss.str();
}

std::string checkCartesianRequest(const Eigen::Vector3d& start_ee, const std::vector<Eigen::Vector3d>& waypoints,
                                  const CartesianOptions& co)
{
  if (waypoints.empty())
    return "waypoints is empty";
  if (waypoints.size() > limits::kMaxWaypoints)
    return "waypoints: " + std::to_string(waypoints.size()) + " waypoints, at most " +
           std::to_string(limits::kMaxWaypoints);
  for (std::size_t i = 0; i < waypoints.size(); ++i)
  {
    std::string e = checkPoint(waypoints[i], "waypoints[" + std::to_string(i) + "]");
    if (!e.empty())
      return e;
  }
  if (!std::isfinite(co.eef_step) || co.eef_step < limits::kMinEefStep || co.eef_step > limits::kMaxEefStep)
    return "eef_step must be 0 (0.01 m) or within [" + fmtBound(limits::kMinEefStep) + ", " +
           fmtBound(limits::kMaxEefStep) + "] m (got " + fmtBound(co.eef_step) + ")";
  if (!(co.jump_threshold >= 0.0 && std::isfinite(co.jump_threshold)))
    return "jump_threshold must be finite and >= 0 (got " + fmtBound(co.jump_threshold) + ")";
  double targets = 0.0;
  Eigen::Vector3d prev = start_ee;
  for (const auto& w : waypoints)
  {
    targets += std::ceil((w - prev).norm() / co.eef_step);
    prev = w;
  }
  if (targets > static_cast<double>(limits::kMaxCartesianTargets))
    return "waypoints / eef_step: the path needs " + fmtBound(targets) + " targets at eef_step " +
           fmtBound(co.eef_step) + " m, at most " + std::to_string(limits::kMaxCartesianTargets) +
           " (use a larger eef_step)";
  return std::string();
}

}  // namespace agsim_planning
