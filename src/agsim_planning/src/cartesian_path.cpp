#include "agsim_planning/cartesian_path.h"

#include "common.h"

#include <algorithm>
#include <cmath>

namespace agsim_planning
{
using detail::contactText;
using detail::fmt;
using detail::fmtd;
using detail::now;

CartesianPath computeCartesianPath(IkSolver& ik, const MotionValidator& motion, const Config& start,
                                   const std::vector<Eigen::Vector3d>& waypoints, const CartesianOptions& co,
                                   double dense_resolution, double deadline, double planning_time)
{
  const RobotModel& model = motion.validity().model();
  CollisionChecker& checker = motion.validity().checker();
  CartesianPath out;
  const KDL::Rotation orientation = model.eeFrame(start).M;
  // interpolated targets from the start position through every waypoint
  std::vector<Eigen::Vector3d> targets;
  Eigen::Vector3d prev = model.eePosition(start);
  double total = 0.0;
  for (const auto& w : waypoints)
  {
    double len = (w - prev).norm();
    // bounded by checkCartesianRequest (<= limits::kMaxCartesianTargets in all)
    const std::size_t steps = static_cast<std::size_t>(std::ceil(len / co.eef_step));
    for (std::size_t k = 1; k <= steps; ++k)
      targets.push_back(prev + (w - prev) * (static_cast<double>(k) / steps));
    total += len;
    prev = w;
  }
  std::vector<Config> path = { start };
  std::vector<double> achieved_len = { 0.0 };
  std::string stop;
  Eigen::Vector3d last_p = model.eePosition(start);
  for (std::size_t k = 0; k < targets.size(); ++k)
  {
    if (now() > deadline)
    {
      stop = "planning time of " + fmtd(planning_time) + " s used up";
      break;
    }
    KDL::Frame target(orientation, KDL::Vector(targets[k].x(), targets[k].y(), targets[k].z()));
    Config seed = gantryFirstSeed(model, path.back(), targets[k]);
    Config q;
    double err = 0.0;
    if (!ik.solve(target, false, seed, q, &err) && !ik.solve(target, false, path.back(), q, &err))
    {
      stop = "no IK solution keeping the start orientation at " + fmt(targets[k]);
      break;
    }
    double maxstep = 0.0;
    for (std::size_t j = 0; j < q.size(); ++j)
      maxstep = std::max(maxstep, std::fabs(q[j] - path.back()[j]));
    if (maxstep > co.max_joint_step)
    {
      stop = "joint-space jump of " + fmtd(maxstep) + " at " + fmt(targets[k]);
      break;
    }
    Contact c;
    if (checker.inCollision(q, &c))
    {
      stop = "collision at " + fmt(targets[k]) + ": " + contactText(c);
      break;
    }
    if (!motion.checkMotion(path.back(), q, dense_resolution))
    {
      stop = "collision between targets near " + fmt(targets[k]);
      break;
    }
    path.push_back(q);
    achieved_len.push_back(achieved_len.back() + (targets[k] - last_p).norm());
    last_p = targets[k];
  }
  // MoveIt's relative jump threshold: truncate at the first step longer than threshold x mean step
  if (co.jump_threshold > 0.0 && path.size() > 2)
  {
    double mean = 0.0;
    for (std::size_t i = 1; i < path.size(); ++i)
      mean += RobotModel::distance(path[i - 1], path[i]);
    mean /= static_cast<double>(path.size() - 1);
    for (std::size_t i = 1; i < path.size(); ++i)
      if (RobotModel::distance(path[i - 1], path[i]) > co.jump_threshold * mean)
      {
        path.resize(i);
        achieved_len.resize(i);
        stop = "joint-space jump above jump_threshold at step " + std::to_string(i);
        break;
      }
  }
  out.fraction = total > 0.0 ? achieved_len.back() / total : 1.0;
  out.path = std::move(path);
  out.length = total;
  out.targets = targets.size();
  out.stop = stop;
  return out;
}

}  // namespace agsim_planning
