#include "agsim_planning/planner.h"

#include "agsim_planning/request_limits.h"

#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jntarray.hpp>

#include <ompl/base/MotionValidator.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>

#include <Eigen/Dense>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace agsim_planning
{
namespace
{
double now()
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string fmt(const Eigen::Vector3d& p)
{
  std::ostringstream ss;
  ss.precision(4);
  ss << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  return ss.str();
}

std::string fmtd(double v, int prec = 3)
{
  std::ostringstream ss;
  ss.precision(prec);
  ss << v;
  return ss.str();
}

Config toConfig(const ob::State* s, std::size_t n)
{
  const auto* rv = s->as<ob::RealVectorStateSpace::StateType>();
  return Config(rv->values, rv->values + n);
}

std::string contactText(const Contact& c)
{
  return c.first + " - " + c.second + " (depth " + fmtd(c.depth * 1000.0, 3) + " mm)";
}

// Uniform/Gaussian sampler with its own generator, so a request's seed makes sampling repeatable
// (OMPL's global seed can be set only once per process).
class SeededSampler : public ob::StateSampler
{
public:
  SeededSampler(const ob::StateSpace* space, unsigned seed) : ob::StateSampler(space), gen_(seed)
  {
    const auto* rv = space->as<ob::RealVectorStateSpace>();
    lo_ = rv->getBounds().low;
    hi_ = rv->getBounds().high;
  }
  void sampleUniform(ob::State* state) override
  {
    auto* v = state->as<ob::RealVectorStateSpace::StateType>()->values;
    for (std::size_t i = 0; i < lo_.size(); ++i)
      v[i] = std::uniform_real_distribution<double>(lo_[i], hi_[i])(gen_);
  }
  void sampleUniformNear(ob::State* state, const ob::State* near, double distance) override
  {
    auto* v = state->as<ob::RealVectorStateSpace::StateType>()->values;
    const auto* c = near->as<ob::RealVectorStateSpace::StateType>()->values;
    for (std::size_t i = 0; i < lo_.size(); ++i)
      v[i] = std::uniform_real_distribution<double>(std::max(lo_[i], c[i] - distance),
                                                    std::min(hi_[i], c[i] + distance))(gen_);
  }
  void sampleGaussian(ob::State* state, const ob::State* mean, double stdDev) override
  {
    auto* v = state->as<ob::RealVectorStateSpace::StateType>()->values;
    const auto* c = mean->as<ob::RealVectorStateSpace::StateType>()->values;
    for (std::size_t i = 0; i < lo_.size(); ++i)
      v[i] = std::min(hi_[i], std::max(lo_[i], std::normal_distribution<double>(c[i], stdDev)(gen_)));
  }

private:
  std::mt19937 gen_;
  std::vector<double> lo_, hi_;
};

// Motion check with a Cartesian bound: samples so that no robot point moves more than the planning
// resolution between two checked states.
class BoundedMotionValidator : public ob::MotionValidator
{
public:
  BoundedMotionValidator(ob::SpaceInformation* si, Planner* planner) : ob::MotionValidator(si), planner_(planner) {}
  bool checkMotion(const ob::State* s1, const ob::State* s2) const override
  {
    const std::size_t n = si_->getStateDimension();
    if (!si_->isValid(s2))
    {
      ++invalid_;
      return false;
    }
    bool ok = planner_->motionValid(toConfig(s1, n), toConfig(s2, n), planner_->planResolution());
    ok ? ++valid_ : ++invalid_;
    return ok;
  }
  bool checkMotion(const ob::State* s1, const ob::State* s2, std::pair<ob::State*, double>& last) const override
  {
    const std::size_t n = si_->getStateDimension();
    Config a = toConfig(s1, n), b = toConfig(s2, n);
    const RobotModel& m = *planner_->model();
    const double count = sampleCount(m.motionBound(a, b), planner_->planResolution());
    if (!(count <= limits::kMaxDenseSamples))
    {
      ++invalid_;  // cannot be checked: not valid
      return false;
    }
    const std::size_t steps = static_cast<std::size_t>(count);
    Config c(n);
    for (std::size_t k = 1; k <= steps; ++k)
    {
      double t = static_cast<double>(k) / steps;
      for (std::size_t i = 0; i < n; ++i)
        c[i] = a[i] + t * (b[i] - a[i]);
      if (!planner_->stateValid(c))
      {
        double tl = static_cast<double>(k - 1) / static_cast<double>(steps);
        if (last.first)
          si_->getStateSpace()->interpolate(s1, s2, tl, last.first);
        last.second = tl;
        ++invalid_;
        return false;
      }
    }
    ++valid_;
    return true;
  }

private:
  Planner* planner_;
};

std::atomic<unsigned> g_seed_counter{ 1 };

struct OmplLogLevel
{
  OmplLogLevel() { ompl::msg::setLogLevel(ompl::msg::LOG_ERROR); }
};
const OmplLogLevel g_ompl_log_level;
}  // namespace

Planner::Planner(std::shared_ptr<const RobotModel> model, std::shared_ptr<CollisionChecker> checker)
  : model_(std::move(model)), checker_(std::move(checker))
{
  // LMA weights: position only (rotation weights 0) or the full pose
  Eigen::Matrix<double, 6, 1> pos, full;
  pos << 1.0, 1.0, 1.0, 0.0, 0.0, 0.0;
  full << 1.0, 1.0, 1.0, 1.0, 1.0, 1.0;
  ik_position_ = std::make_shared<KDL::ChainIkSolverPos_LMA>(model_->chain(), pos, 1e-6, 300);
  ik_pose_ = std::make_shared<KDL::ChainIkSolverPos_LMA>(model_->chain(), full, 1e-6, 300);
}

const std::vector<std::string>& Planner::plannerNames()
{
  static const std::vector<std::string> names = { "RRTConnect", "RRT", "RRTstar", "PRM" };
  return names;
}

bool Planner::stateValid(const Config& q, Contact* c)
{
  for (std::size_t i = 0; i < q.size(); ++i)
    if (!(q[i] >= model_->limits()[i].lower - 1e-9 && q[i] <= model_->limits()[i].upper + 1e-9))
      return false;
  return !checker_->inCollision(q, c);
}

bool Planner::motionValid(const Config& a, const Config& b, double resolution)
{
  const double count = sampleCount(model_->motionBound(a, b), resolution);
  if (!(count <= limits::kMaxDenseSamples))
    return false;  // too many samples to check: never reported as valid
  const std::size_t steps = static_cast<std::size_t>(count);
  Config c(a.size());
  // check the interior in a bisection-like order (coarse first) so that collisions are found early
  std::vector<char> done(steps + 1, 0);
  for (std::size_t stride = std::size_t(1) << 22; stride >= 1; stride >>= 1)
  {
    if (stride > steps)
      continue;
    for (std::size_t k = stride; k <= steps; k += stride)
    {
      if (done[k])
        continue;
      done[k] = 1;
      double t = static_cast<double>(k) / steps;
      for (std::size_t i = 0; i < a.size(); ++i)
        c[i] = a[i] + t * (b[i] - a[i]);
      if (!stateValid(c))
        return false;
    }
  }
  return true;
}

double Planner::denseResolution() const
{
  double r = 0.5 * checker_->minObstacleExtent();
  if (!std::isfinite(r))
    r = 0.5 * plan_resolution_;
  return std::min(r, 0.5 * plan_resolution_);
}

bool Planner::checkPathDense(const std::vector<Config>& path, std::string* why, double resolution)
{
  DenseCheck d = denseCheck(path, resolution, now() + limits::kMaxCheckTime);
  if (!d.valid() && why)
    *why = d.message;
  return d.valid();
}

DenseCheck Planner::denseCheck(const std::vector<Config>& path, double resolution, double deadline)
{
  DenseCheck d;
  d.resolution = resolution > 0.0 ? resolution : denseResolution();
  if (path.empty())
  {
    d.status = CheckStatus::Invalid;
    d.message = "trajectory has no points: nothing to check";
    return d;
  }
  // count the samples first (in double: no overflow), refuse before any work when over the bound
  std::vector<double> steps(path.size(), 0.0);
  for (std::size_t i = 1; i < path.size(); ++i)
  {
    steps[i] = sampleCount(model_->motionBound(path[i - 1], path[i]), d.resolution);
    d.samples += steps[i];
  }
  d.samples += 1.0;
  if (!(d.samples <= limits::kMaxDenseSamples))
  {
    d.message = "not checked: the dense check at " + fmtd(d.resolution, 4) + " m needs " + fmtd(d.samples, 4) +
                " samples, over the bound of " + fmtd(limits::kMaxDenseSamples, 4) + " (use a coarser resolution)";
    return d;
  }
  Contact c;
  std::size_t done = 0;
  for (std::size_t i = 0; i < path.size(); ++i)
  {
    if (!stateValid(path[i], &c))
    {
      d.status = CheckStatus::Invalid;
      d.message = "waypoint " + std::to_string(i) + " invalid" + (c.first.empty() ? " (limits)" : ": " + contactText(c));
      return d;
    }
    if (i == 0)
      continue;
    const Config& a = path[i - 1];
    const Config& b = path[i];
    const std::size_t n = static_cast<std::size_t>(steps[i]);
    Config q(a.size());
    for (std::size_t k = 1; k < n; ++k)
    {
      if ((++done & 255u) == 0 && now() > deadline)
      {
        d.status = CheckStatus::NotChecked;
        d.message = "not checked: the time limit ran out at segment " + std::to_string(i - 1) + "-" +
                    std::to_string(i) + " of " + std::to_string(path.size() - 1) + " (" + fmtd(d.samples, 4) +
                    " samples at " + fmtd(d.resolution, 4) + " m)";
        return d;
      }
      double t = static_cast<double>(k) / static_cast<double>(n);
      for (std::size_t j = 0; j < a.size(); ++j)
        q[j] = a[j] + t * (b[j] - a[j]);
      c = Contact();
      if (!stateValid(q, &c))
      {
        d.status = CheckStatus::Invalid;
        d.message = "segment " + std::to_string(i - 1) + "-" + std::to_string(i) + " at t=" + fmtd(t) + ": " +
                    (c.first.empty() ? std::string("joint limits") : contactText(c));
        return d;
      }
    }
  }
  d.status = CheckStatus::Valid;
  d.message = "collision-free at " + fmtd(d.resolution, 4) + " m (" + fmtd(d.samples, 4) + " samples)";
  return d;
}

DenseCheck Planner::checkTrajectory(const std::vector<std::string>& joint_names, const std::vector<Config>& points,
                                    double resolution, double timeout)
{
  const double t0 = now();
  DenseCheck d;
  d.resolution = resolution > 0.0 ? resolution : denseResolution();
  d.status = CheckStatus::Invalid;
  if (points.empty())
  {
    d.message = "trajectory.points is empty: nothing to check";
    return d;
  }
  if (points.size() > limits::kMaxTrajectoryPoints)
  {
    d.message = "trajectory.points: " + std::to_string(points.size()) + " points, at most " +
                std::to_string(limits::kMaxTrajectoryPoints);
    return d;
  }
  d.message = checkResolution(resolution);
  if (!d.message.empty())
    return d;
  if (joint_names.empty())
  {
    d.message = "trajectory.joint_names is empty";
    return d;
  }
  std::vector<Config> path(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
  {
    const std::string w = "trajectory.points[" + std::to_string(i) + "]";
    d.message = model_->configFromNames(joint_names, points[i], w, path[i]);
    if (d.message.empty())
      d.message = model_->checkConfig(path[i], w);
    if (!d.message.empty())
      return d;
  }
  return denseCheck(path, d.resolution, t0 + std::min(timeout, limits::kMaxCheckTime));
}

// ---------------------------------------------------------------------------------------------- IK
bool Planner::ikLma(const KDL::Frame& target, bool position_only, const Config& seed, Config& out, double* err)
{
  const std::size_t n = model_->dof();
  KDL::ChainIkSolverPos_LMA& solver = *(position_only ? ik_position_ : ik_pose_);
  const auto& lim = model_->limits();
  Config q = seed;
  for (int round = 0; round < 4; ++round)
  {
    KDL::JntArray qi(n), qo(n);
    for (std::size_t i = 0; i < n; ++i)
      qi(i) = q[i];
    solver.CartToJnt(qi, target, qo);
    bool clamped = false;
    for (std::size_t i = 0; i < n; ++i)
    {
      double v = qo(i);
      if (!std::isfinite(v))
        return false;
      if (!lim[i].prismatic)
      {
        while (v > lim[i].upper && v - 2.0 * M_PI >= lim[i].lower - 1e-9)
          v -= 2.0 * M_PI;
        while (v < lim[i].lower && v + 2.0 * M_PI <= lim[i].upper + 1e-9)
          v += 2.0 * M_PI;
      }
      if (v > lim[i].upper || v < lim[i].lower)
      {
        if (std::fabs(v - std::min(lim[i].upper, std::max(lim[i].lower, v))) > 1e-7)
          clamped = true;
        v = std::min(lim[i].upper, std::max(lim[i].lower, v));
      }
      q[i] = v;
    }
    KDL::Frame f = model_->eeFrame(q);
    double perr = (f.p - target.p).Norm();
    double rerr = position_only ? 0.0 : KDL::diff(f.M, target.M).Norm();
    *err = perr;
    if (!clamped && perr <= ik_tolerance_ && rerr <= 1e-3)
    {
      out = q;
      return true;
    }
    if (!clamped)
      return false;  // converged elsewhere (or not at all) inside the limits
  }
  return false;
}

namespace
{
// move the prismatic (gantry) joints so that they cover the end-effector offset (least squares over
// the prismatic Jacobian columns), inside their limits: a seed from which the arm barely has to move
Config gantryFirstSeed(const RobotModel& m, const Config& q, const Eigen::Vector3d& target)
{
  const std::size_t n = m.dof();
  KDL::ChainJntToJacSolver jac_solver(m.chain());
  KDL::JntArray qa(n);
  for (std::size_t i = 0; i < n; ++i)
    qa(i) = q[i];
  KDL::Jacobian J(n);
  jac_solver.JntToJac(qa, J);
  std::vector<int> pris;
  for (std::size_t i = 0; i < n; ++i)
    if (m.limits()[i].prismatic)
      pris.push_back(static_cast<int>(i));
  Config out = q;
  if (pris.empty())
    return out;
  Eigen::MatrixXd Jp(3, pris.size());
  for (std::size_t k = 0; k < pris.size(); ++k)
    Jp.col(k) = J.data.block<3, 1>(0, pris[k]);
  Eigen::Vector3d e = target - m.eePosition(q);
  Eigen::VectorXd d = Jp.completeOrthogonalDecomposition().solve(e);
  for (std::size_t k = 0; k < pris.size(); ++k)
  {
    const auto& l = m.limits()[pris[k]];
    out[pris[k]] = std::min(l.upper, std::max(l.lower, q[pris[k]] + d[k]));
  }
  return out;
}
}  // namespace

IkResult Planner::solvePositionIk(const Eigen::Vector3d& position, const Config& seed, double timeout,
                                  std::mt19937& rng)
{
  IkResult r;
  const double deadline = now() + timeout;
  const std::size_t n = model_->dof();
  KDL::Frame target(KDL::Vector(position.x(), position.y(), position.z()));
  double best = std::numeric_limits<double>::infinity();
  int in_collision = 0;
  Contact last_contact;
  for (int attempt = 0; attempt < ik_max_attempts_; ++attempt)
  {
    if (attempt > 0 && now() > deadline)
      break;
    Config s(n);
    if (attempt == 0)
      s = seed;
    else
      for (std::size_t i = 0; i < n; ++i)
        s[i] = std::uniform_real_distribution<double>(model_->limits()[i].lower, model_->limits()[i].upper)(rng);
    // alternate: plain seed, then the gantry-first variant of it
    Config s2 = gantryFirstSeed(*model_, s, position);
    for (const Config* sp : { &s2, &s })
    {
      ++r.attempts;
      Config q;
      double err = std::numeric_limits<double>::infinity();
      bool ok = ikLma(target, true, *sp, q, &err);
      best = std::min(best, err);
      if (!ok)
        continue;
      Contact c;
      if (checker_->inCollision(q, &c))
      {
        ++in_collision;
        last_contact = c;
        continue;
      }
      r.success = true;
      r.q = q;
      r.error = err;
      return r;
    }
  }
  r.error = best;
  std::ostringstream ss;
  ss << "no collision-free IK solution for end-effector position " << fmt(position) << " within the joint limits after "
     << r.attempts << " attempts";
  if (in_collision > 0)
    ss << " (" << in_collision << " solutions were in collision, last " << contactText(last_contact) << ")";
  else
    ss << " (unreachable: closest end-effector position " << fmtd(best, 3) << " m away)";
  r.message = ss.str();
  return r;
}

// ------------------------------------------------------------------------------------ joint planning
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

bool Planner::planJoint(const Config& start, const Config& goal, const PlanOptions& o, double deadline,
                        PlanResult& result)
{
  const std::size_t n = model_->dof();
  if (RobotModel::distance(start, goal) < 1e-9)
  {
    result.path = { start };
    return true;
  }
  auto space = std::make_shared<ob::RealVectorStateSpace>(static_cast<unsigned>(n));
  ob::RealVectorBounds bounds(static_cast<unsigned>(n));
  for (std::size_t i = 0; i < n; ++i)
  {
    bounds.setLow(i, model_->limits()[i].lower);
    bounds.setHigh(i, model_->limits()[i].upper);
  }
  space->setBounds(bounds);
  std::string last_why;
  for (int round = 0; round < 5; ++round)
  {
    double remaining = deadline - now();
    if (remaining <= 0.0)
      break;
    unsigned seed = o.seed != 0 ? o.seed * 7919u + static_cast<unsigned>(round)
                                : static_cast<unsigned>(std::random_device{}()) ^ g_seed_counter++;
    space->setStateSamplerAllocator(
        [seed](const ob::StateSpace* s) { return std::make_shared<SeededSampler>(s, seed); });
    auto si = std::make_shared<ob::SpaceInformation>(space);
    si->setStateValidityChecker([this, n](const ob::State* s) { return stateValid(toConfig(s, n)); });
    si->setMotionValidator(std::make_shared<BoundedMotionValidator>(si.get(), this));
    si->setup();
    auto pdef = std::make_shared<ob::ProblemDefinition>(si);
    ob::ScopedState<> st(space), gl(space);
    for (std::size_t i = 0; i < n; ++i)
    {
      st[i] = start[i];
      gl[i] = goal[i];
    }
    pdef->setStartAndGoalStates(st, gl);
    ob::PlannerPtr planner;
    if (o.planner == "RRTConnect")
      planner = std::make_shared<og::RRTConnect>(si);
    else if (o.planner == "RRT")
      planner = std::make_shared<og::RRT>(si);
    else if (o.planner == "RRTstar")
      planner = std::make_shared<og::RRTstar>(si);
    else
    {
      planner = std::make_shared<og::PRM>(si);
      // stop at the first solution (the default objective would make PRM use all the time)
      auto obj = std::make_shared<ob::PathLengthOptimizationObjective>(si);
      obj->setCostThreshold(ob::Cost(std::numeric_limits<double>::infinity()));
      pdef->setOptimizationObjective(obj);
    }
    planner->setProblemDefinition(pdef);
    planner->setup();
    ob::PlannerStatus status = planner->solve(ob::timedPlannerTerminationCondition(remaining));
    if (status != ob::PlannerStatus::EXACT_SOLUTION || !pdef->hasExactSolution())
    {
      last_why = "no path found by " + o.planner + " within " + fmtd(o.planning_time) + " s";
      break;
    }
    auto* path = pdef->getSolutionPath()->as<og::PathGeometric>();
    auto extract = [n](const og::PathGeometric& p) {
      std::vector<Config> v;
      for (std::size_t i = 0; i < p.getStateCount(); ++i)
        v.push_back(toConfig(p.getState(i), n));
      return v;
    };
    std::vector<Config> raw = extract(*path);
    std::vector<Config> simplified;
    if (o.simplify)
    {
      og::PathSimplifier ps(si);
      double budget = std::min(deadline - now(), 0.25 * o.planning_time);
      if (budget > 0.0)
      {
        og::PathGeometric copy(*path);
        ps.simplify(copy, ob::timedPlannerTerminationCondition(budget), false);
        simplified = extract(copy);
      }
    }
    for (std::vector<Config>* cand : { &simplified, &raw })
    {
      if (cand->empty())
        continue;
      cand->front() = start;
      cand->back() = goal;
      DenseCheck d = denseCheck(*cand, 0.0, deadline + 1.0);  // the re-check may overrun the plan time by 1 s at most
      if (d.valid())
      {
        result.path = *cand;
        return true;
      }
      last_why = "planned path failed the dense re-check: " + d.message;
      if (d.status == CheckStatus::NotChecked)
        break;
    }
  }
  if (last_why.empty())
    last_why = "no path found by " + o.planner + " within " + fmtd(o.planning_time) + " s";
  result.message = last_why;
  return false;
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
  if (planJoint(start, goal, o, t0 + o.planning_time, r))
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
  IkResult ik = solvePositionIk(position, start, std::max(0.0, t0 + o.planning_time - now()), rng);
  r.ik_attempts = ik.attempts;
  if (!ik.success)
  {
    r.message = ik.message;
    r.planning_time = now() - t0;
    return r;
  }
  r.goal = ik.q;
  r.goal_position_error = ik.error;
  if (planJoint(start, ik.q, o, t0 + o.planning_time, r))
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

// ----------------------------------------------------------------------------------- Cartesian path
PlanResult Planner::planCartesianPath(const Config& start, const std::vector<Eigen::Vector3d>& waypoints,
                                      const CartesianOptions& co, const PlanOptions& o)
{
  const double t0 = now();
  const double deadline = t0 + o.planning_time;
  PlanResult r;
  r.message = validateCommon(start, o);  // the planner name too: an unknown one is refused, not ignored
  if (r.message.empty())
    r.message = checkCartesianRequest(model_->eePosition(start), waypoints, co);
  if (!r.message.empty())
  {
    r.planning_time = now() - t0;
    return r;
  }
  const KDL::Rotation orientation = model_->eeFrame(start).M;
  // interpolated targets from the start position through every waypoint
  std::vector<Eigen::Vector3d> targets;
  Eigen::Vector3d prev = model_->eePosition(start);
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
  Eigen::Vector3d last_p = model_->eePosition(start);
  const double dense = denseResolution();
  for (std::size_t k = 0; k < targets.size(); ++k)
  {
    if (now() > deadline)
    {
      stop = "planning time of " + fmtd(o.planning_time) + " s used up";
      break;
    }
    KDL::Frame target(orientation, KDL::Vector(targets[k].x(), targets[k].y(), targets[k].z()));
    Config seed = gantryFirstSeed(*model_, path.back(), targets[k]);
    Config q;
    double err = 0.0;
    if (!ikLma(target, false, seed, q, &err) && !ikLma(target, false, path.back(), q, &err))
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
    if (checker_->inCollision(q, &c))
    {
      stop = "collision at " + fmt(targets[k]) + ": " + contactText(c);
      break;
    }
    if (!motionValid(path.back(), q, dense))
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
  r.fraction = total > 0.0 ? achieved_len.back() / total : 1.0;
  r.path = path;
  r.goal = path.back();
  finish(r, o, t0);
  r.success = path.size() > 1 || total == 0.0;
  std::ostringstream ss;
  ss << "Cartesian path: fraction " << fmtd(r.fraction, 4) << " of " << fmtd(total) << " m through "
     << waypoints.size() << " waypoints (" << targets.size() << " targets)";
  if (!stop.empty())
    ss << "; stopped: " << stop;
  r.message = ss.str();
  if (!r.success)
    r.message = "Cartesian path failed at the first step: " + (stop.empty() ? std::string("no target reached") : stop);
  r.planning_time = now() - t0;
  return r;
}

}  // namespace agsim_planning
