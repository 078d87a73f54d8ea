#include "agsim_planning/planning_context.h"

#include "agsim_planning/dense_check.h"
#include "agsim_planning/planner_allocator.h"

#include "common.h"

#include <ompl/base/ScopedState.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/util/Console.h>

#include <algorithm>
#include <atomic>
#include <limits>
#include <random>

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace agsim_planning
{
using detail::fmtd;
using detail::now;

namespace
{
std::atomic<unsigned> g_seed_counter{ 1 };

struct OmplLogLevel
{
  OmplLogLevel() { ompl::msg::setLogLevel(ompl::msg::LOG_ERROR); }
};
const OmplLogLevel g_ompl_log_level;

std::vector<Config> extract(const og::PathGeometric& p, std::size_t n)
{
  std::vector<Config> v;
  for (std::size_t i = 0; i < p.getStateCount(); ++i)
    v.push_back(toConfig(p.getState(i), n));
  return v;
}
}  // namespace

PlanningContext::PlanningContext(std::shared_ptr<const RobotModel> model, std::shared_ptr<CollisionChecker> checker)
  : space_(std::make_shared<JointStateSpace>(model)), si_(std::make_shared<ob::SpaceInformation>(space_))
{
  validity_ = std::make_shared<StateValidityChecker>(si_.get(), std::move(model), std::move(checker));
  motion_ = std::make_shared<MotionValidator>(si_.get(), validity_, 0.05);
  si_->setStateValidityChecker(validity_);
  si_->setMotionValidator(motion_);
}

double PlanningContext::denseResolution() const
{
  return agsim_planning::denseResolution(validity_->checker(), planResolution());
}

bool PlanningContext::solve(const Config& start, const Config& goal, const PlanOptions& o, double deadline,
                            std::vector<Config>& path, std::string& why)
{
  const std::size_t n = validity_->model().dof();
  if (RobotModel::distance(start, goal) < 1e-9)
  {
    path = { start };
    return true;
  }
  const PlannerType* type = findPlanner(o.planner);
  if (!type)
  {
    why = checkPlannerName(o.planner);
    return false;
  }
  std::string last_why;
  for (int round = 0; round < 5; ++round)
  {
    double remaining = deadline - now();
    if (remaining <= 0.0)
      break;
    unsigned seed = o.seed != 0 ? o.seed * 7919u + static_cast<unsigned>(round)
                                : static_cast<unsigned>(std::random_device{}()) ^ g_seed_counter++;
    space_->setSamplerSeed(seed);
    og::SimpleSetup ss(si_);
    ob::ScopedState<> st(space_), gl(space_);
    fromConfig(start, st.get());
    fromConfig(goal, gl.get());
    ss.setStartAndGoalStates(st, gl);
    if (type->first_solution)
    {
      // stop at the first solution (the default objective would make a roadmap use all the time)
      auto obj = std::make_shared<ob::PathLengthOptimizationObjective>(si_);
      obj->setCostThreshold(ob::Cost(std::numeric_limits<double>::infinity()));
      ss.setOptimizationObjective(obj);
    }
    ss.setPlanner(type->allocate(si_));
    ss.setup();
    ob::PlannerStatus status = ss.solve(ob::timedPlannerTerminationCondition(remaining));
    const ob::ProblemDefinitionPtr& pdef = ss.getProblemDefinition();
    if (status != ob::PlannerStatus::EXACT_SOLUTION || !pdef->hasExactSolution())
    {
      last_why = "no path found by " + o.planner + " within " + fmtd(o.planning_time) + " s";
      break;
    }
    const auto* solution = pdef->getSolutionPath()->as<og::PathGeometric>();
    std::vector<Config> raw = extract(*solution, n);
    std::vector<Config> simplified;
    if (o.simplify)
    {
      og::PathSimplifier ps(si_);
      double budget = std::min(deadline - now(), 0.25 * o.planning_time);
      if (budget > 0.0)
      {
        og::PathGeometric copy(*solution);
        ps.simplify(copy, ob::timedPlannerTerminationCondition(budget), false);
        simplified = extract(copy, n);
      }
    }
    for (std::vector<Config>* cand : { &simplified, &raw })
    {
      if (cand->empty())
        continue;
      cand->front() = start;
      cand->back() = goal;
      // the re-check may overrun the plan time by 1 s at most
      DenseCheck d = denseCheck(*validity_, *cand, denseResolution(), deadline + 1.0);
      if (d.valid())
      {
        path = *cand;
        return true;
      }
      last_why = "planned path failed the dense re-check: " + d.message;
      if (d.status == CheckStatus::NotChecked)
        break;
    }
  }
  if (last_why.empty())
    last_why = "no path found by " + o.planner + " within " + fmtd(o.planning_time) + " s";
  why = last_why;
  return false;
}

}  // namespace agsim_planning
