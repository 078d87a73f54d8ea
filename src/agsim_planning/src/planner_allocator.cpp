#include "agsim_planning/planner_allocator.h"

#include <ompl/geometric/planners/est/BiEST.h>
#include <ompl/geometric/planners/est/EST.h>
#include <ompl/geometric/planners/est/ProjEST.h>
#include <ompl/geometric/planners/kpiece/BKPIECE1.h>
#include <ompl/geometric/planners/kpiece/KPIECE1.h>
#include <ompl/geometric/planners/kpiece/LBKPIECE1.h>
#include <ompl/geometric/planners/pdst/PDST.h>
#include <ompl/geometric/planners/prm/LazyPRM.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/geometric/planners/rrt/BiTRRT.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/geometric/planners/sbl/SBL.h>
#include <ompl/geometric/planners/stride/STRIDE.h>

#include <algorithm>
#include <memory>

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace agsim_planning
{
namespace
{
template <class P>
PlannerType entry(const std::string& name, bool first_solution = false)
{
  return { name, [](const ob::SpaceInformationPtr& si) -> ob::PlannerPtr { return std::make_shared<P>(si); },
           first_solution };
}
}  // namespace

const std::vector<PlannerType>& plannerTypes()
{
  // the first four are the thesis' (and the node's since its first landing); RRTstar optimises until
  // the time limit, PRM and LazyPRM stop at their first solution. Left out: LazyRRT (its solve overran
  // a 5 s planning time by 11 s around the box of test_core), TRRT (a cost-map planner: 0 of 5 around
  // that box in 5 s without a state cost), the asymptotically optimal roadmaps and trees besides
  // RRTstar (they use the whole planning time) and the batch planners (FMT, BFMT: a sample count).
  static const std::vector<PlannerType> types = {
    entry<og::RRTConnect>("RRTConnect"), entry<og::RRT>("RRT"),         entry<og::RRTstar>("RRTstar"),
    entry<og::PRM>("PRM", true),         entry<og::BiTRRT>("BiTRRT"),   entry<og::KPIECE1>("KPIECE1"),
    entry<og::BKPIECE1>("BKPIECE1"),     entry<og::LBKPIECE1>("LBKPIECE1"), entry<og::EST>("EST"),
    entry<og::BiEST>("BiEST"),           entry<og::ProjEST>("ProjEST"), entry<og::SBL>("SBL"),
    entry<og::STRIDE>("STRIDE"),         entry<og::PDST>("PDST"),       entry<og::LazyPRM>("LazyPRM", true),
  };
  return types;
}

const std::vector<std::string>& plannerNames()
{
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const auto& t : plannerTypes())
      v.push_back(t.name);
    return v;
  }();
  return names;
}

const PlannerType* findPlanner(const std::string& name)
{
  const auto& types = plannerTypes();
  auto it = std::find_if(types.begin(), types.end(), [&](const PlannerType& t) { return t.name == name; });
  return it == types.end() ? nullptr : &*it;
}

std::string checkPlannerName(const std::string& name)
{
  if (findPlanner(name))
    return std::string();
  std::string known;
  for (const auto& n : plannerNames())
    known += (known.empty() ? "" : ", ") + n;
  return "planner: unknown planner '" + name + "' (known: " + known + ")";
}

}  // namespace agsim_planning
