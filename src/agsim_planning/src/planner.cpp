#include "agsim_planning/planner.h"

#include "agsim_planning/request_limits.h"

#include "common.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace agsim_planning
{
using detail::contactText;
using detail::fmtd;
using detail::now;

Planner::Planner(std::shared_ptr<const RobotModel> model, std::shared_ptr<CollisionChecker> checker)
  : model_(std::move(model))
  , checker_(std::move(checker))
  , context_(std::make_shared<PlanningContext>(model_, checker_))
  , ik_(std::make_shared<IkSolver>(model_, checker_))
{
}

IkResult Planner::solvePositionIk(const Eigen::Vector3d& position, const Config& seed, double timeout,
                                  std::mt19937& rng)
{
  return ik_->solvePosition(position, seed, timeout, rng);
}

// ------------------------------------------------------------------------------------- dense checks
bool Planner::checkPathDense(const std::vector<Config>& path, std::string* why, double resolution)
{
  DenseCheck d = denseCheck(path, resolution, now() + limits::kMaxCheckTime);
  if (!d.valid() && why)
    *why = d.message;
  return d.valid();
}

DenseCheck Planner::denseCheck(const std::vector<Config>& path, double resolution, double deadline)
{
  return agsim_planning::denseCheck(context_->validity(), path, resolution > 0.0 ? resolution : denseResolution(),
                                    deadline);
}

DenseCheck Planner::checkTrajectory(const std::vector<std::string>& joint_names, const std::vector<Config>& points,
                                    double resolution, double timeout)
{
  return agsim_planning::checkTrajectory(context_->validity(), joint_names, points, resolution, denseResolution(),
                                         timeout);
}

// ----------------------------------------------------------------------------------------- requests
std::string Planner::validateCommon(const Config& start, const PlanOptions& o)
{
  std::string e = checkPlanOptions(o);
  if (!e.empty())
    return e;
  e = model_->checkConfig(start, "start_state");
  if (!e.empty())
    return e;
  Contact c;
  if (checker_->inCollision(start, &c))
    return "start_state is in collision: " + contactText(c);
  return std::string();
}

void Planner::finish(PlanResult& r, const PlanOptions& o, double t0)
{
  TimingOptions to;
  to.velocity_scaling = o.velocity_scaling;
  to.acceleration_scaling = o.acceleration_scaling;
  r.trajectory = timeParameterize(r.path, model_->limits(), to);
  r.joint_path_length = 0.0;
  for (std::size_t i = 1; i < r.path.size(); ++i)
    r.joint_path_length += RobotModel::distance(r.path[i - 1], r.path[i]);
  r.ee_path.clear();
  r.ee_path_length = 0.0;
  const auto& P = r.trajectory.position;
  for (std::size_t i = 0; i < P.size(); ++i)
  {
    if (i > 0)
    {
      // sub-sample each trajectory segment so that the end effector moves at most ~5 mm per sample
      int sub = std::max(1, static_cast<int>(std::ceil(model_->motionBound(P[i - 1], P[i]) / 0.005)));
      Eigen::Vector3d prev = r.ee_path.back();
      Config q(P[i].size());
      for (int k = 1; k <= sub; ++k)
      {
        double t = static_cast<double>(k) / sub;
        for (std::size_t j = 0; j < q.size(); ++j)
          q[j] = P[i - 1][j] + t * (P[i][j] - P[i - 1][j]);
        Eigen::Vector3d p = model_->eePosition(q);
        r.ee_path_length += (p - prev).norm();
        prev = p;
      }
    }
    r.ee_path.push_back(model_->eePosition(P[i]));
  }
  r.planning_time = now() - t0;
}

PlanResult Planner::planToJointGoal(const Config& start, const Config& goal, const PlanOptions& o)
{
  const double t0 = now();
  PlanResult r;
  r.message = validateCommon(start, o);
  if (r.message.empty())
    r.message = model_->checkConfig(goal, "goal");
  Contact c;
  if (r.message.empty() && checker_->inCollision(goal, &c))
    r.message = "goal configuration is in collision: " + contactText(c);
  if (!r.message.empty())
  {
    r.planning_time = now() - t0;
    return r;
  }
  r.goal = goal;
  if (context_->solve(start, goal, o, t0 + o.planning_time, r.path, r.message))
  {
    finish(r, o, t0);
    r.success = true;
    r.fraction = 1.0;
    r.message = "planned with " + o.planner + ": " + std::to_string(r.path.size()) + " waypoints, " +
                fmtd(r.trajectory.duration()) + " s trajectory";
  }
  r.planning_time = now() - t0;
  return r;
}

PlanResult Planner::planToPosition(const Config& start, const Eigen::Vector3d& position, const PlanOptions& o)
{
  const double t0 = now();
  PlanResult r;
  r.message = validateCommon(start, o);
  if (r.message.empty())
    r.message = checkPoint(position, "goal_position");
  if (!r.message.empty())
  {
    r.planning_time = now() - t0;
    return r;
  }
  std::mt19937 rng(o.seed != 0 ? o.seed : std::random_device{}());
  IkResult ik = ik_->solvePosition(position, start, std::max(0.0, t0 + o.planning_time - now()), rng);
  r.ik_attempts = ik.attempts;
  if (!ik.success)
  {
    r.message = ik.message;
    r.planning_time = now() - t0;
    return r;
  }
  r.goal = ik.q;
  r.goal_position_error = ik.error;
  if (context_->solve(start, ik.q, o, t0 + o.planning_time, r.path, r.message))
  {
    finish(r, o, t0);
    r.success = true;
    r.fraction = 1.0;
    r.message = "planned with " + o.planner + " to IK goal (error " + fmtd(ik.error * 1000.0) + " mm, " +
                std::to_string(ik.attempts) + " IK attempts): " + std::to_string(r.path.size()) + " waypoints, " +
                fmtd(r.trajectory.duration()) + " s trajectory";
  }
  r.planning_time = now() - t0;
  return r;
}

PlanResult Planner::planCartesianPath(const Config& start, const std::vector<Eigen::Vector3d>& waypoints,
                                      const CartesianOptions& co, const PlanOptions& o)
{
  const double t0 = now();
  PlanResult r;
  r.message = validateCommon(start, o);  // the planner name too: an unknown one is refused, not ignored
  if (r.message.empty())
    r.message = checkCartesianRequest(model_->eePosition(start), waypoints, co);
  if (!r.message.empty())
  {
    r.planning_time = now() - t0;
    return r;
  }
  CartesianPath cp = computeCartesianPath(*ik_, context_->motionValidator(), start, waypoints, co, denseResolution(),
                                          t0 + o.planning_time, o.planning_time);
  r.fraction = cp.fraction;
  r.path = cp.path;
  r.goal = cp.path.back();
  finish(r, o, t0);
  r.success = cp.path.size() > 1 || cp.length == 0.0;
  std::ostringstream ss;
  ss << "Cartesian path: fraction " << fmtd(r.fraction, 4) << " of " << fmtd(cp.length) << " m through "
     << waypoints.size() << " waypoints (" << cp.targets << " targets)";
  if (!cp.stop.empty())
    ss << "; stopped: " << cp.stop;
  r.message = ss.str();
  if (!r.success)
    r.message =
        "Cartesian path failed at the first step: " + (cp.stop.empty() ? std::string("no target reached") : cp.stop);
  r.planning_time = now() - t0;
  return r;
}

}  // namespace agsim_planning
